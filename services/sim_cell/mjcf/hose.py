"""The hose as MJCF: a raw ``<flex dim="1">`` discrete elastic rod over one body per free vertex.

Each free vertex is a body on three world-axis slide joints carrying its Voronoi mass;
held vertices sit on their clamp's body. A raw flex is used instead of ``<flexcomp>``
because flexcomp adds a twist hinge per edge (79 extra dofs at N = 80, about 40 % slower)
that an isotropic hose does not need (torsion moves the shape by under 0.01 mm), and
because the raw flex lets each clamp carry its own vertices. MuJoCo treats the section as a
solid circle, so ``young`` makes young · π r⁴ / 4 the tube's E·I. Inextensibility: the flex
edge equality with solref 1e-4 and solimp 0.9999, ``refsafe`` disabled (0.6 % strain at
N = 80, dt = 1 ms; ../shared/docs/sim-notes.md).
"""

from __future__ import annotations

import numpy as np

from services.sim_cell.mjcf.bits import FIXTURE_BIT, GRIPPER_BIT, HOSE_BIT
from services.sim_cell.mjcf.fmt import num, vec
from services.sim_cell.mjcf.layout import HoseLayout
from shared.arrays import F64Array

HOSE_FRICTION = 0.5
ELASTIC_DAMPING = 0.02
"""The rod's elasticity damping (MuJoCo's bending damping coefficient; the notes found 0–0.05
settles fastest). MuJoCo refuses joint damping on flex vertex bodies."""


def hose_xml(layout: HoseLayout) -> tuple[str, str, str]:
    """(worldbody part, deformable part, equality part) of the hose."""
    pinned = layout.pinned
    owner: dict[int, tuple[str, F64Array]] = {}
    bodies: list[str] = []
    for c in layout.clamps:
        centre = layout.rest_m[0] + np.array([c.arc_m, 0.0, 0.0])
        bodies.append(f'<body name="{c.name}" pos="{vec(centre)}"/>')
        for v in c.vertices:
            owner[v] = (c.name, np.array([layout.arcs_m[v] - c.arc_m, 0.0, 0.0]))
    for v in range(layout.n_edges + 1):
        if v in pinned:
            continue
        name = f"hv{v}"
        owner[v] = (name, np.zeros(3))
        m = float(layout.vertex_mass_kg[v])
        joints = "".join(
            f'<joint name="{name}_{a}" type="slide" axis="{ax}"/>'
            for a, ax in (("x", "1 0 0"), ("y", "0 1 0"), ("z", "0 0 1"))
        )
        inertia = num(m * 1e-6)
        bodies.append(
            f'<body name="{name}" pos="{vec(layout.rest_m[v])}">{joints}'
            f'<inertial pos="0 0 0" mass="{num(m)}" diaginertia="{inertia} {inertia} {inertia}"/>'
            "</body>"
        )
    names = " ".join(owner[v][0] for v in range(layout.n_edges + 1))
    verts = " ".join(vec(owner[v][1]) for v in range(layout.n_edges + 1))
    elements = " ".join(f"{i} {i + 1}" for i in range(layout.n_edges))
    flex = (
        f'<flex name="hose" dim="1" radius="{num(layout.radius_m)}" body="{names}" '
        f'vertex="{verts}" element="{elements}" rgba="0.9 0.5 0.1 1">'
        f'<elasticity young="{num(layout.young_pa)}" poisson="{num(layout.cable.poisson_ratio)}" '
        f'damping="{num(ELASTIC_DAMPING)}"/>'
        f'<contact contype="{HOSE_BIT}" conaffinity="{GRIPPER_BIT | FIXTURE_BIT}" '
        f'condim="3" friction="{HOSE_FRICTION} 0.005 0.0001" selfcollide="none"/>'
        "</flex>"
    )
    equality = '<flex name="hose_edges" flex="hose" solref="1e-4 1" solimp="0.9999 0.9999 0.001"/>'
    return "".join(bodies), flex, equality
