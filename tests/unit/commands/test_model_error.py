"""`recording model-error`: each estimate against the simulated hose logged after it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from services.commands.model_error import model_errors
from services.recorder.drivers.mcap_file import McapSink
from shared import keys
from shared.codec import encode, encoding_for
from shared.messages import CableShape, Message, SimTruth
from shared.polyline import distances_to_polyline_m


def _shape(request_id: int, nodes: np.ndarray, held: bool) -> CableShape:
    return CableShape(
        request_id=request_id,
        nodes_m=nodes,
        clipped=(0, 2),
        clip_forces_n=np.zeros((2, 3)),
        clip_moments_nm=np.zeros((2, 3)),
        gripper_force_n=np.zeros(3) if held else None,
        max_bending_strain=0.0,
        solver="fast",
        iterations=1,
        residual_n=0.0,
        solve_ms=1.0,
    )


def _truth(centreline: np.ndarray) -> SimTruth:
    return SimTruth(
        sim_time_s=0.0,
        centreline_m=centreline,
        captured=(True, False, True),
        clip_forces_n=np.zeros((1, 3)),
    )


def _write(path: Path, messages: list[tuple[str, Message]]) -> None:
    sink = McapSink.create(path)
    for k, (key, msg) in enumerate(messages):
        sink.write(key, encode(msg), encoding_for(type(msg)), 1_000_000 * (k + 1))
    sink.close()


def test_each_estimate_is_measured_against_the_next_truth(tmp_path: Path) -> None:
    hose = np.stack([np.linspace(0.0, 0.5, 51), np.zeros(51), np.full(51, 0.1)], axis=1)
    nodes = np.stack([np.linspace(0.0, 0.5, 6), np.zeros(6), np.full(6, 0.1)], axis=1)
    off = nodes.copy()
    off[3, 1] = 0.007  # node 3 lies 7 mm beside the hose
    shape_key = keys.topic("shape.estimate").key("t")
    truth_key = keys.topic("sim.truth").key("t")
    moved = hose + np.array([0.0, 0.0, 0.002])  # the hose sags 2 mm before the second truth
    path = tmp_path / "r.mcap"
    _write(
        path,
        [
            (truth_key, _truth(hose)),  # before any estimate: unused
            (shape_key, _shape(1, nodes, held=False)),
            (truth_key, _truth(hose)),
            (shape_key, _shape(2, off, held=True)),
            (truth_key, _truth(moved)),
            (shape_key, _shape(3, nodes, held=True)),  # no truth after it: skipped
        ],
    )
    errors = list(model_errors(path))
    assert [e.request_id for e in errors] == [1, 2]
    assert errors[0].max_m == pytest.approx(0.0, abs=1e-12)
    assert not errors[0].gripper_holds
    assert errors[1].gripper_holds
    assert errors[1].worst_node == 3
    assert errors[1].max_m == pytest.approx(np.hypot(0.007, 0.002))


def test_distances_to_a_polyline_are_exact() -> None:
    line = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]])
    points = np.array([[0.5, 0.3, 0.0], [2.0, 0.5, 0.0], [-1.0, 0.0, 0.0], [0.5, 0.0, 0.4]])
    assert distances_to_polyline_m(line, points) == pytest.approx([0.3, 1.0, 1.0, 0.4])
