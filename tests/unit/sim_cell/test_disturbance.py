"""The fault hooks of the simulated cell: a push of the hose between the pads, misplaced clips.

Each world test builds its own world (about 1 s of CPU on a 2-core machine).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from services.sim_cell.clip_capture import ClipCaptures
from services.sim_cell.clip_offsets import offset_clips
from services.sim_cell.disturbance import out_of_fingers_m, push_weights
from services.sim_cell.events import HoseDisturbed
from services.sim_cell.settings import Settings
from services.sim_cell.world import SimWorld
from shared.arrays import F64Array
from shared.errors import ConfigError
from shared.gripper import GripperGeometry
from shared.messages import SimDisturbance
from shared.runtime import load_settings
from shared.scene import Scene, parse_scene

from .cells import capture_scene, grasp, run_until_done, straight_scene

GRIPPER = GripperGeometry()
RADIUS_M = 0.004  # the paper's hose, Ø 8 mm


def _pad_totals(world: SimWorld, steps: int) -> F64Array:
    """Each pad's total force (2,) in N, averaged over the next ``steps`` physics steps."""
    world.pad_forces(reset=True)
    world.step(steps)
    return np.asarray(world.pad_forces().sum(axis=(1, 2)), dtype=np.float64)


def test_out_of_fingers_is_down_past_the_fingertips_by_a_diameter_more() -> None:
    # h/2 − z_tip + 2r = 8 + 10 + 8 mm for the simulated gripper and the paper's hose.
    assert out_of_fingers_m(GRIPPER, RADIUS_M) == pytest.approx([0.0, 0.0, -0.026], abs=1e-12)


def test_push_weights_are_the_clamped_beam_shape_between_the_pads_and_the_holds() -> None:
    arcs = np.linspace(0.0, 1.0, 101)  # 1 cm edges
    held = np.zeros(101, dtype=np.bool_)
    held[[10, 11]] = True  # a clamp at 0.10–0.11 m; the hose end at 1 m is free
    w, reach = push_weights(arcs, held, 0.50, 0.05)
    assert w[45:56] == pytest.approx(np.ones(11))
    assert w[:12] == pytest.approx(np.zeros(12))
    assert w[56:] == pytest.approx(np.ones(45))  # a free tail moves rigidly
    # Halfway from the hold (0.11) to the pads (0.45): t = 1/2, 3t² − 2t³ = 1/2.
    assert w[28] == pytest.approx(0.5)
    assert np.all(np.diff(w[11:46]) > 0)
    assert reach == pytest.approx((0.34, 0.45))
    held[50] = True
    with pytest.raises(ValueError, match="between the pads is held"):
        push_weights(arcs, held, 0.50, 0.05)


def test_a_push_down_out_of_the_fingers_leaves_the_pads_feeling_nothing() -> None:
    world = SimWorld(capture_scene(), GRIPPER, rng=None, tcp_start_m=(0.2, 0.0, 0.3))
    grasp(world, 0.2, pinch_n=5.0)
    # Carry the hose 3 cm above where it rests, as an insertion does: out of the fingers it
    # then falls away from them instead of springing back.
    pos, q = world.tcp_pose()
    world.move_linear(pos + np.array([0.0, 0.0, 0.03]), q, 0.05)
    run_until_done(world)
    world.step(200)
    before = _pad_totals(world, 20)
    assert np.all(before > 2.0)
    world.events()
    push = world.disturb(world.out_of_fingers_m())
    assert push.displacement_e_m == pytest.approx([0.0, 0.0, -0.026])
    assert [type(e) for e in world.events()] == [HoseDisturbed]
    world.step(20)
    for _ in range(10):  # 0.5 s, frame by frame
        assert np.all(_pad_totals(world, 50) == 0.0)
    hose = world.hose_in_tcp()
    under = np.abs(hose[:, 0]) < GRIPPER.pad_length_m
    assert np.any(under)
    assert float(hose[under, 2].max()) < GRIPPER.finger_bottom_m - RADIUS_M


