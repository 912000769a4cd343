"""The bookkeeping of one route and the pure rules the procedure applies to it (pure).

`Route` is changed only by the `procedure` package
(tests/unit/routing_supervisor/test_route_writer.py checks it). Lengths in m, angles in rad.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from services.routing_supervisor.pose import TcpPose
from services.routing_supervisor.progress import travelled_along_cable_m
from services.routing_supervisor.recovery import RecoveryLog
from services.routing_supervisor.retention import pulled_out
from services.routing_supervisor.touch import LocalShape, TouchParams, TouchStatus
from shared.abort_reasons import AbortReason
from shared.arrays import F64Array
from shared.scene import Scene

UP = np.array([0.0, 0.0, 1.0])
MAX_GAMMA_TURN_RAD = float(np.radians(10.0))
"""One alignment turns the fingers by at most this; the next sensing corrects the rest."""
OFF_CABLE_M = 0.005
"""The shape estimator accepts a span taut within this."""
SBAR_SPARE_M = 0.001
"""Slack kept on the far side of s̄ (docs/routing-supervisor.md, ΔS and s̄)."""


class Abort(Exception):  # noqa: N818 (it is the route's outcome, not a program error)
    """Ends a route as ABORTED with a reason and a detail; a `transient` one (a motion held
    on stale data) may instead be ridden out by holding and resuming."""

    def __init__(self, reason: AbortReason, detail: str, transient: bool = False) -> None:
        super().__init__(f"{reason.value}: {detail}")
        self.reason = reason
        self.detail = detail
        self.transient = transient


@dataclass
class Route:
    """The bookkeeping of one route: clips, ΔS (`sbar_m`), D, steps and totals."""

    route_id: str
    strategy: str  # "field" or "local-only"
    scene: Scene
    clipped: list[int]  # 0-based clips holding the cable, the two end clips from the start
    next_clip: int = 1
    sbar_m: float = 0.0  # arc from the last clipped clip to the TCP
    opening_d_m: float = 0.0  # D: the opening at which the pads feel the cable
    step: int = 0
    collisions: int = 0
    max_strain: float = 0.0
    compute_s: float = 0.0
    lookahead_m: float | None = None
    nodes_m: F64Array | None = None  # the last S_F, the next estimate's warm start
    planned: list[F64Array] = field(default_factory=list)
    expected_clip: int | None = None  # the clip (0-based) the skill is inserting into
    near_solid: bool = False  # the last planned step passed close to a solid
    recovery: bool = True  # recover instead of aborting where `recovery.py` says how
    recoveries: RecoveryLog = field(default_factory=RecoveryLog)

    @property
    def uses_field(self) -> bool:
        """Whether the route estimates S_F and plans on the potential field."""
        return self.strategy == "field"

    @property
    def routed(self) -> bool:
        """Whether every intermediate clip is clipped."""
        return self.next_clip >= len(self.scene.clips) - 1


def slid_m(positions_m: F64Array, quats_wxyz: F64Array) -> float:
    """ΔS of an executed sliding motion (n, 3) m, (n, 4): its chord, or its projection on
    x_E if longer (docs/routing-supervisor.md, ΔS and s̄)."""
    chord = float(np.linalg.norm(positions_m[-1] - positions_m[0]))
    return max(chord, travelled_along_cable_m(positions_m, quats_wxyz), 0.0)


def trusted(local: LocalShape, touch: TouchParams, kept: bool = False) -> LocalShape:
    """The local shape with γ limited to what one alignment may turn: 0 when saturated
    (|γ| ≥ 0.9 γ_max) or sensed with the fingers `kept` at D, else clipped to
    ±`MAX_GAMMA_TURN_RAD`."""
    gamma = local.gamma_rad
    if kept or abs(gamma) >= 0.9 * touch.gamma_max_rad:
        gamma = 0.0
    gamma = float(np.clip(gamma, -MAX_GAMMA_TURN_RAD, MAX_GAMMA_TURN_RAD))
    return dataclasses.replace(local, gamma_rad=gamma)


def lookahead_gamma(local: LocalShape, kept: bool) -> float:
    """The γ Δχ is computed with: the sensed γ clipped to one turn, or one whole turn when
    the fingers were kept at D (γ not known)."""
    if kept:
        return MAX_GAMMA_TURN_RAD
    return float(np.clip(local.gamma_rad, -MAX_GAMMA_TURN_RAD, MAX_GAMMA_TURN_RAD))


def felt(touch: TouchParams, near_solid: bool, past_solid_force_n: float) -> TouchParams:
    """The touch limits for a reading: past a solid, with the fingers kept at D, a pad
    pressed up to `past_solid_force_n` (a taxel to half of it) is not a pinch."""
    if not near_solid:
        return touch
    force = past_solid_force_n
    return dataclasses.replace(touch, max_pad_force_n=force, max_taxel_force_n=0.5 * force)


def check_touch(local: LocalShape) -> None:
    """Abort on a lost or pinched cable."""
    if local.status is TouchStatus.LOST:
        raise Abort(AbortReason.CABLE_LOST, "no pad pressed")
    if local.status is TouchStatus.PINCHED:
        raise Abort(
            AbortReason.CABLE_PINCHED,
            f"pad forces {local.pad_force_n[0]:.2f}, {local.pad_force_n[1]:.2f} N",
        )


def ahead_of(poses: list[TcpPose], tcp_m: F64Array) -> list[TcpPose]:
    """The goal poses still ahead of the TCP at `tcp_m` (3,) m (the last one always stays)."""
    pts = np.array([p.position_m for p in poses])
    k = int(np.argmin(np.linalg.norm(pts - tcp_m, axis=1)))
    if k + 1 < len(poses) and float((tcp_m - pts[k]) @ (pts[k + 1] - pts[k])) > 0:
        k += 1
    return poses[k:]


def horizontal(v: F64Array) -> F64Array:
    """The unit horizontal part of `v` (3,)."""
    h = np.array([v[0], v[1], 0.0])
    out: F64Array = h / np.linalg.norm(h)
    return out


def consistent_sbar(r: Route, tcp_m: F64Array) -> float:
    """s̄ kept within what the geometry allows, for the TCP at `tcp_m` (3,) m.

    |p_E − p_last| ≤ s̄ ≤ span − |p_E − p_next| − `SBAR_SPARE_M`; both sides taut: the middle.
    Aborts as a lost cable when no s̄ fits within `OFF_CABLE_M`.
    """
    clips = r.scene.clips
    last = r.next_clip - 1
    following = min(c for c in r.clipped if c > last)
    span = sum(clips[k].arc_to_next_m or 0.0 for k in range(last, following))
    lower = float(np.linalg.norm(tcp_m - np.asarray(clips[last].position_m)))
    upper = span - float(np.linalg.norm(tcp_m - np.asarray(clips[following].position_m)))
    if lower > upper + OFF_CABLE_M:
        raise Abort(
            AbortReason.CABLE_LOST,
            f"the TCP is {(lower - upper) * 1000:.1f} mm off any place the cable can be",
        )
    if lower > upper - SBAR_SPARE_M:
        return 0.5 * (lower + upper)  # taut on both sides: the only place left
    return float(np.clip(r.sbar_m, lower, upper - SBAR_SPARE_M))


def check_retention(scene: Scene, clipped: tuple[int, ...], clip_forces_n: F64Array) -> None:
    """Abort when the estimated shape would pull the cable out of a clip (`retention`)."""
    out = pulled_out(scene, clipped, clip_forces_n)
    if out is not None:
        raise Abort(
            AbortReason.CABLE_PULLED_OUT,
            f"clip {out.clip_index + 1} would be pulled up with {out.pull_n:.2f} N > "
            f"its {out.retention_n:.2f} N",
        )
