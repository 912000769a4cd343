"""Services decide on codes, never on another service's words: no code in `services/` or
`shared/` tests the text of a `reason`, `detail` or `fault` (substring, prefix, equality
with a literal, splitting, regular expressions)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
TEXT = frozenset({"reason", "detail", "fault"})
STR_TESTS = frozenset(
    {
        "startswith",
        "endswith",
        "removeprefix",
        "removesuffix",
        "partition",
        "rpartition",
        "split",
        "rsplit",
        "find",
        "rfind",
        "index",
        "count",
        "casefold",
        "lower",
        "upper",
    }
)


def _is_text(node: ast.expr) -> bool:
    return isinstance(node, ast.Attribute) and node.attr in TEXT


def _is_literal(node: ast.expr) -> bool:
    return isinstance(node, ast.JoinedStr) or (
        isinstance(node, ast.Constant) and isinstance(node.value, str)
    )


def text_decisions(source: str) -> list[int]:
    """Lines of `source` that look into a reason's, detail's or fault's text."""
    lines: list[int] = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Compare):
            left = node.left
            for op, right in zip(node.ops, node.comparators, strict=True):
                substring = isinstance(op, ast.In | ast.NotIn) and _is_text(right)
                literal = isinstance(op, ast.Eq | ast.NotEq) and (
                    (_is_text(left) and _is_literal(right))
                    or (_is_text(right) and _is_literal(left))
                )
                if substring or literal:
                    lines.append(node.lineno)
                left = right
        elif isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            func = node.func
            if func.attr in STR_TESTS and _is_text(func.value):
                lines.append(node.lineno)
            module = func.value
            if isinstance(module, ast.Name) and module.id == "re" and any(map(_is_text, node.args)):
                lines.append(node.lineno)
    return lines


@pytest.mark.parametrize(
    "line",
    [
        'transient = any(w in abort.detail for w in ("stale", "deadman"))',
        'if "converge" not in exc.detail: pass',
        'stopped_by = out.reason.removeprefix("stop from ").partition(":")[0]',
        'ok = state.fault.startswith("command link lost")',
        'stuck = summary.reason == "planner stuck"',
        'hit = re.search("deadman", outcome.reason)',
    ],
)
def test_the_checker_sees_a_decision_on_text(line: str) -> None:
    assert text_decisions(line) == [1]


@pytest.mark.parametrize(
    "line",
    [
        'log.warning("stopped", extra={"reason": out.reason})',
        "detail = f'{out.reason} after {n} s'",
        "changed = state.fault != self.fault",
        "if out.reason: pass",
        "if sample.fault is None: pass",
    ],
)
def test_the_checker_lets_text_be_carried_and_shown(line: str) -> None:
    assert text_decisions(line) == []


def test_no_service_decides_on_another_services_text() -> None:
    found = {}
    for path in sorted([*(REPO / "services").rglob("*.py"), *(REPO / "shared").rglob("*.py")]):
        lines = text_decisions(path.read_text(encoding="utf-8"))
        if lines:
            found[path.relative_to(REPO).as_posix()] = lines
    assert found == {}
