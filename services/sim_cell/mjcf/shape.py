"""The hose's initial shape: straight through the end clips, a bowed planar curve between."""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq

from services.sim_cell.mjcf.layout import HoseLayout
from shared.arrays import F64Array
from shared.scene import Scene


def _hermite(p0: F64Array, p1: F64Array, m0: F64Array, m1: F64Array, t: F64Array) -> F64Array:
    t2, t3 = t * t, t * t * t
    h00 = 2 * t3 - 3 * t2 + 1
    h10 = t3 - 2 * t2 + t
    h01 = -2 * t3 + 3 * t2
    h11 = t3 - t2
    return (
        np.outer(h00, p0) + np.outer(h10, m0) + np.outer(h01, p1) + np.outer(h11, m1)
    )  # cubic Hermite basis


def _curve_length(points: F64Array) -> float:
    return float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=1)))


def span_curve(
    p0: F64Array, u0: F64Array, p1: F64Array, u1: F64Array, arc_m: float, bow_sign: float
) -> F64Array:
    """A planar curve (257, 3) from p0 to p1, tangent to u0 and u1 at the ends, of length arc_m.

    A cubic Hermite curve plus a horizontal bow b·sin²(πt)·n (n ⊥ chord, horizontal), b
    found by bisection so the polyline's length matches ``arc_m``; when the Hermite curve
    alone is already too long, the end tangents are shortened instead.
    """
    t = np.linspace(0.0, 1.0, 257)
    chord = p1 - p0
    c = float(np.linalg.norm(chord))
    if c <= 0.0 or arc_m < c:
        raise ValueError(f"arc {arc_m} m cannot span a chord of {c} m")
    n = np.cross([0.0, 0.0, 1.0], chord)
    n_norm = float(np.linalg.norm(n))
    n = n / n_norm if n_norm > 0 else np.array([0.0, 1.0, 0.0])
    bump = np.sin(np.pi * t) ** 2

    def shape(scale: float, bow: float) -> F64Array:
        base = _hermite(p0, p1, u0 * c * scale, u1 * c * scale, t)
        bowed: F64Array = base + np.outer(bow_sign * bow * bump, n)
        return bowed

    if _curve_length(shape(1.0, 0.0)) > arc_m:
        scale = float(brentq(lambda s: _curve_length(shape(s, 0.0)) - arc_m, 0.0, 1.0))
        return shape(scale, 0.0)
    hi = arc_m
    bow = float(brentq(lambda b: _curve_length(shape(1.0, b)) - arc_m, 0.0, hi, xtol=1e-9))
    return shape(1.0, bow)


def _resample(curve: F64Array, arcs: F64Array) -> F64Array:
    seg = np.linalg.norm(np.diff(curve, axis=0), axis=1)
    s = np.concatenate(([0.0], np.cumsum(seg)))
    s *= (arcs[-1] - arcs[0]) / s[-1]
    s += arcs[0]
    return np.stack([np.interp(arcs, s, curve[:, k]) for k in range(3)], axis=1)


def initial_shape(scene: Scene, layout: HoseLayout) -> F64Array:
    """Initial vertex positions (n+1, 3) in m: straight beyond the end clips, bowed between."""
    first, last = scene.clips[0], scene.clips[-1]
    a0, a1 = scene.clip_arcs_m()[0], scene.clip_arcs_m()[-1]
    p0, p1 = np.asarray(first.position_m), np.asarray(last.position_m)
    u0, u1 = np.asarray(first.axis), np.asarray(last.axis)
    chord = p1 - p0
    side = np.cross(chord, [0.0, 0.0, 1.0])
    inner = [np.asarray(c.position_m) - p0 for c in scene.clips[1:-1]]
    lateral = sum(float(-(q @ side)) for q in inner)
    bow_sign = 1.0 if lateral >= 0.0 else -1.0
    curve = span_curve(p0, u0, p1, u1, a1 - a0, bow_sign)
    arcs = layout.arcs_m
    out = np.empty((layout.n_edges + 1, 3))
    before = arcs <= a0
    after = arcs >= a1
    mid = ~(before | after)
    out[before] = p0 + np.outer(arcs[before] - a0, u0)
    out[after] = p1 + np.outer(arcs[after] - a1, u1)
    if np.any(mid):
        out[mid] = _resample(curve, np.concatenate(([a0], arcs[mid], [a1])))[1:-1]
    for clamp in layout.clamps:  # held vertices lie exactly on the clamp's straight stretch
        held = list(clamp.vertices)
        out[held] = np.asarray(clamp.position_m) + np.outer(arcs[held] - clamp.arc_m, clamp.axis)
    return out
