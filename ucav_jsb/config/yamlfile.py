"""Strict YAML reading for every input file: duplicate keys are problems, not silently dropped."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import yaml

from .problems import FILE_PATH, Problem, ScenarioError, _describe

class _StrictLoader(yaml.SafeLoader):
    """SafeLoader that notes duplicate keys: PyYAML silently keeps the last one, which would
    quietly drop, say, a whole ``damage:`` list written twice."""

    def __init__(self, stream: str) -> None:
        super().__init__(stream)
        self.duplicates: list[tuple[str, int]] = []

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict[Any, Any]:
        seen: set[tuple[str, str]] = set()
        for key_node, _ in node.value:
            # Scalar keys only, and not '<<' merges (overriding a merged key is the point).
            if isinstance(key_node, yaml.ScalarNode) and key_node.value != "<<":
                key = (key_node.tag, key_node.value)
                if key in seen:
                    self.duplicates.append((key_node.value, key_node.start_mark.line + 1))
                seen.add(key)
        return super().construct_mapping(node, deep)


def read_yaml(path: Path) -> tuple[Any, list[Problem]]:
    """The file's data and the duplicate-key problems; ScenarioError if unreadable."""

    def fail(message: str) -> ScenarioError:
        return ScenarioError([Problem(FILE_PATH, message)], path)

    if not path.exists():
        raise fail(f"no such file: {path}")
    if path.is_dir():
        raise fail(f"{path} is a directory, not a scenario file")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise fail("not a text file (not UTF-8)") from None
    except OSError as exc:
        raise fail(f"cannot read: {exc.strerror or exc}") from None

    loader = _StrictLoader(text)
    try:
        data = loader.get_single_data()
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        what = ": ".join(s for s in (exc.context, exc.problem) if s)
        raise fail(f"not valid YAML{where}: {what}") from None
    except yaml.YAMLError as exc:
        raise fail(f"not valid YAML: {exc}") from None
    finally:
        loader.dispose()

    if data is None:
        raise fail("the file is empty (expected a mapping of scenario keys)")
    if not isinstance(data, Mapping):
        raise fail(f"top level must be a mapping of scenario keys (got {_describe(data)})")
    dupes = [
        Problem(FILE_PATH, f"line {line}: duplicate key {key!r} (YAML would keep only the last)")
        for key, line in loader.duplicates
    ]
    return data, dupes

