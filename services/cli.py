"""The `cableroute` command line."""

from __future__ import annotations

import argparse
import os
import sys
from importlib.metadata import PackageNotFoundError, version

from services.commands import (
    cell,
    deploy,
    experiments,
    logs,
    plan,
    recording,
    route,
    scenes,
    shape,
    sim,
    start,
    suite,
    tactile,
    topics,
    up,
)
from services.commands.exit_codes import EPILOG, EXIT_OUTPUT_CLOSED, code_for, fail
from shared.deployment.launcher import LaunchError
from shared.errors import CableRouteError


def _version() -> str:
    try:
        return f"cableroute {version('cableroute')}"
    except PackageNotFoundError:
        return "cableroute (not installed: no package metadata)"


def build_parser() -> argparse.ArgumentParser:
    """Every subcommand."""
    parser = argparse.ArgumentParser(
        prog="cableroute",
        description="route a stiff cable through clips by touch",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    commands = (up, start, logs, topics, cell, route, scenes, suite, experiments)
    commands_more = (shape, plan, sim, recording, tactile)
    for module in (*commands, *commands_more, deploy):
        module.register(sub)
    return parser


def _output_closed() -> int:
    """The reader of our output went away (| head): stop quietly, as Unix tools do."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    for stream in (sys.stdout, sys.stderr):
        os.dup2(devnull, stream.fileno())  # nothing left to flush can fail at exit
    os.close(devnull)
    return EXIT_OUTPUT_CLOSED


def _name(args: argparse.Namespace) -> str:
    """The command as typed: `recording info`, `deploy units`, `route`."""
    words = [args.command]
    for action in ("recording_command", "tactile_command", "scenes_command", "what"):
        if getattr(args, action, None):
            words.append(getattr(args, action))
    return " ".join(words)


def run(argv: list[str] | None = None) -> int:
    """Parse `argv`, run the command; its exit code (an expected error: one line on stderr)."""
    command = "?"
    try:
        args = build_parser().parse_args(argv)  # usage errors and --help exit here
        command = _name(args)
        code = int(args.func(args))
        sys.stdout.flush()
    except BrokenPipeError:
        return _output_closed()
    except (CableRouteError, LaunchError, OSError) as exc:
        return fail(command, exc, code_for(exc))
    return code


def main(argv: list[str] | None = None) -> None:
    """Entry point of the `cableroute` console script."""
    sys.exit(run(argv))


if __name__ == "__main__":
    main()
