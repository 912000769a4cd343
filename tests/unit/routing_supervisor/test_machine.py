"""The routing state machine: every state reachable, every running state can abort."""

from __future__ import annotations

import itertools

from services.routing_supervisor.machine import (
    FINAL,
    PHASES,
    TRANSITIONS,
    RoutingState,
    allowed,
    phase_in,
)
from shared.route_phases import RoutePhase

S = RoutingState


def test_every_state_is_reachable_from_idle() -> None:
    seen = {S.IDLE}
    frontier = [S.IDLE]
    while frontier:
        for nxt in TRANSITIONS[frontier.pop()]:
            if nxt not in seen:
                seen.add(nxt)
                frontier.append(nxt)
    assert seen == set(RoutingState)


def test_the_figure_6_loop_is_a_path_of_the_machine() -> None:
    loop = [
        S.IDLE,
        S.WAITING,
        S.APPROACHING,
        S.CLOSING,
        S.SENSING,
        S.ALIGNING,
        S.ESTIMATING,
        S.PLANNING,
        S.MOVING,
        S.SENSING,
        S.ALIGNING,
        S.FINAL_SLIDE,
        S.GRASPING,
        S.CLIPPING,
        S.REOPENING,
        S.ROUTED,
    ]
    assert all(allowed(a, b) for a, b in itertools.pairwise(loop))


def test_running_states_may_hold_or_abort_and_final_states_only_restart() -> None:
    for state in RoutingState:
        if state in FINAL:
            assert TRANSITIONS[state] == frozenset({S.IDLE})
        elif state is not S.IDLE:
            assert allowed(state, S.ABORTED)
            assert state is S.HOLDING or allowed(state, S.HOLDING)
    assert not allowed(S.MOVING, S.CLIPPING)  # clipping only after grasping
    assert not allowed(S.MOVING, S.GRASPING)  # grasping only after sensing the cable
    assert not allowed(S.FINAL_SLIDE, S.PLANNING)  # no field once the final slide began
    assert not allowed(S.IDLE, S.MOVING)


def test_the_loop_marks_approach_sliding_and_clipping_and_holding_keeps_the_phase() -> None:
    loop = [
        (S.WAITING, RoutePhase.APPROACH),
        (S.APPROACHING, RoutePhase.APPROACH),
        (S.CLOSING, RoutePhase.APPROACH),
        (S.SENSING, RoutePhase.SLIDING),
        (S.PLANNING, RoutePhase.SLIDING),
        (S.MOVING, RoutePhase.SLIDING),
        (S.HOLDING, RoutePhase.SLIDING),
        (S.FINAL_SLIDE, RoutePhase.SLIDING),
        (S.GRASPING, RoutePhase.CLIPPING),
        (S.HOLDING, RoutePhase.CLIPPING),
        (S.CLIPPING, RoutePhase.CLIPPING),
        (S.REOPENING, RoutePhase.CLIPPING),
        (S.SENSING, RoutePhase.SLIDING),
        (S.ABORTED, RoutePhase.SLIDING),
    ]
    phase = RoutePhase.APPROACH
    for state, expected in loop:
        phase = phase_in(state, phase)
        assert phase is expected, state
    moving = {s for s in RoutingState if s not in FINAL | {S.IDLE, S.WAITING, S.HOLDING}}
    assert set(PHASES) == moving  # every state that moves the TCP has its phase
