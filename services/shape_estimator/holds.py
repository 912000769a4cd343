"""Which links the clips and the gripper hold, and where the nodes sit along the cable.

Paper Section IV: a clip at p_i grasping link j fixes its two nodes at p_i ∓ (l_j/2)·u_i, u_i
the clip's x axis; the gripper holds the link at the TCP the same way with u the TCP x axis.
method.md: "a clip at arc length s holds the link that contains s".

With n equal links the clip point would lie up to l0/2 from the middle of the link containing
it, and between two clips the model's cable would be up to l0 longer or shorter than s_i: at
n = 19, on four clips 20 cm apart with s_i = 21 cm (the paper's hose), that stretches the hose
by 8 mm between clips 3 and 4 (about 1 kN of tension). So the link boundaries are moved
instead: every hold gets its own link, of the stretch it really holds (`Clip.held_length_m`,
the gripper pad length), centred on its arc length, and the free stretches between holds are
split into equal links, in number proportional to their length, n links in all. Held nodes are
then exactly p ∓ (w/2)·u and the arc between consecutive clips is exactly s_i. A free end
stretch shorter than half a link is absorbed into the neighbouring hold (the end sticks out of
the clip straight).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
import numpy.typing as npt

from services.shape_estimator.errors import ShapeRequestError
from services.shape_estimator.model import BoolArray
from shared.arrays import F64Array


@dataclass(frozen=True)
class Hold:
    """A clip or the gripper holding a straight stretch of cable centred on `arc_m`."""

    kind: Literal["clip", "gripper"]
    label: str  # "clip 2" (1-based, as users see it) or "the gripper"
    arc_m: float  # arc length from the cable's start to the held point
    point_m: F64Array  # (3,) p_i or p_E
    axis: F64Array  # (3,) unit u, the direction of increasing arc length
    length_m: float  # w, the held stretch


@dataclass(frozen=True)
class NodeLayout:
    """Node arc lengths and the link each hold fixes (the masks are read-only)."""

    node_arcs_m: F64Array  # (n + 1,) σ_j, from 0 to l_T
    held_link: tuple[int, ...]  # per hold (in arc order): the link j whose nodes j, j + 1 it fixes
    held_positions_m: F64Array  # (holds, 2, 3): p + (σ − s)·u for the two nodes
    _links: npt.NDArray[np.intp] = field(init=False, repr=False, compare=False)
    _held: BoolArray = field(init=False, repr=False, compare=False)
    _held_links: BoolArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        links = np.array(self.held_link, dtype=np.intp)
        held = np.zeros(len(self.node_arcs_m), dtype=bool)
        held[links] = True
        held[links + 1] = True
        held_links = np.zeros(len(self.node_arcs_m) - 1, dtype=bool)
        held_links[links] = True
        for array in (links, held, held_links):
            array.flags.writeable = False
        object.__setattr__(self, "_links", links)
        object.__setattr__(self, "_held", held)
        object.__setattr__(self, "_held_links", held_links)

    @property
    def n_links(self) -> int:
        """n."""
        return len(self.node_arcs_m) - 1

    def held_mask(self) -> BoolArray:
        """(n + 1,) True at every held node."""
        return self._held

    def held_links_mask(self) -> BoolArray:
        """(n,) True at every held link."""
        return self._held_links

    def place_held(self, nodes_m: F64Array) -> F64Array:
        """A copy of `nodes_m` (n + 1, 3) with every held node at its fixed position."""
        out = np.array(nodes_m, dtype=np.float64, copy=True)
        out[self._links] = self.held_positions_m[:, 0]
        out[self._links + 1] = self.held_positions_m[:, 1]
        return out


def layout_nodes(holds: tuple[Hold, ...], cable_length_m: float, n_links: int) -> NodeLayout:
    """Place n + 1 nodes along [0, l_T] so that each hold (sorted by arc) owns one centred link.

    The few per-hold numbers are Python floats; only the nodes are arrays.
    """
    if not holds:
        raise ShapeRequestError("at least one hold is needed")
    arcs = [h.arc_m for h in holds]
    if any(b <= a for a, b in itertools.pairwise(arcs)):
        raise ShapeRequestError("holds must be in increasing arc order")
    half = [0.5 * h.length_m for h in holds]
    lo = [max(a - w, 0.0) for a, w in zip(arcs, half, strict=True)]
    hi = [min(a + w, cable_length_m) for a, w in zip(arcs, half, strict=True)]
    for k in range(len(holds) - 1):
        if hi[k] >= lo[k + 1]:
            gap = (arcs[k + 1] - arcs[k]) * 1e3
            need = (half[k] + half[k + 1]) * 1e3
            raise ShapeRequestError(
                f"{holds[k].label} and {holds[k + 1].label} are {gap:.1f} mm apart along the "
                f"cable, but together they hold {need:.1f} mm of it: they would overlap"
            )
    nominal = cable_length_m / n_links
    if lo[0] < 0.5 * nominal:
        lo[0] = 0.0
    if cable_length_m - hi[-1] < 0.5 * nominal:
        hi[-1] = cable_length_m
    free_lo = [0.0, *hi]
    free_len = [b - a for a, b in zip(free_lo, [*lo, cable_length_m], strict=True)]
    stretches = sum(f > 0 for f in free_len)  # len(holds) + 1, the end ones possibly empty
    n_free = n_links - len(holds)
    if n_free < stretches:
        raise ShapeRequestError(
            f"n = {n_links} links cannot cover {len(holds)} holds and "
            f"{stretches} free stretches; use more links"
        )
    counts = _allocate(free_len, n_free)
    # segments of nodes σ = start + i·step, i < count (np.linspace's arithmetic): each free
    # stretch split evenly, then the start of the next hold's link, and l_T last
    start, step, count = [], [], []
    for k, c in enumerate(counts):
        if c:
            start.append(free_lo[k])
            step.append(free_len[k] / c)
            count.append(c)
        start.append(lo[k] if k < len(holds) else cable_length_m)
        step.append(0.0)
        count.append(1)
    first = [0, *itertools.accumulate(count[:-1])]
    per_node = np.repeat(np.array((first, step, start)), count, axis=1)  # (3, n + 1)
    node_arcs = (np.arange(n_links + 1) - per_node[0]) * per_node[1] + per_node[2]
    held_link = tuple(k + c for k, c in enumerate(itertools.accumulate(counts[:-1])))
    ends = np.array([[a - s, b - s] for a, b, s in zip(lo, hi, arcs, strict=True)])  # σ − s
    points = np.array([h.point_m for h in holds])
    axes = np.array([h.axis for h in holds])
    positions = points[:, None, :] + ends[:, :, None] * axes[:, None, :]
    return NodeLayout(node_arcs_m=node_arcs, held_link=held_link, held_positions_m=positions)


def _allocate(length: list[float], total: int) -> list[int]:
    """Split `total` links over the free stretches: at least one each, longest links shortest."""
    whole = sum(length)
    counts = [max(math.floor(f / whole * total), 1) if f > 0 else 0 for f in length]
    while sum(counts) > total:  # at most one pass per stretch
        link = [f / c if c > 1 else math.inf for f, c in zip(length, counts, strict=True)]
        counts[link.index(min(link))] -= 1
    while sum(counts) < total:
        link = [f / max(c, 1) if f > 0 else -math.inf for f, c in zip(length, counts, strict=True)]
        counts[link.index(max(link))] += 1
    return counts
