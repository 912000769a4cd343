"""`cableroute recording video REC.mcap OUT.mp4`: a route drawn afterwards from its recording.

The scene (`routing.scene`), the simulated hose (`sim.truth`: its vertices) and the robot
(`sim.robot`, else `robot.state`: the TCP pose and the gripper's opening) are read back;
the scene's MuJoCo model is built again with the simulated cell's own builder, posed for
every frame from the recording (no physics is stepped: the hose between two truth samples
is interpolated, the robot is its latest state, `video_timing`) and drawn by MuJoCo's
offscreen renderer, headless (MUJOCO_GL=egl, the default, or osmesa). The frames are
written as H.264 MP4 by imageio-ffmpeg. Times are the senders' stamps in s from the route's
start; the video runs from the route's start to `tail_s` after its summary, within the
time both streams cover (an end the recording lacks is where they do).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from services.commands.exit_codes import EXIT_BAD_INPUT, EXIT_CANNOT_RUN, EXIT_DONE, fail
from services.commands.mujoco_view import ELEVATION_DEG, Offscreen, RenderError, view_of
from services.commands.outputs import video_file
from services.commands.video_timing import FramePlan, plan_frames
from services.recorder.drivers.mcap_read import RecordingError, iter_recorded
from shared.arrays import F64Array
from shared.errors import ConfigError, DecodeError
from shared.gripper import GripperGeometry
from shared.messages import (
    RobotState,
    RouteSummary,
    SceneAnnouncement,
    SimRobotState,
    SimTruth,
)
from shared.scene import Scene

FPS = 25.0
SIZE = (640, 480)
TAIL_S = 1.0
"""The video goes on this long past the route's summary: the last move is seen to end."""
_TCP_JOINTS = ("x", "y", "z", "yaw", "pitch", "roll")


@dataclass(frozen=True)
class Track:
    """What a video shows, read from a recording (times in s from `t0_ns`).

    hose_m is (T, n + 1, 3) m at hose_s (T,); tcp_m (R, 3) m, tcp_wxyz (R, 4) and
    opening_m (R,) m at robot_s (R,); route_s the route's start (0, the scene's
    announcement) and end (its summary) as far as they are recorded.
    """

    scene: Scene
    t0_ns: int
    hose_s: F64Array
    hose_m: F64Array
    robot_s: F64Array
    tcp_m: F64Array
    tcp_wxyz: F64Array
    opening_m: F64Array
    route_s: tuple[float | None, float | None]


_WANTED: frozenset[str] = frozenset(
    m.schema_name() for m in (SimTruth, SimRobotState, RobotState, SceneAnnouncement, RouteSummary)
)


def _messages(path: Path) -> Iterator[object]:
    for rec in iter_recorded(path):
        if rec.schema_name in _WANTED:
            try:
                yield rec.decode()
            except DecodeError:
                continue  # a sample we cannot read is left out of the video


def load_track(path: Path) -> Track:
    """The scene, hose and robot of a recording; RecordingError naming what is missing."""
    scene: Scene | None = None
    start_ns: int | None = None
    end_ns: int | None = None
    truths: list[SimTruth] = []
    sim_robot: list[SimRobotState] = []
    gateway: list[RobotState] = []
    for msg in _messages(path):
        if isinstance(msg, SceneAnnouncement) and scene is None:
            scene, start_ns = msg.scene, msg.stamp_ns
        elif isinstance(msg, RouteSummary) and end_ns is None:
            end_ns = msg.stamp_ns
        elif isinstance(msg, SimTruth):
            truths.append(msg)
        elif isinstance(msg, SimRobotState):
            sim_robot.append(msg)
        elif isinstance(msg, RobotState):
            gateway.append(msg)
    if scene is None:
        raise RecordingError(f"{path}: no scene (routing.scene): not the recording of a route")
    if not truths:
        raise RecordingError(
            f"{path}: no simulated hose (sim.truth): a video needs a route on the simulated cell"
        )
    robot: list[SimRobotState | RobotState] = [*sim_robot] if sim_robot else [*gateway]
    if not robot:
        raise RecordingError(f"{path}: no robot state (sim.robot or robot.state)")
    n = len(truths[0].centreline_m)
    if any(len(t.centreline_m) != n for t in truths):
        raise RecordingError(f"{path}: sim.truth changes its number of hose vertices")
    truths.sort(key=lambda m: m.stamp_ns)
    robot.sort(key=lambda m: m.stamp_ns)
    t0 = start_ns if start_ns is not None else truths[0].stamp_ns
    route = (None if start_ns is None else 0.0, None if end_ns is None else (end_ns - t0) / 1e9)
    return Track(
        scene=scene,
        t0_ns=t0,
        hose_s=np.array([(m.stamp_ns - t0) / 1e9 for m in truths]),
        hose_m=np.stack([m.centreline_m for m in truths]),
        robot_s=np.array([(m.stamp_ns - t0) / 1e9 for m in robot]),
        tcp_m=np.stack([m.tcp.position_m for m in robot]),
        tcp_wxyz=np.stack([m.tcp.orientation_wxyz for m in robot]),
        opening_m=np.array([m.gripper_opening_m for m in robot]),
        route_s=route,
    )


