"""contact_line.line_loads against analytic line loads."""

from __future__ import annotations

import numpy as np
import pytest

from services.sim_cell.contact_line import line_loads


def _points(x_m: list[float], elem: list[int], depth_m: list[float]) -> dict[str, np.ndarray]:
    """Contacts along x (arc = x) of one group, each with an equal share of 1 N."""
    n = len(x_m)
    pos = np.zeros((n, 3))
    pos[:, 0] = x_m
    return {
        "group": np.zeros(n, dtype=np.int64),
        "elem": np.array(elem, dtype=np.int64),
        "arc_m": np.array(x_m),
        "pos_m": pos,
        "depth_m": np.array(depth_m),
        "force_n": np.full(n, 1.0 / n),
    }


def test_a_shared_vertex_reported_once_or_twice_gives_the_same_loads() -> None:
    # The pinch's stretch: edge 32 from the pad end to its vertex, 33 across, 34 to the
    # other end; one collider reports the shared vertices twice, another once.
    once = _points([-0.01, -0.0039, 0.0053, 0.01], [32, 32, 33, 34], [7e-4] * 4)
    twice = _points(
        [-0.01, -0.0039, -0.0039, 0.0053, 0.0053, 0.01], [32, 32, 33, 33, 34, 34], [7e-4] * 6
    )
    a = line_loads(**once, spacing_m=5e-4)
    b = line_loads(**twice, spacing_m=5e-4)
    assert a[1] == pytest.approx(b[1], abs=1e-12)
    assert a[2] == pytest.approx(b[2], abs=1e-12)
    # Even depth: a uniform line load, 1 N over 20 mm, sub-points at most 0.5 mm apart: the
    # load left of x is (x + 10 mm)/20 mm N, to within one sub-point's load.
    x, force = a[1][:, 0], a[2]
    assert float(force.sum()) == pytest.approx(1.0, abs=1e-12)
    assert np.max(np.diff(np.sort(x))) <= 5e-4 + 1e-12
    for edge in (-0.0075, -0.0039, 0.0, 0.0053, 0.0075):
        left = float(force[x < edge].sum())
        assert left == pytest.approx((edge + 0.01) / 0.02, abs=float(force.max()))


def test_the_line_density_follows_the_depth_linearly() -> None:
    # Depth d0 → d1 over [0, L] (one edge): the load's centroid is L(d0 + 2 d1)/(3(d0 + d1)).
    length, d0, d1 = 0.009, 2e-4, 8e-4
    _, pos, force = line_loads(**_points([0.0, length], [5, 5], [d0, d1]), spacing_m=1e-5)
    centroid = float((pos[:, 0] * force).sum() / force.sum())
    assert centroid == pytest.approx(length * (d0 + 2 * d1) / (3 * (d0 + d1)), rel=1e-6)
    assert float(force.sum()) == pytest.approx(1.0, abs=1e-12)


def test_separate_stretches_and_groups_keep_their_own_force() -> None:
    # Edges 3 and 9 are not neighbours: two stretches; group 1 has one point (stays a point).
    pts = _points([0.0, 0.004, 0.05, 0.054], [3, 3, 9, 9], [5e-4] * 4)
    pts["force_n"] = np.array([0.1, 0.1, 0.3, 0.3])
    group = np.concatenate((pts.pop("group"), [1]))
    pts = {k: np.concatenate((v, v[:1])) for k, v in pts.items()}
    pts["force_n"][-1] = 0.7
    g, pos, force = line_loads(group=group, **pts, spacing_m=1e-3)
    first = (g == 0) & (pos[:, 0] < 0.01)
    assert float(force[first].sum()) == pytest.approx(0.2, abs=1e-12)
    assert float(force[(g == 0) & ~first].sum()) == pytest.approx(0.6, abs=1e-12)
    assert force[g == 1] == pytest.approx([0.7])
    assert pos[g == 1] == pytest.approx(np.zeros((1, 3)))
    with pytest.raises(ValueError, match="spacing_m"):
        line_loads(group=group, **pts, spacing_m=0.0)


def test_no_contacts_give_no_loads() -> None:
    none = np.zeros(0)
    g, pos, force = line_loads(
        none.astype(np.int64), none.astype(np.int64), none, np.zeros((0, 3)), none, none, 1e-3
    )
    assert g.shape == (0,)
    assert pos.shape == (0, 3)
    assert force.shape == (0,)
