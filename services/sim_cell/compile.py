"""A cell's MJCF compiled and posed: clamps at their clips, the hose in its initial shape.

The model is compiled with the hose straight (MuJoCo keeps the compiled bend as rest
curvature, ``mjcf.layout``); the clamp bodies are then moved to their clips, the clamp
junctions' bending stiffness corrected, and each free vertex's slide joints set to its
offset from the compile pose.
"""

from __future__ import annotations

import mujoco
import numpy as np

from services.sim_cell.clamp_forces import fix_clamp_bending
from services.sim_cell.mjcf.cell import CellModel
from shared.errors import DriverError


def compile_cell(
    cell: CellModel, rng: np.random.Generator | None, jitter_m: float
) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """Model and data of ``cell``, the free vertices jittered uniformly by up to ``jitter_m``."""
    try:
        model = mujoco.MjModel.from_xml_string(cell.xml)
    except ValueError as exc:
        raise DriverError(f"MuJoCo rejected the cell model: {exc}") from exc
    data = mujoco.MjData(model)
    layout = cell.layout
    for c in layout.clamps:
        bid = model.body(c.name).id
        model.body_pos[bid] = c.position_m
        model.body_quat[bid] = c.quat_wxyz
    fix_clamp_bending(model, layout)
    init = np.array(cell.initial_m, dtype=np.float64)
    if jitter_m > 0.0:
        if rng is None:
            raise ValueError("initial_jitter_m > 0 needs an rng")
        free = np.array([v not in layout.pinned for v in range(layout.n_edges + 1)])
        init[free] += rng.uniform(-jitter_m, jitter_m, size=(int(free.sum()), 3))
    for v in range(layout.n_edges + 1):
        if v not in layout.pinned:
            adr = int(model.jnt_qposadr[model.joint(f"hv{v}_x").id])
            data.qpos[adr : adr + 3] = init[v] - layout.rest_m[v]
    return model, data