def test_a_push_into_a_pad_is_pushed_back_between_the_pads() -> None:
    world = SimWorld(straight_scene(), GRIPPER, rng=None, tcp_start_m=(0.3, 0.0, 0.26))
    grasp(world, 0.305, pinch_n=1.0)
    before = _pad_totals(world, 50)
    assert world.fingers is not None
    face_m = float(world.fingers.positions_m()[1])  # pad 1's face, on +y
    push = world.disturb([0.0, GRIPPER.pad_thickness_m, 0.0])
    hose = world.hose_in_tcp()
    nearest = hose[int(np.argmin(np.linalg.norm(hose, axis=1)))]
    # 3 mm towards pad 1: the hose's surface is now 3.75 mm into it.
    assert nearest[1] == pytest.approx(GRIPPER.pad_thickness_m, abs=1e-4)
    assert nearest[1] + RADIUS_M - face_m > 0.003
    assert push.moved > 0
    world.step(100)
    hose = world.hose_in_tcp()
    nearest = hose[int(np.argmin(np.linalg.norm(hose, axis=1)))]
    assert abs(float(nearest[1])) < 0.0005
    assert _pad_totals(world, 50) == pytest.approx(before, rel=0.1)
    # 1 cm along y would put the hose's centre past pad 1's face, beside the finger.
    with pytest.raises(ValueError, match="through pad 1"):
        world.disturb([0.0, 0.01, 0.0])


def test_a_push_with_no_hose_between_the_pads_is_refused() -> None:
    world = SimWorld(straight_scene(), GRIPPER, rng=None, tcp_start_m=(0.3, 0.2, 0.3), settle_s=0)
    with pytest.raises(ValueError, match="no hose between the pads"):
        world.disturb([0.0, 0.0, -0.01])
    assert world.events() == []


def test_a_disturbance_is_one_push_of_bounded_size() -> None:
    assert SimDisturbance(out_of_fingers=True).displace_cable_m is None
    with pytest.raises(ValueError, match="exactly one"):
        SimDisturbance()
    with pytest.raises(ValueError, match="exactly one"):
        SimDisturbance(displace_cable_m=np.zeros(3), out_of_fingers=True)
    with pytest.raises(ValueError, match=r"60\.0 mm long"):
        SimDisturbance(displace_cable_m=np.array([0.0, 0.0, -0.06]))


def _moved(scene: Scene, index: int, position_m: np.ndarray) -> Scene:
    """``scene`` with clip ``index`` at ``position_m`` (the scene file a test would write)."""
    clips = [c.model_dump() for c in scene.clips]
    clips[index]["position_m"] = tuple(float(x) for x in position_m)
    return parse_scene({**scene.model_dump(), "clips": clips})


def test_a_clip_built_with_an_offset_sits_and_captures_at_the_scene_position_plus_offset() -> None:
    # Where the middle clip's stretch of hose hangs at rest (about straight below the clips'
    # line). Clip bodies never touch the hose, so it hangs there in every world with these
    # end clips and arcs whose intermediate clip lies on the +y side (the initial bow's side).
    arc = capture_scene().clip_arcs_m()[1]
    resting, _ = SimWorld(capture_scene(), None, rng=None).hose_point(arc)
    target = resting + np.array([0.0, 0.001, 0.0])  # 1 mm beside the hose, on the +y side
    offset = (0.0, 0.0, -0.01)
    scene = _moved(capture_scene(), 1, target - offset)  # the scene's clip, 1 cm higher
    world = SimWorld(offset_clips(scene, {1: offset}), None, rng=None)
    built = world.data.xpos[world.model.body("clip1").id]
    # (the MJCF writes 9 significant digits)
    assert built == pytest.approx(np.asarray(scene.clips[1].position_m) + offset, abs=1e-8)
    assert world.hose_point(arc)[0] == pytest.approx(resting, abs=1e-9)
    at_scene = ClipCaptures(
        world.model, world.data, scene, world.cell.capture_sites, world.hose, []
    )
    assert not at_scene.try_capture(1, world.time_s)  # 10 mm from the scene's clip point
    assert world.try_capture(1)
    world.step(300)
    held, _ = world.hose_point(arc)
    assert held == pytest.approx(target, abs=0.002)


