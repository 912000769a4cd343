"""Scene → MJCF: the simulated cell as a MuJoCo model (hose, clips, obstacles, gripper).

Pure (numpy and the standard library): it returns an XML string and the bookkeeping the
world needs to set the model up (which vertex sits at which arc length, which vertices a
clamp holds). The modelling choices follow ../shared/docs/sim-notes.md, checked against
mujoco 4.0.1:

- The hose is a raw ``<flex dim="1">`` discrete elastic rod over one body per free vertex
  (three world-axis slide joints each). A raw flex is used instead of ``<flexcomp>``
  because mujoco 4.0.1's flexcomp adds a twist hinge per edge (79 extra dofs at N = 80,
  about 40 % slower) that an isotropic hose does not need (torsion moves the shape by
  under 0.01 mm), and because the raw flex lets each clamp carry its own vertices.
- MuJoCo treats the section as a solid circle, so ``young`` is chosen such that
  young · π r⁴ / 4 equals the tube's E·I (r = outer radius).
- MuJoCo keeps, as rest curvature, whatever bend a vertex has in the compiled pose. The
  model is therefore compiled with the hose straight along +x (``HoseLayout.rest_m``);
  the world then moves the clamp bodies to the clips and sets the vertex slide joints to
  the initial shape. Clamps are static bodies, so moving them is a change of
  ``body_pos``/``body_quat`` that nothing else caches.
- Inextensibility: the flex edge equality with solref 1e-4 and solimp 0.9999, with
  ``refsafe`` disabled (0.6 % strain at N = 80, dt = 1 ms in the notes).
- Held (pinned) vertices are exact; the bending stiffness of the vertex where a held edge
  meets a free one is corrected by the world (``clamp_junctions``).
- Clips capture the hose at run time through inactive ``connect`` equalities, one per
  candidate vertex (solref 2e-4: the held point sits 0.003 mm from the clip, and the
  routed shape is within 0.54 mm of the same clip as pinned vertices; 2e-3 gave 0.24 and
  0.89 mm); clip geometry collides with the gripper only (see the contact bits below).
- Gripper: built from the cell's `shared.gripper.GripperGeometry`, the description the
  planner keeps clear, so the two cannot disagree. A body at the TCP with slide x, y, z and
  hinges z, y, x (yaw, pitch, roll; the pose is T(p)·Rz·Ry·Rx), servos on all six whose
  setpoints MuJoCo integrates from commanded rates (with velocity feed-forward), gravity
  compensated, carrying every block (palm, housing, wrist: a box or a cylinder geom named
  after the block, from its bottom to its top above the TCP); two fingers (from
  `finger_bottom_m` up to the palm) on slide joints along the TCP's y axis, coupled by a
  joint equality (q1 = q0, a parallel gripper's linkage), with actuators whose gains the
  world switches between force and position control; pads (boxes, 20 × 16 mm in the
  simulated cell) with their own contact solref ``0.004 2`` and solimp ``.95 .99 .001``,
  friction 0.5, elliptic cones.

Contact bits (a pair collides when ``contype`` of one meets ``conaffinity`` of the other):
hose 1, gripper 2, obstacles and table 4, clips 8. The hose touches the gripper, the
obstacles and the table; the gripper touches everything but itself and the hose touches
no clip.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shared.arrays import F64Array
from shared.gripper import Block, GripperGeometry
from shared.scene import Cable, Clip, Obstacle, Scene

HOSE_BIT = 1
GRIPPER_BIT = 2
FIXTURE_BIT = 4
CLIP_BIT = 8

PALM_MASS_KG = 0.5
FINGER_MASS_KG = 0.05
PALM_KP_N_PER_M = 2.0e4
PALM_KV_N_S_PER_M = 2.0e2
PALM_KP_N_M_PER_RAD = 40.0
PALM_KV_N_M_S_PER_RAD = 0.4
FINGER_KP_N_PER_M = 2.0e3
FINGER_KV_N_S_PER_M = 10.0
HOSE_FRICTION = 0.5
ELASTIC_DAMPING = 0.02
"""The rod's elasticity damping (MuJoCo's bending damping coefficient; the notes found 0–0.05
settles fastest). MuJoCo refuses joint damping on flex vertex bodies."""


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
        """Clamp body orientation (4,): a rotation by the heading about z."""
        h = 0.5 * self.heading_rad
        return np.array([math.cos(h), 0.0, 0.0, math.sin(h)])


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


@dataclass(frozen=True)
class GripperSpec:
    """The gripper to build: its geometry and the TCP's start pose (position (3,) m, yaw rad)."""

    geometry: GripperGeometry
    start_m: tuple[float, float, float]
    start_yaw_rad: float = 0.0