class PosedCell:
    """The scene's MuJoCo model with `gripper` (default: the simulated cell's), posed from
    recorded states (kinematics only)."""

    def __init__(
        self, scene: Scene, n_vertices: int, gripper: GripperGeometry | None = None
    ) -> None:
        import mujoco

        from services.sim_cell.mjcf.cell import scene_model

        cell = scene_model(scene, gripper or GripperGeometry(), n_edges=n_vertices - 1)
        self.model = mujoco.MjModel.from_xml_string(cell.xml)
        self.data = mujoco.MjData(self.model)
        m, layout = self.model, cell.layout
        for clamp in layout.clamps:  # the end clips hold their vertices where the world does
            body = m.body(clamp.name).id
            m.body_pos[body] = clamp.position_m
            m.body_quat[body] = clamp.quat_wxyz
        self.free = np.array(  # the vertices the end clips do not hold
            [v for v in range(layout.n_edges + 1) if v not in layout.pinned], dtype=np.int64
        )
        first = np.array([m.jnt_qposadr[m.joint(f"hv{v}_x").id] for v in self.free])
        self._vertex_q = first[:, None] + np.arange(3)
        self._rest = layout.rest_m[self.free]
        self._tcp_q = np.array([m.jnt_qposadr[m.joint(f"tcp_{n}").id] for n in _TCP_JOINTS])
        self._finger_q = np.array([m.jnt_qposadr[m.joint(f"finger{k}").id] for k in (0, 1)])

    def pose(self, hose_m: F64Array, tcp_m: F64Array, wxyz: F64Array, opening_m: float) -> None:
        """Hose vertices (n + 1, 3) m, TCP position (3,) m and orientation (w, x, y, z), and
        the opening (m, shared by the two fingers); the model's poses follow."""
        import mujoco
        from scipy.spatial.transform import Rotation

        q = self.data.qpos
        q[self._vertex_q] = hose_m[self.free] - self._rest
        yaw_pitch_roll = Rotation.from_quat(wxyz, scalar_first=True).as_euler("ZYX")
        q[self._tcp_q] = np.concatenate([tcp_m, yaw_pitch_roll])  # T(p)·Rz·Ry·Rx
        q[self._finger_q] = 0.5 * opening_m
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_flex(self.model, self.data)


@dataclass(frozen=True)
class VideoReport:
    """What was written: frames, the video's length (s) and the recorded span (s)."""

    path: Path
    frames: int
    video_s: float
    span_s: tuple[float, float]


