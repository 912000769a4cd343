"""`cableroute recording model-error REC.mcap`: how far each estimate S_F lay from the hose.

For every `CableShape` in a recording, the simulated hose is the first `sim/truth` logged
after it; the model error is the largest distance of the estimate's nodes from that
centreline, e = max_j dist(ε_j, hose) (m). Estimates made while the fingers hold the cable
(the model holds the cable at the TCP: it gives a gripper reaction) are told apart from
those it made without the gripper.
"""

from __future__ import annotations

import argparse
import statistics
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from services.commands.exit_codes import EXIT_DONE, EXIT_FAILED, fail
from services.recorder.drivers.mcap_read import iter_recorded
from shared.codec import decode
from shared.messages import CableShape, SimTruth
from shared.polyline import distances_to_polyline_m


@dataclass(frozen=True)
class ModelError:
    """One estimate against the simulated hose."""

    log_time_ns: int
    request_id: int
    gripper_holds: bool
    max_m: float
    worst_node: int


def model_errors(path: Path) -> Iterator[ModelError]:
    """Every estimate of the recording with its largest node distance from the hose logged
    next after it (estimates with no truth after them are skipped)."""
    pending: list[tuple[int, CableShape]] = []
    for rec in iter_recorded(path):
        if rec.schema_name == CableShape.schema_name():
            pending.append((rec.log_time_ns, decode(rec.key, rec.data, CableShape, rec.encoding)))
        elif rec.schema_name == SimTruth.schema_name() and pending:
            truth = decode(rec.key, rec.data, SimTruth, rec.encoding)
            for t_ns, shape in pending:
                d = distances_to_polyline_m(truth.centreline_m, shape.nodes_m)
                worst = int(d.argmax())
                yield ModelError(
                    t_ns,
                    shape.request_id,
                    shape.gripper_force_n is not None,
                    float(d[worst]),
                    worst,
                )
            pending.clear()


def summary_line(errors: list[ModelError], label: str) -> str:
    """Median and worst of the largest node distance over a set of estimates, in mm."""
    if not errors:
        return f"{label:14s} no estimates"
    values = [e.max_m for e in errors]
    return (
        f"{label:14s} {len(values):4d} estimates: median {statistics.median(values) * 1e3:6.2f} mm,"
        f" worst {max(values) * 1e3:6.2f} mm"
    )


def _run(args: argparse.Namespace) -> int:
    errors = list(model_errors(Path(args.recording)))
    if not args.quiet:
        t0 = errors[0].log_time_ns if errors else 0
        print("    t s  request  gripper  max distance mm  at node")
        for e in errors:
            print(
                f"{(e.log_time_ns - t0) / 1e9:7.2f}  {e.request_id:7d}  "
                f"{'holds' if e.gripper_holds else 'none':7s}  {e.max_m * 1e3:15.2f}  "
                f"{e.worst_node:7d}"
            )
    held = [e for e in errors if e.gripper_holds]
    print(summary_line(errors, "all"))
    print(summary_line(held, "gripper hold"))
    print(summary_line([e for e in errors if not e.gripper_holds], "no gripper"))
    if not errors:
        why = f"{args.recording}: no estimate followed by a simulated truth"
        return fail("recording model-error", why, EXIT_FAILED)
    return EXIT_DONE


def register(rec_sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add `recording model-error`."""
    p = rec_sub.add_parser(
        "model-error", help="per estimate, the model's largest distance from the simulated hose"
    )
    p.add_argument("recording", help="a finished MCAP recording of a simulated route")
    p.add_argument("--quiet", action="store_true", help="only the summary lines")
    p.set_defaults(func=_run)
