"""The shipped Foxglove layout shows every channel the views draw, and nothing else."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from services.commands.live_view import LAYOUT
from services.viewer.drivers.foxglove_sink import CHANNELS

REPO = Path(__file__).resolve().parents[3]


def _leaves(node: Any) -> set[str]:
    if isinstance(node, str):
        return {node}
    return _leaves(node["first"]) | _leaves(node["second"])


def _panels(layout: dict[str, Any], kind: str) -> list[dict[str, Any]]:
    return [c for name, c in layout["configById"].items() if name.split("!")[0] == kind]


def test_the_layout_shows_every_channel_in_its_panel() -> None:
    layout = json.loads((REPO / LAYOUT).read_text(encoding="utf-8"))
    assert _leaves(layout["layout"]) == set(layout["configById"])
    by_schema: dict[str, set[str]] = {}
    for c in CHANNELS:
        by_schema.setdefault(c.schema, set()).add(c.topic)
    (three_d,) = _panels(layout, "3D")
    assert set(three_d["topics"]) == by_schema["foxglove.SceneUpdate"]
    assert three_d["followTf"] == "world"
    (image,) = _panels(layout, "Image")
    assert {image["imageMode"]["imageTopic"]} == by_schema["foxglove.RawImage"]
    (log,) = _panels(layout, "Log")
    assert {log["topicToRender"]} == by_schema["foxglove.Log"]
    assert by_schema["foxglove.FrameTransform"] == {"/tf"}  # the 3D panel reads transforms
