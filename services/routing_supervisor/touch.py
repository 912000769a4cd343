"""The local shape of the grasped cable, α, q and γ, from the two pads' taxels (paper §III).

Input: a calibrated taxel image (2, 5, 4) float64, ≥ 0 (N per taxel in the simulated cell),
laid out as `shared.tactile_layout` says: [pad, i along x_E, j along z_E], pad 0 on the −y
side of {E}, 4 mm pitch, the TCP at the pads' centre. All three in {E}:

- q (m): where the pressed line crosses x = 0, along z_E from the pad centre;
- α (rad): the line's inclination in the pads' x–z plane, along (cos α, 0, −sin α);
- γ (rad): the cable's turn in the x–y plane, d ∝ (cos γ, sin γ, ·), > 0 towards +y_E.

The pressed line is the weighted least-squares fit z = q + m·x of both pads' pressed taxels
(weights f − `taxel_floor_n`), α = −atan(m). γ is the turn whose model front/rear profile
fits the pads' column sums best: squeezes h₁,₀(x) = a ± x·tan γ, a = r/cos γ − D/2, a
Winkler pad (w = the circular segment's area) or a linear one (w = h), spread by
`spread_m`, averaged per taxel (`gamma_from_profiles`). Outcomes: `PINCHED` before `LOST`
and `ONE_SIDED`. Derivation and accuracy: docs/routing-supervisor.md, the touch model.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.ndimage import gaussian_filter1d
from scipy.optimize import minimize_scalar

from shared import tactile_layout as layout
from shared.arrays import F64Array

_SUBSAMPLES_PER_CELL = 16
"""Quadrature points across one taxel cell in the γ calibration model."""

_GAMMA_GRID = 60
"""Turns on (0, gamma_max_rad] at which the γ model is tabulated (and as many below 0)."""

_MIN_X_SPREAD_M2 = 1e-8
"""Weighted variance of the pressed taxels' x below which the slope m is not observable."""


class TouchStatus(enum.Enum):
    """What the pads say about the grasp."""

    OK = "ok"
    """Both pads pressed, forces within limits."""
    ONE_SIDED = "one_sided"
    """Only one pad pressed: the cable lies against one finger."""
    LOST = "lost"
    """No pad pressed: the cable is not between the fingers any more."""
    PINCHED = "pinched"
    """A pad's total force or one taxel's force is above its limit."""


@dataclass(frozen=True)
class TouchParams:
    """Thresholds and the geometry of the γ calibration; defaults suit the simulated cell.

    The simulated cell pinches with about 1 N per pad, spread over a few taxels.
    """

    taxel_floor_n: float = 0.01
    """A taxel at or below this reads as unpressed (noise floor); weights are f − floor."""
    contact_force_n: float = 0.05
    """A pad is pressed when its taxels' force above the floor sums to more than this."""
    max_pad_force_n: float = 5.0
    """A pad whose total force exceeds this pinches the cable (`PINCHED`)."""
    max_taxel_force_n: float = 2.0
    """One taxel above this pinches the cable (`PINCHED`)."""
    negative_tolerance_n: float = 1e-3
    """Readings down to −this are calibration noise and are read as 0; below, an error."""
    cable_radius_m: float = 0.004
    """r of the γ model: the paper's hose is an 8 mm tube."""
    pad_model: Literal["winkler", "linear"] = "winkler"
    """The γ model's force density along x: segment area of the section, or depth."""
    spread_m: float = 0.002
    """σ of the pads' pressure spreading (elastic layer; the simulated cell's 2 mm Gaussian)."""
    nominal_squeeze_m: float = 0.0005
    """Squeeze assumed when the opening cannot explain the readings (wider than the cable)."""
    gamma_max_rad: float = math.radians(30.0)
    """Largest |γ| the model resolves; larger turns saturate here."""

    def __post_init__(self) -> None:
        positive = {
            "contact_force_n": self.contact_force_n,
            "max_pad_force_n": self.max_pad_force_n,
            "max_taxel_force_n": self.max_taxel_force_n,
            "cable_radius_m": self.cable_radius_m,
            "gamma_max_rad": self.gamma_max_rad,
            "nominal_squeeze_m": self.nominal_squeeze_m,
        }
        for name, value in positive.items():
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be finite and > 0, got {value}")
        for name, value in (
            ("taxel_floor_n", self.taxel_floor_n),
            ("spread_m", self.spread_m),
            ("negative_tolerance_n", self.negative_tolerance_n),
        ):
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {value}")
        if self.gamma_max_rad >= math.pi / 2.0:
            raise ValueError(f"gamma_max_rad must be < π/2, got {self.gamma_max_rad}")
        if self.pad_model not in ("winkler", "linear"):
            raise ValueError(f"pad_model must be 'winkler' or 'linear', got {self.pad_model!r}")
        if self.max_pad_force_n <= self.contact_force_n:
            raise ValueError("max_pad_force_n must exceed contact_force_n")