def render_video(
    recording: Path,
    out: Path,
    *,
    fps: float = FPS,
    size: tuple[int, int] = SIZE,
    speed: float = 1.0,
    tail_s: float = TAIL_S,
) -> VideoReport:
    """Render `recording` into the MP4 `out` (size (width, height) in pixels, even)."""
    import imageio_ffmpeg
    from tqdm import tqdm

    if fps <= 0.0 or speed <= 0.0:
        raise ConfigError(f"fps {fps:g} and speed {speed:g}: both must be > 0")
    if min(size) < 16 or size[0] % 2 or size[1] % 2:
        raise ConfigError(f"video size {size[0]}x{size[1]}: both sides even and at least 16")
    out = video_file(out)
    track = load_track(recording)
    start, end = track.route_s
    within = (-math.inf if start is None else start, math.inf if end is None else end + tail_s)
    try:
        plan: FramePlan = plan_frames(
            track.hose_s, track.robot_s, fps, speed=speed, within_s=within
        )
    except ValueError as exc:
        raise RecordingError(f"{recording}: {exc}") from None
    try:
        cell = PosedCell(track.scene, track.hose_m.shape[1])
    except ValueError as exc:  # the builder or MuJoCo refused the recorded scene
        raise RecordingError(f"{recording}: cannot build the scene's model: {exc}") from None
    view = Offscreen(cell.model, size)
    seen = np.vstack([track.hose_m[0], track.tcp_m])
    lookat, distance, azimuth = view_of(track.scene, seen, size, float(cell.model.vis.global_.fovy))
    view.camera.lookat[:] = lookat
    view.camera.distance = distance
    view.camera.azimuth = azimuth
    view.camera.elevation = ELEVATION_DEG
    writer = imageio_ffmpeg.write_frames(
        str(out),
        size,
        fps=fps,
        codec="libx264",
        pix_fmt_out="yuv420p",
        macro_block_size=2,
        ffmpeg_log_level="error",
    )
    try:
        writer.send(None)
        for k in tqdm(range(len(plan.times_s)), unit="frame", desc="video", disable=None):
            w = plan.hose_weight[k]
            hose = (1.0 - w) * track.hose_m[plan.hose_before[k]]
            hose += w * track.hose_m[plan.hose_after[k]]
            r = plan.robot[k]
            cell.pose(hose, track.tcp_m[r], track.tcp_wxyz[r], float(track.opening_m[r]))
            text = f"{track.scene.name}   t {plan.times_s[k]:6.2f} s"
            writer.send(view.render(cell.data, text))
    except (OSError, RuntimeError) as exc:  # ffmpeg refused the file or died
        raise RenderError(f"{out}: the video writer failed: {exc}") from None
    finally:
        view.close()
        writer.close()  # ends ffmpeg: the file is complete once this returns
    span = (float(plan.times_s[0]), float(plan.times_s[-1]))
    return VideoReport(out, len(plan.times_s), len(plan.times_s) / fps, span)


def video_size(text: str) -> tuple[int, int]:
    """`WIDTHxHEIGHT` in pixels (argparse type)."""
    width, sep, height = text.lower().partition("x")
    if not sep or not width.isdigit() or not height.isdigit():
        raise argparse.ArgumentTypeError(f"{text!r}: give the size as WIDTHxHEIGHT, e.g. 640x480")
    return int(width), int(height)


def make_video(
    recording: Path,
    out: Path,
    command: str,
    *,
    fps: float = FPS,
    size: tuple[int, int] = SIZE,
    speed: float = 1.0,
) -> int:
    """Render and say what was written; errors as one line with their exit code."""
    try:
        report = render_video(recording, out, fps=fps, size=size, speed=speed)
    except (RecordingError, ConfigError) as exc:
        return fail(command, exc, EXIT_BAD_INPUT)
    except RenderError as exc:
        return fail(command, exc, EXIT_CANNOT_RUN)
    a, b = report.span_s
    print(
        f"video              {report.path} ({report.frames} frames, {report.video_s:.1f} s "
        f"at {fps:g} fps: recorded {a:.1f}–{b:.1f} s)"
    )
    return EXIT_DONE


def video_of_route(new_recordings: list[Path], out: Path) -> int:
    """`route --video`: the video of the one recording the route left."""
    if len(new_recordings) != 1:
        found = ", ".join(p.name for p in new_recordings) or "none"
        why = f"--video: the route left not one new recording but {found}"
        return fail("route", why, EXIT_CANNOT_RUN)
    return make_video(new_recordings[0], out, "route --video")


def add_video_options(parser: argparse.ArgumentParser) -> None:
    """--fps, --speed and --size."""
    parser.add_argument("--fps", type=float, default=FPS, help=f"frames per second ({FPS:g})")
    parser.add_argument(
        "--speed", type=float, default=1.0, help="play this many times faster than recorded"
    )
    parser.add_argument(
        "--size", type=video_size, default=SIZE, help="WIDTHxHEIGHT in pixels (640x480)"
    )


def _video(args: argparse.Namespace) -> int:
    return make_video(
        Path(args.file),
        Path(args.out),
        "recording video",
        fps=args.fps,
        size=args.size,
        speed=args.speed,
    )


def register(rec_sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add `recording video`."""
    p = rec_sub.add_parser("video", help="an MP4 of a simulated route, drawn with MuJoCo")
    p.add_argument("file", help="the route's recording (.mcap)")
    p.add_argument("out", help="the video file (.mp4)")
    add_video_options(p)
    p.set_defaults(func=_video)
