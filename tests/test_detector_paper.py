"""Acceptance tests: the paper's cases, flown end to end (JSBSim airframe, actuators, sensors,
detector), scored by ucav_jsb.results.scoring.

- Fig. 7 (section 4.1, constant input): 20 % then 70 % on the left elevator, both graded
  right, stable output within 1 s ("in 0.8 seconds"), no false alarm;
- Fig. 8 (section 4.2, 10 deg sinusoidal deflection): every hit graded right within 1 s
  ("gives the failure rate output exactly within 1 second"), no false alarm;
- a healthy 120 s manoeuvring flight in moderate turbulence with default sensor noise: no
  false alarm on any surface ("the false alarm rate is very low").

Each run takes a few seconds (about 20x real time), so none is marked slow.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ucav_jsb.api import simulate as run_scenario
from ucav_jsb.config.scenario import load_scenario, scenario_from_dict
from ucav_surfaces import SURFACES

REPO = Path(__file__).resolve().parents[1]
SCENARIOS = REPO / "scenarios"
PAPER_DETECTION_S = 1.0
FLOOR_S = 0.8  # two consecutive 0.4 s windows: no stable output can come earlier


def _run(scenario):
    r = run_scenario(scenario)
    assert r.completed, r.error
    assert r.sim_time_s == pytest.approx(scenario.duration_s)
    return r


def _describe(r) -> str:
    ev = [(e["surface"], e["at_s"], e["failure_rate"], e["outcome"], e["detected_grade"],
           e["detection_time_s"]) for e in r.summary["events"]]
    return f"events {ev}; false alarms {r.summary['false_alarms']}"


def _check_grade_column(r) -> None:
    """The per-sample grade column steps to each detected grade at its output time."""
    t = r["time_s"]
    for o in r.summary["detector_outputs"]:
        g = r[f"{o['surface']}_grade"]
        after = (t >= o["time_s"] + 0.01) & (t <= o["time_s"] + 0.2)
        assert np.all(np.abs(g[after] - o["grade"]) < 1e-9), o


@pytest.fixture(scope="module")
def fig7():
    return _run(load_scenario(SCENARIOS / "paper_fig7_constant.yaml"))


@pytest.fixture(scope="module")
def fig8():
    return _run(load_scenario(SCENARIOS / "paper_fig8_sine.yaml"))


def test_fig7_constant_input(fig7, record_property) -> None:
    r = fig7
    assert [(e["surface"], e["failure_rate"]) for e in r.summary["events"]] == \
        [("elevator_left", 0.2), ("elevator_left", 0.7)]
    for e, grade in zip(r.summary["events"], (0.2, 0.7)):
        assert e["outcome"] == "detected", _describe(r)
        assert e["detected_grade"] == pytest.approx(grade), _describe(r)
        assert FLOOR_S - 1e-9 <= e["detection_time_s"] <= PAPER_DETECTION_S, _describe(r)
        assert e["detected_failure_rate"] == pytest.approx(grade, abs=0.05)
        record_property(f"fig7_detection_s_{grade}", e["detection_time_s"])
    assert r.summary["false_alarms"] == [], _describe(r)
    # exactly the two graded outputs, both on the damaged surface
    assert [o["surface"] for o in r.summary["detector_outputs"]] == ["elevator_left"] * 2
    _check_grade_column(r)
    print("Fig. 7: " + _describe(r))


def test_fig7_estimate_tracks_the_truth(fig7) -> None:
    """Between the hits and after the second, with the output settled, the running estimate
    sits within half a grade step of the true failure rate while observable."""
    r = fig7
    t = r["time_s"]
    f = r["elevator_left_failure_est"]
    ob = r["elevator_left_observable"] > 0.5
    for lo, hi, truth in ((3.0, 6.9, 0.0), (9.0, 23.9, 0.2), (26.0, 40.0, 0.7)):
        m = (t >= lo) & (t < hi) & ob
        assert m.mean() > 0.5 * ((t >= lo) & (t < hi)).mean()
        assert np.all(np.abs(f[m] - truth) < 0.05), (lo, hi, np.nanmin(f[m]), np.nanmax(f[m]))


def test_fig8_sinusoidal_deflection(fig8, record_property) -> None:
    r = fig8
    assert r.summary["events"], "the scenario has no damage events"
    # the input really is a large sinusoidal deflection (the paper: amplitude 10 deg)
    t = r["time_s"]
    pos = r["elevator_left_pos_deg"][(t > 3.0) & (t < r.summary["events"][0]["at_s"])]
    assert (pos.max() - pos.min()) / 2 >= 8.0
    for e in r.summary["events"]:
        assert e["outcome"] == "detected", _describe(r)
        assert FLOOR_S - 1e-9 <= e["detection_time_s"] <= PAPER_DETECTION_S, _describe(r)
        record_property(f"fig8_detection_s_{e['at_s']}", e["detection_time_s"])
    assert r.summary["false_alarms"] == [], _describe(r)
    _check_grade_column(r)
    print("Fig. 8: " + _describe(r))


# A healthy flight that really manoeuvres, in moderate turbulence, default sensor noise.
MANOEUVRES = {
    # pitch sine +-4 deg about 2 deg, bank square +-25 deg (heading hold off: bank given,
    # heading not): continuous turns left and right
    "pitch-sine-bank-square": {
        "pitch_deg": {"kind": "sine", "amplitude": 4.0, "period_s": 8.0, "offset": 2.0,
                      "start_s": 5.0},
        "roll_deg": {"kind": "square", "amplitude": 25.0, "period_s": 30.0, "start_s": 10.0},
    },
    # repeated pitch doublets +-5 deg (square, 6 s) and heading steps +-20 deg with the
    # heading hold on
    "pitch-doublets-heading-square": {
        "pitch_deg": {"kind": "square", "amplitude": 5.0, "period_s": 6.0, "offset": 2.0,
                      "start_s": 5.0},
        "heading_deg": {"kind": "square", "amplitude": 20.0, "period_s": 40.0,
                        "start_s": 10.0},
    },
}


def _manoeuvre_scenario(name: str):
    d = {"name": f"healthy-{name}", "aircraft": "ucav", "duration_s": 120.0, "dt_s": 0.001,
         "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0, "heading_deg": 0.0},
         "commands": MANOEUVRES[name], "turbulence": "moderate", "sensors": {"seed": 3},
         "output": {"rate_hz": 100}, "detector": {"method": "paper"}}
    return scenario_from_dict(d, base_dir=REPO)


def _false_alarm_context(r, fa) -> str:
    """failure_est and observable around a false alarm, for the failure message."""
    t = r["time_s"]
    s = fa["surface"]
    m = (t >= fa["time_s"] - 1.0) & (t <= fa["time_s"] + 0.2)
    rows = [f"{tt:.2f}: f={f:.3f} obs={o:.0f}" for tt, f, o in
            zip(t[m][::10], r[f"{s}_failure_est"][m][::10], r[f"{s}_observable"][m][::10])]
    return f"{s} at {fa['time_s']:.3f} s (grade {fa['grade']}): " + "; ".join(rows)


def _wrapped_delta_deg(psi_deg: np.ndarray) -> np.ndarray:
    return (psi_deg - psi_deg[0] + 180.0) % 360.0 - 180.0


@pytest.mark.parametrize("name", sorted(MANOEUVRES))
def test_healthy_manoeuvring_flight_no_false_alarm(name, record_property) -> None:
    r = _run(_manoeuvre_scenario(name))
    assert r.summary["events"] == []
    # it really manoeuvred, and stayed in the envelope (the run completed)
    assert np.ptp(r["theta_deg"]) >= 6.0
    if "bank" in name:
        assert r["phi_deg"].max() >= 20.0 and r["phi_deg"].min() <= -20.0
    else:
        dpsi = _wrapped_delta_deg(r["psi_deg"])
        assert dpsi.max() >= 15.0 and dpsi.min() <= -15.0
    assert np.ptp(r["elevator_left_pos_deg"]) >= 3.0
    assert np.ptp(r["aileron_left_pos_deg"]) >= 5.0
    outputs = r.summary["detector_outputs"]
    fas = r.summary["false_alarms"]
    record_property("graded_outputs", len(outputs))
    # (after the first second: the detector's filters start from zero, a start-up transient)
    late = r["time_s"] >= 1.0
    summary = {}
    for s in SURFACES:
        ob = r[f"{s}_observable"][late] > 0.5
        f = r[f"{s}_failure_est"][late][ob]
        summary[s] = (float(ob.mean()), float(np.percentile(np.abs(f), 99)) if f.size else 0.0)
    print(f"{name}: {len(outputs)} graded outputs; observable fraction / 99th pct |f| per "
          f"surface: " + ", ".join(f"{s} {a:.2f}/{b:.2f}" for s, (a, b) in summary.items()))
    assert fas == [], "\n".join(_false_alarm_context(r, fa) for fa in fas)
    assert outputs == []


# Beating the paper: its check needs two consecutive 0.4 s windows, a 0.8 s floor on the
# detection time. With two 0.2 s windows (everything else the paper's) the same detector is
# graded right in about half the time, with no false alarm in the manoeuvring flights.
FAST = {"method": "paper", "window_s": 0.2}


@pytest.mark.parametrize("name", ["paper_fig7_constant.yaml", "paper_fig8_sine.yaml"])
def test_short_windows_detect_the_paper_cases_in_under_0_6_s(name) -> None:
    sc = load_scenario(SCENARIOS / name)
    d = sc.to_dict()
    d["detector"] = dict(FAST)
    r = _run(scenario_from_dict(d, base_dir=sc.base_dir))
    assert r.summary["events"], _describe(r)
    for e in r.summary["events"]:
        assert e["outcome"] == "detected", _describe(r)
        assert 0.4 - 1e-9 <= e["detection_time_s"] <= 0.6, _describe(r)
    assert r.summary["false_alarms"] == [], _describe(r)


@pytest.mark.parametrize("name", sorted(MANOEUVRES))
def test_short_windows_no_false_alarm_when_manoeuvring(name) -> None:
    sc = _manoeuvre_scenario(name)
    d = sc.to_dict()
    d["detector"] = dict(FAST)
    r = _run(scenario_from_dict(d, base_dir=REPO))
    assert r.completed
    assert r.summary["false_alarms"] == [], [_false_alarm_context(r, fa)
                                           for fa in r.summary["false_alarms"]]


def _rudder_case(detector: dict):
    # a bank sine loads the rudder through sideslip, but only ~25 mA of hinge current that
    # crosses zero every 3 s
    d = {"name": "rudder-bank-sine", "aircraft": "ucav", "duration_s": 9.0,
         "initial": {"altitude_m": 1000.0, "airspeed_mps": 150.0, "heading_deg": 0.0},
         "commands": {"roll_deg": {"kind": "sine", "amplitude": 15.0, "period_s": 6.0,
                                   "start_s": 0.5}},
         "damage": [{"at_s": 3.0, "surface": "rudder", "failure_rate": 0.4}],
         "sensors": {"seed": 1}, "detector": detector}
    return _run(scenario_from_dict(d, base_dir=REPO))


def test_lightly_loaded_rudder_needs_the_fourth_order_filter() -> None:
    """With the default 2nd-order filter, the potentiometer's 0.01 deg noise, twice
    differentiated into the inertia current (0.057 A per rad/s^2 through the rudder's 43:1
    gear), keeps the estimate from settling within 6 %: no output. Two sections in cascade
    make that noise roll off and the same case is graded right within a second."""
    default = _rudder_case({"method": "paper"})
    assert default.summary["events"][0]["outcome"] in ("missed", "unobservable"), _describe(default)
    fourth = _rudder_case({"method": "paper", "filter_order": 4, "filter_hz": 7.0})
    e = fourth.summary["events"][0]
    assert e["outcome"] == "detected" and e["detection_time_s"] <= 1.0, _describe(fourth)
    assert fourth.summary["false_alarms"] == []
