"""The recovery rules: which abort a recovery is for, budgets per clip, the travel height
and the descent's clearance against exact figures."""

from __future__ import annotations

import numpy as np
import pytest

from services.routing_supervisor.machine import RoutingState, allowed
from services.routing_supervisor.recovery import (
    Budget,
    RecoveryLog,
    clear_arc_m,
    descent_gap_m,
    recovery_for,
    search_offsets_m,
    travel_height_m,
)
from shared.abort_reasons import RECOVERY_GIVES_UP, AbortReason, RecoveryKind
from shared.footprint import BodyStack
from shared.scene import Solid

K = RecoveryKind
S = RoutingState
# Pads from 8 mm below the TCP to 8 mm above it reaching 15 mm; fingers down to 12 mm
# below, reaching 25 mm; a palm from 50 mm up reaching 47 mm.
STACK = BodyStack(
    ("pads", "fingers", "palm"),
    np.array([-0.008, -0.012, 0.05]),
    np.array([0.008, 0.05, 0.09]),
    np.array([0.015, 0.025, 0.047]),
)


@pytest.mark.parametrize(
    ("reason", "kind"),
    [
        (AbortReason.CABLE_LOST, K.CABLE_LOST),
        (AbortReason.INSERTION_MISSED, K.MISSED_INSERTION),
        (AbortReason.COLLISION, None),
        (AbortReason.OPERATOR_STOP, None),
        (AbortReason.SERVICE_MISSING, None),
        (AbortReason.CABLE_PINCHED, None),
    ],
)
def test_only_a_lost_cable_and_a_missed_insertion_are_recovered_in_the_loop(
    reason: AbortReason, kind: RecoveryKind | None
) -> None:
    assert recovery_for(reason, enabled=True, uses_field=True) is kind
    assert recovery_for(reason, enabled=False, uses_field=True) is None
    assert recovery_for(reason, enabled=True, uses_field=False) is None  # the baseline


def test_every_recovery_gives_up_with_a_named_cause() -> None:
    assert set(RECOVERY_GIVES_UP) == set(RecoveryKind)
    assert RECOVERY_GIVES_UP[K.MISSED_INSERTION] is AbortReason.INSERTION_MISSED
    assert RECOVERY_GIVES_UP[K.ESCAPE] is AbortReason.PLANNER_STUCK


def test_the_budget_counts_per_clip_and_the_tally_per_kind() -> None:
    log = RecoveryLog()
    two = Budget(tries=2, time_s=10.0)
    assert log.enter(K.CABLE_LOST, 1, two)
    log.came_back(K.CABLE_LOST)
    assert log.enter(K.CABLE_LOST, 1, two)
    assert not log.enter(K.CABLE_LOST, 1, two)  # spent towards clip 2
    assert log.enter(K.CABLE_LOST, 2, two)  # a new clip, a new budget
    assert log.enter(K.MISSED_INSERTION, 1, two)
    assert log.entered == {K.CABLE_LOST: 3, K.MISSED_INSERTION: 1}
    assert log.recovered == {K.CABLE_LOST: 1}
    assert log.used(K.CABLE_LOST, 1) == 2
    assert not log.enter(K.ESCAPE, 1, Budget(tries=0, time_s=1.0))
    with pytest.raises(ValueError, match="recovered more often"):
        log.came_back(K.ESCAPE)
    with pytest.raises(ValueError, match="budget"):
        Budget(tries=-1, time_s=1.0)


def test_the_machine_leads_every_recovery_back_into_the_loop() -> None:
    assert allowed(S.SENSING, S.REACQUIRING)
    assert allowed(S.REOPENING, S.BACKING_OFF)
    assert allowed(S.BACKING_OFF, S.REACQUIRING)
    assert allowed(S.REACQUIRING, S.CLOSING)
    assert allowed(S.CLOSING, S.REACQUIRING)  # the next place of the search
    assert allowed(S.PLANNING, S.ESCAPING)
    assert allowed(S.ESCAPING, S.MOVING)
    assert allowed(S.REPLANNING, S.MOVING)
    assert not allowed(S.REACQUIRING, S.MOVING)  # D is found again before any step
    for state in (S.ESCAPING, S.REPLANNING, S.BACKING_OFF, S.REACQUIRING):
        assert allowed(state, S.ABORTED)
        assert allowed(state, S.HOLDING)


def test_the_travel_height_clears_the_tallest_solid_with_the_lowest_body() -> None:
    solids = (Solid((0.0, 0.0, 0.10), 0.01), Solid((0.3, 0.0, 0.13), 0.02))
    # 0.13 + 0.012 (the fingers' bottom) + 0.01 clearance
    assert travel_height_m(solids, STACK, 0.01, 0.09, 0.10) == pytest.approx(0.152)
    assert travel_height_m(solids, STACK, 0.01, 0.2) == pytest.approx(0.2)  # already above
    assert travel_height_m((), STACK, 0.01, 0.09) == pytest.approx(0.09)


def test_the_descent_gap_counts_only_bodies_below_a_solids_top() -> None:
    post = (Solid((0.05, 0.0, 0.12), 0.01),)
    # TCP at 0.10: pads (bottom 0.092) and fingers (0.088) are below the top 0.12; the
    # palm (0.15) is not. Gap = 0.05 − 0.01 − 0.025 (the fingers reach farthest).
    assert descent_gap_m(np.array([0.0, 0.0, 0.10]), post, STACK) == pytest.approx(0.015)
    # A lower solid whose top only the fingers' bottom reaches below: 0.089 > 0.088.
    low = (Solid((0.05, 0.0, 0.089), 0.01),)
    assert descent_gap_m(np.array([0.0, 0.0, 0.10]), low, STACK) == pytest.approx(0.015)
    below_all = (Solid((0.05, 0.0, 0.087), 0.01),)
    assert descent_gap_m(np.array([0.0, 0.0, 0.10]), below_all, STACK) == np.inf


def test_the_clear_arc_is_the_nearest_one_wanted_with_enough_gap() -> None:
    arcs = np.array([0.1, 0.2, 0.3, 0.4])
    points = np.zeros((4, 3))
    gaps = np.array([0.02, 0.0, -0.01, 0.03])
    assert clear_arc_m(points, arcs, 0.29, 0.01, gaps) == pytest.approx(0.4)
    assert clear_arc_m(points, arcs, 0.21, 0.01, gaps) == pytest.approx(0.1)
    assert clear_arc_m(points, arcs, 0.3, 0.05, gaps) is None
    with pytest.raises(ValueError, match="one point"):
        clear_arc_m(points[:2], arcs, 0.3, 0.01, gaps)


def test_the_search_sweeps_half_a_capture_width_either_side() -> None:
    assert search_offsets_m(0.03, 0.01) == pytest.approx((0.0, 0.01, -0.01))
    with pytest.raises(ValueError, match="does not take"):
        search_offsets_m(0.008, 0.01)
