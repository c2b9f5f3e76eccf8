"""Scenario schema, loading, every-problem validation, and the setpoint profiles."""

from __future__ import annotations

import copy
import math
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pydantic
import pytest
from ucav_surfaces import UCAV_DIR
import yaml

from ucav_jsb.sim import profiles
from ucav_jsb.config.dotted import get_dotted, parse_dotted, set_dotted
from ucav_jsb.config.problems import FILE_PATH, Problem, ScenarioError
from ucav_jsb.detector import DetectorConfig
from ucav_jsb.config.scenario import (
    Scenario,
    load_scenario,
    resolve_aircraft_dir,
    scenario_from_dict,
    scenario_json_schema,
    validate_file,
)

DATA = Path(__file__).parent / "data" / "scenarios"


def value(profile, t: float) -> float:
    """A profile at one time (profiles are vectorised: the lockstep evaluates whole runs)."""
    return float(profile.values(np.array([t]))[0])


# --------------------------------------------------------------------------------------------
# Profiles against analytic values
# --------------------------------------------------------------------------------------------


def test_constant() -> None:
    p = profiles.Constant(2.5)
    assert value(p, 0.0) == value(p, 1e6) == 2.5
    assert p.bounds() == (2.5, 2.5)


def test_step_switches_at_at_s_inclusive() -> None:
    p = profiles.Step(5.0, at_s=2.0, initial=1.0)
    assert value(p, 1.999) == 1.0
    assert value(p, 2.0) == 5.0  # edges belong to the later segment
    assert value(p, 10.0) == 5.0
    assert p.bounds() == (1.0, 5.0)
    assert value(profiles.Step(3.0, at_s=1.0), 0.0) == 0.0  # initial defaults to 0


def test_square_half_periods_and_offset() -> None:
    p = profiles.Square(amplitude=3.0, period_s=10.0, offset=1.0, start_s=2.0)
    assert value(p, 0.0) == 1.0  # offset before start
    assert value(p, 2.0) == 4.0  # +A at the start
    assert value(p, 6.9) == 4.0
    assert value(p, 7.0) == -2.0  # -A from the half period
    assert value(p, 11.9) == -2.0
    assert value(p, 12.0) == 4.0  # next period
    assert value(p, 2.0 + 10.0 * 37 + 2.5) == 4.0  # many periods later, no drift
    assert p.bounds() == (-2.0, 4.0)


def test_sine_matches_formula() -> None:
    a, period, off, start = 10.0, 4.0, 1.0, 2.0
    p = profiles.Sine(a, period, off, start)
    assert value(p, 1.0) == off
    assert value(p, start) == pytest.approx(off)  # continuous at the start
    assert value(p, start + period / 4) == pytest.approx(off + a)
    assert value(p, start + 3 * period / 4) == pytest.approx(off - a)
    for t in (2.3, 5.7, 13.1):
        assert value(p, t) == pytest.approx(off + a * math.sin(2 * math.pi * (t - start) / period))


def test_doublet() -> None:
    p = profiles.Doublet(amplitude=2.0, at_s=1.0, width_s=0.5, offset=0.5)
    assert [value(p, t) for t in (0.9, 1.0, 1.49, 1.5, 1.99, 2.0, 5.0)] == [
        0.5,
        2.5,
        2.5,
        -1.5,
        -1.5,
        0.5,
        0.5,
    ]
    assert p.bounds() == (-1.5, 2.5)


ALL_PROFILES = [
    profiles.Constant(1.0),
    profiles.Step(2.0, 1.0, -1.0),
    profiles.Square(3.0, 2.0, 0.5, 1.0),
    profiles.Sine(10.0, 4.0, 1.0, 2.0),
    profiles.Doublet(2.0, 1.0, 0.5, 0.1),
]


@pytest.mark.parametrize("p", ALL_PROFILES, ids=lambda p: type(p).__name__)
def test_values_is_the_vectorised_value(p: profiles.Profile) -> None:
    t = np.linspace(0.0, 12.0, 1201)
    np.testing.assert_allclose(p.values(t), [value(p, float(x)) for x in t], atol=1e-12)
    lo, hi = p.bounds()
    assert lo - 1e-12 <= p.values(t).min() and p.values(t).max() <= hi + 1e-12


