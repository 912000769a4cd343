"""The simulated hose as ground truth: its centreline, points along it, stretch and speed."""

from __future__ import annotations

import mujoco
import numpy as np

from services.sim_cell.mjcf.layout import HoseLayout
from shared import rotations
from shared.arrays import F64Array


class HoseTruth:
    """Read-outs of the hose's flex vertices; ``arcs_m`` (n+1,) are their rest arc lengths."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, layout: HoseLayout) -> None:
        self.data = data
        self.layout = layout
        free = [v for v in range(layout.n_edges + 1) if v not in layout.pinned]
        self.free_vertices = np.array(free, dtype=np.int64)
        """Indices of the vertices on slide joints (not pinned)."""
        joints = [model.joint(f"hv{v}_{a}").id for v in free for a in "xyz"]
        self.free_dofs = np.array([model.jnt_dofadr[j] for j in joints], dtype=np.int64)
        """qvel addresses (3 per free vertex, x y z) of the free vertices' slide joints."""
        self.free_qpos = np.array([model.jnt_qposadr[j] for j in joints], dtype=np.int64)
        """qpos addresses of the same joints: a free vertex's offset from its compile pose."""

    def centreline(self) -> F64Array:
        """Hose vertex positions (n+1, 3) in m, from the cable's start to its end."""
        return np.array(self.data.flexvert_xpos, dtype=np.float64)

    def in_frame(self, position_m: F64Array, quat_wxyz: F64Array) -> F64Array:
        """Hose vertices (n+1, 3) in m in the frame at (position, orientation): Rᵀ(x − p)."""
        rmat = rotations.matrix(quat_wxyz)
        return np.asarray((self.centreline() - position_m) @ rmat, dtype=np.float64)

    def point(self, arc_m: float) -> tuple[F64Array, F64Array]:
        """Hose point (3,) and unit tangent (3,) at rest arc length ``arc_m`` (linear interp.)."""
        arcs = self.layout.arcs_m
        if not 0.0 <= arc_m <= arcs[-1]:
            raise ValueError(f"arc_m must be in [0, {arcs[-1]}], got {arc_m}")
        k = min(int(np.searchsorted(arcs, arc_m, side="right")) - 1, len(arcs) - 2)
        pts = self.data.flexvert_xpos
        t = (arc_m - arcs[k]) / (arcs[k + 1] - arcs[k])
        edge = pts[k + 1] - pts[k]
        return pts[k] + t * edge, edge / np.linalg.norm(edge)

    def points(self, arcs_m: F64Array) -> F64Array:
        """Hose points (k, 3) at rest arc lengths (k,) m inside the hose (linear interp.)."""
        pts = np.asarray(self.data.flexvert_xpos)
        return np.stack(
            [np.interp(arcs_m, self.layout.arcs_m, pts[:, a]) for a in range(3)], axis=1
        )

    def edge_strain(self) -> F64Array:
        """Relative stretch of every edge (n,), dimensionless."""
        lengths = np.linalg.norm(np.diff(self.centreline(), axis=0), axis=1)
        return np.asarray(lengths / self.layout.edge_m - 1.0, dtype=np.float64)

    def max_speed_m_s(self) -> float:
        """Fastest free hose vertex's speed in m/s."""
        v = self.data.qvel[self.free_dofs].reshape(-1, 3)
        return float(np.max(np.linalg.norm(v, axis=1))) if len(v) else 0.0
