"""The shape estimator's modules import only numpy, scipy, the stdlib and shared types."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[3] / "services" / "shape_estimator"
PURE = (
    "errors",
    "model",
    "holds",
    "initial_guess",
    "euler",
    "banded",
    "newton",
    "newton_reference",
    "reactions",
    "estimate",
)
ALLOWED_SHARED = {
    "shared.arrays",
    "shared.curve",
    "shared.gripper",
    "shared.scene",
    "shared.params",
    "shared.errors",
}
FORBIDDEN_STDLIB = {"time", "logging", "asyncio", "random"}


def imported(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module is not None:
            names.add(node.module)
    return names


@pytest.mark.parametrize("module", PURE)
def test_pure_module_imports(module: str) -> None:
    for name in imported(PACKAGE / f"{module}.py"):
        top = name.split(".")[0]
        assert top not in FORBIDDEN_STDLIB, f"{module} imports {name}"
        assert top not in {"zenoh", "matplotlib"}, f"{module} imports {name}"
        if top == "shared":
            assert name in ALLOWED_SHARED, f"{module} imports {name}"
        if top == "services":
            assert name.startswith("services.shape_estimator."), f"{module} imports {name}"
