"""MkDocs build hook: pages that are generated from the code, written at build time.

A page holding ``<!-- generated: NAME -->`` gets that marker replaced by the generated
Markdown, so the settings reference comes from the pydantic models alone."""

from __future__ import annotations

import re

_MARKER = re.compile(r"<!-- generated: ([A-Za-z0-9_. -]+?) -->")


def _generated(name: str) -> str:
    from ucav_jsb.config.keyref import key_reference
    from ucav_jsb.config.scenario import scenario_json_schema
    from ucav_jsb.config.sweep import sweep_json_schema

    if name.startswith("model "):
        from ucav_jsb.config.keyref import model_table
        from ucav_jsb.config.scenario import scenario_json_schema
        _, model, path = name.split()
        return model_table(scenario_json_schema(), model, path,
                           link="../reference/scenario-keys.md")
    if name == "manifest-keys":
        from ucav_jsb.aircraft import OPTIONAL_KEY_FAULTS, OPTIONAL_PROPERTY_KEYS, PROPERTY_KEYS
        rows = [*((k, "required", v) for k, v in PROPERTY_KEYS.items()),
                *((k, f"optional ({', '.join(OPTIONAL_KEY_FAULTS.get(k, ()))} faults need it)",
                   v) for k, v in OPTIONAL_PROPERTY_KEYS.items())]
        return "\n".join(["| `properties` key | | the JSBSim property it names |",
                          "| --- | --- | --- |",
                          *(f"| `{k}` | {need} | {v} |" for k, need, v in rows)])
    if name == "columns":
        from ucav_jsb.results.columns import markdown_table
        return markdown_table()
    if name == "allocation-columns":
        from ucav_jsb.results.columns import allocation_markdown_table
        return allocation_markdown_table()
    if name == "fault-codes":
        from ucav_jsb.faults import DIAGNOSIS_KINDS, FAULT_KINDS
        return "\n".join(["| code | kind |", "| --- | --- |",
                          *(f"| {i} | `{k}` |" for i, k in enumerate(FAULT_KINDS)),
                          *(f"| {i} | `{k}` (detector only: floating or a loss of all of "
                            "it) |" for i, k in enumerate(DIAGNOSIS_KINDS)
                            if i >= len(FAULT_KINDS))])
    if name == "rig-wire":
        from ucav_jsb.sim import rig_protocol
        return rig_protocol.markdown_tables()
    if name == "scenario-keys":
        return key_reference(scenario_json_schema())
    if name == "sweep-keys":
        return key_reference(sweep_json_schema(), external={"Scenario": "scenario-keys.md"})
    raise ValueError(f"unknown generated block {name!r}")


def on_page_markdown(markdown: str, **kwargs) -> str:
    return _MARKER.sub(lambda m: _generated(m.group(1)), markdown)
