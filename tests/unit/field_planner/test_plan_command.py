"""`cableroute plan`: arguments, exit status, JSON and picture, with and without S_F."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

import pytest
import yaml

from services.commands import plan


def _run(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="cableroute")
    sub = parser.add_subparsers(dest="command", required=True)
    plan.register(sub)
    args = parser.parse_args(["plan", *argv])
    status = args.func(args)
    assert isinstance(status, int)
    return status


def _scene(tmp_path: Path) -> Path:
    """Configuration III: a clip behind the TCP, two obstacles side by side ahead of it."""
    data: dict[str, Any] = {
        "name": "config3",
        "cable": {
            "length_m": 0.5,
            "mass_kg": 0.012,
            "outer_diameter_m": 0.008,
            "inner_diameter_m": 0.006,
            "youngs_modulus_pa": 1e9,
        },
        "clips": [
            {
                "position_m": [-0.06, 0.0, 0.10],
                "heading_rad": 0.0,
                "arc_to_next_m": 0.32,
                "radius_m": 0.015,
            },
            {"position_m": [0.25, 0.0, 0.10], "heading_rad": 0.0, "radius_m": 0.015},
        ],
        "obstacles": [
            {"top_m": [0.05, 0.047, 0.12], "radius_m": 0.01},
            {"top_m": [0.05, -0.047, 0.12], "radius_m": 0.01},
        ],
    }
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


TCP = ["--tcp", "0", "0", "0.1", "1", "0", "0", "0"]


def test_reshaped_plan_reaches_and_writes_json_and_plot(tmp_path: Path) -> None:
    out, png = tmp_path / "plan.json", tmp_path / "plan.png"
    status = _run(
        [
            str(_scene(tmp_path)),
            *TCP,
            "--lookahead-m",
            "0.1",
            "--no-shape",
            "--gamma-min-m",
            "0.0875",
            "--json",
            str(out),
            "--plot",
            str(png),
        ]
    )
    assert status == 0
    doc = json.loads(out.read_text())
    assert doc["outcome"] == "reached"
    assert doc["plan_ms"] > 0
    assert doc["global_point_m"] is None
    assert doc["local_point_m"] == pytest.approx([0.1, 0.0, 0.1])
    assert doc["target_m"][:2] == pytest.approx([0.1, 0.0])
    assert doc["path_m"][-1] == pytest.approx(doc["target_m"])
    assert len(doc["poses"]) == 11  # the path is 10.01 cm long (5 mm up), poses ≤ 1 cm apart
    last = doc["poses"][-1]
    assert last["position_m"] == pytest.approx(doc["target_m"])
    assert len(last["orientation_wxyz"]) == 4
    assert doc["clearance_m"] >= 0.0
    assert png.stat().st_size > 30_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_unreshaped_plan_is_stuck_and_exits_1(tmp_path: Path) -> None:
    out, png = tmp_path / "plan.json", tmp_path / "plan.png"
    status = _run(
        [
            str(_scene(tmp_path)),
            *TCP,
            "--lookahead-m",
            "0.1",
            "--no-shape",
            "--no-reshape",
            "--json",
            str(out),
            "--plot",
            str(png),
        ]
    )
    assert status == 1
    doc = json.loads(out.read_text())
    assert doc["outcome"] == "no_progress"
    assert doc["stuck_at_m"][0] < 0.05
    assert png.exists()


def _four_clips(tmp_path: Path) -> Path:
    """The paper's hose through four clips in a row (Figure 5), no obstacle."""
    clip = {"heading_rad": 0.0, "radius_m": 0.015}
    data: dict[str, Any] = {
        "name": "four-clips",
        "cable": {
            "length_m": 0.73,
            "mass_kg": 0.018,
            "outer_diameter_m": 0.008,
            "inner_diameter_m": 0.006,
            "youngs_modulus_pa": 1e9,
        },
        "clips": [
            {**clip, "position_m": [0.30, 0.00, 0.10], "arc_to_next_m": 0.21},
            {**clip, "position_m": [0.50, 0.03, 0.10], "arc_to_next_m": 0.21},
            {**clip, "position_m": [0.70, 0.00, 0.10], "arc_to_next_m": 0.21},
            {**clip, "position_m": [0.90, 0.00, 0.10]},
        ],
    }
    path = tmp_path / "four.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


