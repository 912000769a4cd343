"""One row per route of a suite, and the tables that sum them (pure: no I/O).

A route succeeds when the supervisor ends it routed and the simulated truth has every
intermediate clip holding the hose. Its claim agrees with the truth when the clips it says
it inserted are exactly the clips the truth has holding. Motion time per clip is
motion_s / (clips inserted), compute share compute_s / (compute_s + motion_s).
"""

from __future__ import annotations

import statistics
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

SOFT_TUBE_MAX_E_PA = 5e8
"""Hoses are told apart by Young's modulus: the soft tube (1e8 Pa) below this, PA12 above."""


@dataclass(frozen=True)
class RouteRow:
    """How one route of a suite ended."""

    scene: str
    repeat: int
    hose: str
    intermediate_clips: int
    outcome: str  # routed, aborted, or error (the route could not run)
    cause: str  # the typed cause of an abort ("" when routed)
    reason: str
    inserted: tuple[int, ...]
    held: tuple[int, ...] | None  # None: no simulated truth was received
    collisions: tuple[str, ...] = ()  # "body→solid", one per contact
    steps: int = 0
    motion_s: float = 0.0
    compute_s: float = 0.0
    wall_s: float = 0.0
    max_bending_strain: float = 0.0
    recovery: bool = True  # the route could recover (False: --no-recovery)
    recoveries: dict[str, tuple[int, int]] = field(default_factory=dict)  # kind: (in, out)
    extra: dict[str, float] = field(default_factory=dict)

    @property
    def succeeded(self) -> bool:
        """Routed, with every intermediate clip holding in the truth."""
        full = tuple(range(2, self.intermediate_clips + 2))
        return self.outcome == "routed" and self.held == full and self.inserted == full

    @property
    def claim_agrees(self) -> bool | None:
        """The supervisor's clips against the truth's (None without a truth)."""
        return None if self.held is None else self.inserted == self.held

    @property
    def motion_per_clip_s(self) -> float | None:
        """Motion time per inserted clip (None when none was inserted)."""
        return self.motion_s / len(self.inserted) if self.inserted else None

    @property
    def compute_share(self) -> float:
        """Share of compute in compute + motion time."""
        total = self.compute_s + self.motion_s
        return self.compute_s / total if total > 0 else 0.0

    def flat(self) -> dict[str, Any]:
        """A CSV/JSON row: tuples as space-separated text, derived columns added."""
        d = asdict(self)
        d["inserted"] = " ".join(map(str, self.inserted))
        d["held"] = "?" if self.held is None else " ".join(map(str, self.held))
        d["collisions"] = len(self.collisions)
        d["collided"] = " ".join(self.collisions)
        extra = d.pop("extra")
        d.update(extra)
        d["recovery"] = int(self.recovery)
        d["recoveries"] = " ".join(
            f"{kind.replace(' ', '_')}:{i}/{o}" for kind, (i, o) in self.recoveries.items()
        )
        d["succeeded"] = int(self.succeeded)
        agrees = self.claim_agrees
        d["claim_agrees"] = "?" if agrees is None else int(agrees)
        per_clip = self.motion_per_clip_s
        d["motion_per_clip_s"] = "" if per_clip is None else round(per_clip, 2)
        d["compute_share"] = round(self.compute_share, 3)
        for k in ("motion_s", "compute_s", "wall_s"):
            d[k] = round(d[k], 2)
        d["max_bending_strain"] = round(self.max_bending_strain, 4)
        return d


def hose_name(youngs_modulus_pa: float) -> str:
    """ "pa12" or "soft" by the cable's modulus."""
    return "soft" if youngs_modulus_pa < SOFT_TUBE_MAX_E_PA else "pa12"


def _median(values: Iterable[float]) -> float | None:
    v = list(values)
    return statistics.median(v) if v else None


def summarise(rows: Sequence[RouteRow]) -> dict[str, Any]:
    """The suite's figures, over all rows and per hose."""

    def part(sel: Sequence[RouteRow]) -> dict[str, Any]:
        per_clip = [r.motion_per_clip_s for r in sel if r.motion_per_clip_s is not None]
        return {
            "routes": len(sel),
            "succeeded": sum(r.succeeded for r in sel),
            "routed": sum(r.outcome == "routed" for r in sel),
            "claim_disagrees": sum(r.claim_agrees is False for r in sel),
            "collisions": sum(len(r.collisions) for r in sel),
            "routes_with_collision": sum(bool(r.collisions) for r in sel),
            "median_motion_per_clip_s": _median(per_clip),
            "median_compute_share": _median(r.compute_share for r in sel),
            "max_bending_strain": max((r.max_bending_strain for r in sel), default=0.0),
            "model_error_median_m": max(
                (r.extra["model_error_median_m"] for r in sel if "model_error_median_m" in r.extra),
                default=None,
            ),
            "model_error_worst_m": max(
                (r.extra["model_error_max_m"] for r in sel if "model_error_max_m" in r.extra),
                default=None,
            ),
        }

    hoses = sorted({r.hose for r in rows})
    modes = sorted({r.recovery for r in rows}, reverse=True)
    return {
        "all": part(rows),
        "per_hose": {h: part([r for r in rows if r.hose == h]) for h in hoses},
        "per_recovery": {
            ("on" if m else "off"): part([r for r in rows if r.recovery is m]) for m in modes
        },
        "recoveries": recovery_tally(rows),
        "causes": dict(Counter(r.cause for r in rows if not r.succeeded).most_common()),
        "collided": dict(Counter(c for r in rows for c in r.collisions).most_common()),
    }


