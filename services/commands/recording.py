"""`cableroute recording info|recover|export|plot|video FILE` and `cableroute replay FILE`."""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from mcap.records import Attachment, Channel, Footer, Metadata, Schema
from mcap.records import Message as McapMessage

from services.commands import model_error, recording_video
from services.commands.cell_args import cell_name
from services.commands.exit_codes import EXIT_BAD_INPUT, EXIT_DONE, fail
from services.commands.outputs import output_file
from services.recorder.drivers.mcap_file import DROPPED_METADATA, ENCODING_METADATA
from services.recorder.drivers.mcap_read import RecordingError, read_summary, require_mcap
from services.recorder.drivers.mcap_recover import intact_records, recover
from services.recorder.stats import ChannelStats, channel_stats
from shared.errors import ConfigError

DEFAULT_PORT = 7447


@dataclass
class _ChannelInfo:
    key: str
    encoding: str
    schema: str
    log_times_ns: list[int]


@dataclass
class RecordingInfo:
    """What `recording info` shows."""

    path: Path
    size_bytes: int
    finished: bool  # the file has its footer (else: what was intact up to the break)
    stopped_at: str
    channels: list[tuple[_ChannelInfo, ChannelStats]]
    metadata: list[Metadata]
    attachments: list[Attachment]
    dropped: dict[str, int] | None  # key → samples the recorder's queue dropped; None: unknown

    @property
    def messages(self) -> int:
        """Messages in the file."""
        return sum(s.count for _, s in self.channels)

    @property
    def span_ns(self) -> tuple[int, int]:
        """First and last log time of any message."""
        firsts = [s.first_ns for _, s in self.channels]
        lasts = [s.last_ns for _, s in self.channels]
        return (min(firsts), max(lasts)) if firsts else (0, 0)


def _walk(path: Path, problems: list[str]) -> Iterator[object]:
    with path.open("rb") as f:
        yield from intact_records(f, problems)


def dropped_counts(path: Path, metadata: list[Metadata]) -> dict[str, int] | None:
    """The `recording.dropped` record as key → count; None if the file has none."""
    record = next((m for m in metadata if m.name == DROPPED_METADATA), None)
    if record is None:
        return None
    counts: dict[str, int] = {}
    for key, value in record.metadata.items():
        if not value.isdecimal():
            raise RecordingError(
                f"{path}: metadata {DROPPED_METADATA}: {key}: not a count: {value!r}"
            )
        counts[key] = int(value)
    return counts


def recording_info(path: Path, gap_factor: float = 5.0) -> RecordingInfo:
    """Channels, counts, rates, duration and gaps of a recording (finished or not);
    RecordingError for a file that is not MCAP."""
    require_mcap(path)
    problems: list[str] = []
    schemas: dict[int, str] = {}
    channels: dict[int, _ChannelInfo] = {}
    metadata: list[Metadata] = []
    attachments: list[Attachment] = []
    finished = False
    for record in _walk(path, problems):
        if isinstance(record, Schema):
            schemas[record.id] = record.name
        elif isinstance(record, Channel) and record.id not in channels:
            encoding = record.metadata.get(ENCODING_METADATA, record.message_encoding)
            channels[record.id] = _ChannelInfo(
                record.topic, encoding, schemas.get(record.schema_id, ""), []
            )
        elif isinstance(record, McapMessage):
            if record.channel_id in channels:
                channels[record.channel_id].log_times_ns.append(record.log_time)
        elif isinstance(record, Metadata):
            metadata.append(record)
        elif isinstance(record, Attachment):
            attachments.append(record)
        elif isinstance(record, Footer):
            finished = True
    stats = [
        (info, channel_stats(info.log_times_ns, gap_factor=gap_factor))
        for info in sorted(channels.values(), key=lambda c: c.key)
        if info.log_times_ns
    ]
    return RecordingInfo(
        path=path,
        size_bytes=path.stat().st_size,
        finished=finished and not problems,
        stopped_at="; ".join(problems),
        channels=stats,
        metadata=metadata,
        attachments=attachments,
        dropped=dropped_counts(path, metadata),
    )


