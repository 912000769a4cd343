"""Recording files without a bus: the sink, stamps, statistics, recovery, info, offline replay."""

from __future__ import annotations

from datetime import datetime, timedelta, timezone
from pathlib import Path

import msgpack
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import MCAP0_MAGIC

from services.commands.recording import format_info, recording_info
from services.recorder.drivers.mcap_file import McapSink, read_header
from services.recorder.drivers.mcap_read import RecordingError
from services.recorder.drivers.mcap_recover import recover
from services.recorder.naming import recording_name
from services.recorder.stats import channel_stats
from shared import keys
from shared.codec import encode, encoding_for
from shared.messages import StopCommand
from shared.testing import example_messages

KEY = keys.topic("robot.cmd.stop").key("u1")


def _stop(i: int) -> StopCommand:
    return StopCommand(
        seq=i + 1, stamp_ns=1_000_000_000 + i * 10_000_000, reason=str(i), source="t"
    )


def _write(path: Path, n: int, flush_every: int = 0) -> McapSink:
    sink = McapSink.create(path)
    for i in range(n):
        msg = _stop(i)
        sink.write(KEY, encode(msg), encoding_for(StopCommand), msg.stamp_ns + 500)
        if flush_every and (i + 1) % flush_every == 0:
            sink.flush()
    return sink


def test_read_header_finds_seq_and_stamp_of_every_message(rng: np.random.Generator) -> None:
    for msg in example_messages(rng):
        stamped = msg.model_copy(update={"seq": 7, "stamp_ns": 123456789})
        assert read_header(encode(stamped)) == (7, 123456789)


@pytest.mark.parametrize(
    "payload",
    [b"", b"\xc1", b"not msgpack at all", msgpack.packb([1, 2]), msgpack.packb({"seq": -1})],
)
def test_read_header_never_raises_on_garbage(payload: bytes) -> None:
    assert read_header(payload)[1] is None


def test_recording_name_is_cell_and_utc_time() -> None:
    t = datetime(2026, 12, 13, 4, 5, 6, tzinfo=timezone(timedelta(hours=2)))
    assert recording_name("cell1", t) == "cell1_20261213T020506Z.mcap"
    assert recording_name("cell1", t, 2) == "cell1_20261213T020506Z-2.mcap"
    with pytest.raises(ValueError, match="timezone"):
        recording_name("cell1", datetime(2026, 1, 1))


def test_channel_stats_rate_and_gaps() -> None:
    t = np.arange(0, 100) * 10_000_000  # 100 Hz for 0.99 s
    t = np.concatenate([t, t[-1] + 300_000_000 + np.arange(0, 10) * 10_000_000])
    st = channel_stats(t)
    assert st.count == 110
    assert st.median_period_s == pytest.approx(0.01)
    assert len(st.gaps) == 1
    assert st.gaps[0].duration_s == pytest.approx(0.3)
    assert st.rate_hz == pytest.approx(109 / st.duration_s)


def test_sink_keeps_bytes_stamps_and_foreign_encodings(tmp_path: Path) -> None:
    path = tmp_path / "a.mcap"
    sink = _write(path, 5)
    sink.write(KEY, b"raw text", "text/plain", 42)
    sink.close()
    assert sink.write(KEY, b"late", "text/plain", 43) is None
    assert sink.counters.after_close == 1
    with path.open("rb") as f:
        got = list(make_reader(f).iter_messages())
    ours = [(s, c, m) for s, c, m in got if c.metadata["zenoh_encoding"] != "text/plain"]
    assert [m.publish_time for _, _, m in ours] == [_stop(i).stamp_ns for i in range(5)]
    assert [m.sequence for _, _, m in ours] == [1, 2, 3, 4, 5]
    assert [m.data for _, _, m in ours] == [encode(_stop(i)) for i in range(5)]
    assert all(s is not None and s.name == "StopCommand" for s, _, _ in ours)
    (foreign,) = [(s, c, m) for s, c, m in got if c.metadata["zenoh_encoding"] == "text/plain"]
    assert foreign[0] is None  # no schema
    assert foreign[1].message_encoding == "text/plain"
    assert foreign[2].publish_time == 42  # no stamp inside: the receive time


