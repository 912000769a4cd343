"""The environment a graph gives every one of its services.

The graph's `environment`, CABLEROUTE_GRAPH_FILE (the graph file), CABLEROUTE_CELL_FILE
(its cell file), CABLEROUTE_SCENE_FILE (the scene, when there is one) and, when a service
has `settings`, CABLEROUTE_SETTINGS_FILE naming a settings file of one section per service.
The launcher adds the cell's name, the router's endpoint and the notify socket; each
service's own `environment` comes on top.
"""

from __future__ import annotations

import os
from pathlib import Path

import yaml

from shared.deployment.service_table import Graph
from shared.errors import ConfigError
from shared.settings import SETTINGS_FILE_ENV

GRAPH_FILE_ENV = "CABLEROUTE_GRAPH_FILE"
CELL_FILE_ENV = "CABLEROUTE_CELL_FILE"
SCENE_FILE_ENV = "CABLEROUTE_SCENE_FILE"
SETTINGS_FILE = "settings.yaml"


def settings_yaml(graph: Graph) -> str | None:
    """The settings file of the graph's `settings` (a section per service; None: none)."""
    sections = {s.name: s.settings for s in graph.services if s.settings}
    if not sections:
        return None
    return yaml.safe_dump(sections, sort_keys=False, allow_unicode=True)


def graph_environment(graph: Graph, folder: Path, scene_file: Path | None) -> dict[str, str]:
    """What every service of `graph` gets; the settings file, if any, is written in `folder`."""
    env = dict(graph.environment)
    if graph.source is not None:
        env[GRAPH_FILE_ENV] = str(graph.source)
    env[CELL_FILE_ENV] = str(graph.cell_file)
    if scene_file is not None:
        env[SCENE_FILE_ENV] = str(scene_file)
    text = settings_yaml(graph)
    if text is None:
        return env
    given = env.get(SETTINGS_FILE_ENV) or os.environ.get(SETTINGS_FILE_ENV)
    if given:
        raise ConfigError(
            f"{SETTINGS_FILE_ENV}={given} and the graph's settings: give the settings in one place"
        )
    path = folder / SETTINGS_FILE
    path.write_text(text, encoding="utf-8")
    env[SETTINGS_FILE_ENV] = str(path)
    return env
