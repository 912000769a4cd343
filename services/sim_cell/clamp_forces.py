"""The hose's bending table in the compiled model, and the forces it exerts on its clamps.

MuJoCo stores a 1-D flex's bending as one row of 10 numbers per interior vertex (the
stencil's vertices, then k = E·I/(l0 + l1) in column 4). A clamp junction (a held vertex
next to a free edge) gets E·I/l_free instead, which removes the first-order clamp error
(../shared/docs/sim-notes.md). MuJoCo has no dofs at pinned vertices, so it reports no
reaction there; ``ClampReactions`` reconstructs it from the rod's forces.
"""

from __future__ import annotations

import mujoco
import numpy as np

from services.sim_cell.mjcf.layout import HoseLayout
from shared.arrays import F64Array
from shared.errors import DriverError

_ROW = 10
_STIFFNESS_COLUMN = 4


def _bending_rows(model: mujoco.MjModel) -> tuple[int, F64Array]:
    """(address of the first row, rows (count, 10)) of the hose's flex_bending table."""
    fb = model.flex_bending
    adr = int(model.flex_bendingadr[0])
    count = round(fb[adr])
    end = adr + 1 + _ROW * count
    if end > len(fb):
        raise DriverError("unexpected flex_bending layout: the hose must start straight")
    return adr + 1, fb[adr + 1 : end].reshape(count, _ROW)


def fix_clamp_bending(model: mujoco.MjModel, layout: HoseLayout) -> None:
    """Write E·I/l_free into the bending stiffness of each clamp junction vertex."""
    start, rows = _bending_rows(model)
    straight = np.all(rows[:, 3] == -1) and np.all(rows[:, 2] - rows[:, 0] == 2)
    if not straight:
        raise DriverError("unexpected flex_bending layout: the hose must start straight")
    for v, k in layout.clamp_junctions():
        found = np.nonzero(rows[:, 1] == v)[0]
        if len(found) != 1:
            raise DriverError(f"no bending entry for clamp junction vertex {v}")
        model.flex_bending[start + _ROW * int(found[0]) + _STIFFNESS_COLUMN] = k


def bending_stiffness(model: mujoco.MjModel) -> dict[int, float]:
    """Bending stiffness k in N·m of every interior vertex, from flex_bending."""
    _, rows = _bending_rows(model)
    return {round(r[1]): float(r[_STIFFNESS_COLUMN]) for r in rows}


def _bend_energy(k: float, l0: float, pts: F64Array) -> float:
    """k·|κb|² of a three-vertex stencil (3, 3) m with rest edges l0; κb as in DER."""
    e0, e1 = pts[1] - pts[0], pts[2] - pts[1]
    kb = 2.0 * np.cross(e0, e1) / (l0 * l0 + float(e0 @ e1))
    return k * float(kb @ kb)


def _bend_gradient(k: float, l0: float, pts: F64Array, which: int) -> F64Array:
    """∂E/∂x (3,) in N of vertex ``which`` (0, 1, 2) of a stencil, by central differences."""
    h = 1e-7
    grad = np.zeros(3)
    for a in range(3):
        plus, minus = pts.copy(), pts.copy()
        plus[which, a] += h
        minus[which, a] -= h
        grad[a] = (_bend_energy(k, l0, plus) - _bend_energy(k, l0, minus)) / (2 * h)
    return grad


class ClampReactions:
    """Force (n_clamps, 3) in N the hose exerts on each clamp (pinned stretch), in {W}.

    Adds up what the free hose does to the held stretch: the boundary edges' equality
    forces (−λ·u on the held vertex) and, for every bending stencil that mixes held and
    free vertices, −∂E/∂x on its held vertices, with E = k·|κb|², κb = 2 e0 × e1 /
    (l0·l1 + e0·e1) (the discrete elastic rod's curvature binormal; central differences),
    plus the held stretch's own weight. Elastic damping forces are left out (zero at rest).
    Read after ``fix_clamp_bending``.
    """

    def __init__(self, model: mujoco.MjModel, layout: HoseLayout) -> None:
        self.model = model
        self.layout = layout
        self._edge_eq = model.equality("hose_edges").id
        self._edge_dofs = np.flatnonzero(np.asarray(model.flexedge_rigid) == 0)
        self._bend_k = bending_stiffness(model)

    def forces(self, data: mujoco.MjData) -> F64Array:
        """The reactions (n_clamps, 3) N now."""
        layout = self.layout
        x = np.asarray(data.flexvert_xpos, dtype=np.float64)
        rows = np.flatnonzero(
            (data.efc_type == int(mujoco.mjtConstraint.mjCNSTR_EQUALITY))
            & (data.efc_id == self._edge_eq)
        )
        lam = np.zeros(layout.n_edges)
        if len(rows) == len(self._edge_dofs):
            lam[self._edge_dofs] = data.efc_force[rows]
        l0 = layout.edge_m
        g = np.asarray(self.model.opt.gravity, dtype=np.float64)
        out = np.zeros((len(layout.clamps), 3))
        for c, clamp in enumerate(layout.clamps):
            held = set(clamp.vertices)
            force = g * float(layout.vertex_mass_kg[list(clamp.vertices)].sum())
            for v in (min(held) - 1, max(held)):  # the edges (v, v + 1) leaving the stretch
                if 0 <= v < layout.n_edges:
                    inner, outer = (v + 1, v) if v < min(held) else (v, v + 1)
                    u = (x[outer] - x[inner]) / np.linalg.norm(x[outer] - x[inner])
                    force -= lam[v] * u  # the free vertex feels λ·u, u held → free
            for v in range(min(held) - 1, max(held) + 2):
                if not 0 < v < layout.n_edges:
                    continue
                stencil = (v - 1, v, v + 1)
                if set(stencil) <= held or not set(stencil) & held:
                    continue
                for p in (q for q in stencil if q in held):
                    k = self._bend_k.get(v, 0.0)
                    force -= _bend_gradient(k, l0, x[list(stencil)], p - v + 1)
            out[c] = force
        return out
