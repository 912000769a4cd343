"""The scenes, cell files and graphs shipped inside the package, found from any directory.

They live in deploy/scenarios, deploy/cells and deploy/graphs in a checkout;
services/commands/{scenarios,cells,graphs} link there and are package data, so an editable
install and a wheel both have them beside this module (and a graph's ../cells/X.yaml
resolves in both).
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from shared.deployment.service_table import Graph, load_graph
from shared.errors import ConfigError

DEFAULT_GRAPH = "sim.yaml"  # the simulated cell
HARDWARE_SIM_GRAPH = "sim-devices.yaml"  # the hardware drivers on the simulated cell


def scenarios_dir() -> Path:
    """The folder of the shipped scenes (default.yaml, config-1.yaml ... config-3.yaml)."""
    folder = files("services.commands") / "scenarios"
    if not isinstance(folder, Path) or not folder.is_dir():
        raise ConfigError(f"the shipped scenes are missing from the installed package ({folder})")
    return folder


def scene_file(name: str) -> Path:
    """The shipped scene `name` (e.g. default.yaml)."""
    return scenarios_dir() / name


def cell_file(name: str = "sim.yaml") -> Path:
    """The shipped cell file `name` (default the simulated cell's)."""
    folder = files("services.commands") / "cells"
    if not isinstance(folder, Path) or not folder.is_dir():
        raise ConfigError(
            f"the shipped cell files are missing from the installed package ({folder})"
        )
    return folder / name


def graph_file(name: str = DEFAULT_GRAPH) -> Path:
    """The shipped graph file `name` (default the simulated cell's)."""
    folder = files("services.commands") / "graphs"
    if not isinstance(folder, Path) or not folder.is_dir():
        raise ConfigError(f"the shipped graphs are missing from the installed package ({folder})")
    return folder / name


def default_graph(name: str = DEFAULT_GRAPH) -> Graph:
    """The shipped graph `name`, read and checked."""
    return load_graph(graph_file(name))
