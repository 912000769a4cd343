"""The closing procedure that finds the finger distance D (paper §V, Figure 6's first block).

The fingers close in small steps until the taxel readings pass a threshold; that opening is
D, the distance to slide with and to reopen to after every clipping. The fingers are
coupled (they close symmetrically about the TCP), so a cable that lies off the TCP along y
by δ (the shape estimate's error at the grasp point) touches the near pad first, and both
pads only feel it once the fingers have pushed it δ sideways; a stiff cable held close by a
clip resists that more than the fingers' force limit. So the procedure centres the TCP on
the cable instead of pushing it: while one pad alone feels the cable, the TCP moves towards
that pad at the same opening. It is a pure step function: the caller commands the opening
(or moves the TCP along its y axis by the shift) it returns, waits for the fingers and the
TCP to settle and a fresh taxel image, and calls it again, until it answers `DONE` or
`FAILED`.

Decision for an opening o (m), the TCP's shift s so far (m, along its y) and a taxel image
(2, 5, 4) in N, in this order:

1. a pad's total force or one taxel above the pinch limits (`touch.TouchParams`): FAILED
   (the cable is crushed; the step was too big or the threshold unreachable);
2. both pads (or, with `require_both_pads=False`, either) above `threshold_n`: DONE, D = o;
3. one pad k alone above `threshold_n` (k = 0 on −y, 1 on +y: direction σ = ∓1):
   a. s·σ < 0, the TCP was shifted the other way and the cable is now against the other
      pad: it lies within one shift of the centre; go on with rules 4 and 5 (a closing
      step closes the gap);
   b. |s + σ·step_m/2| > o₀/2, o₀ = `start_opening_m`: FAILED; a cable between the pads
      when the closing started lay within o₀/2 of the TCP, a larger shift cannot be
      centring on it;
   c. otherwise SHIFT by σ·step_m/2 (a shift moves each pad face by as much as a closing
      step does);
4. o at the fully closed `min_opening_m` (within 1 µm): FAILED, the fingers closed without
   reaching the threshold: the cable is not between them;
5. otherwise CLOSE to max(o − `step_m`, `min_opening_m`).

Shifts go one way (rule 3a) and stay within o₀/2, so from o₀ there are at most
⌈(o₀ − min_opening_m)/step_m⌉ + ⌈o₀/step_m⌉ + 1 calls: the loop always ends.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

from services.routing_supervisor.touch import TouchParams, check_image
from shared.arrays import F64Array

_AT_LIMIT_M = 1e-6
_PAD_SIDE = (-1.0, 1.0)
"""The side of each pad along the TCP's y axis (pad 0 on −y)."""


class ClosingOutcome(enum.Enum):
    """What to do after one closing step."""

    CLOSE = "close"
    """Command `opening_m` and call again with the next taxel image."""
    SHIFT = "shift"
    """Move the TCP by `shift_m` along its y axis, keep the opening, and call again."""
    DONE = "done"
    """The threshold is passed: `opening_m` is D."""
    FAILED = "failed"
    """Stop: `reason` says why."""


