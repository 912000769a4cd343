"""`cableroute echo KEY` and `cableroute hz KEY`: watch a running cell's topics.

KEY is a topic of the topic table (`robot.state`, `routing.status`, see shared/keys.py)
or a key expression, absolute (`cableroute/cell1/**`) or under the cell's root
(`sim/*`). `echo` decodes each sample by its table row, else by the message type its
encoding names, and prints it as YAML (or `--json` lines), long arrays shortened unless
`--full` (services/commands/topic_format.py); `-n N` stops after N messages. `hz` prints,
every `--period-s`, the rate of each key matching KEY over its last `--window` samples,
timed as they arrive; `-n N` stops after N reports. Both exit 3 when nothing arrives
within `--timeout-s`.
"""

from __future__ import annotations

import argparse
import asyncio
import collections
import difflib
import sys
import time

import zenoh

from services.commands.cell_args import open_bus, target, target_args
from services.commands.exit_codes import EXIT_BAD_INPUT, EXIT_DONE, fail
from services.commands.topic_format import echo_text, rate_stats, rate_text
from shared import keys
from shared.codec import decode, parse_encoding
from shared.errors import DecodeError
from shared.messages import Message

QUEUE_DEPTH = 256  # samples waiting to be printed; a slower terminal drops the oldest
MESSAGES: dict[str, type[Message]] = {
    m.schema_name(): m
    for m in [t.message for t in keys.TOPICS]
    + [q.request for q in keys.QUERIES]
    + [q.reply for q in keys.QUERIES]
}


def key_of(text: str, cell: str) -> tuple[str, str]:
    """(key expression, name to show) of a topic name or key expression; KeyError naming
    close topic names when `text` is neither."""
    if "/" in text or "*" in text:
        expr = text if text.startswith(f"{keys.ROOT}/") else f"{keys.cell_root(cell)}/{text}"
        return expr, expr
    try:
        return keys.topic(text).key(cell), text
    except KeyError:
        names = [t.name for t in keys.TOPICS]
        close = difflib.get_close_matches(text, names, n=3)
        hint = f"did you mean {', '.join(close)}?" if close else "see `cableroute echo --help`"
        raise KeyError(f"no topic {text!r} ({hint})") from None


def model_of(key: str, encoding: str, cell: str) -> type[Message] | None:
    """The message type of a sample: its table row's, else the one its encoding names."""
    for spec in keys.TOPICS:
        if spec.key(cell) == key:
            return spec.message
    try:
        name, _ = parse_encoding(encoding)
    except ValueError:
        return None
    return MESSAGES.get(name)


def _names(cell: str) -> dict[str, str]:
    return {t.key(cell): t.name for t in keys.TOPICS}


async def _echo(args: argparse.Namespace) -> int:
    where = target(args)
    try:
        expr, shown = key_of(args.key, where.cell)
    except KeyError as exc:
        return fail("echo", exc.args[0], EXIT_BAD_INPUT)
    bus = await open_bus(where)
    samples: asyncio.Queue[tuple[str, bytes, str]] = asyncio.Queue(QUEUE_DEPTH)

    def on_sample(key: str, payload: bytes, encoding: str, _: int | None) -> None:
        if samples.full():
            samples.get_nowait()
        samples.put_nowait((key, payload, encoding))

    bus.subscribe_raw(expr, on_sample)
    printed = 0
    try:
        while args.count is None or printed < args.count:
            try:
                key, payload, encoding = await asyncio.wait_for(samples.get(), args.timeout_s)
            except TimeoutError:
                return fail("echo", f"no message on {shown} within {args.timeout_s} s", 3)
            model = model_of(key, encoding, where.cell)
            if model is None:
                print(f"# {key}: not a cableroute message ({encoding or 'no encoding'})")
                continue
            try:
                message = decode(key, payload, model, encoding)
            except DecodeError as exc:
                print(f"# {key}: cannot decode: {exc.field}: {exc.reason}", file=sys.stderr)
                continue
            print(echo_text(key, message, as_json=args.json, full=args.full), flush=True)
            printed += 1
    finally:
        bus.close()
    return EXIT_DONE


async def _hz(args: argparse.Namespace) -> int:
    where = target(args)
    try:
        expr, shown = key_of(args.key, where.cell)
    except KeyError as exc:
        return fail("hz", exc.args[0], EXIT_BAD_INPUT)
    if args.period_s <= 0 or args.window < 2:
        return fail("hz", "--period-s must be > 0 and --window at least 2", EXIT_BAD_INPUT)
    bus = await open_bus(where)
    loop = asyncio.get_running_loop()
    times: dict[str, collections.deque[float]] = {}
    names = _names(where.cell)

    def arrived(key: str, at: float) -> None:
        times.setdefault(key, collections.deque(maxlen=args.window)).append(at)

    def on_sample(sample: zenoh.Sample) -> None:  # a Zenoh thread: stamp now, hand over
        loop.call_soon_threadsafe(arrived, str(sample.key_expr), time.monotonic())

    subscriber = bus.session.declare_subscriber(expr, on_sample)
    reports = 0
    started = loop.time()
    deadline = started
    try:
        while args.count is None or reports < args.count:
            deadline += args.period_s
            await asyncio.sleep(max(deadline - loop.time(), 0.0))
            if not times and args.timeout_s is not None and loop.time() - started > args.timeout_s:
                return fail("hz", f"no message on {shown} within {args.timeout_s} s", 3)
            lines = []
            for key in sorted(times):
                stats = rate_stats(list(times[key]))
                if stats is not None:
                    lines.append(rate_text(names.get(key, key), stats, as_json=args.json))
            if lines:
                print("\n".join(lines), flush=True)
                reports += 1
    finally:
        subscriber.undeclare()  # type: ignore[no-untyped-call]
        bus.close()
    return EXIT_DONE


def _key_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("key", metavar="KEY", help="topic name (robot.state) or key expression")
    parser.add_argument("--json", action="store_true", help="JSON lines instead of text")
    parser.add_argument("-n", "--count", type=int, metavar="N", help="stop after N")
    parser.add_argument(
        "--timeout-s", type=float, help="exit 3 if nothing arrives this long (default: wait)"
    )
    target_args(parser)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add `echo` and `hz`."""
    echo = sub.add_parser("echo", help="print a topic's messages, decoded (YAML or JSON)")
    _key_args(echo)
    echo.add_argument("--full", action="store_true", help="long arrays in full")
    echo.set_defaults(func=lambda a: asyncio.run(_echo(a)))

    hz = sub.add_parser("hz", help="the rate of a topic's messages")
    _key_args(hz)
    hz.add_argument("--period-s", type=float, default=1.0, help="report every (default 1 s)")
    hz.add_argument("--window", type=int, default=1000, help="samples per rate (default 1000)")
    hz.set_defaults(func=lambda a: asyncio.run(_hz(a)))