@pytest.mark.parametrize(
    ("offsets", "match"),
    [
        ({0: (0.01, 0.0, 0.0)}, r"\[0\]: clip 0 is not an intermediate clip"),
        ({2: (0.01, 0.0, 0.0)}, r"\[2\]: clip 2 is not an intermediate clip"),
        ({5: (0.01, 0.0, 0.0)}, r"\[5\]: clip 5 is not an intermediate clip"),
        ({1: (0.0, 0.06, 0.0)}, r"\[1\]: the offset is 60.0 mm long, more than the 50 mm"),
        ({1: (float("nan"), 0.0, 0.0)}, r"\[1\]: the offset must be 3 finite numbers"),
        ({1: (0.0, 0.0, 0.0, 0.0)}, r"\[1\]: the offset must be 3 finite numbers"),
    ],
)
def test_bad_clip_offsets_give_one_clear_error(
    offsets: dict[int, tuple[float, ...]], match: str
) -> None:
    with pytest.raises(ConfigError, match=match) as info:
        offset_clips(capture_scene(), offsets)
    assert "\n" not in str(info.value)


def test_clip_offsets_the_scene_cannot_take_are_refused_with_the_scenes_reason() -> None:
    straight = straight_scene().model_dump()
    half = {**straight["clips"][0], "arc_to_next_m": 0.3}
    middle = {**half, "position_m": (0.3, 0.0, 0.2)}
    scene = parse_scene({**straight, "clips": [half, middle, straight["clips"][1]]})
    with pytest.raises(ConfigError, match=r"impossible: .*shorter than") as info:
        offset_clips(scene, {1: (0.01, 0.0, 0.0)})  # taut: the second span is now too short
    assert "\n" not in str(info.value)


@pytest.mark.usefixtures("clean_env")
def test_clip_offsets_setting_reads_json_and_is_checked_against_the_scene(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    scene_file = Path(__file__).resolve().parents[3] / "deploy" / "scenarios" / "default.yaml"
    monkeypatch.setenv("SIM_CELL_SCENE_FILE", str(scene_file))
    monkeypatch.setenv("SIM_CELL_CLIP_OFFSETS_M", '{"1": [0.0, 0.01, -0.005]}')
    assert load_settings(Settings).clip_offsets_m == {1: (0.0, 0.01, -0.005)}
    monkeypatch.setenv("SIM_CELL_CLIP_OFFSETS_M", '{"2": [0.0, 0.01, 0.0]}')
    with pytest.raises(ConfigError, match=r"CLIP_OFFSETS_M\[2\]: clip 2 is not an intermediate"):
        load_settings(Settings)


def test_a_held_push_keeps_the_fingers_empty_until_it_is_let_go() -> None:
    # Held where it rests, the hose springs back between the pads at once (docs/faults.md);
    # held by the push for 0.2 s, the pads feel nothing all that time, then it comes back.
    world = SimWorld(straight_scene(), GRIPPER, rng=None, tcp_start_m=(0.3, 0.0, 0.26))
    grasp(world, 0.305, pinch_n=1.0)
    assert np.all(_pad_totals(world, 50) > 0.5)
    world.disturb(world.out_of_fingers_m(), hold_s=0.2)
    for _ in range(3):  # 150 ms of the 200 held, in 50 ms frames
        assert np.all(_pad_totals(world, 50) == 0.0)
    world.step(50)  # let go at 200 ms
    world.step(300)
    hose = world.hose_in_tcp()
    nearest = hose[int(np.argmin(np.linalg.norm(hose, axis=1)))]
    assert float(nearest[2]) > GRIPPER.finger_bottom_m  # back up past the fingertips
