"""The JSON Schemas of every input file (scenario, sweep, actuators) describe every key: each
object lists its properties and allows no others, each leaf has a type and a description."""

from __future__ import annotations

from typing import Any

import pytest

from ucav_jsb.config.actuators import actuators_json_schema
from ucav_jsb.config.scenario import scenario_json_schema
from ucav_jsb.config.sweep import sweep_json_schema

_TYPED = ("type", "enum", "const")


def _resolve(node: dict[str, Any], root: dict[str, Any]) -> dict[str, Any]:
    while "$ref" in node:
        ref = node["$ref"]
        assert ref.startswith("#/$defs/"), ref
        node = root["$defs"][ref.removeprefix("#/$defs/")]
    return node


def _members(node: dict[str, Any]) -> list[dict[str, Any]]:
    return [*node.get("anyOf", ()), *node.get("oneOf", ())]


def _is_typed(node: dict[str, Any], root: dict[str, Any]) -> bool:
    node = _resolve(node, root)
    if any(k in node for k in _TYPED):
        return True
    members = _members(node)
    return bool(members) and all(_is_typed(m, root) for m in members)


def _walk(node: dict[str, Any], root: dict[str, Any], where: str, seen: set[int],
          bad: list[str]) -> None:
    node = _resolve(node, root)
    if id(node) in seen:
        return
    seen.add(id(node))
    for m in _members(node):
        _walk(m, root, where, seen, bad)
    if "items" in node:
        _walk(node["items"], root, f"{where}[]", seen, bad)
    if node.get("type") != "object":
        return
    if node.get("additionalProperties") is not False:
        bad.append(f"{where}: additionalProperties is not false")
    children = {**node.get("properties", {}), **node.get("patternProperties", {})}
    if not children:
        bad.append(f"{where}: an object without properties")
    for key, child in children.items():
        path = f"{where}.{key}" if where else key
        if "description" not in child:
            bad.append(f"{path}: no description")
        if not _is_typed(child, root):
            bad.append(f"{path}: no type")
        _walk(child, root, path, seen, bad)


SCHEMAS = {"scenario": scenario_json_schema, "sweep": sweep_json_schema,
           "actuators": actuators_json_schema}


@pytest.mark.parametrize("name", sorted(SCHEMAS))
def test_schema_types_and_describes_every_key(name: str) -> None:
    root = SCHEMAS[name]()
    bad: list[str] = []
    _walk(root, root, "", set(), bad)
    assert bad == []


def test_scenario_schema_types_the_sensor_and_detector_keys() -> None:
    root = scenario_json_schema()
    sensors = _resolve(root["properties"]["sensors"], root)
    current = _resolve(sensors["properties"]["current"], root)
    bits = current["properties"]["adc_bits"]
    assert (bits["type"], bits["minimum"], bits["maximum"], bits["default"]) == (
        "integer", 1, 31, 16)
    assert "[ohm]" in current["properties"]["sampling_resistor_ohm"]["description"]
    detector = _resolve(root["properties"]["detector"], root)
    window = detector["properties"]["window_s"]
    assert (window["minimum"], window["maximum"], window["default"]) == (0.01, 10.0, 0.4)
    assert detector["properties"]["method"]["enum"] == ["paper", "robust", "motion", "fused",
                                                         "none"]


def test_walker_finds_a_free_object() -> None:
    root = {"type": "object", "properties": {"x": {"type": "object", "description": "free"}},
            "additionalProperties": False}
    bad: list[str] = []
    _walk(root, root, "", set(), bad)
    assert bad == ["x: additionalProperties is not false", "x: an object without properties"]