def _f(x: float) -> str:
    return f"{x:.9g}"


def _v(xs: F64Array | tuple[float, ...] | list[float]) -> str:
    return " ".join(_f(float(x)) for x in xs)


def _hose_xml(layout: HoseLayout) -> tuple[str, str, str]:
    """(worldbody part, deformable part, equality part) of the hose."""
    pinned = layout.pinned
    owner: dict[int, tuple[str, F64Array]] = {}
    bodies: list[str] = []
    for c in layout.clamps:
        centre = layout.rest_m[0] + np.array([c.arc_m, 0.0, 0.0])
        bodies.append(f'<body name="{c.name}" pos="{_v(centre)}"/>')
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
        inertia = _f(m * 1e-6)
        bodies.append(
            f'<body name="{name}" pos="{_v(layout.rest_m[v])}">{joints}'
            f'<inertial pos="0 0 0" mass="{_f(m)}" diaginertia="{inertia} {inertia} {inertia}"/>'
            "</body>"
        )
    names = " ".join(owner[v][0] for v in range(layout.n_edges + 1))
    verts = " ".join(_v(owner[v][1]) for v in range(layout.n_edges + 1))
    elements = " ".join(f"{i} {i + 1}" for i in range(layout.n_edges))
    flex = (
        f'<flex name="hose" dim="1" radius="{_f(layout.radius_m)}" body="{names}" '
        f'vertex="{verts}" element="{elements}" rgba="0.9 0.5 0.1 1">'
        f'<elasticity young="{_f(layout.young_pa)}" poisson="{_f(layout.cable.poisson_ratio)}" '
        f'damping="{_f(ELASTIC_DAMPING)}"/>'
        f'<contact contype="{HOSE_BIT}" conaffinity="{GRIPPER_BIT | FIXTURE_BIT}" '
        f'condim="3" friction="{HOSE_FRICTION} 0.005 0.0001" selfcollide="none"/>'
        "</flex>"
    )
    equality = '<flex name="hose_edges" flex="hose" solref="1e-4 1" solimp="0.9999 0.9999 0.001"/>'
    return "".join(bodies), flex, equality


FINGER_COUPLING = (
    '<joint name="finger_coupling" joint1="finger1" joint2="finger0" polycoef="0 1 0 0 0" '
    'solref="0.002 1" solimp="0.99 0.999 0.001"/>'
)
"""The fingers move together (q1 = q0), as a parallel gripper's linkage makes them: a load
across the fingers goes into the palm instead of pushing one finger open."""


def _capture_xml(sites: tuple[CaptureSite, ...]) -> str:
    return "".join(
        f'<connect name="cap{s.clip_index}_{v}" body1="hv{v}" body2="world" anchor="0 0 0" '
        'active="false" solref="0.0002 1" solimp="0.99 0.999 0.001"/>'
        for s in sites
        for v in s.vertices
    )


def clip_box_half_m(clip: Clip) -> tuple[float, float]:
    """Half-sizes (along the clip axis, across it) of a clip's body; its corners lie on r_i."""
    return 0.6 * clip.radius_m, 0.8 * clip.radius_m


