"""Where the hose's vertices are: arc lengths, masses, compile pose, and the clamps holding them.

The model is compiled with the hose straight along +x (``HoseLayout.rest_m``): MuJoCo keeps
as rest curvature whatever bend a vertex has in the compiled pose. Held (pinned) vertices
are exact; the bending stiffness where a held edge meets a free one is corrected
(``clamp_junctions``, ../shared/docs/sim-notes.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared import rotations
from shared.arrays import F64Array
from shared.scene import Cable


@dataclass(frozen=True)
class Clamp:
    """A straight stretch of hose held rigidly (pinned vertices) at a clip or a test clamp.

    ``position_m`` (3,) is where arc length ``arc_m`` is held, ``heading_rad`` the direction
    of increasing arc in the xy plane (the clamp holds the hose horizontal), ``vertices``
    the held vertex indices (consecutive, at least two).
    """

    name: str
    position_m: tuple[float, float, float]
    heading_rad: float
    arc_m: float
    vertices: tuple[int, ...]

    def __post_init__(self) -> None:
        if len(self.vertices) < 2:
            raise ValueError(f"clamp {self.name} must hold at least 2 vertices")
        if any(b - a != 1 for a, b in zip(self.vertices, self.vertices[1:], strict=False)):
            raise ValueError(f"clamp {self.name} vertices must be consecutive: {self.vertices}")

    @property
    def axis(self) -> F64Array:
        """Unit clamp axis (3,)."""
        return np.array([math.cos(self.heading_rad), math.sin(self.heading_rad), 0.0])

    @property
    def quat_wxyz(self) -> F64Array:
        """Clamp body orientation (4,) wxyz: a rotation by the heading about z."""
        return rotations.from_zyx(np.array([self.heading_rad, 0.0, 0.0]))


@dataclass(frozen=True)
class CaptureSite:
    """An intermediate clip that can capture the hose: its candidate vertices at arc ``arc_m``."""

    clip_index: int
    arc_m: float
    vertices: tuple[int, ...]


@dataclass(frozen=True)
class HoseLayout:
    """Where the hose's vertices are: arcs (n+1,) in m, straight compile pose (n+1, 3) in m."""

    cable: Cable
    n_edges: int
    arcs_m: F64Array
    rest_m: F64Array
    vertex_mass_kg: F64Array
    clamps: tuple[Clamp, ...]

    @property
    def edge_m(self) -> float:
        """Rest length of every edge."""
        return self.cable.length_m / self.n_edges

    @property
    def pinned(self) -> frozenset[int]:
        """Indices of all held vertices."""
        return frozenset(v for c in self.clamps for v in c.vertices)

    @property
    def radius_m(self) -> float:
        """Contact and bending radius of the rod (the tube's outer radius)."""
        return 0.5 * self.cable.outer_diameter_m

    @property
    def young_pa(self) -> float:
        """Young's modulus of a solid circular rod with the tube's E·I: EI / (π r⁴ / 4)."""
        return self.cable.bending_stiffness_n_m2 / (math.pi * self.radius_m**4 / 4.0)

    def clamp_junctions(self) -> tuple[tuple[int, float], ...]:
        """(vertex, corrected bending stiffness) for every held vertex next to a free edge.

        MuJoCo gives an interior vertex k = E·I/(l0 + l1). Where one of the two edges is held
        the clamp is then only first-order accurate; E·I / l_free removes the error (notes).
        """
        pinned = self.pinned
        ei = self.cable.bending_stiffness_n_m2
        out: list[tuple[int, float]] = []
        for v in sorted(pinned):
            if v in (0, self.n_edges):
                continue
            prev_held = v - 1 in pinned
            next_held = v + 1 in pinned
            if prev_held != next_held:
                out.append((v, ei / self.edge_m))
        return tuple(out)


def held_vertices(arcs_m: F64Array, arc_m: float, held_length_m: float) -> tuple[int, ...]:
    """Vertices a clip at ``arc_m`` holds: those within ±held/2 and the edge containing it."""
    n = len(arcs_m) - 1
    edge = min(int(np.searchsorted(arcs_m, arc_m, side="right")) - 1, n - 1)
    edge = max(edge, 0)
    inside = np.nonzero(np.abs(arcs_m - arc_m) <= 0.5 * held_length_m + 1e-12)[0]
    chosen = {edge, edge + 1, *(int(i) for i in inside)}
    return tuple(range(min(chosen), max(chosen) + 1))


def make_layout(
    cable: Cable, n_edges: int, clamps: tuple[Clamp, ...], rest_start_m: F64Array
) -> HoseLayout:
    """The hose's vertex arcs, Voronoi masses (summing to the cable mass) and compile pose."""
    if n_edges < 2:
        raise ValueError(f"n_edges must be >= 2, got {n_edges}")
    arcs = np.linspace(0.0, cable.length_m, n_edges + 1)
    rest = np.asarray(rest_start_m, dtype=np.float64) + np.outer(arcs, [1.0, 0.0, 0.0])
    edge = cable.length_m / n_edges
    mass = np.full(n_edges + 1, cable.mass_kg / cable.length_m * edge)
    mass[[0, -1]] *= 0.5
    seen: set[int] = set()
    for c in clamps:
        if max(c.vertices) > n_edges:
            raise ValueError(f"clamp {c.name} holds vertex {max(c.vertices)} > {n_edges}")
        if seen & set(c.vertices):
            raise ValueError(f"clamp {c.name} shares vertices with another clamp")
        seen |= set(c.vertices)
    return HoseLayout(cable, n_edges, arcs, rest, mass, clamps)
