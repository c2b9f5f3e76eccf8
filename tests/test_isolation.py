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


def fly(fault: dict | None, method: str = "paper", commands: dict | None = None,
        duration_s: float = 5.0, probe: dict | None = None):
    detector: dict = {"method": method}
    if probe is not None:
        detector["probe"] = probe
    scenario = {
        "aircraft": "ucav", "duration_s": duration_s,
        "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0, "heading_deg": 0.0},
        "commands": commands or {}, "damage": [] if fault is None else [{"at_s": AT_S, **fault}],
        "sensors": {"seed": 0}, "turbulence": "none", "detector": detector}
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


# The robust method names a missing hinge load no_authority (floating, or a loss of all of
# it: its current cannot tell them apart); the paper method names it floating.
ROBUST_NAME = {k: ("no_authority" if k == "floating" else k) for k in CASES}


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["stuck", "hardover", "floating", "oscillatory", "motor"])
def test_each_kind_is_named_right_with_the_robust_method_and_a_manoeuvre(kind) -> None:
    fault, limit_s = CASES[kind]
    event = only_event(fly(fault, "robust", MANOEUVRE))
    assert (event["outcome"], event["detected_kind"]) == ("detected", ROBUST_NAME[kind]), event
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
    assert (event["outcome"], event["detected_kind"]) == ("detected", "no_authority"), event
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


JAM_PROBE = {"amplitude_deg": 0.5, "frequency_hz": 3.0, "when": "always"}
# scenarios/sweep_faults_probe.yaml's probe
SWEEP_PROBE = {"amplitude_deg": 0.4, "frequency_hz": 2.0, "when": "always",
               "surfaces": [s for s in SURFACES if not s.startswith("rudder")]}


def test_the_jam_probe_names_a_jam_where_the_command_rests_within_0_3_s() -> None:
    # the same jam in steady flight with the flight computer's continuous probe (0.4 deg,
    # 2 Hz on elevators and ailerons): the command now leaves the jam within a fraction of a
    # period
    result = fly({"surface": "elevator_left", "kind": "stuck"}, probe=SWEEP_PROBE)
    event = only_event(result)
    assert (event["outcome"], event["detected_kind"]) == ("detected", "stuck"), event
    assert event["kind_time_s"] < 0.3
    assert result.summary["false_alarms"] == []


def test_a_weak_winding_under_the_probe_is_named_motor_not_loss() -> None:
    # the probe swings the hinge-current ratio about its mean (the inertial current the
    # estimator removes at its healthy size is 1/scale too large); the motor test reads it
    # smoothed: named motor, no loss grade first
    result = fly({"surface": "elevator_left", "kind": "motor", "torque_constant_scale": 0.6},
                 probe=SWEEP_PROBE, duration_s=6.0)
    event = only_event(result)
    assert (event["outcome"], event["detected_kind"]) == ("detected", "motor"), event
    assert result.summary["false_alarms"] == []


def test_a_rudder_jammed_in_a_bank_sine_is_named_from_its_winding_current() -> None:
    # the turn moves the rudder's command away from the jam slowly (0.04 deg in 0.25 s, about
    # three pot steps): the integrator winds the current to twenty times its 0.03 A load
    # within 0.4 s, the signature the creep test reads (before that test: named at 0.64 s)
    result = fly({"surface": "rudder", "kind": "stuck"}, commands=MANOEUVRE, duration_s=4.5)
    event = only_event(result)
    assert (event["outcome"], event["detected_kind"]) == ("detected", "stuck"), event
    assert event["kind_time_s"] < 0.4
    ts = result.timeseries.loc[AT_S:AT_S + event["kind_time_s"]]
    # it did not move: within three steps of the 0.0147 deg pot (noise 0.01 deg rms)
    assert float(ts["rudder_pos_meas_deg"].agg(np.ptp)) < 0.05
    # the true armature current: ten times what the load drew when it jammed
    current = ts["rudder_current_true_a"].abs()
    assert float(current.iloc[-1]) > 10.0 * float(current.iloc[0])


def _amplitude_at(frequency_hz: float):
    """A signal's amplitude at frequency_hz (least squares on sin, cos and a constant)."""

    def amplitude(x) -> float:
        t = x.index.to_numpy()
        basis = np.column_stack([np.sin(2 * np.pi * frequency_hz * t),
                                 np.cos(2 * np.pi * frequency_hz * t), np.ones_like(t)])
        c = np.linalg.lstsq(basis, x.to_numpy(), rcond=None)[0]
        return float(np.hypot(c[0], c[1]))

    return amplitude


