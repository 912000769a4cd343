"""Who touches what in the cell: geom kinds by contact bits, and the gripper's touches of fixtures.

Each geom gets kind bits: pad 0 → 1, pad 1 → 2, other gripper geoms → 4, clips and
obstacles → 8, the rest (the table, and the hose, which MuJoCo reports as geom −1) 0. No
two geoms of one kind collide, so a contact's OR of kinds says what touched what. A touch
(a gripper geom, fixture pair at distance < 0) becomes one ``Collision`` when it ends or
``COLLISION_REPORT_S`` after it began, with the deepest point and largest force seen.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt

from services.sim_cell.events import Collision, Contact, Event
from services.sim_cell.mjcf.bits import GRIPPER_BIT
from services.sim_cell.taxels import PadSample, TaxelImage
from shared.arrays import F64Array
from shared.messages.codes import GripperPart, SolidKind

PAD_BITS = 3
GRIPPER_BITS = 7
FIXTURE_BIT = 8
COLLISION_REPORT_S = 0.02
"""A touch is reported when it ends or after this long, with the peak depth and force so far."""
I64Array = npt.NDArray[np.int64]


def geom_kinds(model: mujoco.MjModel) -> I64Array:
    """Kind bits per geom id (ngeom + 1,); the last slot stands for geom id −1 (the hose)."""
    code = np.zeros(model.ngeom + 1, dtype=np.int64)
    for g in range(model.ngeom):
        name = model.geom(g).name
        if name in ("pad0", "pad1"):
            code[g] = 1 + int(name == "pad1")
        elif model.geom_contype[g] == GRIPPER_BIT:  # fingers, palm, every block above
            code[g] = 4
        elif name.startswith(("clip", "obstacle")):
            code[g] = FIXTURE_BIT
    return code


def gripper_part(geom_name: str) -> GripperPart:
    """The gripper body a geom is: 'finger0_body' → 'finger0'; pads and blocks ('pad1',
    'palm', 'tool_flange') are named as their geoms."""
    return geom_name.removesuffix("_body") if geom_name.startswith("finger") else geom_name


def solid_of(geom_name: str) -> tuple[SolidKind, int]:
    """'clip2_jawa' → (CLIP, 2), 'obstacle0_cap' → (OBSTACLE, 0): the index in the scene."""
    for kind in SolidKind:
        if geom_name.startswith(kind.value):
            digits = geom_name[len(kind.value) :].split("_", maxsplit=1)[0]
            return kind, int(digits)
    raise ValueError(f"geom {geom_name!r} is not a clip's or an obstacle's")


def contact_force(data: mujoco.MjData, idx: int) -> float:
    """Normal force in N of contact ``idx`` (0 when it has no constraint row)."""
    adr = int(data.contact.efc_address[idx])
    return float(data.efc_force[adr]) if adr >= 0 else 0.0


def gripper_touches(kinds: I64Array, data: mujoco.MjData) -> I64Array:
    """Rows of the contacts in which a gripper geom touches a fixture at distance < 0."""
    con = data.contact
    if data.ncon == 0:
        return np.zeros(0, dtype=np.int64)
    both = kinds[con.geom[:, 0]] | kinds[con.geom[:, 1]]
    hit = ((both & FIXTURE_BIT) > 0) & ((both & GRIPPER_BITS) > 0) & (con.dist < 0.0)
    return np.flatnonzero(hit)


@dataclass
class _Touch:
    start_s: float
    depth_m: float
    force_n: float
    position_m: F64Array
    reported: bool = False


class Touches:
    """The gripper's running touches of clips and obstacles, reported into ``events``."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, events: list[Event]) -> None:
        self.model, self.data = model, data
        self.kinds = geom_kinds(model)
        self._events = events
        self._touches: dict[tuple[int, int], _Touch] = {}

    @property
    def active(self) -> bool:
        """True while some touch is running."""
        return bool(self._touches)

    def pair(self, idx: int) -> tuple[int, int]:
        """(gripper geom, other geom) of contact ``idx``."""
        g0, g1 = (int(g) for g in self.data.contact.geom[idx])
        return (g0, g1) if self.kinds[g0] & GRIPPER_BITS else (g1, g0)

    def update(self, rows: I64Array, time_s: float) -> None:
        """Track the touches in contact ``rows`` now; end the ones that stopped."""
        con = self.data.contact
        now: set[tuple[int, int]] = set()
        for i in rows:
            key = self.pair(int(i))
            depth = -float(con.dist[i])
            force = contact_force(self.data, int(i))
            touch = self._touches.get(key)
            if touch is None:
                touch = _Touch(time_s, depth, force, con.pos[i].copy())
                self._touches[key] = touch
            elif key not in now:
                if depth > touch.depth_m:
                    touch.depth_m, touch.position_m = depth, con.pos[i].copy()
                touch.force_n = max(touch.force_n, force)
            now.add(key)
            if not touch.reported and time_s - touch.start_s >= COLLISION_REPORT_S:
                self._report(key, touch, time_s)
        self.end(now, time_s)

    def end(self, now: set[tuple[int, int]], time_s: float) -> None:
        """End every touch not in ``now``, reporting those not reported yet."""
        for key in [k for k in self._touches if k not in now]:
            touch = self._touches.pop(key)
            if not touch.reported:
                self._report(key, touch, time_s)

    def _report(self, key: tuple[int, int], touch: _Touch, time_s: float) -> None:
        touch.reported = True
        self._events.append(
            Collision(
                time_s,
                gripper_part(self.model.geom(key[0]).name),
                *solid_of(self.model.geom(key[1]).name),
                touch.position_m,
                touch.depth_m,
                touch.force_n,
            )
        )

    def clearance_m(self, gripper_part: str, fixture_geom: str, max_m: float) -> float:
        """Signed distance in m between two geoms by name (mj_geomDistance), up to ``max_m``."""
        m, d = self.model, self.data
        g0, g1 = m.geom(gripper_part).id, m.geom(fixture_geom).id
        return float(mujoco.mj_geomDistance(m, d, g0, g1, max_m, np.zeros(6)))

    def current(self) -> list[Contact]:
        """Gripper geoms touching (distance < 0) a clip or an obstacle now."""
        con = self.data.contact
        out = []
        for i in gripper_touches(self.kinds, self.data):
            g, f = self.pair(int(i))
            out.append(
                Contact(
                    gripper_part(self.model.geom(g).name),
                    *solid_of(self.model.geom(f).name),
                    con.pos[i].copy(),
                    -float(con.dist[i]),
                    contact_force(self.data, int(i)),
                )
            )
        return out