@dataclass(frozen=True)
class PressedLine:
    """One pad's pressed line z = q + m·x in {E}, from its pressed taxels."""

    q_m: float
    """z of the line at x = 0 (m)."""
    alpha_rad: float
    """−atan(m); 0 when the pressed taxels all lie in one column (slope not observable)."""
    x_centroid_m: float
    """Pressure centroid along x_E (m): the front/rear balance of this pad."""
    force_n: float
    """Sum of the weights (force above the floor) of the pad (N)."""
    n_pressed: int
    """Number of taxels above the floor."""


@dataclass(frozen=True)
class LocalShape:
    """The grasped cable's local shape and the pads' state.

    α, q and γ are 0.0 when `status` is `LOST` (nothing to measure); with `PINCHED` they
    are still estimated from whatever pads are pressed.
    """

    status: TouchStatus
    alpha_rad: float
    q_m: float
    gamma_rad: float
    contact: tuple[bool, bool]
    """Whether pad 0 (−y) and pad 1 (+y) are pressed."""
    pad_force_n: tuple[float, float]
    """Total force of each pad (raw readings, N)."""
    peak_force_n: float
    """Largest single-taxel reading (N)."""
    lines: tuple[PressedLine | None, PressedLine | None]
    """Each pad's own line fit, None for a pad with no taxel above the floor."""

    @property
    def has_contact(self) -> bool:
        """True when at least one pad is pressed, so α, q and γ come from data."""
        return any(self.contact)