def _utc(ns: int) -> str:
    return datetime.fromtimestamp(ns / 1e9, UTC).isoformat(timespec="milliseconds")


def format_info(info: RecordingInfo) -> str:
    """The text `recording info` prints."""
    first, last = info.span_ns
    state = "finished" if info.finished else f"UNFINISHED ({info.stopped_at}): recover it"
    span = f"{_utc(first)} → {_utc(last)}  duration {(last - first) / 1e9:.3f} s"
    lines = [
        f"file      {info.path}  ({info.size_bytes / 1e3:.1f} kB, {state})",
        f"span      {span if info.messages else '(no messages)'}",
        f"messages  {info.messages} on {len(info.channels)} channels",
        f"dropped   {_dropped_line(info.dropped)}",
        "",
        f"{'key':52s} {'schema':18s} {'count':>7s} {'rate_hz':>8s} {'first_s':>8s} "
        f"{'last_s':>8s} {'gaps':>5s} {'max_gap_s':>9s} {'dropped':>7s}",
    ]
    gap_lines: list[str] = []
    for ch, st in info.channels:
        schema = ch.schema or f"({ch.encoding})"
        max_gap = max((g.duration_s for g in st.gaps), default=0.0)
        lines.append(
            f"{ch.key:52s} {schema:18.18s} {st.count:7d} {st.rate_hz:8.1f} "
            f"{(st.first_ns - first) / 1e9:8.3f} {(st.last_ns - first) / 1e9:8.3f} "
            f"{len(st.gaps):5d} {max_gap:9.3f} {_dropped_of(info.dropped, ch.key):>7s}"
        )
        gap_lines += [
            f"  {ch.key}: {(g.start_ns - first) / 1e9:.3f} s → {(g.end_ns - first) / 1e9:.3f} s "
            f"({g.duration_s:.3f} s, median period {st.median_period_s * 1e3:.1f} ms)"
            for g in st.gaps[:5]
        ]
        if len(st.gaps) > 5:
            gap_lines.append(f"  {ch.key}: ... {len(st.gaps) - 5} more")
    recorded = {ch.key for ch, _ in info.channels}
    lines += [
        f"{key:52s} {'(none recorded)':18s} {0:7d} {'':8s} {'':8s} {'':8s} {'':5s} {'':9s} {n:7d}"
        for key, n in sorted((info.dropped or {}).items())
        if key not in recorded and n
    ]
    if gap_lines:
        lines += ["", "gaps (intervals over 5× the median period):", *gap_lines]
    lines += ["", "metadata:    " + ", ".join(m.name for m in info.metadata)]
    lines.append(
        "attachments: " + ", ".join(f"{a.name} ({len(a.data)} B)" for a in info.attachments)
    )
    return "\n".join(lines)


def _dropped_line(dropped: dict[str, int] | None) -> str:
    if dropped is None:
        return f"unknown (no {DROPPED_METADATA} record: recorded before it was kept, or cut off)"
    total = sum(dropped.values())
    keys = sum(1 for n in dropped.values() if n)
    return f"{total} by the recorder's queue" + (f" on {keys} keys" if total else "")


def _dropped_of(dropped: dict[str, int] | None, key: str) -> str:
    return "unknown" if dropped is None else str(dropped.get(key, 0))


def _info(args: argparse.Namespace) -> int:
    try:
        info = recording_info(Path(args.file), gap_factor=args.gap_factor)
    except RecordingError as exc:
        return fail("recording info", exc, EXIT_BAD_INPUT)
    print(format_info(info))
    return EXIT_DONE


def recovered_path(path: Path) -> Path:
    """Where `recording recover` writes by default: `<name>.recovered.mcap`."""
    return path.with_name(f"{path.stem}.recovered.mcap")


