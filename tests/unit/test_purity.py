"""Pure modules import only numpy, scipy, the standard library and pure shared modules."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

# Service modules that are shells, drivers or CLI glue; everything else there is pure.
SHELLS = {"app.py", "__main__.py", "settings.py"}
# The routing supervisor's shell is split along its seams: these modules do its I/O too.
SUPERVISOR_SHELL = {
    f"services/routing_supervisor/{name}.py"
    for name in (
        "inputs",
        "procedure/__init__",
        "procedure/actions",
        "procedure/loop",
        "procedure/recover",
        "requests",
        "robot_link",
        "skill",
        "summary",
        "transitions",
    )
}
# The robot gateway's shell: its decisions and its publications.
GATEWAY_SHELL = {f"services/robot_gateway/{name}.py" for name in ("gateway", "reports")}
IMPURE_PACKAGES = {"commands", "sim_cell", "drivers"}
PURE_SHARED = {
    "shared/abort_reasons.py",
    "shared/curve.py",
    "shared/footprint.py",
    "shared/ordering.py",
    "shared/polyline.py",
    "shared/rotations.py",
    "shared/route_phases.py",
    "shared/tactile_layout.py",
    "shared/errors.py",
}
# Pure modules of the CLI layer: they may combine the pure modules of several services.
PURE_COMMANDS = {
    "services/commands/scene_checks.py",
    "services/commands/soak_check.py",
    "services/commands/scene_draw.py",
    "services/commands/scene_generator.py",
    "services/commands/scene_shapes.py",
    "services/commands/video_timing.py",
    "services/commands/workspace_check.py",
}
ALLOWED_ROOTS = {"numpy", "scipy", "__future__", "shared", "services"}
FORBIDDEN_STDLIB = {"time", "logging", "asyncio", "socket", "threading", "subprocess", "random"}
ALLOWED_SHARED = {
    "shared.abort_reasons",
    "shared.arrays",
    "shared.curve",
    "shared.footprint",
    "shared.gripper",
    "shared.ordering",
    "shared.polyline",
    "shared.rotations",
    "shared.params",
    "shared.route_phases",
    "shared.tactile_layout",
    "shared.errors",
    "shared.messages.codes",  # enums only, standard library
    "shared.scene",
}


def _pure_modules() -> list[Path]:
    modules = [REPO / p for p in sorted(PURE_SHARED)]
    for path in sorted((REPO / "services").rglob("*.py")):
        rel = path.relative_to(REPO / "services").parts
        if len(rel) < 2 or path.name in SHELLS or set(rel[:-1]) & IMPURE_PACKAGES:
            continue
        if path.relative_to(REPO).as_posix() in SUPERVISOR_SHELL | GATEWAY_SHELL:
            continue
        modules.append(path)
    return modules


def _module_name(path: Path) -> str:
    return ".".join(path.relative_to(REPO).with_suffix("").parts)


def _imports(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module in ("shared", "services"):
                names |= {f"{node.module}.{a.name}" for a in node.names}
            else:
                names.add(node.module)
    return names


def _stdlib(name: str) -> bool:
    import sys

    return name.split(".", maxsplit=1)[0] in sys.stdlib_module_names


@pytest.mark.parametrize("path", _pure_modules(), ids=lambda p: str(p.relative_to(REPO)))
def test_pure_module_imports(path: Path) -> None:
    own_service = path.relative_to(REPO).parts[1] if path.parts[-3] != "shared" else None
    for name in _imports(path):
        root = name.split(".")[0]
        if _stdlib(name):
            assert root not in FORBIDDEN_STDLIB, f"{path.name} imports {name}"
            continue
        assert root in ALLOWED_ROOTS, f"{path.name} imports {name}"
        if root == "shared":
            assert name in ALLOWED_SHARED, f"{path.name} imports {name}"
        if root == "services":
            assert name.split(".")[1] == own_service, f"{path.name} imports another service"


PURE_NAMES = {_module_name(p) for p in _pure_modules()} | {
    _module_name(REPO / p) for p in PURE_COMMANDS
}


@pytest.mark.parametrize("path", sorted(PURE_COMMANDS))
def test_pure_command_module_imports(path: str) -> None:
    for name in _imports(REPO / path):
        root = name.split(".")[0]
        if _stdlib(name):
            assert root not in FORBIDDEN_STDLIB, f"{path} imports {name}"
            continue
        assert root in ALLOWED_ROOTS, f"{path} imports {name}"
        if root == "shared":
            assert name in ALLOWED_SHARED, f"{path} imports {name}"
        if root == "services":
            assert name in PURE_NAMES, f"{path} imports {name}, which is not pure"
