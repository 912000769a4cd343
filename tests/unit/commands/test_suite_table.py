"""The suite's rows and tables: success, claim against truth, per-hose sums, causes."""

from __future__ import annotations

import pytest

from services.commands.suite_table import RouteRow, hose_name, markdown, summarise


def _row(**kw: object) -> RouteRow:
    base: dict[str, object] = {
        "scene": "s",
        "repeat": 1,
        "hose": "pa12",
        "intermediate_clips": 2,
        "outcome": "routed",
        "cause": "",
        "reason": "",
        "inserted": (2, 3),
        "held": (2, 3),
    }
    base.update(kw)
    return RouteRow(**base)  # type: ignore[arg-type]


def test_success_needs_routed_and_every_clip_held_in_the_truth() -> None:
    assert _row().succeeded
    assert not _row(held=(2,)).succeeded
    assert not _row(held=None).succeeded
    assert not _row(outcome="aborted", cause="planner_stuck", inserted=(2,), held=(2,)).succeeded


def test_the_claim_is_judged_against_the_truth() -> None:
    assert _row().claim_agrees is True
    assert _row(held=(2,)).claim_agrees is False  # claims clip 3, which is empty
    assert _row(outcome="aborted", inserted=(2,), held=(2,)).claim_agrees is True
    assert _row(held=None).claim_agrees is None


def test_motion_per_clip_and_compute_share() -> None:
    r = _row(motion_s=30.0, compute_s=10.0)
    assert r.motion_per_clip_s == pytest.approx(15.0)
    assert r.compute_share == pytest.approx(0.25)
    assert _row(inserted=(), held=(), outcome="aborted").motion_per_clip_s is None


def test_summary_per_hose_causes_and_collisions() -> None:
    rows = [
        _row(),
        _row(hose="soft", held=(2,)),
        _row(
            outcome="aborted",
            cause="collision",
            inserted=(),
            held=(),
            collisions=("palm→obstacle1",),
        ),
        _row(
            outcome="aborted",
            cause="collision",
            inserted=(),
            held=(),
            collisions=("palm→obstacle1", "finger0→clip2"),
        ),
    ]
    s = summarise(rows)
    assert s["all"]["succeeded"] == 1
    assert s["all"]["claim_disagrees"] == 1
    assert s["per_hose"]["pa12"]["routes"] == 3
    assert s["per_hose"]["soft"]["succeeded"] == 0
    assert s["causes"] == {"collision": 2, "": 1}
    assert s["collided"] == {"palm→obstacle1": 2, "finger0→clip2": 1}
    table = markdown(rows)
    assert "| pa12 | 1/3 (33 %) |" in table
    assert "| palm→obstacle1 | 2 |" in table


def test_hoses_are_told_apart_by_modulus() -> None:
    assert hose_name(1e8) == "soft"
    assert hose_name(1e9) == "pa12"


def test_recoveries_are_tallied_per_kind_and_the_modes_side_by_side() -> None:
    rows = [
        _row(recoveries={"cable lost": (2, 1), "missed insertion": (1, 1)}),
        _row(
            outcome="aborted",
            cause="collision",
            inserted=(),
            held=(),
            collisions=("fingers→clip 2",),
            recoveries={"cable lost": (1, 0)},
        ),
        _row(recovery=False, outcome="aborted", cause="insertion_missed", inserted=(), held=()),
    ]
    s = summarise(rows)
    assert s["recoveries"] == {
        "cable lost": {"routes": 2, "entered": 3, "recovered": 1, "routed": 1, "collisions": 1},
        "missed insertion": {
            "routes": 1,
            "entered": 1,
            "recovered": 1,
            "routed": 1,
            "collisions": 0,
        },
    }
    assert s["per_recovery"]["on"]["succeeded"] == 1
    assert s["per_recovery"]["off"]["routes"] == 1
    table = markdown(rows)
    assert "| cable lost | 2 | 3 | 1 | 1 | 1 |" in table
    assert "| off | 0/1 (0 %) | 0/1 (0 %) | 0 |" in table
    assert rows[0].flat()["recoveries"] == "cable_lost:2/1 missed_insertion:1/1"
