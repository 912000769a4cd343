"""The import graph's layers: services never import another service's internals, and only
the CLI, the router service and the recorder (which records the graph file it runs in)
import the deployment package."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
DEPLOYMENT_USERS = {"commands", "router", "recorder"}
# The simulated devices speak the hardware drivers' protocols: they reuse the gateways'
# protocol codecs (EGM, RWS, the pads' UDP frames) rather than a second copy.
SHARED_DRIVER_CODE = {("sim_devices", "robot_gateway"), ("sim_devices", "tactile_gateway")}


def _imports(path: Path) -> set[str]:
    names: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def _service_modules() -> list[Path]:
    return sorted(p for p in (REPO / "services").rglob("*.py") if len(p.parts) > 1)


@pytest.mark.parametrize("path", _service_modules(), ids=lambda p: str(p.relative_to(REPO)))
def test_a_service_imports_no_other_service(path: Path) -> None:
    rel = path.relative_to(REPO / "services").parts
    if len(rel) < 2 or rel[0] == "commands":  # the CLI drives every service
        return
    own = rel[0]
    for name in _imports(path):
        parts = name.split(".")
        if parts[0] == "services" and len(parts) > 1 and parts[1] != own:
            assert (own, parts[1]) in SHARED_DRIVER_CODE, f"{path.name} imports {name}"


@pytest.mark.parametrize("path", _service_modules(), ids=lambda p: str(p.relative_to(REPO)))
def test_only_the_cli_and_the_router_import_deployment(path: Path) -> None:
    rel = path.relative_to(REPO / "services").parts
    if rel[0] in DEPLOYMENT_USERS or len(rel) < 2:
        return
    for name in _imports(path):
        assert not name.startswith("shared.deployment"), f"{path} imports {name}"


def test_shared_below_deployment_never_imports_it_or_a_service() -> None:
    for path in sorted((REPO / "shared").rglob("*.py")):
        if "deployment" in path.relative_to(REPO / "shared").parts or "testing" in path.parts:
            continue
        for name in _imports(path):
            assert not name.startswith("shared.deployment"), f"{path} imports {name}"
            assert not name.startswith("services"), f"{path} imports {name}"
