"""Only the upward pull on an intermediate clip can take the cable out of it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from services.routing_supervisor.retention import pulled_out
from shared.scene import load_scene

SCENE = load_scene(Path(__file__).resolve().parents[3] / "deploy" / "scenarios" / "config-2.yaml")
RETENTION = SCENE.clips[1].retention_force_n


def test_a_span_squeezed_along_the_clip_and_pressed_down_keeps_the_cable() -> None:
    # Clip 2 pushing the cable back along its axis with 15 N (a buckled 17 cm span), and
    # holding up a little of its weight: nothing pulls the cable out of the channel.
    forces = np.array([[15.3, 4.3, 0.06], [-15.3, -4.3, 0.03], [-1.0, -0.2, 0.05]])
    assert pulled_out(SCENE, (0, 1, 3), forces) is None


def test_an_upward_pull_over_the_retention_force_is_reported_for_that_clip() -> None:
    forces = np.array(
        [[0.0, 0.0, 0.1], [0.0, 0.0, 0.1], [0.0, 0.0, -(RETENTION + 0.5)], [0, 0, 0.1]]
    )
    out = pulled_out(SCENE, (0, 1, 2, 3), forces)
    assert out is not None
    assert (out.clip_index, out.pull_n, out.retention_n) == (2, RETENTION + 0.5, RETENTION)


def test_the_end_clips_are_not_checked_and_the_forces_must_match_the_clips() -> None:
    pull = np.array([[0.0, 0.0, -50.0], [0.0, 0.0, -50.0]])  # both ends, hard up
    assert pulled_out(SCENE, (0, 3), pull) is None
    with pytest.raises(ValueError, match="2 clip forces for 3"):
        pulled_out(SCENE, (0, 1, 3), pull)