def test_recover_keeps_every_flushed_message_of_a_killed_writer(tmp_path: Path) -> None:
    path = tmp_path / "killed.mcap"
    sink = _write(path, 250, flush_every=100)  # 200 flushed, 50 still in the open chunk
    sink._stream.flush()  # the process dies here: no finish()
    report = recover(path, tmp_path / "fixed.mcap")
    assert report.messages == 200
    assert not report.complete
    with (tmp_path / "fixed.mcap").open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None
        assert summary.statistics is not None
        assert summary.statistics.message_count == 200
        stamps = [m.publish_time for _, _, m in reader.iter_messages()]
    assert stamps == [_stop(i).stamp_ns for i in range(200)]
    sink.close()


def test_recover_stops_at_a_corrupt_chunk(tmp_path: Path) -> None:
    path = tmp_path / "a.mcap"
    sink = _write(path, 300, flush_every=100)
    sink.close()
    with path.open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None
    second = sorted(c.chunk_start_offset for c in summary.chunk_indexes)[1]
    data = bytearray(path.read_bytes())
    data[second + 60 : second + 90] = bytes(30)  # inside the second chunk's compressed records
    broken = tmp_path / "broken.mcap"
    broken.write_bytes(bytes(data))
    report = recover(broken, tmp_path / "fixed.mcap")
    assert report.messages == 100
    assert not report.complete
    assert "CRC" in report.stopped_at or "Zstd" in report.stopped_at


def test_recover_of_a_finished_file_keeps_everything(tmp_path: Path) -> None:
    path = tmp_path / "a.mcap"
    _write(path, 30).close()
    report = recover(path, tmp_path / "copy.mcap")
    assert report.complete
    assert report.messages == 30
    with pytest.raises(ValueError, match="new file"):
        recover(path, path)


def test_info_counts_rates_and_unfinished_files(tmp_path: Path) -> None:
    path = tmp_path / "a.mcap"
    sink = _write(path, 150, flush_every=100)
    sink._stream.flush()
    info = recording_info(path)
    assert not info.finished
    assert info.messages == 100
    sink.close()
    info = recording_info(path)
    assert info.finished
    ((channel, st),) = info.channels
    assert channel.key == KEY
    assert st.count == 150
    assert st.rate_hz == pytest.approx(100.0)
    text = format_info(info)
    assert "finished" in text
    assert KEY in text


def test_info_refuses_a_file_that_is_not_mcap(tmp_path: Path) -> None:
    path = tmp_path / "junk.mcap"
    path.write_bytes(b"hello")
    with pytest.raises(RecordingError, match="not an MCAP recording"):
        recording_info(path)
    path.write_bytes(b"")
    with pytest.raises(RecordingError, match="empty"):
        recording_info(path)


def test_info_of_an_mcap_file_cut_after_its_magic(tmp_path: Path) -> None:
    path = tmp_path / "cut.mcap"
    path.write_bytes(MCAP0_MAGIC)
    info = recording_info(path)
    assert not info.finished
    assert info.messages == 0
    text = format_info(info)
    assert "UNFINISHED" in text
    assert "(no messages)" in text
    assert "1970" not in text


def test_sink_metadata_and_attachments_are_stored(tmp_path: Path) -> None:
    path = tmp_path / "a.mcap"
    sink = McapSink.create(path)
    sink.add_metadata("m", {"a": "1"})
    sink.add_attachment("scene/x.json", "application/json", b"{}", 5)
    sink.close()
    with path.open("rb") as f:
        reader = make_reader(f)
        assert [(m.name, m.metadata) for m in reader.iter_metadata()] == [("m", {"a": "1"})]
        assert [(a.name, a.data) for a in reader.iter_attachments()] == [("scene/x.json", b"{}")]
    with pytest.raises(FileExistsError):
        McapSink.create(path)  # never overwrites a recording


def test_sink_tracks_how_far_behind_the_senders_it_records(tmp_path: Path) -> None:
    sink = McapSink.create(tmp_path / "a.mcap")
    msg = _stop(0)
    sink.write(KEY, encode(msg), encoding_for(StopCommand), msg.stamp_ns + 2_500_000_000)
    sink.write(KEY, encode(msg), encoding_for(StopCommand), msg.stamp_ns + 1_000_000)
    assert sink.counters.reset_lag() == 2500
    assert sink.counters.reset_lag() == 0
    sink.close()
