"""The recorder's bounded queue: a stalled writer, what is dropped, the counts in the file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from services.cli import run as cli
from services.commands.recording import format_info, recording_info
from services.recorder.app import Recorder, state_streams
from services.recorder.drivers.mcap_file import DROPPED_METADATA, McapSink
from services.recorder.handover import HandOver, Sample
from services.recorder.settings import Settings, queue_messages_for
from shared import keys
from shared.codec import encode, encoding_for
from shared.messages import Message, MotionOutcome, RobotState
from shared.testing import example_messages

CELL = "u1"
STATE = keys.topic("robot.state").key(CELL)  # LATEST
EVENT = keys.topic("robot.outcome").key(CELL)  # EVERY
BOUND = 20
TURNS = 50
STATE_PER_TURN = 8
EVENTS_PER_TURN = 2
WRITTEN_PER_TURN = 4  # the stalled writer: fewer than the 10 that arrive each turn
# Kept: written each turn, then what finish() drains (the queue is full before each write
# from the third turn on). Events arrive slower than the writer writes: only state drops.
DROPPED = TURNS * (STATE_PER_TURN + EVENTS_PER_TURN) - (
    TURNS * WRITTEN_PER_TURN + BOUND - WRITTEN_PER_TURN
)


def _example(kind: type[Message]) -> Message:
    return next(m for m in example_messages(np.random.default_rng(3)) if isinstance(m, kind))


def _sample(key: str, msg: Message, seq: int) -> tuple[str, bytes, str, int | None]:
    stamped = msg.model_copy(update={"seq": seq, "stamp_ns": 1_000_000_000 + seq})
    return key, encode(stamped), encoding_for(type(msg)), None


def _sample_of(key: str, seq: int) -> Sample:
    return Sample(key, b"", "x", seq, None)


def _recorded_seqs(path: Path, key: str) -> list[int]:
    with path.open("rb") as f:
        return [m.sequence for _, _, m in make_reader(f).iter_messages(topics=[key])]


def _stalled_recording(path: Path) -> tuple[Recorder, int]:
    """TURNS turns of 8 state + 2 event samples with 4 written per turn; the finished file."""
    clock = iter(range(1, 10**9))
    recorder = Recorder(
        McapSink.create(path), CELL, lambda: next(clock), HandOver(BOUND, state_streams(CELL))
    )
    state, event = _example(RobotState), _example(MotionOutcome)
    most_queued = 0
    for turn in range(TURNS):
        for i in range(STATE_PER_TURN):
            recorder.on_sample(*_sample(STATE, state, turn * STATE_PER_TURN + i + 1))
            most_queued = max(most_queued, len(recorder.handover))
        for i in range(EVENTS_PER_TURN):
            recorder.on_sample(*_sample(EVENT, event, turn * EVENTS_PER_TURN + i + 1))
            most_queued = max(most_queued, len(recorder.handover))
        assert recorder.write_queued(WRITTEN_PER_TURN) == WRITTEN_PER_TURN
    recorder.finish()  # writes the BOUND samples still queued, then the metadata
    return recorder, most_queued


def test_a_stalled_writer_keeps_the_bound_and_drops_the_oldest_state_first(
    tmp_path: Path,
) -> None:
    path = tmp_path / "stalled.mcap"
    recorder, most_queued = _stalled_recording(path)
    assert most_queued == BOUND
    assert recorder.handover.high_water == BOUND
    arrived_state = TURNS * STATE_PER_TURN
    assert recorder.handover.dropped == {STATE: DROPPED}
    assert _recorded_seqs(path, EVENT) == list(range(1, TURNS * EVENTS_PER_TURN + 1))
    state_seqs = _recorded_seqs(path, STATE)
    assert len(state_seqs) == arrived_state - recorder.handover.dropped[STATE]
    assert state_seqs == sorted(set(state_seqs))  # in order, none twice
    assert state_seqs[-1] == arrived_state  # the newest survive
    with path.open("rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert meta[DROPPED_METADATA] == {STATE: str(DROPPED), EVENT: "0"}
    assert meta["recording.end"]["dropped"] == str(DROPPED)
    assert meta["recording.end"]["queue_max"] == str(BOUND)


def test_a_queue_full_of_events_drops_the_arriving_sample() -> None:
    queue = HandOver(3, is_state=lambda key: key == "state")
    for seq in range(1, 4):
        assert queue.put(_sample_of("event", seq)) is None
    refused = _sample_of("event", 4)
    assert queue.put(refused) is refused
    state = _sample_of("state", 5)
    assert queue.put(state) is state  # nothing of a state stream queued to give way
    assert queue.dropped == {"event": 1, "state": 1}
    assert [s.received_ns for s in queue.take(10)] == [1, 2, 3]  # a gap-free prefix


def test_a_full_queue_gives_the_oldest_state_sample_and_keeps_arrival_order() -> None:
    queue = HandOver(3, is_state=lambda key: key.startswith("state"))
    queue.put(_sample_of("state/a", 1))
    queue.put(_sample_of("event", 2))
    queue.put(_sample_of("state/b", 3))
    victim = queue.put(_sample_of("event", 4))
    assert victim is not None
    assert (victim.key, victim.received_ns) == ("state/a", 1)
    victim = queue.put(_sample_of("state/a", 5))
    assert victim is not None
    assert (victim.key, victim.received_ns) == ("state/b", 3)
    assert queue.dropped == {"state/a": 1, "state/b": 1}
    assert [s.received_ns for s in queue.take(2)] == [2, 4]
    assert [s.received_ns for s in queue.take(2)] == [5]


def test_the_bound_is_a_setting_derived_from_the_topic_rates() -> None:
    total_hz = sum(t.rate_hz for t in keys.TOPICS)
    assert total_hz >= 250.0 + 100.0  # robot state and tactile frames at least
    assert queue_messages_for(2.0) == int(np.ceil(2.0 * total_hz)) + 1
    assert Settings().queue_max_messages == queue_messages_for(5.0)
    assert Settings(queue_max_messages=7).queue_max_messages == 7
    with pytest.raises(ValueError, match="max_messages"):
        HandOver(0, is_state=lambda key: True)


def test_recording_info_shows_the_drop_counts(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "stalled.mcap"
    _stalled_recording(path)
    info = recording_info(path)
    assert info.dropped == {STATE: DROPPED, EVENT: 0}
    assert cli(["recording", "info", str(path)]) == 0
    out = capsys.readouterr().out
    assert f"dropped   {DROPPED} by the recorder's queue on 1 keys" in out
    rows = {
        line.split()[0]: line.split()[-1] for line in out.splitlines() if line.startswith(keys.ROOT)
    }
    assert rows == {STATE: str(DROPPED), EVENT: "0"}


def test_recording_info_of_a_recording_without_drop_counts_says_unknown(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = tmp_path / "old.mcap"
    sink = McapSink.create(path)  # as the recorder wrote before it kept the counts
    sink.write(*_sample(STATE, _example(RobotState), 1)[:3], 5)
    sink.close()
    info = recording_info(path)
    assert info.dropped is None
    assert "dropped   unknown" in format_info(info)
    assert cli(["recording", "info", str(path)]) == 0
    row = next(line for line in capsys.readouterr().out.splitlines() if line.startswith(STATE))
    assert row.split()[-1] == "unknown"
