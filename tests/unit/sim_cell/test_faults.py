"""The simulated cell's fault stage: exact behaviour on seeded streams."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from services.sim_cell.faults import FaultyStream
from shared.messages import StreamFaults


def _run(faults: StreamFaults, n: int = 2000, period_s: float = 0.004) -> tuple[list[int], float]:
    """Offer 0..n-1 every period; everything released by the end, and the last release time."""
    stream: FaultyStream[int] = FaultyStream(np.random.default_rng(7), faults)
    out: list[int] = []
    t = 0.0
    for i in range(n):
        t = i * period_s
        stream.offer(t, i)
        out += stream.due(t)
    out += stream.due(t + 10.0)
    return out, t


def test_no_faults_passes_everything_at_once_in_order() -> None:
    stream: FaultyStream[int] = FaultyStream(np.random.default_rng(0))
    for i in range(5):
        stream.offer(float(i), i)
        assert stream.due(float(i)) == [i]


def test_drop_loses_about_the_given_share_and_counts_it() -> None:
    stream_out, _ = _run(StreamFaults(drop=0.1))
    lost = 2000 - len(stream_out)
    assert 150 < lost < 250
    assert stream_out == sorted(stream_out)  # no reordering from drops


def test_fixed_delay_holds_every_message_that_long() -> None:
    stream: FaultyStream[int] = FaultyStream(np.random.default_rng(0), StreamFaults(delay_s=0.05))
    stream.offer(1.0, 1)
    assert stream.due(1.049) == []
    assert stream.due(1.05) == [1]


def test_jitter_delays_within_bounds_and_reorders() -> None:
    stream: FaultyStream[int] = FaultyStream(np.random.default_rng(3), StreamFaults(jitter_s=0.05))
    released: dict[int, float] = {}
    order: list[int] = []
    for i in range(500):
        t = i * 0.004
        stream.offer(t, i)
        for item in stream.due(t):
            released[item] = t
            order.append(item)
    late = [released[i] - i * 0.004 for i in range(480)]
    assert max(late) <= 0.05 + 0.004
    assert min(late) >= 0.0
    assert order != sorted(order)  # messages overtook each other


def test_duplicates_and_reordering_keep_every_message() -> None:
    out, _ = _run(StreamFaults(duplicate=0.1, reorder=0.1))
    # every message arrives (the last one only if it was not held back behind a next one)
    assert set(range(1999)) <= set(out)
    assert len(out) > 2000  # the duplicates
    swaps = sum(1 for a, b in itertools.pairwise(out) if b < a)
    assert swaps > 50


def test_frozen_stream_sends_nothing_not_even_what_was_in_flight() -> None:
    stream: FaultyStream[int] = FaultyStream(np.random.default_rng(0), StreamFaults(delay_s=0.1))
    stream.offer(0.0, 1)
    stream.set_faults(StreamFaults(frozen=True))
    stream.offer(0.01, 2)
    assert stream.due(5.0) == []
    assert stream.counts.frozen == 1
    stream.set_faults(StreamFaults())
    stream.offer(6.0, 3)
    assert stream.due(6.0) == [3]


@pytest.mark.parametrize("field", ["drop", "duplicate", "reorder"])
def test_probabilities_outside_zero_one_are_refused(field: str) -> None:
    with pytest.raises(ValueError, match=field):
        StreamFaults.model_validate({field: 1.5})
