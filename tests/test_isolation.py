"""The detector's fault isolation (ucav_jsb/detector/isolation.py) on real simulate() runs:
each fault kind, injected by the truth side's physics, named right once, within the time the
issue's targets allow, and nothing named on a healthy flight.

One scripted case per kind (5 s flights, fault at 3 s, elevator or aileron at 3000 m /
180 m/s). The truth physics is tested on its own in tests/test_faults_truth.py; here only the
detector's answer is checked, against the scenario (the kind injected), never against what
the detector computed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import ucav_jsb
from ucav_jsb.detector.isolation import DiagnosingDetector, FaultIsolator
from ucav_jsb.faults import FAULT_CODE
from ucav_surfaces import SURFACES

AT_S = 3.0
MANOEUVRE = {"roll_deg": {"kind": "sine", "amplitude": 15.0, "period_s": 6.0, "start_s": 0.5}}


def fly(fault: dict, method: str = "paper", commands: dict | None = None,
        duration_s: float = 5.0):
    scenario = {
        "aircraft": "ucav", "duration_s": duration_s,
        "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0, "heading_deg": 0.0},
        "commands": commands or {}, "damage": [{"at_s": AT_S, **fault}],
        "sensors": {"seed": 0}, "turbulence": "none", "detector": {"method": method}}
    return ucav_jsb.simulate(scenario)


def only_event(result) -> dict:
    (event,) = result.summary["events"]
    return event


# (fault, largest time to the right kind in s) -- the targets: 0.3 s for stuck,
# hardover and floating; 3 periods for an oscillation; motor and loss as the estimator's
# acceptance allows (the paper's two 0.4 s windows make 0.8 s its floor)
CASES = {
    "stuck": ({"surface": "aileron_left", "kind": "stuck", "position_deg": 3.0}, 0.3),
    "hardover": ({"surface": "elevator_left", "kind": "hardover", "direction": 1}, 0.3),
    "floating": ({"surface": "aileron_left", "kind": "floating"}, 0.3),
    "oscillatory": ({"surface": "elevator_left", "kind": "oscillatory", "amplitude_deg": 2.0,
                     "frequency_hz": 3.0}, 3.0 / 3.0),
    "motor": ({"surface": "elevator_left", "kind": "motor", "torque_constant_scale": 0.6},
              1.0),
    "loss": ({"surface": "elevator_left", "kind": "loss", "failure_rate": 0.4}, 1.0),
}


@pytest.mark.parametrize("kind", list(CASES))
def test_each_kind_is_named_right_once_on_a_flown_case(kind) -> None:
    fault, limit_s = CASES[kind]
    result = fly(fault)
    event = only_event(result)
    assert event["kind"] == kind
    assert event["outcome"] == "detected", event
    assert event["detected_kind"] == kind
    assert 0.0 < event["kind_time_s"] <= limit_s
    if kind == "loss":
        assert event["detected_grade"] == pytest.approx(0.4)
    assert result.summary["false_alarms"] == []
    # the recorded kind column holds the code from the naming on, and none before it
    col = result.timeseries[f"{fault['surface']}_fault_kind"]
    t_named = AT_S + event["kind_time_s"]
    assert set(col.loc[:AT_S].unique()) == {FAULT_CODE["none"]}
    assert set(col.loc[t_named + 0.01:].unique()) == {FAULT_CODE[kind]}
    for s in SURFACES:
        if s != fault["surface"]:
            assert set(result.timeseries[f"{s}_fault_kind"].unique()) == {0.0}, s


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["stuck", "hardover", "floating", "oscillatory", "motor"])
def test_each_kind_is_named_right_with_the_robust_method_and_a_manoeuvre(kind) -> None:
    fault, limit_s = CASES[kind]
    event = only_event(fly(fault, "robust", MANOEUVRE))
    assert (event["outcome"], event["detected_kind"]) == ("detected", kind), event
    assert event["kind_time_s"] <= limit_s


def test_a_lightly_loaded_aileron_with_a_hinge_offset_is_not_named_floating() -> None:
    # Level flight at 1000 m / 150 m/s: each aileron carries ~30-35 mA while a -2.37 N m
    # rigging offset alone is -36 mA on it, so the ratio of measured to model current
    # swings through 1 with no damage at all. Before the resolution gate the robust
    # method named both ailerons floating here (at 3.9 and 4.85 s); the same floating test
    # must still name a disconnected aileron in the same level flight (ideal plant, where
    # its estimate resolves the missing load).
    healthy = ucav_jsb.simulate({
        "aircraft": "ucav", "duration_s": 5.0,
        "initial": {"altitude_m": 1000.0, "airspeed_mps": 150.0, "heading_deg": 0.0},
        "commands": {}, "sensors": {"seed": 1842316971}, "turbulence": "light",
        "plant": {"hinge_offset_nm": -2.37}, "detector": {"method": "robust"}})
    assert healthy.summary["false_alarms"] == []
    event = only_event(fly(CASES["floating"][0], "robust"))
    assert (event["outcome"], event["detected_kind"]) == ("detected", "floating"), event
    assert event["kind_time_s"] <= CASES["floating"][1]


def test_motor_and_loss_are_told_apart_by_the_sign_of_the_current_ratio() -> None:
    # the same surface, the same flight: a weakened motor draws more current than the model
    # (running failure rate < 0), a damaged surface less (> 0)
    motor = fly(CASES["motor"][0])
    loss = fly(CASES["loss"][0])
    f_motor = motor.timeseries["elevator_left_failure_est"].loc[AT_S + 1.0:].median()
    f_loss = loss.timeseries["elevator_left_failure_est"].loc[AT_S + 1.0:].median()
    # 1 - 1/0.6 for the motor (the same hinge moment draws 1/scale the current), 0.4 for loss
    assert f_motor == pytest.approx(1.0 - 1.0 / 0.6, abs=0.05)
    assert f_loss == pytest.approx(0.4, abs=0.03)
    assert only_event(motor)["detected_kind"] == "motor"
    assert only_event(loss)["detected_kind"] == "loss"


def test_a_jam_where_the_command_stays_is_named_from_the_integrators_drift() -> None:
    # stuck where it is in steady flight: the command stays within a thousandth of a degree
    # of the jam (below the potentiometer's step), so nothing fights visibly; the loop's
    # integrator still winds the current away from the (unchanged) load, and that drift
    # names it -- seconds later, never as a loss
    result = fly({"surface": "elevator_left", "kind": "stuck"}, duration_s=7.0)
    event = only_event(result)
    assert (event["outcome"], event["detected_kind"]) == ("detected", "stuck"), event
    assert 1.0 < event["kind_time_s"] < 4.0
    assert result.summary["false_alarms"] == []
    assert result.timeseries["elevator_left_pos_meas_deg"].loc[AT_S:].agg(np.ptp) < 0.1


def test_a_healthy_manoeuvring_flight_names_nothing() -> None:
    # the loss-only paper scenarios are checked bit-identical elsewhere; here a manoeuvre on
    # a damaged elevator: no surface gets a kind other than loss, and its outputs are the
    # estimator's own
    result = fly({"surface": "elevator_left", "kind": "loss", "failure_rate": 0.3},
                 "robust", MANOEUVRE, duration_s=6.0)
    outs = result.summary["detector_outputs"]
    assert {o["kind"] for o in outs} <= {"loss", "none"}
    assert result.summary["false_alarms"] == []
    assert only_event(result)["outcome"] == "detected"


def test_the_diagnosis_stream_is_the_estimators_when_only_loss_is_named() -> None:
    """Without a naming, the diagnosis outputs are the estimator's outputs with a kind
    appended (loss above grade 0, none at 0): the paper's Fig. 7/8 scores stay as they were."""

    class Estimator:
        view = {"current_model_a": np.zeros(5), "failure_est": np.zeros(5),
                "grade": np.zeros(5), "observable": np.zeros(5)}
        _n_events = 0
        outputs: list = []

        def update(self, *args):
            return self.view

    class Model:
        motors = [type("M", (), dict(travel_rad=0.4, supply_v=270.0, ce_v_s_per_rad=4.66,
                                     gear_ratio=24.0, ra_ohm=13.0, kp_v_per_rad=0.0,
                                     ki_v_per_rad_s=0.0, inductance_h=0.0,
                                     cm_nm_per_a=4.66))()] * 5

    from ucav_jsb.detector import DetectorConfig

    est = Estimator()
    det = DiagnosingDetector(est, FaultIsolator(DetectorConfig(), Model(), 0.001))
    z = np.zeros(5)
    for k in range(50):
        if k == 20:
            est.outputs = [(0.02, 0, 0.31, 0.3)]
            est._n_events = 1
        if k == 40:
            est.outputs = [(0.02, 0, 0.31, 0.3), (0.04, 0, 0.02, 0.0)]
            est._n_events = 2
        det.update(z, z, z, np.zeros(10))
    assert det.outputs[0][:4] == (0.02, 0, 0.31, 0.3)
    assert det.outputs[0][4] == FAULT_CODE["loss"]
    assert det.outputs[1][4] == FAULT_CODE["none"]
    assert math.isclose(det.outputs[1][3], 0.0)


def test_a_loss_on_a_slow_loaded_servo_is_not_read_as_a_jam_after_its_grade() -> None:
    """The flying wing's drag rudder (gear 134, trimmed open and loaded): after a 0.3 loss its
    current is 0.7 of the model's while the yaw disturbance moves the load. A load fit over
    both sides of the hit read that step as a load the current does not follow and named the
    graded loss stuck 0.97 s later (sweep_flying_wing cases 154 and 188, found on the merge);
    the fit restarts at a graded loss, so the grade stays the one diagnosis."""
    r = ucav_jsb.simulate({"aircraft": "flying_wing", "duration_s": 9.0,
                           "initial": {"altitude_m": 1000.0, "airspeed_mps": 150.0},
                           "damage": [{"at_s": 3.0, "surface": "drag_rudder_right",
                                       "failure_rate": 0.3}]})
    (ev,) = r.summary["events"]
    assert ev["outcome"] == "detected" and ev["detected_kind"] == "loss"
    assert ev["detected_grade"] == pytest.approx(0.3)
    assert [(o["surface"], o["kind"]) for o in r.summary["detector_outputs"]] == [
        ("drag_rudder_right", "loss")]
