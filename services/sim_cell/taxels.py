"""The pads' taxel image: each pad's normal contact force spread over the 5 × 4 taxel cells.

The hose's contacts with a pad are one load along its contact stretch (``contact_line``),
laid as sub-points at most ``LINE_SPACING_M`` apart; other pad contacts stay points. A load
at pad-frame (x, z) with normal force f adds f·g_x(i)·g_z(j) to taxel (i, j), g the share of
a Gaussian of σ = ``TAXEL_SIGMA_M`` falling in the cell. The image is the mean over the
contact samples since the last reset, because single 1 ms steps of a slide may have no
contact (../shared/docs/sim-notes.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy.special import erf

from services.sim_cell.contact_line import line_loads
from shared import tactile_layout as tl
from shared.arrays import F64Array

TAXEL_SIGMA_M = 0.002
"""Standard deviation of the Gaussian each pad contact is spread with."""
LINE_SPACING_M = TAXEL_SIGMA_M
"""Largest gap between the sub-point loads of a contact stretch (midpoint rule)."""
_MAX_PENDING_SAMPLES = 200
I64Array = npt.NDArray[np.int64]


def cell_integrals(centres_m: F64Array, coords_m: F64Array, sigma_m: float) -> F64Array:
    """Share of a 1-D Gaussian N(c, σ²) falling in each taxel cell: (k,) × (m,) → (k, m).

    Cells are ``coords_m`` ± pitch/2, centres one pitch apart (so each cell's upper edge is
    the next one's lower edge); share = ½[erf((b − c)/(σ√2)) − erf((a − c)/(σ√2))].
    """
    half = 0.5 * tl.PITCH_M
    scale = 1.0 / (sigma_m * math.sqrt(2.0))
    edges = np.append(coords_m - half, coords_m[-1] + half)
    cdf = erf((edges[None, :] - centres_m[:, None]) * scale)
    return np.asarray(0.5 * np.diff(cdf, axis=1), dtype=np.float64)


def spread_on_taxels(
    pad: I64Array, x_m: F64Array, z_m: F64Array, force_n: F64Array, sigma_m: float = TAXEL_SIGMA_M
) -> F64Array:
    """Taxel image (2, 5, 4) in N of point forces at pad-frame (x, z), each spread by σ."""
    gx = cell_integrals(x_m, tl.taxel_x_m(), sigma_m)
    gz = cell_integrals(z_m, tl.taxel_z_m(), sigma_m)
    image = np.zeros(tl.SHAPE)
    for p in range(tl.N_PADS):
        sel = pad == p
        if np.any(sel):
            image[p] = (gx[sel] * force_n[sel, None]).T @ gz[sel]  # Σ_k f_k gx_ki gz_kj
    return image


@dataclass(frozen=True)
class PadSample:
    """The pad contacts (k rows) of one sample, kept until the taxel image is folded."""

    pad: I64Array  # (k,) pad 0 or 1
    pos_m: F64Array  # (k, 3) world contact points
    force_n: F64Array  # (k,) normal forces
    pad_pos_m: F64Array  # (2, 3) the pads' centres
    pad_mat: F64Array  # (2, 9) the pads' row-major rotation matrices
    edge: I64Array  # (k,) flex edge of each hose contact, −1 for contacts without the hose
    depth_m: F64Array  # (k,) penetration
    verts_m: F64Array  # (n + 1, 3) hose vertex positions at the sample


class TaxelImage:
    """The mean taxel image (2, 5, 4) in N over the contact samples of a window.

    ``stash`` keeps one sample's raw pad contacts; they are spread onto the image in batches
    (vectorised over samples) when the image is read or the stash grows long. ``vertex_arcs_m``
    (n + 1,) are the hose vertices' rest arc lengths (edge e runs from vertex e to e + 1).
    """

    def __init__(self, vertex_arcs_m: F64Array) -> None:
        self._arcs = np.asarray(vertex_arcs_m, dtype=np.float64)
        self._sum = np.zeros(tl.SHAPE)
        self._samples = 0
        self._pending: list[PadSample] = []

    def stash(self, sample: PadSample) -> None:
        """One sample's pad contacts."""
        self._pending.append(sample)
        if len(self._pending) > _MAX_PENDING_SAMPLES:
            self._fold()

    def count_sample(self) -> None:
        """One more contact sample in the window (with or without pad contacts)."""
        self._samples += 1

    def mean(self, reset: bool) -> F64Array:
        """Mean image (2, 5, 4) N since the last reset (zeros before any sample)."""
        self._fold()
        image = self._sum / max(self._samples, 1)
        if reset:
            self._sum = np.zeros(tl.SHAPE)
            self._samples = 0
        return image

    def clear(self) -> None:
        """Start a new window, dropping what was stashed."""
        self._sum = np.zeros(tl.SHAPE)
        self._samples = 0
        self._pending.clear()

    def _fold(self) -> None:
        """Spread the stashed contacts onto the image sum: local = Rᵀ(p − c) in the pad frame.

        Hose contacts become the line load of their stretch, ordered by arc length
        s = s_e + (p − x_e)·û_e along their edge e; other pad contacts stay point loads.
        """
        if not self._pending:
            return
        pending = self._pending
        pad = np.concatenate([p.pad for p in pending])
        pos = np.concatenate([p.pos_m for p in pending])
        force = np.clip(np.concatenate([p.force_n for p in pending]), 0.0, None)
        edge = np.concatenate([p.edge for p in pending])
        depth = np.concatenate([p.depth_m for p in pending])
        sample = np.repeat(np.arange(len(pending)), [len(p.pad) for p in pending])
        centre = np.stack([p.pad_pos_m for p in pending])[sample, pad]  # (k, 3)
        rmat = np.stack([p.pad_mat for p in pending])[sample, pad].reshape(-1, 3, 3)
        local = np.einsum("ki,kij->kj", pos - centre, rmat)
        on = edge >= 0
        e, at = edge[on], sample[on]
        verts = np.stack([p.verts_m for p in pending])
        x0, u = verts[at, e], verts[at, e + 1] - verts[at, e]
        along = np.einsum("ki,ki->k", pos[on] - x0, u) / np.linalg.norm(u, axis=1)
        group, line_pos, line_force = line_loads(
            at * tl.N_PADS + pad[on],
            e,
            self._arcs[e] + along,
            local[on],
            depth[on],
            force[on],
            LINE_SPACING_M,
        )
        pad = np.concatenate((group % tl.N_PADS, pad[~on]))
        local = np.concatenate((line_pos, local[~on]))
        force = np.concatenate((line_force, force[~on]))
        self._sum += spread_on_taxels(pad, local[:, 0], local[:, 2], force)
        self._pending.clear()