def test_plan_with_the_shape_estimate(tmp_path: Path) -> None:
    out = tmp_path / "plan.json"
    status = _run(
        [
            str(_four_clips(tmp_path)),
            "--clipped",
            "1,4",
            "--tcp",
            "0.35",
            "0",
            "0.1",
            "1",
            "0",
            "0",
            "0",
            "--tcp-arc",
            "0.05",
            "--lookahead-m",
            "0.06",
            "--w-local",
            "0",
            "--w-global",
            "1",
            "--json",
            str(out),
        ]
    )
    assert status == 0
    doc = json.loads(out.read_text())
    assert doc["shape_ms"] > 0
    o_g = doc["global_point_m"]
    assert o_g is not None
    assert o_g[0] == pytest.approx(0.41, abs=1e-6)  # Δχ ahead along x_E = +x
    assert doc["target_m"][:2] == pytest.approx(o_g[:2])


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--no-shape", "--falloff-m", "0.02"], "falloff"),
        (["--no-shape", "--w-local", "-1"], "overrides"),
        (["--clipped", "1,7"], "clipped"),
        ([], "--tcp-arc"),
        (["--no-shape", "--lookahead-m", "0"], "lookahead"),
    ],
)
def test_bad_input_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], extra: list[str], message: str
) -> None:
    argv = [str(_scene(tmp_path)), *TCP, "--lookahead-m", "0.1", "--clipped", "1,2", *extra]
    assert _run(argv) == 2
    assert message in capsys.readouterr().err


def test_missing_scene_exits_2(tmp_path: Path) -> None:
    assert _run([str(tmp_path / "nope.yaml"), *TCP, "--lookahead-m", "0.1", "--no-shape"]) == 2


def test_the_plot_draws_each_bodys_footprint_round_a_tall_post(tmp_path: Path) -> None:
    import matplotlib.pyplot as plt
    import numpy as np

    from services.commands.plan_plot import _draw_footprints
    from services.field_planner import Obstruction, plan_step
    from shared.gripper import GripperGeometry
    from shared.params import FieldParams

    gripper = GripperGeometry()
    tall = Obstruction(np.array([0.06, 0.025, 0.16]), 0.012)  # above the palm's bottom
    short = Obstruction(np.array([-0.06, 0.0, 0.10]), 0.015)  # a clip below it
    identity = np.array([1.0, 0.0, 0.0, 0.0])
    r = plan_step(
        np.array([0.0, 0.0, 0.1]), identity, 0.06, None, [tall, short], FieldParams(), gripper
    )
    fig, ax = plt.subplots()
    _draw_footprints(ax, r)
    radii = sorted(round(float(p.radius), 6) for p in ax.patches)  # type: ignore[attr-defined]
    plt.close(fig)
    fingers, palm = gripper.reach_m + 0.001, gripper.palm.reach_m + 0.001  # the field's margin
    expected = [fingers, palm, 0.012 + fingers, 0.015 + fingers, 0.012 + palm]
    assert radii == sorted(round(x, 6) for x in expected)  # pads, housing, wrist never widen


def test_plan_with_another_cells_gripper(tmp_path: Path) -> None:
    """The GoFa cell's palm starts 8.4 cm above the TCP: the obstacles (3 cm above it) stay
    below it and the reshaped plan reaches O_T as with the simulated gripper."""
    png = tmp_path / "plan.png"
    cell = Path(__file__).resolve().parents[3] / "deploy" / "cells" / "gofa.yaml"
    scene = str(_scene(tmp_path))
    args = [scene, *TCP, "--lookahead-m", "0.1", "--no-shape", "--gamma-min-m", "0.0875"]
    assert _run([*args, "--cell", str(cell), "--plot", str(png)]) == 0
    assert png.stat().st_size > 10_000
    assert _run([*args, "--cell", str(tmp_path / "missing.yaml")]) == 2
