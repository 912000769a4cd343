"""The scenes and cell files shipped inside the package, found from any working directory.

They live in deploy/scenarios and deploy/cells in a checkout; services/commands/scenarios
and services/commands/cells link there and are package data, so an editable install and a
wheel both have them beside this module.
"""

from __future__ import annotations

from importlib.resources import files
from pathlib import Path

from shared.errors import ConfigError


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
