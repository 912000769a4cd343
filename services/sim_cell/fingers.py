"""The parallel gripper's fingers: position control with a force limit, or constant-force pinch.

Each finger is a slide joint with one actuator whose gains are switched: a position servo
kp·(q* − q) − kv·q' capped at a force, or a velocity servo towards closed, saturated at
the pinch force, which is a constant force once the pads are blocked by the hose.
"""

from __future__ import annotations

import mujoco
import numpy as np

from services.sim_cell.mjcf.gripper import FINGER_KP_N_PER_M, FINGER_KV_N_S_PER_M
from shared.arrays import F64Array

MAX_PINCH_N = 50.0
DEFAULT_FINGER_FORCE_N = 20.0
FINGER_CLOSE_SPEED_M_S = 0.1
"""Each finger's closing speed limit in force mode (slamming shut at 5 N tunnels the hose)."""
FINGER_CLOSE_GAIN_N_S_PER_M = 200.0


class Fingers:
    """The two finger actuators and joints of a model with a gripper."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, max_opening_m: float) -> None:
        """Fingers of the model, opened to ``max_opening_m`` (placed there at once)."""
        self.model, self.data = model, data
        self.max_opening_m = max_opening_m
        self.pad_geoms = np.array([model.geom("pad0").id, model.geom("pad1").id])
        self.qadr = np.array([model.jnt_qposadr[model.joint(f"finger{k}").id] for k in (0, 1)])
        self._actuators = [model.actuator(f"finger{k}").id for k in (0, 1)]
        self.command(opening_m=max_opening_m)
        data.qpos[self.qadr] = 0.5 * max_opening_m

    def command(self, opening_m: float | None = None, pinch_force_n: float | None = None) -> None:
        """Command the fingers.

        - ``opening_m`` only: go to that opening (each finger at opening/2), up to 20 N.
        - ``pinch_force_n`` only: close at up to 0.1 m/s per finger, then press with that
          constant force per pad (force control).
        - both: go to that opening, pushing with at most ``pinch_force_n``.
        """
        if opening_m is None and pinch_force_n is None:
            raise ValueError("set_gripper needs opening_m, pinch_force_n or both")
        if opening_m is not None and not 0.0 <= opening_m <= self.max_opening_m:
            raise ValueError(f"opening_m must be in [0, {self.max_opening_m}], got {opening_m}")
        if pinch_force_n is not None and not 0.0 < pinch_force_n <= MAX_PINCH_N:
            raise ValueError(f"pinch_force_n must be in (0, {MAX_PINCH_N}], got {pinch_force_n}")
        m = self.model
        for a in self._actuators:
            if opening_m is None:
                if pinch_force_n is None:
                    raise ValueError("unreachable: checked above")
                m.actuator_gainprm[a, 0] = FINGER_CLOSE_GAIN_N_S_PER_M
                m.actuator_biasprm[a, :3] = (0.0, 0.0, -FINGER_CLOSE_GAIN_N_S_PER_M)
                m.actuator_forcerange[a] = (-pinch_force_n, pinch_force_n)
                self.data.ctrl[a] = -FINGER_CLOSE_SPEED_M_S
            else:
                limit = DEFAULT_FINGER_FORCE_N if pinch_force_n is None else pinch_force_n
                m.actuator_gainprm[a, 0] = FINGER_KP_N_PER_M
                m.actuator_biasprm[a, :3] = (0.0, -FINGER_KP_N_PER_M, -FINGER_KV_N_S_PER_M)
                m.actuator_forcerange[a] = (-limit, limit)
                self.data.ctrl[a] = 0.5 * opening_m

    def opening_m(self) -> float:
        """Measured distance between the pad faces in m."""
        return float(np.sum(self.data.qpos[self.qadr]))

    def positions_m(self) -> F64Array:
        """Each pad face's distance (2,) in m from the TCP's x–z plane (finger 0 on −y)."""
        return np.array(self.data.qpos[self.qadr], dtype=np.float64)