def _clip_xml(i: int, clip: Clip, cable_radius_m: float) -> str:
    """A clip: a post from the table up to just under the hose seat and two jaws beside it.

    The jaws leave a channel of the hose's diameter and reach 5 mm above the clip point.
    """
    hx, hy = clip_box_half_m(clip)
    px, py, pz = clip.position_m
    seat = pz - cable_radius_m - 0.001
    top = pz + 0.005
    jaw_hy = max(0.5 * (hy - cable_radius_m - 0.0005), 0.0005)
    jaw_y = hy - jaw_hy
    bits = f'contype="{CLIP_BIT}" conaffinity="{GRIPPER_BIT}"'
    rgba = 'rgba="0.2 0.4 0.9 1"'
    quat = _v([math.cos(0.5 * clip.heading_rad), 0.0, 0.0, math.sin(0.5 * clip.heading_rad)])
    geoms = []
    if seat > 0.0:
        geoms.append(
            f'<geom name="clip{i}_post" type="box" size="{_v([hx, hy, 0.5 * seat])}" '
            f'pos="0 0 {_f(0.5 * seat - pz)}" {bits} {rgba}/>'
        )
    half_jaw_z = 0.5 * (top - max(seat, 0.0))
    jaw_z = max(seat, 0.0) + half_jaw_z - pz
    for side, sign in (("a", -1.0), ("b", 1.0)):
        geoms.append(
            f'<geom name="clip{i}_jaw{side}" type="box" size="{_v([hx, jaw_hy, half_jaw_z])}" '
            f'pos="0 {_f(sign * jaw_y)} {_f(jaw_z)}" {bits} {rgba}/>'
        )
    return (
        f'<body name="clip{i}" pos="{_v([px, py, pz])}" quat="{quat}">{"".join(geoms)}'
        f'<site name="clip{i}_point" size="0.002" rgba="1 1 0 1"/></body>'
    )


def _obstacle_xml(k: int, obstacle: Obstacle) -> str:
    x, y, top = obstacle.top_m
    r = obstacle.radius_m
    bits = f'contype="{FIXTURE_BIT}" conaffinity="{HOSE_BIT | GRIPPER_BIT}"'
    rgba = 'rgba="0.6 0.6 0.6 1"'
    parts = [f'<geom name="obstacle{k}_cap" type="sphere" size="{_f(r)}" {bits} {rgba}/>']
    if top > 0.0:
        parts.append(
            f'<geom name="obstacle{k}_body" type="cylinder" size="{_f(r)} {_f(0.5 * top)}" '
            f'pos="0 0 {_f(-0.5 * top)}" {bits} {rgba}/>'
        )
    return f'<body name="obstacle{k}" pos="{_v([x, y, top])}">{"".join(parts)}</body>'


def _block_xml(block: Block, bits: str) -> str:
    """One block of the gripper as a geom on the TCP body: a box or a vertical cylinder."""
    half_z = 0.5 * (block.top_m - block.bottom_m)
    pos = f'pos="0 0 {_f(block.bottom_m + half_z)}"'
    if block.radius_m is not None:
        shape = f'type="cylinder" size="{_f(block.radius_m)} {_f(half_z)}"'
    else:
        shape = f'type="box" size="{_v([block.half_x_m or 0.0, block.half_y_m or 0.0, half_z])}"'
    return f'<geom name="{block.name}" {shape} {pos} {bits} rgba="0.3 0.3 0.3 1"/>'


