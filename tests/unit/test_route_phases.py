"""A route summary's phases: run-length marks along the executed path, checked on arrival."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from shared.codec import decode, encode, encoding_for
from shared.messages import PhaseStart, RouteSummary
from shared.route_phases import RoutePhase, phase_starts

A, S, C = RoutePhase.APPROACH, RoutePhase.SLIDING, RoutePhase.CLIPPING


def test_phase_starts_mark_where_each_run_begins() -> None:
    assert phase_starts([A, A, S, S, S, C, C, S]) == ((A, 0), (S, 2), (C, 5), (S, 7))
    assert phase_starts([S]) == ((S, 0),)
    assert phase_starts([]) == ()


def _summary(n: int, starts: list[tuple[RoutePhase, int]]) -> RouteSummary:
    return RouteSummary(
        route_id="r",
        outcome="routed",
        reason="",
        clips_inserted=(2,),
        collisions=0,
        max_bending_strain=0.0,
        steps=3,
        compute_s=0.0,
        motion_s=1.0,
        executed_path_m=np.zeros((n, 3)),
        phases=tuple(PhaseStart(phase=p, start=i) for p, i in starts),
    )


def test_phases_travel_with_the_summary() -> None:
    summary = _summary(8, [(A, 0), (S, 2), (C, 5)])
    again = decode("k", encode(summary), RouteSummary, encoding_for(RouteSummary))
    assert [(p.phase, p.start) for p in again.phases] == [(A, 0), (S, 2), (C, 5)]


@pytest.mark.parametrize(
    ("starts", "match"),
    [
        ([(S, 1)], "rise from 0"),
        ([(A, 0), (S, 3), (C, 3)], "rise from 0"),
        ([(A, 0), (S, 8)], "past"),
    ],
)
def test_phases_outside_the_path_are_refused(
    starts: list[tuple[RoutePhase, int]], match: str
) -> None:
    with pytest.raises(ValidationError, match=match):
        _summary(8, starts)