def recovery_tally(rows: Sequence[RouteRow]) -> dict[str, dict[str, int]]:
    """Per recovery kind over the rows: routes that entered it, times entered and
    recovered, routes that ended routed after it, and collisions in the routes that
    entered it (a collision ends a route, so this bounds those during a recovery)."""
    out: dict[str, dict[str, int]] = {}
    for r in rows:
        for kind, (entered, recovered) in r.recoveries.items():
            t = out.setdefault(
                kind, {"routes": 0, "entered": 0, "recovered": 0, "routed": 0, "collisions": 0}
            )
            t["routes"] += 1
            t["entered"] += entered
            t["recovered"] += recovered
            t["routed"] += r.outcome == "routed"
            t["collisions"] += len(r.collisions)
    return out


def _model_error(r: RouteRow) -> str:
    med, worst = r.extra.get("model_error_median_m"), r.extra.get("model_error_max_m")
    if med is None or worst is None:
        return "–"
    return f"{med * 1e3:.1f} / {worst * 1e3:.1f}"


def _pct(n: int, d: int) -> str:
    return f"{n}/{d} ({100.0 * n / d:.0f} %)" if d else "0/0"


def _mm(v: float | None) -> str:
    return "–" if v is None else f"{v * 1e3:.1f}"


def _fmt(v: float | None, digits: int = 2) -> str:
    return "–" if v is None else f"{v:.{digits}f}"


def markdown(rows: Sequence[RouteRow]) -> str:
    """The per-route table, the per-hose summary and the histogram of failure causes."""
    out = [
        "| scene | # | hose | clips | recovery | outcome | inserted | held | collisions | steps "
        "| motion/clip s | compute share | max strain | model error mm (median / worst) "
        "| recoveries (entered/recovered) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        f = r.flat()
        outcome = r.outcome + (f" ({r.reason})" if r.reason else "")
        recovered = ", ".join(f"{k} {i}/{o}" for k, (i, o) in r.recoveries.items()) or "–"
        out.append(
            f"| {r.scene} | {r.repeat} | {r.hose} | {r.intermediate_clips} | "
            f"{'on' if r.recovery else 'off'} | {outcome} | "
            f"{f['inserted']} | {f['held']} | {f['collided'] or 0} | {r.steps} | "
            f"{f['motion_per_clip_s'] or '–'} | {f['compute_share']} | "
            f"{f['max_bending_strain']} | {_model_error(r)} | {recovered} |"
        )
    s = summarise(rows)
    out += [
        "",
        "| hose | succeeded | routed | claim ≠ truth | collisions | median motion/clip s "
        "| median compute share | max strain | model error mm (largest route median / worst) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, p in [*s["per_hose"].items(), ("all", s["all"])]:
        out.append(
            f"| {name} | {_pct(p['succeeded'], p['routes'])} | {_pct(p['routed'], p['routes'])} "
            f"| {p['claim_disagrees']} | {p['collisions']} "
            f"| {_fmt(p['median_motion_per_clip_s'], 1)} | {_fmt(p['median_compute_share'], 3)} "
            f"| {p['max_bending_strain']:.4f} | {_mm(p['model_error_median_m'])} / "
            f"{_mm(p['model_error_worst_m'])} |"
        )
    if len(s["per_recovery"]) > 1:
        out += ["", "| recovery | succeeded | routed | collisions |", "|---|---|---|---|"]
        out += [
            f"| {mode} | {_pct(p['succeeded'], p['routes'])} | {_pct(p['routed'], p['routes'])} "
            f"| {p['collisions']} |"
            for mode, p in s["per_recovery"].items()
        ]
    if s["recoveries"]:
        out += [
            "",
            "| recovery of | routes entering | entered | recovered | routes then routed "
            "| collisions in those routes |",
            "|---|---|---|---|---|---|",
        ]
        out += [
            f"| {kind} | {t['routes']} | {t['entered']} | {t['recovered']} | {t['routed']} "
            f"| {t['collisions']} |"
            for kind, t in s["recoveries"].items()
        ]
    out += ["", "| failure cause | routes |", "|---|---|"]
    out += [
        f"| {cause or '(routed, a clip not holding)'} | {n} |" for cause, n in s["causes"].items()
    ]
    if s["collided"]:
        out += ["", "| gripper body → solid | contacts |", "|---|---|"]
        out += [f"| {c} | {n} |" for c, n in s["collided"].items()]
    return "\n".join(out) + "\n"
