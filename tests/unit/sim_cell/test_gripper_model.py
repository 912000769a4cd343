"""The simulated gripper is built from the cell's geometry, and the planner's footprints
never claim clear where the simulated bodies touch."""

from __future__ import annotations

import itertools

import mujoco
import numpy as np
import pytest

from services.sim_cell.contacts import geom_kinds as _geom_codes
from services.sim_cell.mjcf.cell import scene_model
from shared.footprint import Lean, gaps_by_body_m
from shared.gripper import Block, GripperGeometry

from .cells import straight_scene

POST = {"top_m": [0.3, 0.1, 0.26], "radius_m": 0.012}  # hose at 0.2 m: apex 7.2 cm above it


def _model(gripper: GripperGeometry) -> mujoco.MjModel:
    cell = scene_model(straight_scene([POST]), gripper, n_edges=20, tcp_start_m=(0.1, 0, 0.3))
    return mujoco.MjModel.from_xml_string(cell.xml)


def test_every_block_is_a_geom_of_its_size_and_height() -> None:
    g = GripperGeometry()
    model = _model(g)
    for block in g.blocks:
        geom = model.geom(block.name)
        half_z = 0.5 * (block.top_m - block.bottom_m)
        assert geom.pos == pytest.approx([0.0, 0.0, block.bottom_m + half_z])
        if block.is_box:
            assert geom.type == mujoco.mjtGeom.mjGEOM_BOX
            assert geom.size == pytest.approx([block.half_x_m, block.half_y_m, half_z])
        else:
            assert geom.type == mujoco.mjtGeom.mjGEOM_CYLINDER
            assert geom.size[:2] == pytest.approx([block.radius_m, half_z])
    finger = model.geom("finger0_body")
    assert finger.pos[2] - finger.size[2] == pytest.approx(g.finger_bottom_m)
    assert finger.pos[2] + finger.size[2] == pytest.approx(g.palm.bottom_m)
    assert model.geom("pad0").size == pytest.approx(
        [g.pad_length_m / 2, g.pad_thickness_m / 2, g.pad_height_m / 2]
    )
    assert model.jnt_range[model.joint("finger0").id][1] == pytest.approx(g.max_opening_m / 2)
    codes = _geom_codes(model)
    for name in ("palm", "housing", "wrist", "finger0_body"):
        assert codes[model.geom(name).id] == 4  # a gripper body that reports collisions


def test_another_cell_builds_its_own_gripper() -> None:
    g = GripperGeometry(
        max_opening_m=0.04,
        blocks=(
            Block(name="palm", bottom_m=0.084, top_m=0.182, half_x_m=0.0265, half_y_m=0.0375),
            Block(name="flange", bottom_m=0.182, top_m=0.2, radius_m=0.04),
        ),
    )
    model = _model(g)
    assert model.geom("flange").size[:2] == pytest.approx([0.04, 0.009])
    assert model.geom("palm").pos[2] == pytest.approx(0.133)
    with pytest.raises(KeyError):
        model.geom("housing")


def test_the_footprints_never_say_clear_where_the_bodies_touch() -> None:
    """At TCP poses round the post (yawed, pitched, rolled: the lean read off the pose),
    every body's planner gap (its footprint disc against the solid) is at most MuJoCo's
    distance between its geom and the post."""
    g = GripperGeometry()
    model = _model(g)
    data = mujoco.MjData(model)
    upright = g.stack(0.0)  # the simulated fingers start closed at qpos 0
    names = {"fingers": "finger0_body", "palm": "palm", "housing": "housing", "wrist": "wrist"}
    post = [model.geom(n).id for n in ("obstacle0_cap", "obstacle0_body")]
    tops, radii = np.array([POST["top_m"]]), np.array([POST["radius_m"]])
    joint = {n: model.jnt_qposadr[model.joint(f"tcp_{n}").id] for n in ("x", "y", "z")}
    turns = {n: model.jnt_qposadr[model.joint(f"tcp_{n}").id] for n in ("yaw", "pitch", "roll")}
    checked = 0
    for dy, z, yaw, (pitch, roll) in itertools.product(
        (0.02, 0.04, 0.06), (0.2, 0.23, 0.09), (0.0, 0.7), ((0.0, 0.0), (0.08, 0.0), (0.0, -0.08))
    ):
        tcp = np.array([0.3, 0.1 - dy, z])
        data.qpos[:] = model.qpos0
        for axis, value in zip("xyz", tcp, strict=True):  # the TCP body sits at the origin
            data.qpos[joint[axis]] = value
        for name, value in (("yaw", yaw), ("pitch", pitch), ("roll", roll)):
            data.qpos[turns[name]] = value
        mujoco.mj_forward(model, data)
        rot = data.xmat[model.body("tcp").id].reshape(3, 3)
        x = rot[:2, 0] / np.linalg.norm(rot[:2, 0])
        lean_xy = rot[:2, 2]  # z_E's horizontal part
        lean = Lean(abs(float(lean_xy @ x)), abs(float(lean_xy[1] * x[0] - lean_xy[0] * x[1])))
        stack = upright
        gaps = gaps_by_body_m(tcp[None, :], tops, radii, stack, lean)[0, 0]
        for body, geom in names.items():
            planned = float(gaps[stack.names.index(body)])
            if not np.isfinite(planned):
                continue
            fromto = np.zeros(6)
            touching = min(
                mujoco.mj_geomDistance(model, data, model.geom(geom).id, p, 0.2, fromto)
                for p in post
            )
            assert planned <= touching + 1e-6, (body, dy, z, yaw, pitch, roll)
            checked += 1
    assert checked > 60