# --------------------------------------------------------------------------------------------
# Helpers: a dummy aircraft and scenario files in tmp_path
# --------------------------------------------------------------------------------------------


@pytest.fixture()
def aircraft_dir(tmp_path: Path) -> Path:
    # A dummy XML and the ucav's surface manifest are enough: validation checks the folder
    # layout and the surface names, not the model.
    d = tmp_path / "ucav_test"
    d.mkdir()
    (d / "ucav_test.xml").write_text("<fdm_config/>\n")
    shutil.copy2(UCAV_DIR / "surfaces.yaml", d / "surfaces.yaml")
    return d


@pytest.fixture()
def base(aircraft_dir: Path) -> dict[str, Any]:
    """The paper example, flying the dummy aircraft (by path relative to the scenario)."""
    d = yaml.safe_load((DATA / "paper_fig7.yaml").read_text())
    d["aircraft"] = aircraft_dir.name  # relative to tmp_path, where scenarios are written
    return d


def write(tmp_path: Path, data: Any, name: str = "scenario.yaml") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


def problems_of(tmp_path: Path, data: Any) -> list[Problem]:
    return validate_file(write(tmp_path, data))


def paths(problems: list[Problem]) -> list[str]:
    return [p.path for p in problems]


# --------------------------------------------------------------------------------------------
# Valid scenarios
# --------------------------------------------------------------------------------------------


def test_paper_example_loads(tmp_path: Path, base: dict[str, Any], aircraft_dir: Path) -> None:
    s = load_scenario(write(tmp_path, base, "fig7.yaml"))
    assert s.name == "paper-fig7"
    assert s.aircraft_dir == aircraft_dir.resolve()
    assert s.source_path == tmp_path / "fig7.yaml"
    assert s.base_dir == tmp_path.resolve()
    assert (s.n_steps, s.output_stride, s.output_rate_hz) == (40000, 5, 200.0)
    assert [(e.at_s, e.surface, e.failure_rate) for e in s.damage_schedule()] == [
        (7.0, "elevator_left", 0.2),
        (24.0, "elevator_left", 0.7),
    ]
    cmd = s.command_profiles()
    assert cmd["pitch_deg"] == profiles.Constant(2.0)
    assert cmd["roll_deg"] == profiles.Sine(10.0, 4.0, 0.0, 2.0)
    assert cmd["heading_deg"] == profiles.Square(3.0, 10.0)
    assert cmd["airspeed_mps"] == profiles.Constant(180.0)  # speed hold at the initial speed
    assert s.seed == 1


def test_minimal_file_takes_defaults(tmp_path: Path, aircraft_dir: Path) -> None:
    text = (DATA / "minimal.yaml").read_text().replace("aircraft: ucav", "aircraft: ucav_test")
    s = load_scenario(write(tmp_path, text, "minimal.yaml"))
    assert s.name == "minimal"  # the file's stem
    assert s.dt_s == 0.001 and s.turbulence == "none" and s.damage == ()
    assert s.detector == DetectorConfig()
    assert s.seed == 0
    assert s.output.rate_hz is None and s.output_rate_hz == 200.0
    assert s.initial.heading_deg == 0.0
    cmd = s.command_profiles()
    assert cmd["pitch_deg"] is None  # hold the trimmed pitch
    assert cmd["roll_deg"] == profiles.Constant(0.0)
    assert cmd["heading_deg"] == profiles.Constant(0.0)
    assert cmd["airspeed_mps"] == profiles.Constant(180.0)


def test_default_output_rate_divides_odd_step(tmp_path: Path, base: dict[str, Any]) -> None:
    base.update(dt_s=0.003, duration_s=30.0)
    del base["output"]
    s = load_scenario(write(tmp_path, base))
    assert s.output_stride == 2  # 333.3 Hz step rate -> 166.7 Hz, the fastest <= 200 that fits


