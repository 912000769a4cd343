"""The fake controller's simulated arm and fingers: what they send and what they measure."""

from __future__ import annotations

import numpy as np
import pytest

from services.sim_devices.drivers.sim_robot import LatestState, SimArm, SimFingers
from shared.messages import Pose, SimCommand, SimRobotState

DOWN = np.array([0.0, 1.0, 0.0, 0.0])


def _state(x_m: float, opening_m: float = 0.03) -> SimRobotState:
    return SimRobotState(
        sim_time_s=1.0, tcp=Pose.of([x_m, 0.0, 0.1], DOWN), gripper_opening_m=opening_m, moving=True
    )


def test_each_target_is_one_follow_that_reaches_it_within_the_cycle() -> None:
    sent: list[SimCommand] = []
    latest = LatestState(_state(0.5))
    arm = SimArm(latest, sent.append, 0.004)
    arm.servo(np.array([0.5004, 0.0, 0.1]), DOWN)
    latest.set(_state(0.5003))
    arm.servo(np.array([0.5008, 0.0, 0.1]), DOWN)
    assert [c.kind for c in sent] == ["follow", "follow"]
    assert arm.forwarded == 2
    first, second = sent
    assert first.positions_m is not None
    assert first.orientations_wxyz is not None
    np.testing.assert_allclose(first.positions_m, [[0.5004, 0.0, 0.1]])
    np.testing.assert_allclose(first.orientations_wxyz, [DOWN])
    assert first.speed_m_s == pytest.approx(0.0004 / 0.004)
    # 0.5 mm from the measured TCP, more than the 0.4 mm from the previous target
    assert second.speed_m_s == pytest.approx(0.0005 / 0.004)


def test_the_measured_pose_is_the_newest_simulated_state() -> None:
    latest = LatestState(_state(0.5))
    arm = SimArm(latest, lambda _: None, 0.004)
    arm.advance(0.004)  # nothing to integrate
    latest.set(_state(0.52))
    position, orientation = arm.pose()
    np.testing.assert_allclose(position, [0.52, 0.0, 0.1])
    np.testing.assert_allclose(orientation, DOWN)


def test_gripper_io_becomes_a_simulated_gripper_command_in_si_units() -> None:
    sent: list[SimCommand] = []
    latest = LatestState(_state(0.5, opening_m=0.03))
    fingers = SimFingers(latest, sent.append)
    fingers.command(12.0, 5.0)
    fingers.command(0.0, 5.0)  # closed: the simulated fingers pinch with the force limit
    assert [(c.kind, c.opening_m, c.max_force_n) for c in sent] == [
        ("gripper", pytest.approx(0.012), 5.0),
        ("gripper", 0.0, 5.0),
    ]
    assert fingers.opening_mm() == pytest.approx(30.0)
    latest.set(_state(0.5, opening_m=0.0121))
    assert fingers.opening_mm() == pytest.approx(12.1)
