"""`cableroute tactile calibrate`: record the unloaded pads and a known load, write the file.

cableroute tactile calibrate (--udp HOST:PORT | --serial PORT [--baud B]) --load-n F
    --out FILE [--frames N] [--settle-s S] [--min-response-counts C] [--device NAME]

1. "Unload both pads": after Enter and `--settle-s`, N frames are recorded (offsets).
2. "Put the known load on both pads": F newtons per pad, spread evenly over its 20 taxels
   (a flat weight or a calibration block squeezed to F on a load cell); again N frames.
3. Offsets and gains per taxel (services.tactile_gateway.calibration_fit, eq. (2)) go to
   FILE in the calibration file format (services.tactile_gateway.drivers.calibration_file).

Exit status: 0 written, 1 a taxel did not respond (or the load saturates), 2 bad arguments,
3 the pads could not be read.
"""

from __future__ import annotations

import argparse
import asyncio
import datetime as dt
import time
from collections.abc import Awaitable, Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from services.commands.exit_codes import (
    EXIT_BAD_INPUT,
    EXIT_CANNOT_RUN,
    EXIT_DONE,
    EXIT_FAILED,
    fail,
)
from services.commands.outputs import output_file
from services.tactile_gateway.calibration import Calibration
from services.tactile_gateway.calibration_fit import fit_calibration
from services.tactile_gateway.drivers.base import TactileDriver
from services.tactile_gateway.drivers.calibration_file import calibration_to_data, save_calibration
from services.tactile_gateway.drivers.pads import PadsDriver, PadsOptions
from shared import tactile_layout as layout
from shared.arrays import F64Array
from shared.errors import ConfigError, DriverError

Prompt = Callable[[str], Awaitable[None]]
TAXELS_PER_PAD = layout.N_ALONG_X * layout.N_ALONG_Z


@dataclass(frozen=True)
class CalibrationRun:
    """What one calibration recorded and fitted."""

    calibration: Calibration
    unloaded: F64Array  # (n, 2, 5, 4) counts
    loaded: F64Array  # (n, 2, 5, 4) counts


async def record(driver: TactileDriver, n_frames: int, settle_s: float) -> F64Array:
    """Discard frames for `settle_s`, then return the next `n_frames` counts (n, 2, 5, 4)."""
    settle_until = time.monotonic() + settle_s
    while time.monotonic() < settle_until:
        await driver.next_frame()
    frames = [(await driver.next_frame()).counts for _ in range(n_frames)]
    return np.array(frames, dtype=np.float64)


async def calibrate(
    driver: TactileDriver,
    *,
    load_n_per_pad: float,
    n_frames: int,
    settle_s: float,
    min_response_counts: float,
    prompt: Prompt,
) -> CalibrationRun:
    """The two recordings and the fit; the driver must be open."""
    await prompt("Unload both pads (nothing touching them), then press Enter.")
    unloaded = await record(driver, n_frames, settle_s)
    await prompt(
        f"Put the known load on both pads ({load_n_per_pad} N per pad, spread evenly), "
        "then press Enter."
    )
    loaded = await record(driver, n_frames, settle_s)
    cal = fit_calibration(
        unloaded, loaded, load_n_per_pad / TAXELS_PER_PAD, min_response_counts=min_response_counts
    )
    return CalibrationRun(calibration=cal, unloaded=unloaded, loaded=loaded)


def _driver(args: argparse.Namespace) -> PadsDriver:
    options = PadsOptions(open_timeout_s=args.open_timeout_s, stale_timeout_s=1.0)
    if args.udp:
        host, _, port = str(args.udp).rpartition(":")
        if not host or not port.isdigit():
            raise ValueError(f"--udp must be HOST:PORT, got {args.udp!r}")
        return PadsDriver(udp=(host, int(port)), options=options)
    return PadsDriver(serial_port=args.serial, baudrate=args.baud, options=options)


async def run_calibrate(args: argparse.Namespace, prompt: Prompt) -> int:
    """Open the pads, calibrate, write the file; the exit status."""
    try:
        driver = _driver(args)
        out = output_file(args.out)
    except (ValueError, ConfigError) as exc:
        return fail("tactile calibrate", exc, EXIT_BAD_INPUT)
    try:
        await driver.open()
        try:
            run = await calibrate(
                driver,
                load_n_per_pad=args.load_n,
                n_frames=args.frames,
                settle_s=args.settle_s,
                min_response_counts=args.min_response_counts,
                prompt=prompt,
            )
        finally:
            await driver.close()
    except DriverError as exc:
        return fail("tactile calibrate", exc, EXIT_CANNOT_RUN)
    except ValueError as exc:  # the fit: a taxel that did not respond, a saturating load
        return fail("tactile calibrate", exc, EXIT_FAILED)
    save_calibration(
        out,
        calibration_to_data(
            run.calibration,
            device=args.device,
            load_n_per_pad=args.load_n,
            n_unloaded=len(run.unloaded),
            n_loaded=len(run.loaded),
            created=dt.datetime.now(dt.UTC),
        ),
    )
    cal = run.calibration
    noise = float(np.median(run.unloaded.std(axis=0)))
    print(
        f"wrote {out}: offsets {cal.offset_counts.min():.0f}..{cal.offset_counts.max():.0f}"
        f" counts, gains {cal.gain_n_per_count.min() * 1000:.3f}.."
        f"{cal.gain_n_per_count.max() * 1000:.3f} mN/count, median noise {noise:.2f} counts,"
        f" frames corrupt {driver.counters.corrupt} missing {driver.counters.missing}"
    )
    return EXIT_DONE


async def _ask(message: str) -> None:
    await asyncio.to_thread(input, message + " ")


def _calibrate_cmd(args: argparse.Namespace) -> int:
    if args.load_n <= 0 or args.frames < 1 or args.settle_s < 0:
        need = "--load-n > 0, --frames >= 1 and --settle-s >= 0"
        return fail("tactile calibrate", f"{need} are needed", EXIT_BAD_INPUT)
    return asyncio.run(run_calibrate(args, _ask))


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add `tactile calibrate`."""
    tactile = sub.add_parser("tactile", help="fingertip pads: calibration")
    tsub = tactile.add_subparsers(dest="tactile_command", required=True, metavar="COMMAND")
    cal = tsub.add_parser(
        "calibrate", help="record the unloaded pads and a known load, write offsets and gains"
    )
    source = cal.add_mutually_exclusive_group(required=True)
    source.add_argument("--udp", metavar="HOST:PORT", help="listen for the pads on UDP")
    source.add_argument("--serial", metavar="PORT", help="read the pads from a serial port")
    cal.add_argument("--baud", type=int, default=460800, help="serial baud rate (default 460800)")
    cal.add_argument("--load-n", type=float, required=True, help="known load per pad, N")
    cal.add_argument("--out", type=Path, required=True, help="calibration file to write")
    cal.add_argument("--frames", type=int, default=200, help="frames per recording (200)")
    cal.add_argument("--settle-s", type=float, default=1.0, help="wait after Enter (1 s)")
    cal.add_argument("--min-response-counts", type=float, default=10.0)
    cal.add_argument("--device", default="pads", help="name stored in the file")
    cal.add_argument("--open-timeout-s", type=float, default=5.0)
    cal.set_defaults(func=_calibrate_cmd)