@dataclass(frozen=True)
class ClosingParams:
    """The closing procedure's step and thresholds."""

    step_m: float = 0.0005
    """How much to close per step (m); the TCP shifts by half of it."""
    threshold_n: float = 0.3
    """Total force a pad must pass to count as closed on the cable (N)."""
    require_both_pads: bool = True
    """Both pads must pass `threshold_n` (the cable between, not against one finger)."""
    min_opening_m: float = 0.0
    """The fully closed opening (m)."""
    max_opening_m: float = 0.05
    """The widest opening (m); a larger current opening is an error."""
    start_opening_m: float | None = None
    """The opening the closing starts from (m); it bounds the shift. None: `max_opening_m`."""
    touch: TouchParams = field(default_factory=TouchParams)
    """Validation and pinch limits of the taxel image."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.step_m) and self.step_m > 0.0):
            raise ValueError(f"step_m must be finite and > 0, got {self.step_m}")
        if not (math.isfinite(self.threshold_n) and self.threshold_n > 0.0):
            raise ValueError(f"threshold_n must be finite and > 0, got {self.threshold_n}")
        if not (0.0 <= self.min_opening_m < self.max_opening_m < math.inf):
            raise ValueError(
                f"need 0 <= min_opening_m ({self.min_opening_m}) < max_opening_m "
                f"({self.max_opening_m}) < inf"
            )
        start = self.start_opening_m
        if start is not None and not (self.min_opening_m < start <= self.max_opening_m):
            raise ValueError(
                f"start_opening_m ({start}) must be in ({self.min_opening_m}, {self.max_opening_m}]"
            )

    @property
    def max_shift_m(self) -> float:
        """The largest shift of the TCP onto the cable (m): half the starting opening."""
        start = self.max_opening_m if self.start_opening_m is None else self.start_opening_m
        return 0.5 * start


@dataclass(frozen=True)
class ClosingStep:
    """One decision of the closing procedure."""

    outcome: ClosingOutcome
    opening_m: float
    """CLOSE: the next opening to command; DONE: D; SHIFT, FAILED: the current opening (m)."""
    pad_force_n: tuple[float, float]
    """Total force of each pad in the image the decision was made on (N)."""
    reason: str = ""
    """Why it FAILED; empty otherwise."""
    shift_m: float = 0.0
    """SHIFT: how far to move the TCP along its own y axis (m, signed); 0 otherwise."""


def closing_step(
    opening_m: float,
    image: F64Array,
    params: ClosingParams | None = None,
    shifted_m: float = 0.0,
) -> ClosingStep:
    """Decide the next step from the current opening (m), the TCP's shift along its y axis
    so far in this closing (m) and the taxel image (2, 5, 4) in N."""
    p = params if params is not None else ClosingParams()
    if not math.isfinite(opening_m):
        raise ValueError(f"opening_m must be finite, got {opening_m}")
    if not (p.min_opening_m - _AT_LIMIT_M <= opening_m <= p.max_opening_m + _AT_LIMIT_M):
        raise ValueError(f"opening_m {opening_m} is outside [{p.min_opening_m}, {p.max_opening_m}]")
    if not math.isfinite(shifted_m):
        raise ValueError(f"shifted_m must be finite, got {shifted_m}")
    taxels = check_image(image, p.touch)
    totals = taxels.sum(axis=(1, 2))
    forces = (float(totals[0]), float(totals[1]))
    peak = float(taxels.max())

    if max(forces) > p.touch.max_pad_force_n or peak > p.touch.max_taxel_force_n:
        return ClosingStep(
            ClosingOutcome.FAILED,
            opening_m,
            forces,
            f"pinched while closing: pad forces {forces[0]:.3f}, {forces[1]:.3f} N, "
            f"peak taxel {peak:.3f} N",
        )
    passed = [force >= p.threshold_n for force in forces]
    if all(passed) or (any(passed) and not p.require_both_pads):
        return ClosingStep(ClosingOutcome.DONE, opening_m, forces)
    if any(passed) and shifted_m * _PAD_SIDE[passed.index(True)] >= 0.0:
        return _shift(opening_m, forces, passed.index(True), shifted_m, p)
    if opening_m <= p.min_opening_m + _AT_LIMIT_M:
        return ClosingStep(
            ClosingOutcome.FAILED,
            opening_m,
            forces,
            "fully closed without reaching the contact threshold on "
            + ("both pads" if p.require_both_pads else "either pad")
            + ": the cable is not between the fingers",
        )
    return ClosingStep(ClosingOutcome.CLOSE, max(opening_m - p.step_m, p.min_opening_m), forces)


def _shift(
    opening_m: float, forces: tuple[float, float], pad: int, shifted_m: float, p: ClosingParams
) -> ClosingStep:
    """Rules 3b and 3c: pad `pad` alone feels the cable; shift the TCP towards it."""
    shift = _PAD_SIDE[pad] * 0.5 * p.step_m
    if abs(shifted_m + shift) > p.max_shift_m + _AT_LIMIT_M:
        return ClosingStep(
            ClosingOutcome.FAILED,
            opening_m,
            forces,
            f"the cable presses pad {pad} alone ({forces[pad]:.3f} N) with the TCP shifted "
            f"{abs(shifted_m) * 1000:.1f} mm towards it, half the opening the closing "
            "started from: it cannot be centred between the fingers",
        )
    return ClosingStep(ClosingOutcome.SHIFT, opening_m, forces, shift_m=shift)
