"""The exit codes of `cableroute`, the --help text that lists them, and errors as one line.

Every command returns one of these. The services run on their own (systemd, `python -m
services.X`) keep theirs (`shared.runtime`: 0, 1 failure, 78 bad setting); where the
command line runs a service or the cell, `from_service` maps them here.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable

from shared.deployment.launcher import LaunchError
from shared.deployment.run_state import CellNotUpError
from shared.errors import BusError, DriverError, RequestError
from shared.runtime import EXIT_CONFIG, EXIT_OK

EXIT_DONE = 0  # routed, or done
EXIT_FAILED = 1  # ran, but did not route (did not reach its goal)
EXIT_BAD_INPUT = 2  # usage, or a missing or invalid file, scene or setting
EXIT_CANNOT_RUN = 3  # a service failed to start, no router, robot or pads reachable
EXIT_OUTPUT_CLOSED = 128 + signal.SIGPIPE  # what a shell shows for a reader gone (| head)

EPILOG = f"""\
exit codes:
  {EXIT_DONE}    routed, or done
  {EXIT_FAILED}    ran, but did not route (plan: O_T not reached; health: a service missing;
       replay --service: a result differs; tactile calibrate: a taxel did not respond)
  {EXIT_BAD_INPUT}    usage or bad input: a missing or invalid file, scene, cell file or setting
       (a service run by cableroute that exits {EXIT_CONFIG}, a bad setting, gives {EXIT_BAD_INPUT})
  {EXIT_CANNOT_RUN}    could not run: a service failed to start, no router reachable, the robot
       or the pads not reached (stop: the stop was NOT delivered), no cell up (down, ps,
       start, echo, hz), no summary or message in time
  {EXIT_OUTPUT_CLOSED}  the output was closed early (e.g. | head): the command stopped quietly
"""

# Errors that mean the work could not be done, not that the input was wrong.
_CANNOT_RUN = (BusError, RequestError, DriverError, TimeoutError, ConnectionError, CellNotUpError)


def from_service(code: object) -> int:
    """A service's exit status (sys.exit's argument) as a `cableroute` exit code."""
    if code is None or code == EXIT_OK:
        return EXIT_DONE
    if code == EXIT_CONFIG:
        return EXIT_BAD_INPUT
    return EXIT_CANNOT_RUN


def run_service_main(main: Callable[[list[str]], object], argv: list[str]) -> int:
    """Run a service's `main(argv)` in this process; its exit status as our exit code."""
    try:
        main(argv)
    except SystemExit as done:  # a service's main ends in sys.exit
        return from_service(done.code)
    return EXIT_DONE


def code_for(exc: BaseException) -> int:
    """The exit code of an expected error that reached the entry point."""
    if isinstance(exc, LaunchError):  # a service of the cell that exited 78 refused a setting
        return from_service(exc.exit_code)
    if isinstance(exc, _CANNOT_RUN):
        return EXIT_CANNOT_RUN
    if isinstance(exc, OSError):  # a file the user named (missing, unreadable), or else I/O
        return EXIT_BAD_INPUT if exc.filename is not None else EXIT_CANNOT_RUN
    return EXIT_BAD_INPUT  # ConfigError, SceneError, RecordingError, DecodeError, ...


def one_line(exc: BaseException) -> str:
    """The error's message on one line (a list of problems joined with '; ')."""
    if isinstance(exc, OSError) and exc.strerror:
        where = exc.filename if exc.filename is not None else type(exc).__name__
        return f"{where}: {exc.strerror}"
    lines = [line.strip() for line in str(exc).splitlines() if line.strip()]
    if not lines:
        return type(exc).__name__
    head, rest = lines[0], lines[1:]
    return f"{head}: {'; '.join(rest)}" if rest else head


def fail(command: str, problem: object, code: int) -> int:
    """Print `cableroute COMMAND: problem` as one line on stderr; return `code`."""
    text = one_line(problem) if isinstance(problem, BaseException) else str(problem)
    print(f"cableroute {command}: {' '.join(text.split())}", file=sys.stderr, flush=True)
    return code
