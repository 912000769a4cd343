"""SimWorld behaviour: settling, sliding grasp, tactile images, collisions, clip capture.

Worlds use the full 80-edge hose except where noted; each test builds its own world
(about 1 s of CPU each on a 2-core machine).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from services.sim_cell.events import CableCaptured, CableLeftClip, Collision
from services.sim_cell.taxels import TAXEL_SIGMA_M, cell_integrals
from services.sim_cell.world import SimWorld
from shared import rotations
from shared import tactile_layout as tl
from shared.gripper import GripperGeometry
from shared.messages import SolidKind
from shared.scene import load_scene

from .cells import (
    HOSE_Z_M,
    IDENTITY,
    capture_scene,
    grasp,
    run_until_done,
    straight_scene,
)

GRIPPER = GripperGeometry()
CLIP_1 = (SolidKind.CLIP, 1)  # the scene's second clip
OBSTACLE_0 = (SolidKind.OBSTACLE, 0)


def _centroid_z(image: np.ndarray) -> float:
    """Force-weighted z (m, in {E}) of a (5, 4) pad image."""
    return float(np.sum(image * tl.taxel_z_m()[None, :]) / np.sum(image))


def test_taxel_cell_shares_sum_to_one_far_from_the_edges() -> None:
    wide = (np.arange(41, dtype=np.float64) - 20.0) * tl.PITCH_M
    shares = cell_integrals(np.array([0.0013]), wide, 0.002)
    assert shares.sum() == pytest.approx(1.0, abs=1e-12)
    assert int(np.argmax(shares)) == 20


def test_both_ends_clipped_hose_settles_to_rest() -> None:
    scene = load_scene("deploy/scenarios/default.yaml")
    world = SimWorld(
        scene, None, rng=np.random.default_rng(5), settle_s=0.0, initial_jitter_m=0.001
    )
    took = world.settle(4.0, speed_m_s=1e-4)
    assert took < 4.0
    before = world.hose_centreline()
    world.step(500)
    moved = np.linalg.norm(world.hose_centreline() - before, axis=1)
    assert float(moved.max()) < 1e-4
    assert float(np.abs(world.edge_strain()).max()) < 0.006
    held = world.hose_point(scene.clip_arcs_m()[-1])[0]
    assert held == pytest.approx(np.asarray(scene.clips[-1].position_m), abs=1e-9)


def test_gripper_slides_20cm_along_the_hose_without_it_passing_through_a_pad() -> None:
    world = SimWorld(straight_scene(), GRIPPER, rng=None, tcp_start_m=(0.15, 0.0, 0.26))
    grasp(world, 0.155, pinch_n=1.0)
    start, _ = world.tcp_pose()
    world.pad_forces(reset=True)
    world.move_linear(start + np.array([0.2, 0.0, 0.0]), IDENTITY, 0.15)
    worst_gap = np.inf
    weakest = np.inf
    while not world.motion_done:
        world.step(10)
        weakest = min(weakest, float(world.pad_forces(reset=True).sum(axis=(1, 2)).min()))
        hose = world.hose_in_tcp()
        between = (np.abs(hose[:, 0]) < 0.5 * GRIPPER.pad_length_m) & (
            np.abs(hose[:, 2]) < 0.5 * GRIPPER.pad_height_m
        )
        assert np.any(between), "no hose vertex between the pads"
        assert world.fingers is not None
        half = world.fingers.positions_m()
        y = hose[between, 1]
        worst_gap = min(worst_gap, float(np.min(np.minimum(y + half[0], half[1] - y))))
    end, _ = world.tcp_pose()
    assert end - start == pytest.approx([0.2, 0.0, 0.0], abs=1e-3)
    # The centreline stays between the pad faces by most of the hose radius (4 mm).
    assert worst_gap > 0.003
    # Averaged over 10 ms frames (5 samples with the default sampling every 2 steps), each
    # pad's image always holds at least 40 % of the 1 N pinch (the image itself loses
    # 8 % off the pad ends; single steps of a slide can lose a pad's contact).
    assert weakest > 0.4
    assert float(np.abs(world.edge_strain()).max()) < 0.006


def test_pinch_image_carries_the_pinch_force() -> None:
    world = SimWorld(straight_scene(), GRIPPER, rng=None, tcp_start_m=(0.3, 0.0, 0.26))
    grasp(world, 0.305, pinch_n=1.0)
    world.pad_forces(reset=True)
    world.step(100)
    image = world.pad_forces()
    assert image.shape == tl.SHAPE
    # The straight hose presses evenly along the pad's length L = 20 mm, which the taxels
    # cover, at z = 0. Spread by σ = 2 mm, a uniform line load on [−L/2, L/2] keeps
    # (1/L)∫[Φ((L/2 − c)/σ) − Φ((−L/2 − c)/σ)] dc = erf(L/σ√2) − (2σ/L)(1 − e^(−L²/2σ²))/√(2π)
    # = 0.920 on the taxels along x, and erf(8 mm/σ√2) = 0.9999 along z. The force-limited
    # finger holds the 1 N pinch to 0.1 % in this window; 1 % also covers the 0.5 mm
    # midpoint rule of the line (0.02 %).
    s, length = TAXEL_SIGMA_M, GRIPPER.pad_length_m
    along_x = math.erf(length / (s * math.sqrt(2))) - (2 * s / length) * (
        1 - math.exp(-(length**2) / (2 * s**2))
    ) / math.sqrt(2 * math.pi)
    along_z = math.erf(0.5 * GRIPPER.pad_height_m / (s * math.sqrt(2)))
    totals = image.sum(axis=(1, 2))
    assert totals == pytest.approx([along_x * along_z] * 2, rel=0.01)
    assert totals[0] == pytest.approx(totals[1], rel=0.02)
    # The hose runs along x at the pad centre: every column is pressed, rows 1–2 most.
    assert np.all(image[:, :, 1:3].sum(axis=2) > image[:, :, [0, 3]].sum(axis=2))


@pytest.mark.parametrize("offset_m", [-0.004, 0.004])
def test_tactile_centroid_follows_a_hose_offset_along_z(offset_m: float) -> None:
    world = SimWorld(straight_scene(), GRIPPER, rng=None, tcp_start_m=(0.3, 0.0, 0.26))
    # The TCP sits offset_m below the hose, so the hose lies at +offset_m along z of {E}.
    grasp(world, 0.305, pinch_n=1.0, offset_e=(0.0, 0.0, -offset_m))
    world.pad_forces(reset=True)
    world.step(100)
    image = world.pad_forces()
    true_z = float(np.median(world.hose_in_tcp()[:, 2][np.abs(world.hose_in_tcp()[:, 0]) < 0.01]))
    for pad in range(tl.N_PADS):
        z = _centroid_z(image[pad])
        assert math.copysign(1.0, z) == math.copysign(1.0, offset_m)
        assert z == pytest.approx(true_z, abs=0.0015)


@pytest.mark.parametrize("pitch_rad", [-0.15, 0.15])
def test_tactile_line_follows_a_tilt_of_the_hose_in_the_pad_plane(pitch_rad: float) -> None:
    world = SimWorld(straight_scene(), GRIPPER, rng=None, tcp_start_m=(0.3, 0.0, 0.26))
    grasp(world, 0.305, pinch_n=1.0, pitch_rad=pitch_rad)
    world.pad_forces(reset=True)
    world.step(100)
    image = world.pad_forces()
    hose = world.hose_in_tcp()
    near = np.abs(hose[:, 0]) < 0.015
    true_slope = float(np.polyfit(hose[near, 0], hose[near, 2], 1)[0])
    # Rotating the gripper by +pitch about y, the world-horizontal hose's direction
    # (1, 0, 0) reads (cos, 0, sin)(pitch) in {E}: z_E = tan(pitch)·x_E.
    assert true_slope == pytest.approx(math.tan(pitch_rad), abs=0.03)
    for pad in range(tl.N_PADS):
        columns = image[pad]
        z_per_column = (columns * tl.taxel_z_m()[None, :]).sum(axis=1) / columns.sum(axis=1)
        slope = float(np.polyfit(tl.taxel_x_m(), z_per_column, 1)[0])
        assert math.copysign(1.0, slope) == math.copysign(1.0, true_slope)
        assert abs(slope) > 0.4 * abs(true_slope)


def test_touching_an_obstacle_is_a_collision_and_passing_clear_is_not() -> None:
    obstacle = {"top_m": [0.3, 0.2, 0.1], "radius_m": 0.03}
    scene = straight_scene([obstacle])
    world = SimWorld(scene, GRIPPER, rng=None, tcp_start_m=(0.2, 0.2, 0.2), settle_s=0.5)
    world.set_gripper(opening_m=0.0)
    world.step(200)
    world.events()
    # Clear pass: fingertips 10 mm above the cap's apex (z 0.13), straight over it.
    world.move_linear([0.3, 0.2, 0.15], IDENTITY, 0.15)
    world.move_linear([0.4, 0.2, 0.15], IDENTITY, 0.15)
    run_until_done(world)
    world.step(50)
    assert [e for e in world.events() if isinstance(e, Collision)] == []
    assert world.clearance_m("finger0_body", "obstacle0_cap") > 0.005
    # Touch: come down onto the cap until the fingertips are 5 mm into it, go back up.
    world.move_linear([0.3, 0.2, 0.15], IDENTITY, 0.15)
    run_until_done(world)
    world.events()
    world.move_linear([0.3, 0.2, 0.135], IDENTITY, 0.05)
    run_until_done(world)
    world.step(50)
    assert any((c.solid, c.solid_index) == OBSTACLE_0 for c in world.collisions())
    world.move_linear([0.3, 0.2, 0.2], IDENTITY, 0.15)
    run_until_done(world)
    world.step(50)
    hits = [e for e in world.events() if isinstance(e, Collision)]
    assert hits, "touching the obstacle raised no collision event"
    assert {(h.solid, h.solid_index) for h in hits} == {OBSTACLE_0}
    top = max(hits, key=lambda h: h.force_n)
    assert top.depth_m > 0.0
    assert top.force_n > 0.1
    assert top.position_m == pytest.approx([0.3, 0.2, 0.13], abs=0.012)
    assert world.collisions() == []


def _swing(world: SimWorld, to_rad: float, steps: int = 8) -> None:
    """Carry the held hose round the clips' line (the x axis at z = 0.2 m) to angle ``to_rad``.

    Angle 0 is the +y side, −π/2 straight below; the radius is kept. A slack hose held at
    both ends can turn its bow about that line at almost no cost, so this moves it without
    fighting its buckled stiffness.
    """
    pos, q = world.tcp_pose()
    rel = pos - np.array([pos[0], 0.0, HOSE_Z_M])
    radius = float(np.hypot(rel[1], rel[2]))
    start = math.atan2(rel[2], rel[1])
    for angle in np.linspace(start, to_rad, steps + 1)[1:]:
        world.move_linear(
            [pos[0], radius * math.cos(angle), HOSE_Z_M + radius * math.sin(angle)], q, 0.1
        )


def _insert(world: SimWorld, clip_index: int, grasp_back_m: float = 0.035) -> bool:
    """The scripted clipping skill for ``capture_scene``: grasp the hanging bow just before
    the clip, swing it up to the clip's side and press it in, asking the clip to capture
    every 10 ms (as the cell service would); returns whether it captured."""
    scene = world.scene
    assert scene is not None
    arc = scene.clip_arcs_m()[clip_index]
    grasp(world, arc - grasp_back_m, pinch_n=5.0)
    _swing(world, 0.0)
    run_until_done(world)
    # Press on until the held point is level with the clip point, beside it along x.
    pos, q = world.tcp_pose()
    clip_y = scene.clips[clip_index].position_m[1]
    world.move_linear([pos[0], clip_y, pos[2]], q, 0.02)
    captured = False
    while not world.motion_done:
        world.step(10)
        captured = captured or world.try_capture(clip_index)
    world.step(100)
    return captured or world.try_capture(clip_index)


def test_try_capture_fails_before_and_succeeds_after_an_insertion() -> None:
    scene = capture_scene()
    world = SimWorld(scene, GRIPPER, rng=None, tcp_start_m=(0.2, 0.0, 0.3))
    assert world.try_capture(1) is False
    with pytest.raises(ValueError, match="intermediate"):
        world.try_capture(0)
    assert _insert(world, 1)
    assert world.try_capture(1) is True
    events = world.events()
    assert any(isinstance(e, CableCaptured) and e.clip_index == 1 for e in events)
    # Let go and move away: the clip keeps the hose.
    world.set_gripper(opening_m=GRIPPER.max_opening_m)
    world.step(100)
    pos, q = world.tcp_pose()
    world.move_linear(pos + np.array([0.0, 0.0, 0.06]), q, 0.15)
    run_until_done(world)
    world.step(800)
    held, _ = world.hose_point(scene.clip_arcs_m()[1])
    assert held == pytest.approx(np.asarray(scene.clips[1].position_m), abs=0.002)
    assert world.captured() == frozenset({1})
    force = world.clip_forces()[1]
    # The slack hose's bow presses the clip sideways and along x; it does not pull up out
    # of the slot, so the clip keeps it whatever that push.
    assert float(np.linalg.norm(force)) > 0.1
    assert float(force[2]) < scene.clips[1].retention_force_n
    assert not any(isinstance(e, CableLeftClip) for e in world.events())


def test_pulling_harder_than_the_retention_force_takes_the_hose_out() -> None:
    scene = capture_scene(retention_force_n=2.0)
    world = SimWorld(scene, GRIPPER, rng=None, tcp_start_m=(0.2, 0.0, 0.3))
    assert _insert(world, 1)
    world.step(200)
    assert world.captured() == frozenset({1})
    # Lift the hose over the clips' line: it pulls up, out of the clip's slot.
    _swing(world, 0.5 * math.pi)
    run_until_done(world)
    world.step(100)
    left = [e for e in world.events() if isinstance(e, CableLeftClip)]
    assert [e.clip_index for e in left] == [1]
    assert left[0].force_n > 2.0
    assert world.captured() == frozenset()


def test_tcp_follows_a_linear_move_at_the_speed_limit_and_reaches_the_pose() -> None:
    world = SimWorld(straight_scene(), GRIPPER, rng=None, tcp_start_m=(0.3, 0.2, 0.3), settle_s=0)
    start, _ = world.tcp_pose()
    goal_q = rotations.from_zyx(np.array([0.4, 0.1, 0.0]))
    goal = start + np.array([0.15, 0.0, 0.0])
    world.move_linear(goal, goal_q, 0.15)  # 1.0 s by distance, 0.41 s by angle
    world.step(500)
    halfway, _ = world.tcp_pose()
    moving = world.motion_done
    assert not moving
    assert halfway == pytest.approx(start + 0.5 * (goal - start), abs=0.002)
    world.step(520)
    assert world.motion_done
    world.step(200)
    pos, quat = world.tcp_pose()
    assert pos == pytest.approx(goal, abs=2e-4)
    assert abs(float(quat @ goal_q)) == pytest.approx(1.0, abs=1e-6)
    with pytest.raises(ValueError, match="speed_m_s"):
        world.move_linear(goal, goal_q, 0.0)
    with pytest.raises(ValueError, match="unit quaternion"):
        world.move_linear(goal, np.array([1.0, 1.0, 0.0, 0.0]), 0.1)


def test_stop_holds_the_tcp_where_its_setpoint_is() -> None:
    world = SimWorld(straight_scene(), GRIPPER, rng=None, tcp_start_m=(0.3, 0.2, 0.3), settle_s=0)
    start, q = world.tcp_pose()
    world.move_linear(start + np.array([0.0, 0.1, 0.0]), q, 0.1)
    world.step(300)
    world.stop()
    held, _ = world.tcp_setpoint()
    world.step(300)
    assert world.motion_done
    assert world.tcp_pose()[0] == pytest.approx(held, abs=2e-4)
    assert held[1] - start[1] == pytest.approx(0.03, abs=0.002)


def test_opening_the_gripper_empties_the_tactile_image() -> None:
    world = SimWorld(straight_scene(), GRIPPER, rng=None, tcp_start_m=(0.3, 0.0, 0.26))
    grasp(world, 0.305, pinch_n=1.0)
    world.pad_forces(reset=True)
    world.step(50)
    assert world.pad_forces().sum() > 1.0
    world.set_gripper(opening_m=GRIPPER.max_opening_m)
    world.step(300)
    world.pad_forces(reset=True)
    world.step(50)
    assert world.pad_forces().sum() == 0.0
    assert world.gripper_opening_m() == pytest.approx(GRIPPER.max_opening_m, abs=1e-3)


def test_coming_down_on_a_clip_is_a_collision_with_that_clip() -> None:
    scene = capture_scene()
    clip = np.asarray(scene.clips[1].position_m)  # the middle clip, away from the hose
    world = SimWorld(scene, GRIPPER, rng=None, tcp_start_m=(0.3, 0.04, 0.3), settle_s=0.5)
    world.set_gripper(opening_m=0.0)
    world.step(200)
    world.events()
    # Fingertips are 10 mm below the TCP; the jaws reach 5 mm above the clip point.
    world.move_linear(clip + np.array([0.0, 0.0, 0.020]), IDENTITY, 0.05)
    run_until_done(world)
    world.step(50)
    assert world.collisions() == []
    world.move_linear(clip + np.array([0.0, 0.0, 0.013]), IDENTITY, 0.02)
    run_until_done(world)
    world.step(50)
    touching = world.collisions()
    assert touching
    assert {(c.solid, c.solid_index) for c in touching} == {CLIP_1}
    world.move_linear(clip + np.array([0.0, 0.0, 0.05]), IDENTITY, 0.05)
    run_until_done(world)
    hits = [e for e in world.events() if isinstance(e, Collision)]
    assert hits
    assert {(h.solid, h.solid_index) for h in hits} == {CLIP_1}
    assert {h.gripper_part for h in hits} <= {"finger0", "finger1", "pad0", "pad1"}
