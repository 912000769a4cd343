"""The fault hooks of the simulated cell: a push of the hose between the pads.

Each world test builds its own world (about 1 s of CPU on a 2-core machine).
"""

from __future__ import annotations

import numpy as np
import pytest

from services.sim_cell.disturbance import out_of_fingers_m, push_weights
from services.sim_cell.events import HoseDisturbed
from services.sim_cell.world import SimWorld
from shared.arrays import F64Array
from shared.gripper import GripperGeometry
from shared.messages import SimDisturbance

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
