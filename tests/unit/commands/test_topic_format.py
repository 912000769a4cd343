"""`cableroute echo` and `hz`: messages as plain data (arrays shortened), and rates."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from services.commands.route_report import status_text
from services.commands.topic_format import (
    ELIDE_OVER,
    KEEP,
    echo_text,
    plain,
    rate_stats,
    rate_text,
)
from services.commands.topics import key_of, model_of
from shared import keys
from shared.codec import encoding_for
from shared.messages import MotionStatus, Pose, RobotState, RoutingStatus, SimTruth


def robot_state(joints: int) -> RobotState:
    return RobotState(
        seq=7,
        tcp=Pose.of([0.5, 0.0, 0.25], [1.0, 0.0, 0.0, 0.0]),
        joints_rad=np.arange(joints, dtype=np.float64),
        status=MotionStatus.MOVING,
        gripper_opening_m=0.01,
    )


def test_a_message_is_its_fields_with_arrays_as_lists_and_enums_as_values() -> None:
    data = plain(robot_state(6))
    assert data == {
        "seq": 7,
        "stamp_ns": 0,
        "tcp": {"position_m": [0.5, 0.0, 0.25], "orientation_wxyz": [1.0, 0.0, 0.0, 0.0]},
        "joints_rad": [0.0, 1.0, 2.0, 3.0, 4.0, 5.0],
        "status": "moving",
        "gripper_opening_m": 0.01,
        "motion_id": None,
        "fault": None,
    }


def test_a_long_array_keeps_its_first_items_and_says_how_many_more() -> None:
    n = ELIDE_OVER + 84
    assert plain(robot_state(n))["joints_rad"] == [
        *map(float, range(KEEP)),
        f"... {n - KEEP} more (float64 [{n}])",
    ]
    assert plain(robot_state(n), full=True)["joints_rad"] == list(map(float, range(n)))


def test_rows_of_a_long_point_set_are_kept_whole() -> None:
    points = np.arange(120 * 3, dtype=np.float64).reshape(120, 3)
    truth = SimTruth(
        sim_time_s=1.0,
        centreline_m=points,
        captured=(True, False, True),
        clip_forces_n=np.zeros((1, 3)),
    )
    shown = plain(truth)["centreline_m"]
    head = [[0.0, 1.0, 2.0], [3.0, 4.0, 5.0], [6.0, 7.0, 8.0]]
    assert shown == [*head, "... 117 more (float64 [120, 3])"]


def test_yaml_and_json_output_read_back_as_the_plain_data() -> None:
    msg = robot_state(6)
    key = keys.topic("robot.state").key("c1")
    text = echo_text(key, msg, as_json=False, full=False)
    head, _, rest = text.partition("\n")
    assert head == f"# {key}"
    assert rest.endswith("\n---")
    assert yaml.safe_load(rest.removesuffix("---")) == plain(msg)
    line = echo_text(key, msg, as_json=True, full=False)
    assert "\n" not in line
    assert json.loads(line) == {"key": key, "message": plain(msg)}


def test_keys_are_topic_names_or_key_expressions() -> None:
    assert key_of("robot.state", "c1") == (keys.topic("robot.state").key("c1"), "robot.state")
    assert key_of("sim/*", "c1")[0] == "cableroute/c1/sim/*"
    assert key_of("cableroute/c2/**", "c1")[0] == "cableroute/c2/**"
    with pytest.raises(KeyError, match=r"did you mean robot\.state"):
        key_of("robot.stat", "c1")


def test_a_sample_is_decoded_by_its_row_else_by_its_encoding() -> None:
    key = keys.topic("robot.state").key("c1")
    assert model_of(key, "", "c1") is RobotState
    assert model_of("cableroute/c1/x/y", encoding_for(SimTruth), "c1") is SimTruth
    assert model_of("cableroute/c1/x/y", "text/plain", "c1") is None


def test_evenly_spaced_samples_have_their_exact_rate() -> None:
    stats = rate_stats([0.004 * i for i in range(251)])
    assert stats is not None
    assert stats.rate_hz == pytest.approx(250.0, rel=1e-12)
    assert stats.min_gap_s == pytest.approx(0.004, rel=1e-9)
    assert stats.max_gap_s == pytest.approx(0.004, rel=1e-9)
    assert stats.std_gap_s == pytest.approx(0.0, abs=1e-12)
    assert stats.window == 251


def test_uneven_gaps_give_their_min_max_and_deviation() -> None:
    stats = rate_stats([0.0, 0.01, 0.04])  # gaps 10 ms and 30 ms
    assert stats is not None
    assert stats.rate_hz == pytest.approx(50.0)
    assert (stats.min_gap_s, stats.max_gap_s) == pytest.approx((0.01, 0.03))
    assert stats.std_gap_s == pytest.approx(0.01)
    assert rate_text("robot.state", stats, as_json=False) == (
        "robot.state  50.0 Hz  min 10.0 ms  max 30.0 ms  std 10.0 ms  n 3"
    )
    assert json.loads(rate_text("k", stats, as_json=True))["rate_hz"] == pytest.approx(50.0)


def test_too_few_samples_have_no_rate() -> None:
    assert rate_stats([]) is None
    assert rate_stats([1.0]) is None


def test_the_status_line_says_state_clip_step_and_time() -> None:
    status = RoutingStatus(
        state="moving", strategy="field", next_clip=1, clipped=(), delta_s_m=0.0, step=4
    )
    assert status_text(status, 3, 12.34) == "moving       clip 2 of 3  step 4  12.3 s"