def test_profile_given_as_number_string_and_kinds(tmp_path: Path, base: dict[str, Any]) -> None:
    # PyYAML reads 1e-3 (no dot) as a string; it is still the number the user meant.
    text = yaml.safe_dump(base, sort_keys=False).replace("pitch_deg: 2.0", "pitch_deg: 1e-1")
    base_cmds = {
        "roll_deg": {"kind": "doublet", "amplitude": 5.0, "at_s": 1.0, "width_s": 0.5},
        "airspeed_mps": {"kind": "step", "value": 190.0, "at_s": 5.0, "initial": 180.0},
    }
    data = yaml.safe_load(text)
    data["commands"].update(base_cmds)
    data["commands"]["heading_deg"] = {"kind": "constant", "value": 10.0}
    s = load_scenario(write(tmp_path, data))
    cmd = s.command_profiles()
    assert cmd["pitch_deg"] == profiles.Constant(0.1)
    assert cmd["roll_deg"] == profiles.Doublet(5.0, 1.0, 0.5)
    assert cmd["airspeed_mps"] == profiles.Step(190.0, 5.0, 180.0)
    assert cmd["heading_deg"] == profiles.Constant(10.0)


def test_aircraft_relative_to_the_scenario_not_cwd(
    tmp_path: Path, base: dict[str, Any], monkeypatch: pytest.MonkeyPatch
) -> None:
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    base["aircraft"] = "./ucav_test"
    assert load_scenario(write(tmp_path, base)).aircraft_dir == (tmp_path / "ucav_test").resolve()


