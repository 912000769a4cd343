"""`cableroute logs`: the services' JSON lines made readable, prefixed, in time order."""

from __future__ import annotations

import json
import logging
from datetime import UTC

from services.commands.log_format import Entry, entries, merge, readable
from services.commands.logs import as_json
from shared.logs import JsonFormatter


def json_line(service: str, msg: str, created: float, **extra: object) -> str:
    """A line exactly as a service writes it (shared.logs.JsonFormatter)."""
    record = logging.LogRecord("cableroute.x", logging.INFO, __file__, 1, msg, (), None)
    record.created = created
    record.msecs = round(created % 1 * 1000)
    for key, value in extra.items():
        setattr(record, key, value)
    return JsonFormatter(service).format(record)


def test_a_json_line_becomes_time_level_message_and_fields() -> None:
    raw = json_line("recorder", "started", 1766181181.25, pid=42, path="/a b")
    (entry,) = entries("recorder", [raw])
    assert entry.stamp_s == 1766181181.25
    assert readable(entry, 10, UTC) == [
        'recorder   | 21:53:01.250 INFO    started pid=42 path="/a b"'
    ]


def test_a_traceback_stays_under_its_service() -> None:
    raw = json.dumps(
        {"ts": "2025-12-19T21:53:01.000Z", "level": "ERROR", "service": "a", "logger": "x",
         "msg": "crashed", "exc": "Traceback (most recent call last):\n  boom"}
    )  # fmt: skip
    lines = readable(Entry("a", raw, None), 1, UTC)
    assert lines == [
        "a | 21:53:01.000 ERROR   crashed",
        "a | Traceback (most recent call last):",
        "a |   boom",
    ]


def test_a_line_that_is_not_json_passes_as_it_is() -> None:
    assert readable(Entry("sim_cell", "Segmentation fault\n", None), 9, UTC) == [
        "sim_cell  | Segmentation fault"
    ]


def test_merge_orders_by_stamp_and_lines_without_one_follow_their_line() -> None:
    a = entries("a", [json_line("a", "a1", 10.0), "a-plain", json_line("a", "a2", 30.0)])
    b = entries("b", [json_line("b", "b1", 20.0), json_line("b", "b2", 5.0)])
    assert [e.stamp_s for e in a] == [10.0, 10.0, 30.0]
    order = [json.loads(e.raw)["msg"] if e.raw.startswith("{") else e.raw for e in merge([a, b])]
    assert order == ["b2", "a1", "a-plain", "b1", "a2"]


def test_json_output_keeps_service_lines_and_wraps_the_others() -> None:
    raw = json_line("a", "hello", 10.0)
    assert as_json(Entry("a", raw + "\n", 10.0)) == raw
    wrapped = json.loads(as_json(Entry("a", "plain", 10.0)))
    assert wrapped == {
        "ts": "1970-01-01T00:00:10+00:00",
        "service": "a",
        "level": "OUTPUT",
        "msg": "plain",
    }
