"""The TCP's motion: queued linear moves that the palm servos' set-points follow.

The set-points are (x, y, z, yaw, pitch, roll) in m and rad, R = Rz·Ry·Rx, held as the
servos' activations; MuJoCo integrates them from the commanded rates (act' = ctrl), with
velocity feed-forward, so a linear move needs no per-step Python and the world may step in
chunks (never across the end of a move). The measured pose lags a fraction of a millimetre
and yields a little under contact, like a real arm.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from shared import rotations
from shared.arrays import F64Array

MAX_ANGULAR_SPEED_RAD_S = 1.0
MAX_SPEED_M_S = 0.5
TCP_AXES = ("x", "y", "z", "yaw", "pitch", "roll")


@dataclass
class _Move:
    """A queued linear move as set-points (x, y, z, yaw, pitch, roll) and a step count."""

    start: F64Array
    end: F64Array
    steps: int
    done: int = 0


class TcpMotion:
    """The palm's six servos and the queue of linear moves they follow."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, start: F64Array) -> None:
        """Servos of the model's ``tcp_*`` joints, placed and held at ``start`` (6,)."""
        self.model, self.data = model, data
        self._dt = float(model.opt.timestep)
        self.body = model.body("tcp").id
        qadr = np.array([model.jnt_qposadr[model.joint(f"tcp_{n}").id] for n in TCP_AXES])
        self._act = np.array(
            [model.actuator_actadr[model.actuator(f"tcp_{n}").id] for n in TCP_AXES],
            dtype=np.int64,
        )
        self._servo = np.array([model.actuator(f"tcp_{n}").id for n in TCP_AXES])
        self._ff = np.array([model.actuator(f"tcp_{n}_ff").id for n in TCP_AXES])
        data.qpos[qadr] = start
        data.act[self._act] = start
        self._moves: list[_Move] = []

    @property
    def done(self) -> bool:
        """True when no move is queued or running (the set-point has arrived)."""
        return not self._moves

    def steps_left(self) -> int:
        """Physics steps until the running move ends (0 when none runs)."""
        return self._moves[0].steps - self._moves[0].done if self._moves else 0

    def move_linear(
        self,
        target_position_m: Sequence[float] | F64Array,
        target_orientation_wxyz: Sequence[float] | F64Array,
        speed_m_s: float,
    ) -> None:
        """Queue a straight-line move of the TCP to a pose at ``speed_m_s`` (≤ 0.5 m/s).

        Position and yaw/pitch/roll are interpolated linearly, which is the slerp for turns
        about one axis and close to it for small turns; the move takes the longer of
        distance / speed and rotation angle / 1 rad/s, rounded up to whole steps.
        """
        p = np.asarray(target_position_m, dtype=np.float64)
        q = np.asarray(target_orientation_wxyz, dtype=np.float64)
        if p.shape != (3,) or not np.all(np.isfinite(p)):
            raise ValueError(f"target_position_m must be 3 finite numbers, got {p}")
        if q.shape != (4,) or not np.all(np.isfinite(q)) or abs(np.linalg.norm(q) - 1) > 1e-3:
            raise ValueError(f"target_orientation_wxyz must be a unit quaternion, got {q}")
        if not 0.0 < speed_m_s <= MAX_SPEED_M_S:
            raise ValueError(f"speed_m_s must be in (0, {MAX_SPEED_M_S}], got {speed_m_s}")
        q = q / np.linalg.norm(q)
        start = self._moves[-1].end if self._moves else self.setpoint()
        angles = rotations.to_zyx(q)
        angles = start[3:] + (angles - start[3:] + np.pi) % (2 * np.pi) - np.pi  # unwrap
        end = np.concatenate((p, angles))
        dist = float(np.linalg.norm(p - start[:3]))
        angle = float(rotations.angle_between(rotations.from_zyx(start[3:]), q))
        duration = max(dist / speed_m_s, angle / MAX_ANGULAR_SPEED_RAD_S)
        steps = max(1, math.ceil(duration / self._dt - 1e-9))
        self._moves.append(_Move(start, end, steps))
        if len(self._moves) == 1:
            self._begin()

    def stop(self) -> None:
        """Drop every queued move; the TCP holds its current set-point."""
        self._moves.clear()
        self._set_rates(np.zeros(6))

    def advance(self, steps: int) -> None:
        """``steps`` physics steps have passed: end the running move if it is through."""
        if not self._moves:
            return
        mv = self._moves[0]
        mv.done += steps
        if mv.done < mv.steps:
            return
        self.data.act[self._act] = mv.end  # exact, whatever the integration did
        self._moves.pop(0)
        if self._moves:
            self._begin()
        else:
            self._set_rates(np.zeros(6))

    def pose(self) -> tuple[F64Array, F64Array]:
        """Measured TCP pose: position (3,) in m and orientation (4,) wxyz in {W}."""
        return self.data.xpos[self.body].copy(), self.data.xquat[self.body].copy()

    def setpoint(self) -> F64Array:
        """(x, y, z, yaw, pitch, roll) set-points (6,) in m and rad, the servos' activations."""
        return np.array(self.data.act[self._act], dtype=np.float64)

    def _set_rates(self, rates: F64Array) -> None:
        ctrl = self.data.ctrl
        ctrl[self._servo] = rates
        ctrl[self._ff] = rates

    def _begin(self) -> None:
        mv = self._moves[0]
        self.data.act[self._act] = mv.start
        self._set_rates((mv.end - mv.start) / (mv.steps * self._dt))
