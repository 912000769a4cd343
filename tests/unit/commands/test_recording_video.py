"""`recording video` on a small recording written here: the model posed exactly as recorded,
the frames drawn headless, and the MP4 read back with imageio-ffmpeg (frames and size)."""

from __future__ import annotations

import subprocess
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest

from services.cli import run
from services.commands.exit_codes import EXIT_BAD_INPUT, EXIT_DONE
from services.commands.mujoco_view import Offscreen
from services.commands.recording_video import PosedCell, load_track
from services.commands.video_timing import frame_times_s
from services.recorder.drivers.mcap_file import McapSink
from shared import keys
from shared.codec import encode, encoding_for
from shared.messages import (
    Message,
    Pose,
    RouteSummary,
    SceneAnnouncement,
    SimRobotState,
    SimTruth,
)
from shared.scene import Scene
from shared.testing import two_clip_scene

pytestmark = pytest.mark.timeout(300)  # software GL on a loaded 2-core host

CELL = "vid"
T0_NS = 1_800_000_000_000_000_000
N_VERTICES = 21
TRUTH_HZ, ROBOT_HZ = 10.0, 50.0
RECORDED_S = 2.0
SUMMARY_S = 1.5  # the route ends here; the video runs TAIL_S past it, as far as truth goes


def _hose(scene: Scene, t_s: float) -> np.ndarray:
    """A hose through the clips' line, swaying sideways with time (N_VERTICES, 3) m."""
    a, b = (np.array(c.position_m) for c in (scene.clips[0], scene.clips[-1]))
    s = np.linspace(-0.25, 1.25, N_VERTICES)[:, None]
    line = a + s * (b - a)
    sway = 0.04 * np.sin(np.pi * np.clip(s[:, 0], 0.0, 1.0)) * np.cos(2.0 * t_s)
    return np.asarray(line + np.outer(sway, [0.0, 1.0, 0.0]))


def _tcp(t_s: float) -> np.ndarray:
    return np.array([0.35 + 0.2 * t_s, 0.02, 0.2 - 0.03 * t_s])


QUAT = np.array([0.0, 1.0, 0.0, 0.0])  # TCP pointing down: 180° about x


def _write(sink: McapSink, topic: str, msg: Message, t_ns: int) -> None:
    stamped = msg.model_copy(update={"stamp_ns": t_ns})
    sink.write(keys.topic(topic).key(CELL), encode(stamped), encoding_for(type(msg)), t_ns)


def _record(path: Path, scene: Scene, *, truth: bool = True) -> None:
    sink = McapSink.create(path)
    _write(sink, "routing.scene", SceneAnnouncement(scene=scene, route_id="r"), T0_NS)
    for k in range(int(RECORDED_S * ROBOT_HZ) + 1):
        t = k / ROBOT_HZ
        state = SimRobotState(
            sim_time_s=t,
            tcp=Pose.of(_tcp(t), QUAT),
            gripper_opening_m=0.02 + 0.01 * t,
            moving=True,
        )
        _write(sink, "sim.robot", state, T0_NS + round(t * 1e9))
    for k in range(int(RECORDED_S * TRUTH_HZ) + 1 if truth else 0):
        t = k / TRUTH_HZ
        shape = SimTruth(
            sim_time_s=t, centreline_m=_hose(scene, t), captured=(), clip_forces_n=np.zeros((0, 3))
        )
        _write(sink, "sim.truth", shape, T0_NS + round(t * 1e9))
    summary = RouteSummary(
        route_id="r",
        outcome="routed",
        reason="",
        clips_inserted=(),
        collisions=0,
        max_bending_strain=0.0,
        steps=1,
        compute_s=0.1,
        motion_s=1.0,
        executed_path_m=np.zeros((0, 3)),
    )
    _write(sink, "routing.summary", summary, T0_NS + round(SUMMARY_S * 1e9))
    sink.close()


def _read_back(path: Path) -> tuple[tuple[int, int], float, np.ndarray]:
    """(width, height), frame rate and frames (k, height, width, 3) of a video, read back
    with imageio-ffmpeg: its reader for the stream's header, its ffmpeg for the frames.

    The reader is closed while its ffmpeg still runs (the frames are more than a pipe
    holds), the case in which it closes its pipes; one read to the end leaves them open.
    """
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    reader.close()
    width, height = meta["size"]
    decode = [imageio_ffmpeg.get_ffmpeg_exe(), "-v", "error", "-i", str(path)]
    decode += ["-f", "rawvideo", "-pix_fmt", "rgb24", "-"]
    raw = subprocess.run(decode, capture_output=True, check=True, timeout=120).stdout
    frames = np.frombuffer(raw, dtype=np.uint8).reshape(-1, height, width, 3)
    return (width, height), float(meta["fps"]), frames