def _gripper_xml(spec: GripperSpec) -> tuple[str, str]:
    """(worldbody part, actuator part) of the gripper."""
    g = spec.geometry
    bits = f'contype="{GRIPPER_BIT}" conaffinity="{HOSE_BIT | FIXTURE_BIT | CLIP_BIT}"'
    pad_contact = (
        'priority="1" solref="0.004 2" solimp="0.95 0.995 0.001" condim="3" '
        f'friction="{HOSE_FRICTION} 0.005 0.0001"'
    )
    half_open = 0.5 * g.max_opening_m
    finger_bottom = g.finger_bottom_m
    finger_half_z = 0.5 * (g.palm.bottom_m - finger_bottom)
    finger_cz = finger_bottom + finger_half_z
    palm_cz = 0.5 * (g.palm.bottom_m + g.palm.top_m)
    fingers = []
    for k, sign in ((0, -1.0), (1, 1.0)):
        pad_y = sign * 0.5 * g.pad_thickness_m
        fin_y = sign * (g.pad_thickness_m + 0.5 * g.finger_thickness_m)
        fingers.append(
            f'<body name="finger{k}" gravcomp="1">'
            f'<joint name="finger{k}" type="slide" axis="0 {_f(sign)} 0" '
            f'range="0 {_f(half_open)}" limited="true" damping="2"/>'
            f'<inertial pos="0 {_f(fin_y)} {_f(finger_cz)}" mass="{FINGER_MASS_KG}" '
            'diaginertia="2e-5 2e-5 2e-5"/>'
            f'<geom name="pad{k}" type="box" pos="0 {_f(pad_y)} 0" '
            f'size="{_v([0.5 * g.pad_length_m, 0.5 * g.pad_thickness_m, 0.5 * g.pad_height_m])}" '
            f'{bits} {pad_contact} rgba="0.1 0.8 0.1 1"/>'
            f'<geom name="finger{k}_body" type="box" pos="0 {_f(fin_y)} {_f(finger_cz)}" '
            f'size="{_v([0.5 * g.finger_width_m, 0.5 * g.finger_thickness_m, finger_half_z])}" '
            f'{bits} friction="{HOSE_FRICTION} 0.005 0.0001" rgba="0.3 0.3 0.3 1"/>'
            "</body>"
        )
    joints = "".join(
        f'<joint name="tcp_{n}" type="{t}" axis="{a}" damping="{d}"/>'
        for n, t, a, d in (
            ("x", "slide", "1 0 0", 0),
            ("y", "slide", "0 1 0", 0),
            ("z", "slide", "0 0 1", 0),
            ("yaw", "hinge", "0 0 1", 0),
            ("pitch", "hinge", "0 1 0", 0),
            ("roll", "hinge", "1 0 0", 0),
        )
    )
    body = (
        f'<body name="tcp" pos="0 0 0" gravcomp="1">{joints}'
        f'<inertial pos="0 0 {_f(palm_cz)}" mass="{PALM_MASS_KG}" diaginertia="1e-3 1e-3 1e-3"/>'
        f"{''.join(_block_xml(b, bits) for b in g.blocks)}"
        '<site name="tcp" size="0.002" rgba="1 0 0 1"/>'
        f"{''.join(fingers)}</body>"
    )
    # Palm: per joint a servo whose setpoint is its own activation, integrated from the
    # commanded rate (dyntype integrator: act' = ctrl), force kp·(act − q) − kv·q', plus
    # a velocity feed-forward kv·ctrl. Both controls stay constant along a linear move,
    # so MuJoCo advances the setpoint itself and the world can step in chunks.
    gains = {"x": (PALM_KP_N_PER_M, PALM_KV_N_S_PER_M)}
    gains["y"] = gains["z"] = gains["x"]
    gains["yaw"] = gains["pitch"] = gains["roll"] = (PALM_KP_N_M_PER_RAD, PALM_KV_N_M_S_PER_RAD)
    act = []
    for n, (kp, kv) in gains.items():
        act.append(
            f'<general name="tcp_{n}" joint="tcp_{n}" dyntype="integrator" gainprm="{kp}" '
            f'biasprm="0 {-kp} {-kv}" biastype="affine"/>'
        )
    for k in (0, 1):
        act.append(
            f'<general name="finger{k}" joint="finger{k}" gainprm="{FINGER_KP_N_PER_M}" '
            f'biasprm="0 {-FINGER_KP_N_PER_M} {-FINGER_KV_N_S_PER_M}" biastype="affine" '
            'forcelimited="true" forcerange="-20 20"/>'
        )
    for n, (_, kv) in gains.items():
        act.append(f'<general name="tcp_{n}_ff" joint="tcp_{n}" gainprm="{kv}"/>')
    return body, "".join(act)


def build_xml(
    layout: HoseLayout,
    *,
    clips: tuple[Clip, ...] = (),
    capture_sites: tuple[CaptureSite, ...] = (),
    obstacles: tuple[Obstacle, ...] = (),
    gripper: GripperSpec | None = None,
    table: bool = True,
    timestep_s: float = 0.001,
    model_name: str = "cell",
) -> str:
    """The MJCF of a cell: the hose from ``layout`` plus fixtures and an optional gripper."""
    if not 0.0 < timestep_s <= 0.002:
        raise ValueError(f"timestep_s must be in (0, 0.002], got {timestep_s}")
    hose_bodies, flex, hose_eq = _hose_xml(layout)
    world = [hose_bodies]
    world += [_clip_xml(i, c, layout.radius_m) for i, c in enumerate(clips)]
    world += [_obstacle_xml(k, o) for k, o in enumerate(obstacles)]
    actuators = ""
    coupling = ""
    if gripper is not None:
        body, actuators = _gripper_xml(gripper)
        world.append(body)
        coupling = FINGER_COUPLING
    if table:
        world.append(
            f'<geom name="table" type="plane" size="2 2 0.01" contype="{FIXTURE_BIT}" '
            f'conaffinity="{HOSE_BIT | GRIPPER_BIT}" rgba="0.8 0.8 0.75 1"/>'
        )
    light = '<light pos="0.6 -0.4 1.2" dir="0 0.3 -1" directional="true"/>'
    return (
        f'<mujoco model="{model_name}">'
        f'<option timestep="{_f(timestep_s)}" integrator="discrete" solver="Newton" '
        'tolerance="1e-8" cone="elliptic" impratio="10" gravity="0 0 -9.81">'
        '<flag refsafe="disable"/></option>'
        '<visual><global offwidth="1280" offheight="960"/></visual>'
        f"<worldbody>{light}{''.join(world)}</worldbody>"
        f"<deformable>{flex}</deformable>"
        f"<equality>{hose_eq}{coupling}{_capture_xml(capture_sites)}</equality>"
        f"{f'<actuator>{actuators}</actuator>' if actuators else ''}"
        "</mujoco>"
    )


