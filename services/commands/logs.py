"""`cableroute logs [SERVICE ...] [-f] [--json]`: the logs of the cell `up` brought up.

Every service's log file in the run-state folder (and the detached launcher's), merged in
time order with a per-service prefix (`log_format`). `--tail N` keeps the last N lines;
`-f` then follows the files until the cell goes down (or Ctrl-C). `--json` prints the
services' JSON lines as written; a line that is not JSON comes as `{"ts", "service",
"level": "OUTPUT", "msg"}`. Works on a cell that is down too: its last run's logs.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path

from services.commands.cell_args import cell_name, state_dir_arg
from services.commands.exit_codes import EXIT_BAD_INPUT, EXIT_DONE, fail
from services.commands.log_format import Entry, entries, merge, parse, readable
from shared.deployment.run_state import LAUNCHER_LOG, find_cell, is_up, read_state

FOLLOW_POLL_S = 0.25  # how often -f looks for new lines, as `tail -f` does
LAUNCHER = "launcher"


@dataclass
class _Source:
    """One log file being read: where it was read to, and the stamp of its last line."""

    service: str
    path: Path
    offset: int = 0
    partial: str = ""
    last_stamp_s: float | None = None
    buffer: list[Entry] = field(default_factory=list)

    def read_new(self) -> list[Entry]:
        """The complete lines written since the last call."""
        try:
            with self.path.open("r", encoding="utf-8", errors="replace") as f:
                f.seek(0, 2)
                if f.tell() < self.offset:  # a new run truncated it
                    self.offset, self.partial = 0, ""
                f.seek(self.offset)
                text = self.partial + f.read()
                self.offset = f.tell()
        except FileNotFoundError:
            return []
        lines = text.split("\n")
        self.partial = lines.pop()
        got = entries(self.service, lines, self.last_stamp_s)
        if got:
            self.last_stamp_s = got[-1].stamp_s
        return got


def as_json(entry: Entry) -> str:
    """The entry as one JSON line (a line that is not JSON wrapped as level OUTPUT)."""
    if parse(entry.raw) is not None:
        return entry.raw.strip()
    stamp = entry.stamp_s
    ts = None if stamp is None else datetime.fromtimestamp(stamp, UTC).isoformat()
    wrapped = {"ts": ts, "service": entry.service, "level": "OUTPUT", "msg": entry.raw}
    return json.dumps(wrapped, ensure_ascii=False)


def _sources(folder: Path, wanted: list[str]) -> list[_Source]:
    state = read_state(folder)
    known = {s.name: s.log for s in state.services}
    launcher = folder / LAUNCHER_LOG
    if launcher.exists():
        known[LAUNCHER] = launcher
    unknown = [name for name in wanted if name not in known]
    if unknown:
        raise KeyError(
            f"no service {', '.join(unknown)} in cell {state.cell} (has: {', '.join(known)})"
        )
    return [_Source(name, known[name]) for name in (wanted or list(known))]


def _logs(args: argparse.Namespace) -> int:
    folder = find_cell(Path(args.state_dir) if args.state_dir else None, args.cell, running=False)
    try:
        sources = _sources(folder, args.services)
    except KeyError as exc:
        return fail("logs", exc.args[0], EXIT_BAD_INPUT)
    width = max(len(s.service) for s in sources)

    def show(batch: list[Entry]) -> None:
        for entry in batch:
            if args.json:
                print(as_json(entry))
            else:
                print("\n".join(readable(entry, width)))
        sys.stdout.flush()

    lines = merge([s.read_new() for s in sources])
    show(lines[max(len(lines) - args.tail, 0) :] if args.tail is not None else lines)
    if not args.follow:
        return EXIT_DONE
    try:
        while is_up(folder):
            time.sleep(FOLLOW_POLL_S)
            show(merge([s.read_new() for s in sources]))
        show(merge([s.read_new() for s in sources]))
    except KeyboardInterrupt:
        pass
    return EXIT_DONE


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add `logs`."""
    p = sub.add_parser("logs", help="the services' logs, readable, one prefix per service")
    p.add_argument("services", nargs="*", metavar="SERVICE", help="only these (default all)")
    p.add_argument("-f", "--follow", action="store_true", help="follow until the cell is down")
    p.add_argument("--json", action="store_true", help="the JSON lines as the services wrote")
    p.add_argument("-n", "--tail", type=int, metavar="N", help="only the last N lines")
    p.add_argument("--cell", type=cell_name, help="which cell (default: the one up, or ran)")
    state_dir_arg(p)
    p.set_defaults(func=_logs)
