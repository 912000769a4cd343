"""SimWorld: the simulated cell as a synchronous object (MuJoCo behind it).

One ``SimWorld`` owns one MuJoCo model and data. Nothing here sleeps or reads a clock: the
caller steps it (``step(n)``, 1 ms per step) and reads state between steps. Frames:
world {W} z up; the TCP frame {E} as in ../shared/docs/method.md (x along the cable, y the
fingers' closing axis, z from the fingertips back to the wrist); quaternions (w, x, y, z).
With the identity orientation the gripper hangs fingertips-down and closes along world y.

It is a facade over its parts, each also reachable as an attribute: ``motion``
(``motion.TcpMotion``: queued linear moves of the TCP), ``fingers`` (``fingers.Fingers``),
``taxels`` (``taxels.TaxelImage``: the pads' image), ``touches`` (``contacts.Touches``:
gripper against clips and obstacles), ``hose`` (``hose_truth.HoseTruth``), ``clamps``
(``clamp_forces.ClampReactions``) and ``clips`` (``clip_capture.ClipCaptures``). Clip 1 and
clip N hold the hose ends for good (pinned vertices); the hose passes through clip bodies
(only the gripper collides with them) and an intermediate clip holds it once captured.
``disturb`` is a test's hook: it pushes the hose between the pads (``disturbance``).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np
import numpy.typing as npt

from services.sim_cell.clamp_forces import ClampReactions
from services.sim_cell.clip_capture import ClipCaptures
from services.sim_cell.compile import compile_cell
from services.sim_cell.contacts import Touches, sample_contacts
from services.sim_cell.disturbance import Push, out_of_fingers_m, push_hose
from services.sim_cell.events import Contact, Event, HoseDisturbed
from services.sim_cell.fingers import Fingers
from services.sim_cell.hose_truth import HoseTruth
from services.sim_cell.mjcf.cell import CellModel, scene_model
from services.sim_cell.motion import TcpMotion
from services.sim_cell.taxels import TaxelImage
from shared import rotations
from shared.arrays import F64Array
from shared.errors import DriverError
from shared.gripper import GripperGeometry
from shared.scene import Scene

IntArray = npt.NDArray[np.intp]


class SimWorld:
    """The simulated cell: hose, clips, obstacles and gripper, stepped 1 ms at a time.

    ``SimWorld(scene, gripper_geometry, rng=rng)`` builds the scene's world (hose ends
    held by clip 1 and clip N, initial shape from ``mjcf.shape.initial_shape``) and lets it
    settle for up to ``settle_s`` of simulated time; ``time_s`` then restarts at 0.
    ``rng`` jitters the initial shape by up to ``initial_jitter_m`` (0 by default).
    Contacts and clip pulls are sampled every ``sample_every_steps`` physics steps (the
    taxel image is the mean over those samples); 1 samples every step, 2 (default) halves
    the Python work per simulated second.
    """

    def __init__(
        self,
        scene: Scene,
        gripper_geometry: GripperGeometry | None,
        *,
        rng: np.random.Generator | None,
        n_edges: int = 80,
        settle_s: float = 3.0,
        timestep_s: float = 0.001,
        tcp_start_m: tuple[float, float, float] | None = None,
        initial_jitter_m: float = 0.0,
        sample_every_steps: int = 2,
    ) -> None:
        cell = scene_model(
            scene, gripper_geometry, n_edges=n_edges, timestep_s=timestep_s, tcp_start_m=tcp_start_m
        )
        self._setup(cell, scene, gripper_geometry, rng, initial_jitter_m, sample_every_steps)
        self.settle(settle_s)
        self.data.time = 0.0
        self.taxels.clear()

    @classmethod
    def from_cell(
        cls: type[SimWorld],
        model: CellModel,
        *,
        rng: np.random.Generator | None = None,
        settle_s: float = 0.0,
    ) -> SimWorld:
        """A world from a hand-built ``CellModel`` (no scene: no clips to capture, no gripper
        unless the model has one). Used by the beam tests."""
        world = cls.__new__(cls)
        world._setup(model, None, None, rng, 0.0, 1)
        world.settle(settle_s)
        return world

    def _setup(
        self,
        cell: CellModel,
        scene: Scene | None,
        gripper: GripperGeometry | None,
        rng: np.random.Generator | None,
        jitter_m: float,
        sample_every_steps: int,
    ) -> None:
        if sample_every_steps < 1:
            raise ValueError(f"sample_every_steps must be >= 1, got {sample_every_steps}")
        self._sample_every = sample_every_steps
        self.model, self.data = compile_cell(cell, rng, jitter_m)
        self._dt = float(self.model.opt.timestep)
        self.cell, self.scene, self.gripper = cell, scene, gripper
        m, d = self.model, self.data
        self.clamps = ClampReactions(m, cell.layout)
        self.hose = HoseTruth(m, d, cell.layout)
        self._events: list[Event] = []
        self._hold: tuple[IntArray, IntArray, F64Array, float] | None = None
        self.touches = Touches(m, d, self._events)
        self.taxels = TaxelImage(cell.layout.arcs_m)
        self.clips = (
            None
            if scene is None
            else ClipCaptures(m, d, scene, cell.capture_sites, self.hose, self._events)
        )
        self.motion: TcpMotion | None = None
        self.fingers: Fingers | None = None
        if m.nu > 0:
            self.motion, self.fingers = _robot(m, d, cell, gripper)
        self._pad_geoms = np.zeros(0, np.int64) if self.fingers is None else self.fingers.pad_geoms
        mujoco.mj_forward(m, d)

    @property
    def time_s(self) -> float:
        """Simulated time in s."""
        return float(self.data.time)

    @property
    def timestep_s(self) -> float:
        """The physics step in s."""
        return float(self.model.opt.timestep)

    def step(self, n: int = 1) -> None:
        """Advance the cell by n physics steps.

        MuJoCo runs up to ``sample_every_steps`` steps at a time (never across the end of a
        move); contacts (taxels, collisions) and clip pulls are sampled after each chunk.
        """
        if n < 0:
            raise ValueError(f"n must be >= 0, got {n}")
        m, d = self.model, self.data
        motion, clips, touches = self.motion, self.clips, self.touches
        left = n
        while left > 0:
            chunk = min(left, self._sample_every)
            if motion is not None and not motion.done:
                chunk = min(chunk, motion.steps_left())
            if clips is not None and clips.holding:
                clips.ramp(chunk * self._dt)
            mujoco.mj_step(m, d, nstep=chunk)
            self._keep_held()
            left -= chunk
            if motion is not None:
                motion.advance(chunk)
            if d.ncon:
                sample_contacts(d, touches, self.taxels, self._pad_geoms, self.time_s)
            elif touches.active:
                touches.end(set(), self.time_s)
            if clips is not None and clips.holding:
                clips.check_release(chunk * self._dt, self.time_s)
            self.taxels.count_sample()
        if d.warning.number[int(mujoco.mjtWarning.mjWARN_BADQACC)] > 0:
            raise DriverError(f"simulation diverged (bad qacc) before t = {d.time:.4f} s")

    def settle(self, max_s: float, speed_m_s: float = 1e-4) -> float:
        """Step until every free vertex is slower than ``speed_m_s`` (or ``max_s`` passed).

        Returns the simulated time it took in s (``max_s`` if it never came to rest).
        """
        if max_s < 0:
            raise ValueError(f"max_s must be >= 0, got {max_s}")
        t0 = self.time_s
        while self.time_s - t0 < max_s:
            self.step(10)
            if self.hose.max_speed_m_s() < speed_m_s:
                break
        return self.time_s - t0

    def events(self) -> list[Event]:
        """Drain the events since the last call, in time order."""
        out = list(self._events)
        self._events.clear()
        return out

    def _motion(self) -> TcpMotion:
        if self.motion is None:
            raise DriverError("this world has no gripper")
        return self.motion

    def _fingers(self) -> Fingers:
        if self.fingers is None:
            raise DriverError("this world has no gripper")
        return self.fingers

    def move_linear(
        self,
        target_position_m: Sequence[float] | F64Array,
        target_orientation_wxyz: Sequence[float] | F64Array,
        speed_m_s: float,
    ) -> None:
        """Queue a straight-line TCP move at ``speed_m_s`` (``TcpMotion.move_linear``)."""
        self._motion().move_linear(target_position_m, target_orientation_wxyz, speed_m_s)

    def stop(self) -> None:
        """Drop every queued move; the TCP holds its current set-point."""
        self._motion().stop()

    @property
    def motion_done(self) -> bool:
        """True when no move is queued or running (the set-point has arrived)."""
        return self._motion().done

    def tcp_pose(self) -> tuple[F64Array, F64Array]:
        """Measured TCP pose: position (3,) in m and orientation (4,) wxyz in {W}."""
        return self._motion().pose()

    def tcp_setpoint(self) -> tuple[F64Array, F64Array]:
        """Commanded TCP pose now: position (3,) m, orientation (4,) wxyz."""
        sp = self._motion().setpoint()
        return sp[:3].copy(), rotations.from_zyx(sp[3:])

    def set_gripper(
        self, opening_m: float | None = None, pinch_force_n: float | None = None
    ) -> None:
        """Command the fingers (``Fingers.command``)."""
        self._fingers().command(opening_m, pinch_force_n)

    def gripper_opening_m(self) -> float:
        """Measured distance between the pad faces in m."""
        return self._fingers().opening_m()

    def pad_forces(self, reset: bool = True) -> F64Array:
        """Mean taxel forces (2, 5, 4) in N since the last reset, per shared.tactile_layout.

        ``reset`` starts a new averaging window. Before any step of a window: zeros.
        """
        self._fingers()
        return self.taxels.mean(reset)

    def collisions(self) -> list[Contact]:
        """Gripper geoms touching (distance < 0) a clip or an obstacle after the last step."""
        return self.touches.current()

    def clearance_m(self, gripper_part: str, fixture_geom: str, max_m: float = 0.1) -> float:
        """Signed distance in m between a gripper geom and a fixture geom (mj_geomDistance)."""
        return self.touches.clearance_m(gripper_part, fixture_geom, max_m)

    def hose_centreline(self) -> F64Array:
        """Hose vertex positions (n+1, 3) in m, from the cable's start to its end."""
        return self.hose.centreline()

    def hose_in_tcp(self) -> F64Array:
        """Hose vertices (n+1, 3) in the TCP frame {E}, m."""
        return self.hose.in_frame(*self.tcp_pose())

    def hose_point(self, arc_m: float) -> tuple[F64Array, F64Array]:
        """Hose point (3,) and unit tangent (3,) at rest arc length ``arc_m`` (linear interp.)."""
        return self.hose.point(arc_m)

    def edge_strain(self) -> F64Array:
        """Relative stretch of every edge (n,), dimensionless."""
        return self.hose.edge_strain()

    def max_hose_speed_m_s(self) -> float:
        """Fastest free hose vertex's speed in m/s."""
        return self.hose.max_speed_m_s()

    def clamp_forces(self) -> F64Array:
        """Force (n_clamps, 3) in N the hose exerts on each clamp (``ClampReactions``)."""
        return self.clamps.forces(self.data)

    def out_of_fingers_m(self) -> F64Array:
        """The push (3,) m in {E} that takes the hose out of the fingers, down past the
        fingertips (``disturbance.out_of_fingers_m``)."""
        self._fingers()
        return out_of_fingers_m(self._geometry(), self.hose.layout.radius_m)

    def disturb(self, displacement_e_m: Sequence[float] | F64Array, hold_s: float = 0.0) -> Push:
        """Move the hose between the pads by ``displacement_e_m`` (3,) m in {E} at once
        (``disturbance.push_hose``) and keep the moved stretch there for ``hold_s`` (a hand
        holding it; then it is let go); a ``HoseDisturbed`` event says what moved.

        ValueError when no hose lies between the pads, a clip holds it there, or the push
        would carry it through a pad.
        """
        fingers = self._fingers()
        held = np.zeros(self.hose.layout.n_edges + 1, dtype=np.bool_)
        held[list(self.hose.layout.pinned)] = True
        if self.clips is not None:
            held[list(self.clips.held_vertices())] = True
        push = push_hose(
            self.model,
            self.data,
            self.hose,
            held,
            self.tcp_pose(),
            self._geometry(),
            fingers.opening_m(),
            np.asarray(displacement_e_m, dtype=np.float64),
        )
        self._events.append(
            HoseDisturbed(self.time_s, push.displacement_e_m, push.arc_m, push.moved, push.reach_m)
        )
        if hold_s > 0:
            index = push.qpos_index
            self._hold = (index, push.dof_index, self.data.qpos[index].copy(), self.time_s + hold_s)
        return push

    def _keep_held(self) -> None:
        """Put a held push's vertices back where the push left them, at rest, until its
        time is up."""
        if self._hold is None:
            return
        index, dofs, positions, until_s = self._hold
        if self.time_s >= until_s:
            self._hold = None
            return
        self.data.qpos[index] = positions
        self.data.qvel[dofs] = 0.0

    def _geometry(self) -> GripperGeometry:
        return self.gripper if self.gripper is not None else GripperGeometry()

    def _clips(self) -> ClipCaptures:
        if self.clips is None:
            raise DriverError("this world was built without a scene")
        return self.clips

    def try_capture(self, clip_index: int) -> bool:
        """Capture the hose in intermediate clip ``clip_index`` if it lies in the clip."""
        return self._clips().try_capture(clip_index, self.time_s)

    def captured(self) -> frozenset[int]:
        """Indices of the intermediate clips holding the hose now."""
        return frozenset() if self.clips is None else self.clips.captured()

    def clip_forces(self) -> F64Array:
        """Force (n_clips, 3) in N that the hose exerts on each clip, in {W}
        (``ClipCaptures.forces``; the end clips' from ``clamp_forces``)."""
        return self._clips().forces(self.clamp_forces())


def _robot(
    model: mujoco.MjModel, data: mujoco.MjData, cell: CellModel, gripper: GripperGeometry | None
) -> tuple[TcpMotion, Fingers]:
    """The palm's motion and the fingers of a model with a gripper, at the cell's start."""
    if cell.gripper_start is None:
        raise DriverError("the cell model has no gripper")
    (x, y, z), yaw = cell.gripper_start
    motion = TcpMotion(model, data, np.array([x, y, z, yaw, 0.0, 0.0]))
    geometry = gripper if gripper is not None else GripperGeometry()
    return motion, Fingers(model, data, geometry.max_opening_m)