@dataclass(frozen=True)
class CellModel:
    """A scene's MJCF plus what the world needs to pose it."""

    xml: str
    layout: HoseLayout
    capture_sites: tuple[CaptureSite, ...]
    initial_m: F64Array
    """Initial hose shape (n+1, 3) in m, through the end clamps."""
    gripper_start: tuple[tuple[float, float, float], float] | None = None
    """TCP start position (3,) in m and yaw in rad, when the model has a gripper."""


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
    from scipy.optimize import brentq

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


def scene_model(
    scene: Scene,
    gripper: GripperGeometry | None,
    *,
    n_edges: int = 80,
    timestep_s: float = 0.001,
    tcp_start_m: tuple[float, float, float] | None = None,
) -> CellModel:
    """Build a scene's cell: the hose held by clip 1 and clip N, the rest capturable.

    Initial shape: straight through each end clip along its axis, and between them the
    planar ``span_curve`` of the scene's arc length, bowed towards the side where the
    intermediate clips lie (gravity then settles it).
    """
    cable = scene.cable
    arcs_clip = scene.clip_arcs_m()
    tmp_arcs = np.linspace(0.0, cable.length_m, n_edges + 1)
    first, last = scene.clips[0], scene.clips[-1]
    clamps = (
        Clamp(
            "clip_first_hold",
            first.position_m,
            first.heading_rad,
            arcs_clip[0],
            held_vertices(tmp_arcs, arcs_clip[0], first.held_length_m),
        ),
        Clamp(
            "clip_last_hold",
            last.position_m,
            last.heading_rad,
            arcs_clip[-1],
            held_vertices(tmp_arcs, arcs_clip[-1], last.held_length_m),
        ),
    )
    if set(clamps[0].vertices) & set(clamps[1].vertices):
        raise ValueError("the end clips hold overlapping vertices; use more edges")
    p_first = np.asarray(first.position_m)
    layout = make_layout(cable, n_edges, clamps, p_first - np.array([arcs_clip[0], 0, 0]))
    sites = tuple(
        CaptureSite(i, arcs_clip[i], held_vertices(layout.arcs_m, arcs_clip[i], c.held_length_m))
        for i, c in enumerate(scene.clips)
        if 0 < i < len(scene.clips) - 1
    )
    for s in sites:
        if layout.pinned & set(s.vertices):
            raise ValueError(f"clip {s.clip_index + 1} is too close to an end clip")
    initial = initial_shape(scene, layout)
    if gripper is not None and tcp_start_m is None:
        mid = 0.5 * (p_first + np.asarray(scene.clips[1].position_m))
        top = max(c.position_m[2] for c in scene.clips) + 0.12
        tcp_start_m = (float(mid[0]), float(mid[1]), float(top))
    grip = None
    if gripper is not None and tcp_start_m is not None:
        grip = GripperSpec(gripper, tcp_start_m, first.heading_rad)
    xml = build_xml(
        layout,
        clips=scene.clips,
        capture_sites=sites,
        obstacles=scene.obstacles,
        gripper=grip,
        timestep_s=timestep_s,
        model_name=scene.name,
    )
    start = None if grip is None else (grip.start_m, grip.start_yaw_rad)
    return CellModel(xml, layout, sites, initial, start)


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