def test_the_jam_probe_excites_each_pair_in_antiphase_so_its_pitch_input_cancels() -> None:
    # healthy flight, every surface probed: the two elevators swing 0.5 deg in antiphase
    # (their difference at 3 Hz, their sum without it), the detector names nothing, and the
    # pitch attitude stays within 0.01 deg of trim -- an in-phase pair would be a 0.5 deg
    # elevator input at 3 Hz (measured with scripts/probe_cost.py: 0.056 deg, 1.0 deg/s)
    result = fly(None, probe=JAM_PROBE)
    assert result.summary["detector_outputs"] == []
    ts = result.timeseries.loc[1.0:]
    left, right = ts["elevator_left_pos_deg"], ts["elevator_right_pos_deg"]
    amplitude = _amplitude_at(3.0)
    # the elevator servo passes 3 Hz with its ~8.7 Hz bandwidth: 0.5 deg each, within 5 %
    assert amplitude(left - right) == pytest.approx(1.0, rel=0.05)
    assert amplitude(left + right) < 0.02
    assert float((ts["theta_deg"] - ts["theta_deg"].iloc[0]).abs().max()) < 0.01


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
    the fit restarts at a graded loss, so the grade stays the one diagnosis. With the robust
    method (the default) the grade comes 0.2 s after the hit, while the smoothed currents
    still settle from the step: a fit restarted then read the settling as a frozen load
    (named stuck 1.7 s later, both cases) until it waited FROZEN_SETTLE_S."""
    r = ucav_jsb.simulate({"aircraft": "flying_wing", "duration_s": 9.0,
                           "initial": {"altitude_m": 1000.0, "airspeed_mps": 150.0},
                           "damage": [{"at_s": 3.0, "surface": "drag_rudder_right",
                                       "failure_rate": 0.3}]})
    (ev,) = r.summary["events"]
    assert ev["outcome"] == "detected" and ev["detected_kind"] == "loss"
    assert ev["detected_grade"] == pytest.approx(0.3)
    assert [(o["surface"], o["kind"]) for o in r.summary["detector_outputs"]] == [
        ("drag_rudder_right", "loss")]


@pytest.fixture(scope="module")
def recorded_flight():
    """A loss and an oscillation at 3 s (elevator, aileron), flown without a detector: every
    sensor sample and the flight computer's command at it."""
    scenario = ucav_jsb.load_scenario({
        "aircraft": "ucav", "duration_s": 5.0,
        "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0, "heading_deg": 0.0},
        "damage": [{"at_s": AT_S, "surface": "elevator_left", "kind": "loss",
                    "failure_rate": 0.4},
                   {"at_s": AT_S, "surface": "aileron_left", "kind": "oscillatory",
                    "amplitude_deg": 2.0, "frequency_hz": 3.0}],
        "sensors": {"seed": 0}, "turbulence": "none"})
    samples, commands = [], []

    def capture(sample, _outputs):
        samples.append(sample.copy())

    def command(ctl):  # called after capture, the same step
        if len(commands) < len(samples):
            commands.append(np.array(ctl.command_rad))
        return False

    ucav_jsb.simulate(scenario, detector=False, on_sample=capture, step_hook=command)
    return scenario, samples, commands


@pytest.mark.parametrize("method", ["paper", "robust"])
def test_one_compiled_call_per_sample_gives_the_separate_calls_outputs(recorded_flight,
                                                                       method) -> None:
    """DiagnosingDetector runs estimator and isolator in one compiled call per sample
    (ucav_jsb/detector/bundles.py) when its estimator is this package's and does not probe.
    Fed the same samples, the same detector with the estimator behind a plain object (so the
    diagnosis calls the estimator's and the isolator's own updates one after the other) must
    give the same outputs bit for bit, every sample."""
    from ucav_jsb.api import _detector_factory

    scenario, samples, commands = recorded_flight
    scenario = scenario.model_copy(
        update={"detector": scenario.detector.model_copy(update={"method": method})})
    factory = _detector_factory(scenario)
    one_call = factory(scenario, scenario.sensors, scenario.dt_s).det

    class Plain:
        def __init__(self, est):
            self.est, self.view, self.probe_rad = est, est.view, None

        def update(self, *args):
            return self.est.update(*args)

        @property
        def outputs(self):
            return self.est.outputs

        @property
        def _n_events(self):
            return self.est._n_events

    two = factory(scenario, scenario.sensors, scenario.dt_s).det
    separate = DiagnosingDetector(Plain(two.estimator), two.isolator)
    for s, c in zip(samples, commands):
        a = one_call.update(s.current_a, s.position_rad, c, s.flight_state, s.pitot_pa)
        b = separate.update(s.current_a, s.position_rad, c, s.flight_state, s.pitot_pa)
        for key in a:
            np.testing.assert_array_equal(a[key], b[key], err_msg=key)
    assert one_call.estimator.outputs == two.estimator.outputs
    assert one_call.isolator.events == two.isolator.events
    assert one_call.outputs == separate.outputs
    kinds = {c for *_, c in one_call.outputs}
    assert {FAULT_CODE["loss"], FAULT_CODE["oscillatory"]} <= kinds  # both paths exercised


