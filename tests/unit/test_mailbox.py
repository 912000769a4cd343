"""The bus mailbox keeps the newest samples, drops the oldest and counts what it dropped."""

from __future__ import annotations

import pytest

from shared.bus_endpoints import Mailbox, RawSample


def _sample(i: int) -> RawSample:
    return RawSample("k", bytes([i]), "enc")


def test_a_mailbox_keeps_the_newest_depth_samples_in_order() -> None:
    box = Mailbox(depth=3)
    for i in range(5):
        box.put(_sample(i))
    assert [s.payload[0] for s in box.take()] == [2, 3, 4]
    assert (box.arrived, box.taken, box.dropped) == (5, 3, 2)
    assert box.take() == []
    box.put(_sample(9))
    assert box.dropped == 2
    assert [s.payload[0] for s in box.take()] == [9]


def test_a_latest_only_mailbox_holds_one() -> None:
    box = Mailbox(depth=1)
    box.put(_sample(1))
    box.put(_sample(2))
    assert [s.payload[0] for s in box.take()] == [2]


def test_a_mailbox_needs_room() -> None:
    with pytest.raises(ValueError, match="depth"):
        Mailbox(depth=0)
