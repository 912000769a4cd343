"""The routing state machine: every state reachable, every running state can abort."""

from __future__ import annotations

import itertools

from services.routing_supervisor.machine import FINAL, TRANSITIONS, RoutingState, allowed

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
