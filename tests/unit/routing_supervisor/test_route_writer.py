"""The route's bookkeeping has one writer: no module of the supervisor outside the
`procedure` package assigns to, or mutates in place, an attribute named like a field of
`Route`."""

from __future__ import annotations

import ast
import dataclasses
from pathlib import Path

from services.routing_supervisor.route import Route

PACKAGE = Path(__file__).resolve().parents[3] / "services" / "routing_supervisor"
WRITER = PACKAGE / "procedure"
FIELDS = frozenset(f.name for f in dataclasses.fields(Route))
MUTATORS = frozenset(
    {"append", "extend", "insert", "pop", "remove", "clear", "sort", "reverse", "__setitem__"}
)


def _field_of(target: ast.expr) -> list[str]:
    """The Route-like fields an assignment target writes (`x.f`, `x.f[i]`, `a, x.f`)."""
    if isinstance(target, ast.Subscript):
        return _field_of(target.value)
    if isinstance(target, ast.Tuple | ast.List | ast.Starred):
        elts = [target.value] if isinstance(target, ast.Starred) else target.elts
        return [name for e in elts for name in _field_of(e)]
    if isinstance(target, ast.Attribute) and target.attr in FIELDS:
        return [target.attr]
    return []


def route_writes(source: str) -> list[tuple[int, str]]:
    """(line, field) of every write to a Route-like attribute in `source`."""
    found: list[tuple[int, str]] = []
    for node in ast.walk(ast.parse(source)):
        targets: list[ast.expr] = []
        if isinstance(node, ast.Assign | ast.Delete):
            targets = list(node.targets)
        elif isinstance(node, ast.AugAssign | ast.AnnAssign):
            targets = [node.target]
        elif isinstance(node, ast.Call):
            func = node.func
            if (
                isinstance(func, ast.Attribute)
                and func.attr in MUTATORS
                and isinstance(func.value, ast.Attribute)
                and func.value.attr in FIELDS
            ):
                found.append((node.lineno, func.value.attr))
            if isinstance(func, ast.Name) and func.id == "setattr" and len(node.args) >= 2:
                name = node.args[1]
                if isinstance(name, ast.Constant) and name.value in FIELDS:
                    found.append((node.lineno, str(name.value)))
        if targets:
            line = targets[0].lineno
            found += [(line, name) for t in targets for name in _field_of(t)]
    return found


def test_the_checker_sees_every_kind_of_write() -> None:
    source = (
        "r.sbar_m += 1.0\n"
        "self.route.next_clip = 3\n"
        "r.clipped.append(2)\n"
        "r.planned[0] = x\n"
        "a, r.step = 1, 2\n"
        "setattr(r, 'near_solid', True)\n"
        "r.unrelated = 1\n"
        "sbar_m = 2.0\n"
    )
    assert sorted(name for _, name in route_writes(source)) == [
        "clipped",
        "near_solid",
        "next_clip",
        "planned",
        "sbar_m",
        "step",
    ]


def test_the_procedure_writes_the_route() -> None:
    written = {
        name
        for path in WRITER.glob("*.py")
        for _, name in route_writes(path.read_text(encoding="utf-8"))
    }
    assert {"sbar_m", "next_clip", "clipped", "step", "opening_d_m", "near_solid"} <= written


def test_no_other_module_writes_the_route() -> None:
    writes = {
        str(path.relative_to(PACKAGE)): route_writes(path.read_text(encoding="utf-8"))
        for path in sorted(PACKAGE.rglob("*.py"))
        if WRITER not in path.parents
    }
    assert {name: w for name, w in writes.items() if w} == {}