def test_aircraft_by_name_from_the_aircraft_root(
    tmp_path: Path, aircraft_dir: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import ucav_jsb.aircraft

    monkeypatch.setattr(ucav_jsb.aircraft, "aircraft_root", lambda: tmp_path)
    assert resolve_aircraft_dir("ucav_test", tmp_path / "nowhere") == aircraft_dir.resolve()
    with pytest.raises(FileNotFoundError, match="did you mean 'ucav_test'"):
        resolve_aircraft_dir("ucav_tset", tmp_path / "nowhere")


def test_round_trip_through_to_dict(tmp_path: Path, base: dict[str, Any]) -> None:
    s = load_scenario(write(tmp_path, base))
    d = s.to_dict()
    again = scenario_from_dict(d, s.base_dir, "ignored")
    assert again.model_dump() == s.model_dump()
    assert again.to_dict() == d
    assert again.aircraft_dir == s.aircraft_dir


def test_scenario_is_frozen(tmp_path: Path, base: dict[str, Any]) -> None:
    s = load_scenario(write(tmp_path, base))
    with pytest.raises(pydantic.ValidationError, match="frozen"):
        s.duration_s = 1.0  # type: ignore[misc]


# --------------------------------------------------------------------------------------------
# Bad input: each class names its key path
# --------------------------------------------------------------------------------------------

BAD_VALUES = [
    # (dotted key to set, value, expected problem path, expected words in the message)
    ("initial.altitud_m", 3000.0, "initial.altitud_m", "did you mean 'altitude_m'"),
    ("turbulance", "light", "turbulance", "did you mean 'turbulence'"),
    ("initial.altitude_m", 50.0, "initial.altitude_m", "between 100 and 15000"),
    ("initial.airspeed_mps", 400, "initial.airspeed_mps", "(got 400)"),
    ("duration_s", 0.0, "duration_s", "> 0"),
    ("duration_s", 40.0005, "duration_s", "whole number of dt_s steps"),
    ("dt_s", 0.1, "dt_s", "between 0.0001 and 0.01"),
    ("damage[1].failure_rate", 1.3, "damage[1].failure_rate", "must be between 0 and 1 (got 1.3)"),
    ("damage[0].surface", "elevator_lft", "damage[0].surface", "did you mean 'elevator_left'"),
    ("damage[1].at_s", 40.0, "damage[1].at_s", "inside the run"),
    ("damage[0].at_s", -1.0, "damage[0].at_s", ">= 0"),
    ("damage[0].failure_rate", True, "damage[0].failure_rate", "must be a number"),
    ("commands.roll_deg.kind", "sin", "commands.roll_deg.kind", "did you mean 'sine'"),
    ("commands.roll_deg.amplitud", 1.0, "commands.roll_deg.amplitud", "did you mean 'amplitude'"),
    ("commands.roll_deg.period_s", 0.0, "commands.roll_deg.period_s", "> 0"),
    ("commands.roll_deg.amplitude", float("nan"), "commands.roll_deg.amplitude", "finite"),
    ("commands.roll_deg.offset", 55.0, "commands.roll_deg", "-60 and 60"),
    (
        "commands.heading_deg",
        {"kind": "square", "amplitude": 3.0},
        "commands.heading_deg.period_s",
        "required for a 'square' profile",
    ),
    ("commands.heading_deg", {"amplitude": 3.0}, "commands.heading_deg.kind", "required"),
    ("commands.pitch_deg", 45.0, "commands.pitch_deg", "-30 and 30"),
    ("commands.pitch_deg", "up", "commands.pitch_deg", "number or a profile mapping"),
    ("commands.yaw_deg", 1.0, "commands.yaw_deg", "unknown key"),
    ("output.rate_hz", 300, "output.rate_hz", "must divide the step rate"),
    ("output.rate_hz", 2000, "output.rate_hz", "at most the step rate"),
    ("turbulence", "lite", "turbulence", "did you mean 'light'"),
    ("detector", [1], "detector", "must be a mapping"),
    ("detector.probe", {"when": "sometimes"}, "detector.probe.when",
     "one of: light_load, always"),
    ("detector.probe", {"surfaces": ["rudderr"]}, "detector.probe.surfaces[0]",
     "did you mean 'rudder'"),
    ("initial", None, "initial", "must be a mapping"),
    ("aircraft", "./no_such_aircraft", "aircraft", "no aircraft folder"),
    ("sensors.seed", -1, "sensors.seed", "non-negative"),
    ("sensors.sample_period_s", 0.0025, "sensors.sample_period_s", "whole number"),
    ("name", "a/b", "name", "without '/'"),
]


@pytest.mark.parametrize(
    ("key", "value", "path", "words"), BAD_VALUES, ids=[b[0] for b in BAD_VALUES]
)
def test_bad_value_names_its_path(
    tmp_path: Path, base: dict[str, Any], key: str, value: Any, path: str, words: str
) -> None:
    set_dotted(base, key, value)
    problems = problems_of(tmp_path, base)
    assert path in paths(problems), problems
    message = next(p.message for p in problems if p.path == path)
    assert words in message
    # Plain words only: no pydantic codes or documentation links.
    assert "type=" not in message and "http" not in message


def test_missing_required_keys(tmp_path: Path, base: dict[str, Any]) -> None:
    del base["duration_s"], base["initial"]["airspeed_mps"]
    assert {"duration_s", "initial.airspeed_mps"} <= set(paths(problems_of(tmp_path, base)))


def test_aircraft_folder_without_its_xml(tmp_path: Path, base: dict[str, Any]) -> None:
    (tmp_path / "empty_ac").mkdir()
    base["aircraft"] = "./empty_ac"
    [problem] = problems_of(tmp_path, base)
    assert problem.path == "aircraft" and "empty_ac.xml" in problem.message


def test_unknown_aircraft_name(
    tmp_path: Path, base: dict[str, Any], monkeypatch: pytest.MonkeyPatch
) -> None:
    import ucav_jsb.aircraft

    monkeypatch.setattr(ucav_jsb.aircraft, "aircraft_root", lambda: tmp_path / "root")
    base["aircraft"] = "no_such_plane"
    [problem] = problems_of(tmp_path, base)
    assert problem.path == "aircraft" and "no_such_plane" in problem.message


def test_sensor_block_checked_by_the_sensor_config(
    tmp_path: Path, base: dict[str, Any]
) -> None:
    base["sensors"] = {"seed": 1.5}
    assert paths(problems_of(tmp_path, base)) == ["sensors.seed"]
    base["sensors"] = {"seed": 1, "anything": {"goes": True}}
    assert problems_of(tmp_path, base) != []


def test_bad_keys_inside_sensors_and_detector_name_their_full_path(
    tmp_path: Path, base: dict[str, Any]
) -> None:
    base["sensors"] = {"seed": 1, "current": {"adc_bits": 40, "noise_v_rms": "1e-3"},
                       "air_data": {"alpha_nois_deg": 0.1}, "sample_period_s": -1.0}
    base["detector"] = {"metod": "paper", "window_s": 20.0, "filter_order": 3,
                        "model_error": {"hinge_scale": 0.1}}
    problems = {p.path: p.message for p in problems_of(tmp_path, base)}
    assert problems == {
        "sensors.current.adc_bits": "must be between 1 and 31 (got 40)",
        "sensors.current.noise_v_rms":
            "must be a number (got '1e-3'; in YAML write exponents with a dot, e.g. 1.0e-3)",
        "sensors.air_data.alpha_nois_deg": "unknown key; did you mean 'alpha_noise_deg'?",
        "sensors.sample_period_s": "must be > 0 s (got -1)",
        "detector.metod": "unknown key; did you mean 'method'?",
        "detector.window_s": "must be between 0.01 and 10 s (got 20)",
        "detector.filter_order": "must be one of: 2, 4 (got 3)",
        "detector.model_error.hinge_scale": "must be between 0.2 and 5 (got 0.1)",
    }


def test_sensors_and_detector_blocks_are_typed_with_defaults(
    tmp_path: Path, base: dict[str, Any]
) -> None:
    from ucav_jsb.config.sensors import SensorConfig

    base["sensors"] = {"seed": 7, "current": {"noise_v_rms": 0.002}}
    base["detector"] = {"window_s": 0.3}
    s = load_scenario(write(tmp_path, base))
    assert s.seed == 7 and s.sensors.current.noise_v_rms == 0.002
    assert s.sensors.position == SensorConfig().position
    assert s.detector.window_s == 0.3 and s.detector == DetectorConfig(window_s=0.3)
    again = scenario_from_dict(s.to_dict(), s.base_dir)
    assert again.sensors == s.sensors and again.detector == s.detector


def test_duplicate_damage_events_are_ambiguous(tmp_path: Path, base: dict[str, Any]) -> None:
    base["damage"].append(dict(base["damage"][0], failure_rate=0.5))
    assert paths(problems_of(tmp_path, base)) == ["damage[2]"]


# --------------------------------------------------------------------------------------------
# The file as a whole
# --------------------------------------------------------------------------------------------


def test_missing_file(tmp_path: Path) -> None:
    [problem] = validate_file(tmp_path / "nope.yaml")
    assert problem.path == FILE_PATH and "no such file" in problem.message


def test_not_yaml_reports_the_line(tmp_path: Path) -> None:
    [problem] = problems_of(tmp_path, "aircraft: ucav\nduration_s: [1, 2\ninitial: {}\n")
    assert problem.path == FILE_PATH
    assert "not valid YAML" in problem.message and "line 3" in problem.message


@pytest.mark.parametrize("text", ["", "# just a comment\n"])
def test_empty_file(tmp_path: Path, text: str) -> None:
    [problem] = problems_of(tmp_path, text)
    assert problem.path == FILE_PATH and "empty" in problem.message


def test_list_at_top_level(tmp_path: Path) -> None:
    [problem] = problems_of(tmp_path, "- aircraft: ucav\n- duration_s: 3\n")
    assert problem.path == FILE_PATH and "must be a mapping" in problem.message


def test_duplicate_yaml_key(tmp_path: Path, base: dict[str, Any]) -> None:
    text = yaml.safe_dump(base, sort_keys=False) + "turbulence: light\n"
    [problem] = problems_of(tmp_path, text)
    assert problem.path == FILE_PATH and "duplicate key 'turbulence'" in problem.message


def test_load_raises_scenario_error_with_every_problem(tmp_path: Path) -> None:
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path / "nope.yaml")
    assert info.value.problems == validate_file(tmp_path / "nope.yaml")
    assert "no such file" in str(info.value)


