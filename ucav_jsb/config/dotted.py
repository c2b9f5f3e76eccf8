"""Dotted key paths into a scenario's plain-dict form (sweeps: "damage[0].failure_rate")."""

from __future__ import annotations

import re
from collections.abc import Mapping
from typing import Any

from .problems import Problem, ScenarioError, format_path

_DOTTED_TOKEN = re.compile(r"(?:^|\.)([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]")


def parse_dotted(path: str) -> list[str | int]:
    """``'damage[0].failure_rate'`` -> ``['damage', 0, 'failure_rate']``; ValueError if
    malformed."""
    parts: list[str | int] = []
    pos = 0
    while pos < len(path):
        m = _DOTTED_TOKEN.match(path, pos)
        if m is None or (m.group(1) is not None and pos > 0 and path[pos] != "."):
            raise ValueError(f"malformed key path {path!r} (expected e.g. damage[0].failure_rate)")
        parts.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
        pos = m.end()
    if not parts or not isinstance(parts[0], str):
        raise ValueError(f"malformed key path {path!r} (expected e.g. damage[0].failure_rate)")
    return parts


def _descend(container: Any, key: str | int, path: str, create: bool) -> Any:
    where = format_path([key]) if isinstance(key, int) else key
    if isinstance(key, int):
        if not isinstance(container, list):
            raise ScenarioError([Problem(path, f"{where}: not a list here")])
        if not 0 <= key < len(container):
            raise ScenarioError(
                [Problem(path, f"index {key} out of range (the list has {len(container)} entries)")]
            )
        return container[key]
    if not isinstance(container, dict):
        raise ScenarioError([Problem(path, f"cannot set {key!r}: its parent is not a mapping")])
    if key not in container:
        if not create:
            raise ScenarioError([Problem(path, f"no key {key!r}")])
        container[key] = {}
    return container[key]


def get_dotted(d: Mapping[str, Any], path: str) -> Any:
    """The value at a key path in a scenario dict; ScenarioError if it is not there."""
    try:
        parts = parse_dotted(path)
    except ValueError as exc:
        raise ScenarioError([Problem(path, str(exc))]) from None
    node: Any = d
    for key in parts:
        node = _descend(node, key, path, create=False)
    return node


def set_dotted(d: dict[str, Any], path: str, value: Any) -> None:
    """Set the value at a key path in a scenario dict, in place (copy first to keep a base:
    ``Scenario.to_dict()`` returns a fresh dict each call). Missing mappings on the way are
    created (``output.rate_hz`` with no ``output``); list indices must exist. Re-validate the
    result with ``scenario_from_dict``. ScenarioError if the path cannot be followed."""
    try:
        parts = parse_dotted(path)
    except ValueError as exc:
        raise ScenarioError([Problem(path, str(exc))]) from None
    node: Any = d
    for key in parts[:-1]:
        node = _descend(node, key, path, create=True)
    last = parts[-1]
    if isinstance(last, int):
        _descend(node, last, path, create=False)  # checks list and range
        node[last] = value
    elif isinstance(node, dict):
        node[last] = value
    else:
        raise ScenarioError([Problem(path, f"cannot set {last!r}: its parent is not a mapping")])
