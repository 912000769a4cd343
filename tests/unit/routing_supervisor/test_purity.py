"""The supervisor's pure modules import only numpy, scipy, the stdlib and shared types."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

PURE = (
    "pose",
    "touch",
    "lookahead",
    "closing",
    "alignment",
    "progress",
    "clipping",
    "near_target",
    "machine",
    "retention",
    "waypoints",
    "route",
    "recovery",
)
PACKAGE = Path(__file__).resolve().parents[3] / "services" / "routing_supervisor"
ALLOWED_SHARED = {
    "shared.abort_reasons",
    "shared.arrays",
    "shared.curve",
    "shared.footprint",
    "shared.gripper",
    "shared.params",
    "shared.route_phases",  # pure: the phases of a route's executed path
    "shared.scene",
    "shared.tactile_layout",
    "shared.errors",
    "shared.messages.codes",  # enums only, standard library
}
FORBIDDEN_STDLIB = {"time", "logging", "asyncio", "random"}


def imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                raise AssertionError(f"{path.name}: relative import")
            if node.module == "shared":
                names.update(f"shared.{alias.name}" for alias in node.names)
            elif node.module is not None:
                names.add(node.module)
    return names


@pytest.mark.parametrize("module", PURE)
def test_pure_module_imports(module: str) -> None:
    for name in imported_modules(PACKAGE / f"{module}.py"):
        top = name.split(".")[0]
        if top in {"numpy", "scipy", "__future__"}:
            continue
        if top == "shared":
            assert name in ALLOWED_SHARED, f"{module} imports {name}"
        elif top == "services":
            assert name.removeprefix("services.routing_supervisor.") in PURE, (
                f"{module} imports {name}"
            )
        else:
            assert top in sys.stdlib_module_names, f"{module} imports {name}"
            assert top not in FORBIDDEN_STDLIB, f"{module} imports {name}"