def test_the_model_takes_the_recorded_hose_and_gripper_exactly() -> None:
    scene = two_clip_scene()
    cell = PosedCell(scene, N_VERTICES)
    hose = _hose(scene, 0.7)
    cell.pose(hose, _tcp(0.7), QUAT, 0.03)
    free = cell.free
    assert len(free) > N_VERTICES // 2
    np.testing.assert_allclose(np.asarray(cell.data.flexvert_xpos)[free], hose[free], atol=1e-9)
    tcp = cell.model.body("tcp").id
    np.testing.assert_allclose(cell.data.xpos[tcp], _tcp(0.7), atol=1e-12)
    q = cell.data.xquat[tcp]
    assert abs(float(q @ QUAT)) == pytest.approx(1.0, abs=1e-12)
    fingers = [cell.model.jnt_qposadr[cell.model.joint(f"finger{k}").id] for k in (0, 1)]
    np.testing.assert_allclose(cell.data.qpos[fingers], [0.015, 0.015])


def test_a_frame_is_drawn_from_the_pose_alone() -> None:
    scene = two_clip_scene()
    cell = PosedCell(scene, N_VERTICES)
    view = Offscreen(cell.model, (96, 64))
    try:
        view.camera.lookat[:] = [0.55, 0.0, 0.1]
        view.camera.distance = 1.0
        view.camera.elevation = -30.0
        cell.pose(_hose(scene, 0.0), _tcp(0.0), QUAT, 0.02)
        first = view.render(cell.data, "")
        again = view.render(cell.data, "")
        cell.pose(_hose(scene, 0.0), _tcp(1.0), QUAT, 0.02)
        moved = view.render(cell.data, "")
    finally:
        view.close()
    assert first.shape == (64, 96, 3)
    assert first.dtype == np.uint8
    np.testing.assert_array_equal(first, again)  # no physics: same pose, same picture
    assert np.any(first != moved)


def test_recording_video_writes_every_frame_at_its_size(tmp_path: Path) -> None:
    rec, out = tmp_path / "run.mcap", tmp_path / "video" / "run.mp4"
    scene = two_clip_scene()
    _record(rec, scene)
    track = load_track(rec)
    start, end = track.route_s
    assert start == 0.0
    assert end == pytest.approx(SUMMARY_S)
    assert track.hose_m.shape == (int(RECORDED_S * TRUTH_HZ) + 1, N_VERTICES, 3)
    fps = 10.0
    code = run(["recording", "video", str(rec), str(out), "--fps", "10", "--size", "160x112"])
    assert code == EXIT_DONE
    size, rate, images = _read_back(out)
    assert size == (160, 112)
    assert rate == pytest.approx(fps)
    # From the route's start (0 s) to the truth's last sample (2 s < 1.5 s + TAIL_S).
    assert len(images) == len(frame_times_s(0.0, RECORDED_S, fps)) == 21
    assert np.abs(images[0].astype(int) - images[-1].astype(int)).max() > 0


def test_a_recording_without_the_simulated_hose_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rec = tmp_path / "hardware.mcap"
    _record(rec, two_clip_scene(), truth=False)
    code = run(["recording", "video", str(rec), str(tmp_path / "x.mp4")])
    assert code == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert err.startswith("cableroute recording video:")
    assert "no simulated hose (sim.truth)" in err
    assert "\n" not in err
    assert not (tmp_path / "x.mp4").exists()


def test_bad_video_options_are_refused(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    rec = tmp_path / "run.mcap"
    _record(rec, two_clip_scene())
    assert run(["recording", "video", str(rec), str(tmp_path / "x.avi")]) == EXIT_BAD_INPUT
    assert "ends in .mp4" in capsys.readouterr().err
    args = ["recording", "video", str(rec), str(tmp_path / "x.mp4")]
    assert run([*args, "--size", "161x120"]) == EXIT_BAD_INPUT
    assert "both sides even" in capsys.readouterr().err
    assert run([*args, "--fps", "0"]) == EXIT_BAD_INPUT
    assert "must be > 0" in capsys.readouterr().err
    with pytest.raises(SystemExit) as usage:
        run([*args, "--size", "big"])
    assert usage.value.code == EXIT_BAD_INPUT