def _recover(args: argparse.Namespace) -> int:
    source = Path(args.file)
    try:
        require_mcap(source)
        target = output_file(args.out) if args.out else recovered_path(source)
        report = recover(source, target)
    except (RecordingError, ConfigError, ValueError) as exc:
        return fail("recording recover", f"{source}: cannot recover: {exc}", EXIT_BAD_INPUT)
    last = "" if report.last_log_time_ns is None else f", last at {_utc(report.last_log_time_ns)}"
    print(
        f"kept {report.messages} messages on {report.channels} channels"
        f" ({report.schemas} schemas, {report.attachments} attachments,"
        f" {report.metadata} metadata{last}) → {target}"
    )
    if report.complete:
        print("the source was finished: nothing was lost")
    else:
        print(f"the source ends in a broken record: {report.stopped_at or 'cut off'}")
    return EXIT_DONE


def _export(args: argparse.Namespace) -> int:
    from services.commands.recording_export import export_foxglove

    try:
        read_summary(Path(args.file))  # before any folder is made for the copy
        counts = export_foxglove(Path(args.file), output_file(args.foxglove))
    except (RecordingError, ConfigError) as exc:
        return fail("recording export", exc, EXIT_BAD_INPUT)
    for name, n in sorted(counts.items()):
        print(f"{name:48s} {n:7d}")
    print(f"wrote {args.foxglove}")
    return EXIT_DONE


def _plot(args: argparse.Namespace) -> int:
    from services.commands.recording_plot import plot_recording

    out = Path(args.out) if args.out else Path(args.file).with_suffix("")
    try:
        written = plot_recording(Path(args.file), out, steps=args.steps)  # makes `out`
    except RecordingError as exc:
        return fail("recording plot", exc, EXIT_BAD_INPUT)
    for path in written:
        print(path)
    return EXIT_DONE


def _replay(args: argparse.Namespace) -> int:
    from services.commands.replay import replay_command

    return replay_command(args)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add `recording {info,recover,export,plot,model-error,video}` and `replay`."""
    rec = sub.add_parser("recording", help="look at, repair and convert MCAP recordings")
    rec_sub = rec.add_subparsers(dest="recording_command", required=True, metavar="ACTION")

    info = rec_sub.add_parser("info", help="channels, counts, rates, duration, gaps")
    info.add_argument("file")
    info.add_argument("--gap-factor", type=float, default=5.0, help="gap = N × median period")
    info.set_defaults(func=_info)

    rcv = rec_sub.add_parser("recover", help="rebuild a valid MCAP from a killed recording")
    rcv.add_argument("file")
    rcv.add_argument("--out", help="output file (default FILE.recovered.mcap)")
    rcv.set_defaults(func=_recover)

    exp = rec_sub.add_parser("export", help="a copy the Foxglove app opens")
    exp.add_argument("file")
    exp.add_argument("--foxglove", required=True, metavar="OUT.mcap")
    exp.set_defaults(func=_export)

    plot = rec_sub.add_parser("plot", help="PNG pictures of a run")
    plot.add_argument("file")
    plot.add_argument("--out", help="output folder (default: next to FILE, named after it)")
    plot.add_argument(
        "--steps", type=int, nargs="*", default=None, help="routing steps for tactile maps"
    )
    plot.set_defaults(func=_plot)

    model_error.register(rec_sub)
    recording_video.register(rec_sub)

    rep = sub.add_parser("replay", help="publish a recording back onto Zenoh, or re-run a service")
    rep.add_argument("file")
    rep.add_argument("--rate", type=float, default=1.0, help="speed-up (0 = as fast as possible)")
    rep.add_argument("--topics", nargs="*", help="topic names (robot.state) or keys to replay")
    rep.add_argument(
        "--cell", type=cell_name, help="publish into this cell (default: the recorded one)"
    )
    rep.add_argument("--port", type=int, default=DEFAULT_PORT, help="router port on 127.0.0.1")
    rep.add_argument("--connect", help="router endpoint (default tcp/127.0.0.1:PORT)")
    rep.add_argument(
        "--service",
        choices=["shape_estimator"],
        help="re-compute this service's outputs offline and compare with the recorded ones",
    )
    rep.add_argument(
        "--wait-s", type=float, default=2.0, help="wait up to this long for subscribers"
    )
    rep.add_argument("--tolerance-m", type=float, default=1e-6, help="--service: node tolerance")
    rep.set_defaults(func=_replay)