def test_the_aileron_pair_is_probed_in_phase_so_its_roll_input_cancels() -> None:
    # trailing edges down together, the two ailerons roll the aircraft opposite ways, so the
    # pair is probed in phase (a flap-like input) and the bank stays at trim; probed in
    # antiphase, as before this rule, the pair was a 0.5 deg roll input at 3 Hz (measured
    # with scripts/probe_cost.py with every surface probed: 0.097 deg of bank, 1.8 deg/s)
    result = fly(None, probe={**JAM_PROBE, "surfaces": ["aileron_left", "aileron_right"]})
    assert result.summary["detector_outputs"] == []
    ts = result.timeseries.loc[1.0:]
    left, right = ts["aileron_left_pos_deg"], ts["aileron_right_pos_deg"]
    amplitude = _amplitude_at(3.0)
    # the aileron servo passes 3 Hz: 0.5 deg each (sum 1 deg), within 5 %
    assert amplitude(left + right) == pytest.approx(1.0, rel=0.05)
    assert amplitude(left - right) < 0.01
    assert float(ts["phi_deg"].abs().max()) < 0.01
    assert float(ts["p_dps"].abs().max()) < 0.05
    # roll_pairs: antiphase (the jam probe's) is the roll input, on purpose: the pair's
    # difference carries the probe's 1 deg plus the roll loop's answer to it
    rolled = fly(None, probe={**JAM_PROBE, "surfaces": ["aileron_left", "aileron_right"],
                              "roll_pairs": "antiphase"}).timeseries.loc[1.0:]
    r_left, r_right = rolled["aileron_left_pos_deg"], rolled["aileron_right_pos_deg"]
    assert amplitude(r_left - r_right) > 0.95
    assert amplitude(r_left + r_right) < 0.01
    assert float(rolled["p_dps"].abs().max()) > 0.5


def _still_surface(config, load_sd_a: float, duration_s: float = 6.0) -> list:
    """The fault isolation alone (no JSBSim, no estimator) on every surface held still at
    2 deg, tracking its command, while the model's load current swings about 26 mA with
    standard deviation load_sd_a and the measured current stays at the load's mean: what a
    jam does, and what a healthy resting shaft does while its load changes by less than its
    friction band (Coulomb friction is set-valued at rest). Returns the namings."""
    from test_detector import AIRCRAFT

    from ucav_jsb.detector import OnboardModel

    model = OnboardModel.from_aircraft(AIRCRAFT)
    dt = 0.001
    iso = FaultIsolator(config, model, dt)
    n_s = len(SURFACES)
    pos = np.full(n_s, math.radians(2.0))
    for k in range(round(duration_s / dt)):
        x = 0.026 + load_sd_a * math.sqrt(2.0) * math.sin(2.0 * math.pi * 0.5 * k * dt)
        est = {"current_model_a": np.full(n_s, x), "failure_est": np.zeros(n_s),
               "observable": np.ones(n_s), "grade": np.zeros(n_s),
               "uncertainty": np.full(n_s, 0.05)}
        iso.update(np.full(n_s, 0.026), pos, pos, est)
    return iso.events


def test_a_resting_shafts_friction_is_not_a_jam() -> None:
    # A load swinging 8 mA (sd) while the current stays: the paper method's still-position
    # test names it stuck; with the robust method's stated friction uncertainty (3 x 0.03 N m
    # motor side, 19 mA on the ucav's motors) a resting shaft may hold that much load with no
    # change of current, so it is not named. A load swinging 60 mA, well beyond the friction
    # band, is a jam to both.
    from ucav_jsb.detector import DetectorConfig

    paper, robust = DetectorConfig(method="paper"), DetectorConfig(method="robust")
    band = 3.0 * robust.robust.friction_prior_nm / 4.6582  # the ucav's C_m, actuators.yaml
    assert 0.008 < band
    stuck = FAULT_CODE["stuck"]
    assert {c for _, _, c in _still_surface(paper, 0.008)} == {stuck}
    assert _still_surface(robust, 0.008) == []
    assert {(i, c) for _, i, c in _still_surface(robust, 0.06)} == {
        (i, stuck) for i in range(len(SURFACES))}