def sample_contacts(
    data: mujoco.MjData,
    touches: Touches,
    image: TaxelImage,
    pad_geoms: I64Array,
    time_s: float,
) -> None:
    """After a step: stash the pad contacts (raw) into ``image`` and track the touches."""
    con = data.contact
    kind = touches.kinds[con.geom]
    both = kind[:, 0] | kind[:, 1]
    union = int(np.bitwise_or.reduce(both))
    if union & PAD_BITS:
        rows = np.flatnonzero(both & PAD_BITS)
        efc = con.efc_address[rows]
        force = data.efc_force[efc]
        if efc.min() < 0:
            force = np.where(efc >= 0, force, 0.0)
        image.stash(
            PadSample(
                pad=(both[rows] & PAD_BITS) >> 1,
                pos_m=con.pos[rows],
                force_n=force,
                pad_pos_m=data.geom_xpos[pad_geoms],
                pad_mat=data.geom_xmat[pad_geoms],
                edge=con.elem[rows].max(axis=1),
                depth_m=-con.dist[rows],
                verts_m=np.array(data.flexvert_xpos),
            )
        )
    if union & FIXTURE_BIT or touches.active:
        hit = ((both & FIXTURE_BIT) > 0) & ((both & GRIPPER_BITS) > 0) & (con.dist < 0)
        touches.update(np.flatnonzero(hit), time_s)