# --------------------------------------------------------------------------------------------
# Every problem at once
# --------------------------------------------------------------------------------------------


def test_several_problems_all_reported(tmp_path: Path, aircraft_dir: Path) -> None:
    text = (DATA / "bad_many.yaml").read_text().replace("aircraft: ucav", "aircraft: ucav_test")
    problems = problems_of(tmp_path, text)
    assert set(paths(problems)) == {
        "initial.altitud_m",
        "initial.altitude_m",  # the misspelt key leaves the real one missing
        "commands.roll_deg.kind",
        "commands.heading_deg.period_s",
        "damage[0].surface",
        "damage[1].failure_rate",
        "damage[1].at_s",
        "turbulence",
        "output.rate_hz",
    }
    # Reported in the file's order of blocks, so the list reads top to bottom.
    tops = [p.path.split(".")[0].split("[")[0] for p in problems]
    assert tops == sorted(tops, key=["initial", "commands", "damage", "turbulence", "output"].index)


def test_cross_checks_run_even_when_fields_fail(tmp_path: Path, base: dict[str, Any]) -> None:
    # A pydantic failure elsewhere must not hide the damage-time and aircraft checks.
    base["initial"]["altitude_m"] = "high"
    base["damage"][1]["at_s"] = 99.0
    base["aircraft"] = "./missing"
    assert set(paths(problems_of(tmp_path, base))) == {
        "initial.altitude_m",
        "damage[1].at_s",
        "aircraft",
    }


