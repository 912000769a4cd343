"""YAML as the project reads it: safe types only, and a mapping key given twice is an error.

`yaml.safe_load` keeps the last of two equal keys without a word, so a scene, cell or
settings file edited by hand could silently lose a value. `load_yaml` refuses it, naming the
key and both lines; `describe` turns any YAML error into one line with its line and column.
Merge keys (`<<: *base`) may still be overridden by the mapping's own keys.
"""

from __future__ import annotations

from collections.abc import Hashable
from typing import Any

import yaml
from yaml.constructor import ConstructorError
from yaml.nodes import MappingNode

MERGE_TAG = "tag:yaml.org,2002:merge"


class StrictLoader(yaml.SafeLoader):
    """SafeLoader that raises ConstructorError on a key repeated within one mapping."""

    def construct_mapping(self, node: MappingNode, deep: bool = False) -> dict[Hashable, Any]:
        """The mapping of `node`, once every one of its own keys is known to be unique."""
        first_line: dict[Hashable, int] = {}
        for key_node, _ in node.value:
            if key_node.tag == MERGE_TAG:
                continue
            key = self.construct_object(key_node, deep=True)
            if not isinstance(key, Hashable):
                continue  # SafeLoader itself reports an unhashable key
            line = key_node.start_mark.line + 1
            if key in first_line:
                raise ConstructorError(
                    None,
                    None,
                    f"duplicate key {key!r}",
                    key_node.start_mark,
                    f"first given on line {first_line[key]}",
                )
            first_line[key] = line
        return super().construct_mapping(node, deep=deep)


def load_yaml(text: str) -> Any:
    """Parse one YAML document with StrictLoader; yaml.YAMLError when it is not valid."""
    return yaml.load(text, Loader=StrictLoader)


def describe(exc: yaml.YAMLError) -> str:
    """One line: what is wrong, and where (1-based line and column) when YAML knows."""
    if isinstance(exc, yaml.MarkedYAMLError) and exc.problem:
        mark = exc.problem_mark
        where = "" if mark is None else f" on line {mark.line + 1}, column {mark.column + 1}"
        note = f" ({exc.note})" if exc.note else ""
        return f"{exc.problem}{where}{note}"
    return " ".join(str(exc).split())