def check_image(image: F64Array, params: TouchParams) -> F64Array:
    """Validate a taxel image (2, 5, 4) in N; return a float64 copy with noise clipped to 0.

    Raises ValueError on a wrong shape, NaN or infinite values, or a reading below
    −`negative_tolerance_n`.
    """
    array = np.array(image, dtype=np.float64)
    if array.shape != layout.SHAPE:
        raise ValueError(f"taxel image must have shape {layout.SHAPE}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        bad = int(array.size - np.count_nonzero(np.isfinite(array)))
        raise ValueError(f"taxel image has {bad} NaN or infinite reading(s)")
    lowest = float(array.min())
    if lowest < -params.negative_tolerance_n:
        raise ValueError(
            f"taxel image has a negative force {lowest} N "
            f"(tolerance {params.negative_tolerance_n} N)"
        )
    return np.maximum(array, 0.0)


def pad_pressed(image: F64Array, params: TouchParams) -> tuple[bool, bool]:
    """Whether each pad of a checked image (2, 5, 4) is pressed beyond `contact_force_n`."""
    above = np.maximum(image - params.taxel_floor_n, 0.0).sum(axis=(1, 2))
    return bool(above[0] > params.contact_force_n), bool(above[1] > params.contact_force_n)


def _weighted_line(x: F64Array, z: F64Array, w: F64Array) -> tuple[float, float, float, float]:
    """Weighted LSQ z = q + m·x over points with weights w > 0; returns q, m, x̄, Σw."""
    total = float(w.sum())
    x_mean = float((w * x).sum() / total)
    z_mean = float((w * z).sum() / total)
    sxx = float((w * (x - x_mean) ** 2).sum() / total)
    sxz = float((w * (x - x_mean) * (z - z_mean)).sum() / total)
    slope = sxz / sxx if sxx > _MIN_X_SPREAD_M2 else 0.0
    return z_mean - slope * x_mean, slope, x_mean, total


def _grid() -> tuple[F64Array, F64Array]:
    """x and z of every taxel of one pad, each (5, 4), in m."""
    x, z = np.meshgrid(layout.taxel_x_m(), layout.taxel_z_m(), indexing="ij")
    return x, z


def fit_pressed_line(pad: F64Array, params: TouchParams) -> PressedLine | None:
    """Fit one pad's pressed line; pad is a checked (5, 4) image in N; None if nothing pressed."""
    if pad.shape != layout.SHAPE[1:]:
        raise ValueError(f"pad image must have shape {layout.SHAPE[1:]}, got {pad.shape}")
    weight = np.maximum(pad - params.taxel_floor_n, 0.0)
    pressed = weight > 0.0
    if not pressed.any():
        return None
    x, z = _grid()
    q, slope, _, total = _weighted_line(x[pressed], z[pressed], weight[pressed])
    x_mean = float((pad[pressed] * x[pressed]).sum() / pad[pressed].sum())
    return PressedLine(
        q_m=q,
        alpha_rad=-math.atan(slope),
        x_centroid_m=x_mean,
        force_n=total,
        n_pressed=int(pressed.sum()),
    )


def _line_density(depth_m: F64Array, params: TouchParams) -> F64Array:
    """Force per unit length (arbitrary scale) of a section pressed `depth_m` (m) into a pad."""
    if params.pad_model == "linear":
        return depth_m
    r = params.cable_radius_m
    h = np.minimum(depth_m, 2.0 * r)
    return np.asarray(
        r**2 * np.arccos(1.0 - h / r) - (r - h) * np.sqrt(np.maximum(2.0 * r * h - h**2, 0.0)),
        dtype=np.float64,
    )


def gamma_model_profiles(
    gammas_rad: F64Array,
    opening_m: float,
    params: TouchParams,
    squeeze_m: float | None = None,
) -> F64Array:
    """Pad 1's front/rear pressure profile (n, 5), each row summing to 1, for turns γ (n,) rad.

    The geometric model of this module's docstring: w(h(x)), h(x) = a + x·tan γ with
    a = r/cos γ − D/2 (D = `opening_m`), or a = `squeeze_m` if given, on the pad only,
    spread by the pad's Gaussian of `spread_m` (what spreads past the pad's ends is lost),
    averaged over each 4 mm taxel cell (i = 0 rear … 4 front). A row is NaN where the
    cable does not touch the pad. Pad 0's profile is pad 1's reversed.
    """
    gammas = np.atleast_1d(np.asarray(gammas_rad, dtype=np.float64))
    step = layout.PITCH_M / _SUBSAMPLES_PER_CELL
    n_x = layout.N_ALONG_X * _SUBSAMPLES_PER_CELL
    x = (np.arange(n_x) + 0.5) * step - n_x * step / 2.0
    if squeeze_m is None:
        squeeze = params.cable_radius_m / np.cos(gammas) - opening_m / 2.0
    else:
        squeeze = np.full(gammas.shape, squeeze_m)
    depth = np.maximum(squeeze[:, None] + x[None, :] * np.tan(gammas)[:, None], 0.0)
    density = _line_density(depth, params)
    if params.spread_m > 0.0:
        density = gaussian_filter1d(density, params.spread_m / step, axis=1, mode="constant")
    cells = density.reshape(gammas.size, layout.N_ALONG_X, _SUBSAMPLES_PER_CELL).mean(axis=2)
    total = cells.sum(axis=1, keepdims=True)
    touching = total > 0.0
    return np.where(touching, cells / np.where(touching, total, 1.0), np.nan)


def _profile_misfit(
    gammas_rad: F64Array,
    measured: F64Array,
    opening_m: float,
    params: TouchParams,
    squeeze_m: float | None,
) -> F64Array:
    """Σ (measured − model)² over the columns, (n,), for signed turns γ (n,); inf: no contact."""
    gammas = np.atleast_1d(np.asarray(gammas_rad, dtype=np.float64))
    model = gamma_model_profiles(np.abs(gammas), opening_m, params, squeeze_m)
    model = np.where(gammas[:, None] >= 0.0, model, model[:, ::-1])
    misfit = ((model - measured[None, :]) ** 2).sum(axis=1)
    return np.where(np.isfinite(misfit), misfit, np.inf)


def gamma_from_profiles(
    profile_pad0: F64Array | None,
    profile_pad1: F64Array | None,
    opening_m: float,
    params: TouchParams,
) -> float:
    """The turn γ (rad) whose model best explains the pads' front/rear pressure profiles.

    Each profile is a pad's column sums (5,) in N (i = 0 rear … 4 front), None for a pad
    without contact: normalised, pad 0's reversed, averaged; γ minimises the squared
    difference to the model's profile over [−`gamma_max_rad`, `gamma_max_rad`] (tabulated
    on `_GAMMA_GRID`, then refined by bounded scalar minimisation). Squeeze a = r/cos γ −
    D/2; when D ≥ 2r or only one pad is pressed, turns with `nominal_squeeze_m` are
    candidates too, so an even profile reads as a small turn.
    """
    if not (math.isfinite(opening_m) and opening_m >= 0.0):
        raise ValueError(f"opening_m must be finite and >= 0, got {opening_m}")
    normalised = []
    for k, profile in enumerate((profile_pad0, profile_pad1)):
        if profile is None:
            continue
        column = np.asarray(profile, dtype=np.float64)
        if column.shape != (layout.N_ALONG_X,) or not np.all(np.isfinite(column)):
            raise ValueError(f"profile of pad {k} must be finite with shape (5,)")
        if np.any(column < 0.0) or column.sum() <= 0.0:
            raise ValueError(f"profile of pad {k} must be >= 0 with a positive sum")
        column = column / column.sum()
        normalised.append(column[::-1] if k == 0 else column)
    if not normalised:
        raise ValueError("gamma_from_profiles needs at least one pad's profile")
    measured = np.mean(normalised, axis=0)

    squeezes: list[float | None] = [None]
    if opening_m >= 2.0 * params.cable_radius_m or len(normalised) == 1:
        squeezes.append(params.nominal_squeeze_m)
    grid = np.linspace(-params.gamma_max_rad, params.gamma_max_rad, 2 * _GAMMA_GRID + 1)
    best_misfit, best_gamma, best_squeeze = math.inf, 0.0, squeezes[0]
    for squeeze in squeezes:
        misfit = _profile_misfit(grid, measured, opening_m, params, squeeze)
        k = int(np.argmin(misfit))
        if misfit[k] < best_misfit:
            best_misfit, best_gamma, best_squeeze = float(misfit[k]), float(grid[k]), squeeze
    if not math.isfinite(best_misfit):
        # The model cannot touch the pads at this opening below gamma_max_rad: a larger turn.
        return math.copysign(params.gamma_max_rad, float(measured @ layout.taxel_x_m()))
    spacing = float(grid[1] - grid[0])
    result = minimize_scalar(
        lambda g: float(
            _profile_misfit(np.array([g]), measured, opening_m, params, best_squeeze)[0]
        ),
        bounds=(
            max(best_gamma - spacing, -params.gamma_max_rad),
            min(best_gamma + spacing, params.gamma_max_rad),
        ),
        method="bounded",
        options={"xatol": 1e-6},
    )
    refined = float(result.x)
    refined_misfit = float(result.fun)
    return refined if refined_misfit <= best_misfit else best_gamma


def estimate_local_shape(
    image: F64Array, opening_m: float, params: TouchParams | None = None
) -> LocalShape:
    """α, q, γ and the grasp status from a taxel image (2, 5, 4) in N at finger distance D (m).

    `opening_m` is the distance between the pad faces (the gripper's current opening, or
    the D found when closing); it sets the squeeze of the γ model.
    """
    p = params if params is not None else TouchParams()
    if not (math.isfinite(opening_m) and opening_m >= 0.0):
        raise ValueError(f"opening_m must be finite and >= 0, got {opening_m}")
    taxels = check_image(image, p)
    contact = pad_pressed(taxels, p)
    totals = taxels.sum(axis=(1, 2))
    pad_force = (float(totals[0]), float(totals[1]))
    peak = float(taxels.max())
    lines = (fit_pressed_line(taxels[0], p), fit_pressed_line(taxels[1], p))

    pinched = max(pad_force) > p.max_pad_force_n or peak > p.max_taxel_force_n
    if pinched:
        status = TouchStatus.PINCHED
    elif not any(contact):
        status = TouchStatus.LOST
    elif all(contact):
        status = TouchStatus.OK
    else:
        status = TouchStatus.ONE_SIDED

    if not any(contact):
        return LocalShape(status, 0.0, 0.0, 0.0, contact, pad_force, peak, lines)

    used = np.array(contact)
    weight = np.maximum(taxels[used] - p.taxel_floor_n, 0.0)
    x, z = _grid()
    xs = np.broadcast_to(x, weight.shape)
    zs = np.broadcast_to(z, weight.shape)
    pressed = weight > 0.0
    q, slope, _, _ = _weighted_line(xs[pressed], zs[pressed], weight[pressed])

    columns = np.where(taxels > p.taxel_floor_n, taxels, 0.0).sum(axis=2)
    gamma = gamma_from_profiles(
        columns[0] if contact[0] else None,
        columns[1] if contact[1] else None,
        opening_m,
        p,
    )
    return LocalShape(
        status=status,
        alpha_rad=-math.atan(slope),
        q_m=q,
        gamma_rad=gamma,
        contact=contact,
        pad_force_n=pad_force,
        peak_force_n=peak,
        lines=lines,
    )