# --------------------------------------------------------------------------------------------
# Dotted keys, dict round trip and the JSON Schema
# --------------------------------------------------------------------------------------------


def test_parse_dotted() -> None:
    assert parse_dotted("damage[0].failure_rate") == ["damage", 0, "failure_rate"]
    assert parse_dotted("commands.roll_deg.amplitude") == ["commands", "roll_deg", "amplitude"]
    for bad in ("", "[0]", "damage[x]", "a..b", "a.", "damage[0]failure_rate"):
        with pytest.raises(ValueError):
            parse_dotted(bad)


def test_set_dotted_then_revalidate(tmp_path: Path, base: dict[str, Any]) -> None:
    s = load_scenario(write(tmp_path, base))
    d = s.to_dict()
    set_dotted(d, "damage[0].surface", "rudder")
    set_dotted(d, "damage[0].failure_rate", 0.5)
    set_dotted(d, "output.rate_hz", 100)
    assert get_dotted(d, "damage[0].surface") == "rudder"
    changed = scenario_from_dict(d, s.base_dir, "case")
    assert (changed.damage[0].surface, changed.damage[0].failure_rate) == ("rudder", 0.5)
    assert changed.output_stride == 10
    assert s.damage[0].surface == "elevator_left"  # the base is untouched

    set_dotted(d, "damage[0].failure_rate", 2.0)
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(d, s.base_dir, "case")
    assert paths(info.value.problems) == ["damage[0].failure_rate"]


def test_set_dotted_creates_missing_mappings_but_not_list_entries() -> None:
    d: dict[str, Any] = {"damage": []}
    set_dotted(d, "output.rate_hz", 50)
    assert d["output"] == {"rate_hz": 50}
    with pytest.raises(ScenarioError, match="out of range"):
        set_dotted(d, "damage[0].at_s", 1.0)
    with pytest.raises(ScenarioError, match="not a mapping"):
        set_dotted({"commands": {"roll_deg": 5.0}}, "commands.roll_deg.amplitude", 1.0)


def test_scenario_from_dict_does_not_modify_its_input(base: dict[str, Any], tmp_path: Path) -> None:
    del base["name"]
    before = copy.deepcopy(base)
    assert scenario_from_dict(base, tmp_path, "dflt").name == "dflt"
    assert base == before


def test_json_schema() -> None:
    schema = scenario_json_schema()
    assert "damage" in schema["properties"]
    assert set(schema["required"]) == {"aircraft", "duration_s", "initial"}
    assert Scenario.model_json_schema()["properties"].keys() == schema["properties"].keys()
