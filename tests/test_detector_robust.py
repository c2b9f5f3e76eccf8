"""`detector.method: robust`: each ingredient on synthetic samples (no JSBSim), then flown.

Synthetic streams reuse test_detector's independent healthy current (own ISA, own table
lookup, motor constants from the YAML); the measured current is scale * k(t) * I_healthy, the
scale standing for a multiplicative hinge-table / torque-constant error of the onboard model.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from test_detector import AIRCRAFT, DT, DELTA_DEG, healthy_hinge_current, flight_state

import ucav_jsb
from ucav_jsb.aircraft import read_hinge_tables
from ucav_jsb.detector import DetectorConfig, FailureDetector, OnboardModel
from ucav_surfaces import SURFACES

ROBUST = DetectorConfig(method="robust")
T_HIT_S = 3.0


@pytest.fixture(scope="module")
def ih():
    tables = read_hinge_tables(AIRCRAFT)
    actuators = yaml.safe_load((AIRCRAFT / "actuators.yaml").read_text())
    return healthy_hinge_current(tables, actuators, DELTA_DEG)


@pytest.fixture(scope="module")
def model():
    return OnboardModel.from_aircraft(AIRCRAFT)


def fly_synthetic(model, ih, k_of_t, duration_s, scale=1.0, delta_deg=DELTA_DEG,
                  noise_a=0.002, config=ROBUST):
    """Constant deflection and flight state; measured current scale * k(t) * I_h + noise.
    Returns (observable per sample (n, 5), the detector's graded outputs)."""
    det = FailureDetector(config, model, DT)
    fs = flight_state()
    pos = np.full(len(SURFACES), math.radians(delta_deg))
    n = round(duration_s / DT)
    noise = np.random.default_rng(7).normal(0.0, noise_a, (n, len(SURFACES)))
    obs = np.empty((n, len(SURFACES)))
    for j in range(n):
        obs[j] = det.update(scale * k_of_t(j * DT) * ih + noise[j], pos, fs)["observable"]
    return obs, det.outputs


def grades(outputs, surface=0):
    return [(round(t, 3), g) for t, i, _, g in outputs if i == surface]


@pytest.mark.parametrize("scale", [0.8, 1.0, 1.2])
def test_calibration_absorbs_a_multiplicative_model_error(model, ih, scale) -> None:
    obs, healthy = fly_synthetic(model, ih, lambda t: 1.0, 6.0, scale)
    assert healthy == []
    assert obs[-1].all()  # calibrated and diagnosing, not silent
    _, hit = fly_synthetic(model, ih, lambda t: 1.0 if t < T_HIT_S else 0.6, 6.0, scale)
    for s in range(len(SURFACES)):
        (t, g), = grades(hit, s)  # one output, right, once in place
        assert g == pytest.approx(0.4)
        assert 0.0 < t - T_HIT_S <= 0.35


def test_paper_reads_the_same_model_error_as_damage(model, ih) -> None:
    """Why calibration earns its place: 20 % model error grades a healthy surface 0.2."""
    _, out = fly_synthetic(model, ih, lambda t: 1.0, 4.0, 0.8,
                         config=DetectorConfig(method="paper"))
    assert [g for _, _, _, g in out] == [pytest.approx(0.2)] * len(SURFACES)


def test_not_observable_while_calibrating(model, ih) -> None:
    """Nothing is decided while calibrating, nor while the estimate's noise (which sizes the
    change test) is being learnt after it."""
    from ucav_jsb.detector.robust import NOISE_TAU_S

    obs, _ = fly_synthetic(model, ih, lambda t: 1.0, 2.0)
    ready_n = round((ROBUST.robust.calibration_s + NOISE_TAU_S) / DT)
    assert not obs[:ready_n - 1].any()
    assert obs[ready_n + 1:].all()


def fly_synthetic_detector(model, ih, k_of_t, duration_s, scale=1.0, noise_a=0.002,
                           config=ROBUST, hold_a=None):
    """As fly_synthetic, returning the detector itself; ``hold_a(t)`` (A per surface, or
    None) is added to the measured current: what a resting shaft's friction holds."""
    det = FailureDetector(config, model, DT)
    fs = flight_state()
    pos = np.full(len(SURFACES), math.radians(DELTA_DEG))
    n = round(duration_s / DT)
    noise = np.random.default_rng(7).normal(0.0, noise_a, (n, len(SURFACES)))
    for j in range(n):
        cur = scale * k_of_t(j * DT) * ih + noise[j]
        if hold_a is not None:
            cur = cur + hold_a(j * DT)
        det.update(cur, pos, fs)
    return det


def test_damage_before_calibration_ends(model, ih) -> None:
    """A loss present from the first sample is what the calibration learns. One the design
    model's stated uncertainty covers (0.2: a slope of 0.8 is 1.3 sigma of scale_prior_sd)
    reads healthy and is not flagged. One beyond calibration_bound (0.6) makes every
    surface's calibration suspect at the calibration's end, and the grade comes from the
    design model: the true 0.6, where the calibrated line alone gave 1 - 0.4 / 0.6 = 0.3."""
    small = fly_synthetic_detector(model, ih, lambda t: 0.8, 4.0)
    assert small.outputs == []
    assert not np.isfinite(small.calibration_suspect_s).any()
    assert not small.view["calibration_suspect"].any()
    big = fly_synthetic_detector(model, ih, lambda t: 0.4, 4.0)
    assert [g for _, _, _, g in big.outputs] == [pytest.approx(0.6)] * len(SURFACES)
    cal_s = ROBUST.robust.calibration_s
    assert np.all((big.calibration_suspect_s > cal_s - 0.01)
                  & (big.calibration_suspect_s < cal_s + 0.1))
    assert big.view["calibration_suspect"].all()


def test_a_suspect_calibration_can_withhold_its_grade(model, ih) -> None:
    """suspect_grade withhold: the suspect surfaces are flagged and never graded (nor called
    observable); the design model's estimate is still shown."""
    cfg = DetectorConfig(method="robust", robust={"suspect_grade": "withhold"})
    det = fly_synthetic_detector(model, ih, lambda t: 0.4, 4.0, config=cfg)
    assert det.outputs == []
    assert det.view["calibration_suspect"].all()
    assert not det.view["observable"].any()
    assert det.view["failure_est"] == pytest.approx(0.6, abs=0.03)


def test_a_hit_in_the_calibrations_first_half_makes_it_suspect(model, ih) -> None:
    """A 0.5 loss 0.3 s into the flight, inside the calibration's first half: no part of the
    calibration is known healthy (its second quarter departs from its first quarter's line),
    so it is suspect and the loss is graded from the design model, 0.5. (Calibrated on the
    mix of both lines, the fit absorbed part of the loss and the grade was one or two steps
    low.) A healthy flight with a 20 % model error is not flagged."""
    det = fly_synthetic_detector(model, ih, lambda t: 1.0 if t < 0.3 else 0.5, 4.0)
    assert det.view["calibration_suspect"].all()
    assert [g for _, _, _, g in det.outputs] == [pytest.approx(0.5)] * len(SURFACES)
    for scale in (0.8, 1.2):
        healthy = fly_synthetic_detector(model, ih, lambda t: 1.0, 4.0, scale)
        assert not healthy.view["calibration_suspect"].any()
        assert healthy.outputs == []


def test_friction_a_resting_shaft_holds_is_not_damage(model, ih) -> None:
    """A shaft at rest holds any Coulomb friction within +-F (set-valued at rest: the
    actuator model's, tests/test_actuator.py): its current follows the servo's integrator,
    not the load. Held still, a surface's measured current moving from +F to -F of a
    0.03 N m motor-side friction (the prior's sd) over 0.2 s, twice, is no damage: no output
    on any surface. A 0.3 loss on the same resting surfaces is still graded 0.3."""
    fric = np.array([0.03 / m.cm_nm_per_a for m in model.motors])

    def hold(t):
        x = min(max((t - 2.5) / 0.2, 0.0), 1.0) - min(max((t - 3.5) / 0.2, 0.0), 1.0)
        return fric * (1.0 - 2.0 * x)

    assert fly_synthetic_detector(model, ih, lambda t: 1.0, 4.5, hold_a=hold).outputs == []
    hit = fly_synthetic_detector(model, ih, lambda t: 1.0 if t < T_HIT_S else 0.7, 4.5)
    for s in range(len(SURFACES)):
        (t, g), = grades(hit.outputs, s)
        assert g == pytest.approx(0.3)


@pytest.mark.parametrize("loss", [0.3, 0.8])
def test_a_hit_in_the_calibrations_second_half_is_graded(model, ih, loss) -> None:
    """A hit 0.7 s into the 1 s calibration: the second half departs from the first half's
    line by a step, so the line is the first half's, and the change test starts on a
    changed surface (its deviation a mean from the first sample, not a spread): every
    surface graded the loss. Fitted on the whole window the hit was split between slope and
    offset and read smaller."""
    _, out = fly_synthetic(model, ih, lambda t: 1.0 if t < 0.7 else 1.0 - loss, 4.0)
    assert sorted(i for _, i, _, _ in out) == list(range(len(SURFACES)))
    assert [g for _, _, _, g in out] == [pytest.approx(loss)] * len(SURFACES)


def test_slow_degradation_is_not_swallowed(model, ih) -> None:
    """k falls 1 -> 0.6 over 20 s: calibration follows at most calibration_drift of it, so the
    surface is graded as it degrades, ending within one step of the truth."""
    _, out = fly_synthetic(model, ih, lambda t: 1.0 - 0.4 * min(max(t - 2.0, 0.0) / 20.0, 1.0),
                           26.0)
    for s in range(len(SURFACES)):
        g = grades(out, s)
        assert g, "a 40 % slow loss produced no output"
        assert abs(g[-1][1] - 0.4) <= 0.1 + 1e-9


def test_surface_on_its_stop_never_grades(model, ih) -> None:
    travel = max(m.travel_rad for m in model.motors)
    obs, out = fly_synthetic(model, ih, lambda t: 1.0 if t < T_HIT_S else 0.5, 6.0,
                             delta_deg=math.degrees(travel))
    assert out == []
    assert not obs.any()


def test_voltage_saturation_gates(model, ih) -> None:
    """A current whose R_a I alone exceeds the supply: the loop is saturated, no diagnosis."""
    m = model.motors[0]
    big = np.full(len(SURFACES), 1.2 * m.supply_v / m.ra_ohm) / ih
    obs, out = fly_synthetic(model, ih, lambda t: 1.0 if t < T_HIT_S else 0.9, 5.0,
                             scale=big)
    assert out == []
    assert not obs.any()


def fly_swept(model, tables, actuators, k_of_t, duration_s, scale=1.0, offset_a=0.0,
              sweep_from_s=0.0, noise_a=0.002):
    """Deflection 2 - 6 (1 - cos(2 pi 0.25 t)) deg from sweep_from_s (2 deg before; deflection
    and rate continuous, as a flight's are, so the filters see no start transient), crossing
    zero hinge current twice per period. Measured current
    scale * k(t) * I_h(delta) + offset_a + the rotor's inertial current, i.e. the affine plant
    of a hinge-moment offset (which damage does not scale) or a current-sensor offset."""
    det = FailureDetector(ROBUST, model, DT)
    fs = flight_state()
    n = round(duration_s / DT)
    noise = np.random.default_rng(11).normal(0.0, noise_a, (n, len(SURFACES)))
    w = 2.0 * math.pi * 0.25
    inertia = np.array([m.j_eq_kgm2 * m.gear_ratio / m.cm_nm_per_a for m in model.motors])
    for j in range(n):
        t = j * DT
        ts = max(t - sweep_from_s, 0.0)
        d_deg = 2.0 - 6.0 * (1.0 - math.cos(w * ts))
        acc = -math.radians(6.0) * w * w * math.cos(w * ts) if t >= sweep_from_s else 0.0
        ih = healthy_hinge_current(tables, actuators, d_deg)
        cur = scale * k_of_t(t) * ih + offset_a + inertia * acc + noise[j]
        det.update(cur, np.full(len(SURFACES), math.radians(d_deg)), fs)
    return det.outputs


@pytest.fixture(scope="module")
def tables_actuators():
    return (read_hinge_tables(AIRCRAFT),
            yaml.safe_load((AIRCRAFT / "actuators.yaml").read_text()))


@pytest.mark.parametrize("scale, offset_a", [(1.0, 0.04), (1.1, -0.04)])
def test_calibration_absorbs_an_affine_plant(model, tables_actuators, scale, offset_a) -> None:
    """A 40 mA offset (a 3 N m hinge offset on an aileron) on a swept surface: the ratio alone
    would read it as a deflection-dependent damage; measured = a model + b absorbs it."""
    tables, actuators = tables_actuators
    assert fly_swept(model, tables, actuators, lambda t: 1.0, 8.0, scale, offset_a) == []
    hit = fly_swept(model, tables, actuators, lambda t: 1.0 if t < 5.0 else 0.6, 8.0, scale,
                    offset_a)
    for s in range(len(SURFACES)):
        (t, g), = grades(hit, s)
        assert g == pytest.approx(0.4)
        assert 0.0 < t - 5.0 <= 0.35


def test_offset_learnt_once_the_surface_sweeps(model, tables_actuators) -> None:
    """Held still through calibration, the data fix only the line's value at that load: the
    slope prior keeps the slope near the model's and the offset takes the difference. When
    the surface starts sweeping at 3 s the calibration goes on learning the line, so neither
    the sweep (no output on a healthy flight) nor a later hit (the right grade, every surface,
    the rudder included: 40 mA is a quarter of its current here) is misread. Before the line
    calibration the ratio alone read the offset as a deflection-dependent damage."""
    tables, actuators = tables_actuators
    assert fly_swept(model, tables, actuators, lambda t: 1.0, 17.0, 1.0, 0.04,
                     sweep_from_s=3.0) == []
    out = fly_swept(model, tables, actuators, lambda t: 1.0 if t < 14.0 else 0.6, 17.0, 1.0,
                    0.04, sweep_from_s=3.0)
    for s in range(len(SURFACES)):
        (t, g), = grades(out, s)
        assert g == pytest.approx(0.4)
        assert 0.0 < t - 14.0 <= 0.35


def _fig7(robust_plant: dict, damage: list) -> dict:
    d = yaml.safe_load(open(ucav_jsb.__file__.replace("ucav_jsb/__init__.py",
                                                      "scenarios/paper_fig7_constant.yaml")))
    d.update(duration_s=10.0, damage=damage, detector={"method": "robust"},
             plant=robust_plant)
    return d


@pytest.mark.parametrize("hinge_scale", [0.8, 1.2])
def test_flown_hinge_error_is_absorbed(hinge_scale, tmp_path) -> None:
    healthy = ucav_jsb.simulate(_fig7({"hinge_scale": hinge_scale}, []))
    assert healthy.summary["detector_outputs"] == []
    hit = ucav_jsb.simulate(_fig7({"hinge_scale": hinge_scale},
                                  [{"at_s": 7.0, "surface": "elevator_left",
                                    "failure_rate": 0.2}]))
    (event,) = hit.summary["events"]
    assert event["outcome"] == "detected"
    assert event["detection_time_s"] < 0.35
    assert hit.summary["false_alarms"] == []


def _level_rudder_hit(probe, failure_rate=0.5, at_s=5.0, altitude_m=3000.0,
                      airspeed_mps=180.0, seed=0):
    det = {"method": "robust"} if probe is None else {"method": "robust", "probe": probe}
    return ucav_jsb.simulate({
        "name": "rudder-probe", "aircraft": "ucav", "duration_s": at_s + 2.0,
        "initial": {"altitude_m": altitude_m, "airspeed_mps": airspeed_mps,
                    "heading_deg": 0.0},
        "commands": {}, "turbulence": "none", "sensors": {"seed": seed},
        "damage": [{"at_s": at_s, "surface": "rudder", "failure_rate": failure_rate}],
        "output": {"rate_hz": 100}, "detector": det})


def test_probing_makes_a_rudder_hit_in_level_flight_gradeable() -> None:
    """In coordinated level flight the rudder's hinge current (~11 mA) is below the 20 mA
    gate: a hit is not graded. A 1 deg, 2 Hz zero-mean probe on its command, which the
    detector asks for only while the rudder is unloaded, loads it through its own
    deflection: the same hit is graded right within 0.5 s, no other output, and the probe
    is visible as the rudder's deflection (zero mean, ~1 deg amplitude). Its cost in this
    flight: 0.10 deg of peak sideslip (0.07 deg without the first second)."""
    without = _level_rudder_hit(None)
    assert without.summary["detector_outputs"] == []
    with_probe = _level_rudder_hit({"amplitude_deg": 1.0, "frequency_hz": 2.0})
    (event,) = with_probe.summary["events"]
    assert event["outcome"] == "detected", event
    assert event["detected_grade"] == pytest.approx(0.5)
    assert event["detection_time_s"] < 0.5
    assert with_probe.summary["false_alarms"] == []
    ts = with_probe.timeseries
    before = ts[(ts.index > 2.0) & (ts.index < 5.0)]
    assert abs(before["rudder_pos_deg"].mean()) < 0.1
    assert 0.8 < before["rudder_pos_deg"].abs().max() < 1.3
    assert ts["beta_deg"].abs().max() < 0.15


def test_a_probed_rudder_resolves_a_tenth_soon_after_its_calibration() -> None:
    """sweep_damage_probe's level case at 1000 m: the rudder, probed 1 deg at 2 Hz, ends its
    calibration at 1.6 s and is hit by 10 % at 3 s, over eight sensor-noise seeds. Before:
    never graded (0 of 8). Taken per sample, the fit's residual was the inertial current's
    estimate (the differentiated potentiometer), white and ~10 mA rms: slope sd 2.6-3.2 %,
    an allowance of 0.09-0.10. Fitted on samples smoothed over CAL_CORR_S while probed: 5 of
    8. The other three summed to 0.97 of the CUSUM's threshold and decayed: the probe's load
    crosses zero twice a period, where 3 sigma of the ratio exceeds resolve_step and the
    allowance used to double. Without that doubling on a probed surface: 8 of 8."""
    for seed in range(8):
        run = _level_rudder_hit({"amplitude_deg": 1.0, "frequency_hz": 2.0},
                                failure_rate=0.1, at_s=3.0, altitude_m=1000.0,
                                airspeed_mps=150.0, seed=seed)
        (event,) = run.summary["events"]
        assert event["outcome"] == "detected", (seed, event)
        assert event["detected_grade"] == pytest.approx(0.1)
        assert event["detection_time_s"] < 1.0
        assert run.summary["false_alarms"] == []


def test_noise_follows_the_load(model, tables_actuators) -> None:
    """The model's residual error is additive (here 3 mA rms with 0.3 s correlation, as
    turbulence makes it): in the ratio it grows as 1 / load. A surface held heavily loaded
    (12 deg) for 4 s and then lightly (1 deg) must not grade the light phase's larger ratio
    noise as damage, and a hit in the light phase is still graded right. Measured over 8
    noise seeds: a noise learnt in the ratio (before) gave false grades in 7 of 8 (0.1 to
    0.2, ailerons and elevators); learnt in current, none. (At 4 mA: 8 of 8 before, 2 of 8
    now, one grade of 0.1 each.)"""
    tables, actuators = tables_actuators
    rng = np.random.default_rng(5)
    n = round(12.0 / DT)
    lam = math.exp(-DT / 0.3)
    white = rng.normal(0.0, 0.003 * math.sqrt(1.0 - lam * lam), (n, len(SURFACES)))
    err = np.zeros((n, len(SURFACES)))
    for j in range(1, n):
        err[j] = lam * err[j - 1] + white[j]
    fs = flight_state()
    inertia = np.array([m.j_eq_kgm2 * m.gear_ratio / m.cm_nm_per_a for m in model.motors])

    def fly(k_of_t):
        det = FailureDetector(ROBUST, model, DT)
        for j in range(n):
            t = j * DT
            # 12 deg to 1 deg over 0.5 s at 4 s (a smoothstep: deflection and rate
            # continuous), the rotor's inertial current with it
            x = min(max((t - 4.0) / 0.5, 0.0), 1.0)
            d_deg = 12.0 - 11.0 * (3.0 * x * x - 2.0 * x ** 3)
            acc = -math.radians(11.0) * (6.0 - 12.0 * x) / 0.25 if 0.0 < x < 1.0 else 0.0
            ih = healthy_hinge_current(tables, actuators, d_deg)
            det.update(k_of_t(t) * ih + inertia * acc + err[j],
                       np.full(len(SURFACES), math.radians(d_deg)), fs)
        return det.outputs

    assert fly(lambda t: 1.0) == []
    out = fly(lambda t: 1.0 if t < 8.0 else 0.5)
    for s in range(4):  # the rudder carries under 20 mA at 1 deg here: not observable
        (t, g), = grades(out, s)
        assert g == pytest.approx(0.5)
        assert 0.0 < t - 8.0 <= 0.5


def test_slow_degradation_of_a_load_swinging_about_zero(model, tables_actuators) -> None:
    """A rudder swept 3 deg at 1 Hz about zero (a probed rudder's load: its mean is nil, so
    the line's mean-load prediction, which calibration_drift bounds, does not see a slope
    change) loses 40 % over 20 s: the slope's own drift bound keeps the calibration from
    following it, and the noise estimate takes d's mean in the ratio (a bias is not noise
    however the load swings), so the rudder is graded as it degrades, ending within one
    step. Measured before either: no output (the line followed the loss, then the noise
    estimate read the growing bias times the swinging load as noise, 3 sigma 0.56)."""
    tables, actuators = tables_actuators
    det = FailureDetector(ROBUST, model, DT)
    fs = flight_state()
    w = 2.0 * math.pi * 1.0
    inertia = np.array([m.j_eq_kgm2 * m.gear_ratio / m.cm_nm_per_a for m in model.motors])
    noise = np.random.default_rng(3).normal(0.0, 0.002, (round(26.0 / DT), len(SURFACES)))
    for j in range(noise.shape[0]):
        t = j * DT
        d_deg = 3.0 * math.sin(w * t)
        acc = -math.radians(3.0) * w * w * math.sin(w * t)
        k = 1.0 - 0.4 * min(max(t - 2.0, 0.0) / 20.0, 1.0)
        ih = healthy_hinge_current(tables, actuators, d_deg)
        det.update(k * ih + inertia * acc + noise[j],
                   np.full(len(SURFACES), math.radians(d_deg)), fs)
    g = grades(det.outputs, SURFACES.index("rudder"))
    assert g, "a 40 % slow loss produced no output"
    assert abs(g[-1][1] - 0.4) <= 0.1 + 1e-9


def test_a_graded_large_loss_is_not_renamed_floating_as_its_load_falls() -> None:
    """A case of sweep_uncertainty_robust (its draw rounded): 90 % of the left aileron shot
    away in the bank sine, on a plant whose potentiometer reads 0.06 deg off. That offset puts
    the model's load where the surface is not, an error the hit scales with the load, so the
    estimate of the 10 % left reads 0.92 at 390 mA of model load and ~1.0 at 80 mA. Graded 0.9
    at the hit, it was renamed floating 1.0 s later (before this rule: ``unstable``); a loss
    grade held now keeps the isolator's floating test off, and the one output stays."""
    result = ucav_jsb.simulate({
        "aircraft": "ucav", "duration_s": 13.0, "turbulence": "light", "sensors": {"seed": 0},
        "initial": {"altitude_m": 6000.0, "airspeed_mps": 200.0, "heading_deg": 0.0},
        "commands": {"roll_deg": {"kind": "sine", "amplitude": 15.0, "period_s": 6.0,
                                  "start_s": 0.5}},
        "damage": [{"at_s": 7.0, "surface": "aileron_left", "failure_rate": 0.9}],
        "plant": {"hinge_scale": {"aileron_left": 0.95}, "hinge_offset_nm": -0.03,
                  "motor": {"resistance_scale": 0.96, "coulomb_friction_nm": 0.028,
                            "viscous_friction_nm_s": 0.0005},
                  "current_sensor": {"offset_a": 0.0048, "gain": 0.997},
                  "potentiometer": {"offset_deg": 0.058}},
        "atmosphere": {"wind_mps": {"north": -2.1, "east": -3.0}},
        "detector": {"method": "robust"}})
    (event,) = result.summary["events"]
    assert event["outcome"] == "detected", result.summary["detector_outputs"]
    assert event["detected_grade"] == pytest.approx(0.9)
    assert [o["kind"] for o in result.summary["detector_outputs"]] == ["loss"]


def _fly_probed(model, tables, actuators, k_of_t, probe, d0_deg=0.1, base_deg=0.0,
                offset_a=0.02, duration_s=8.0, slope=True):
    """Surfaces held at base_deg plus the detector's own probe offset (0.8 deg at 2 Hz,
    ``when: always``, no servo lag), on a plant whose potentiometer reads d0_deg short of the
    surface: the true hinge current is k(t) I_h(delta + d0) + offset_a (+ the rotor's
    inertial current), the model evaluates I_h(delta). The potentiometer's error is a
    load the hit scales with the rest, the offset one it does not."""
    probe_cfg = ({"amplitude_deg": 0.8, "frequency_hz": 2.0, "when": "always",
                  "grade_from_slope": slope} if probe else None)
    det = FailureDetector(DetectorConfig(method="robust", probe=probe_cfg), model, DT)
    fs = flight_state()
    inertia = np.array([m.j_eq_kgm2 * m.gear_ratio / m.cm_nm_per_a for m in model.motors])
    n = round(duration_s / DT)
    noise = np.random.default_rng(11).normal(0.0, 0.002, (n, len(SURFACES)))
    offset = np.zeros(len(SURFACES))
    history = [offset.copy(), offset.copy()]
    for j in range(n):
        acc = (offset - 2.0 * history[-1] + history[-2]) / DT ** 2
        history = [history[-1], offset.copy()]
        d_deg = base_deg + np.degrees(offset)
        true = np.array([healthy_hinge_current(tables, actuators, d + d0_deg)[s]
                         for s, d in enumerate(d_deg)])
        det.update(k_of_t(j * DT) * true + offset_a + inertia * acc + noise[j],
                   np.radians(d_deg), fs)
        if det.probe_rad is not None:
            offset = det.probe_rad.copy()
    return det.outputs


def test_a_probed_surface_is_graded_from_the_post_change_slope(model, tables_actuators) -> None:
    """Held at 0 deg (a level-flying aileron's 53-58 mA of load, the rudder none) on a plant
    whose potentiometer is 0.1 deg off: the calibration takes the offset's 4-6 mA of load
    into its offset, a hit of 0.5 scales it, and the ratio reads 0.57-0.66 (graded 0.6 and
    0.7 on the four loaded surfaces, measured here without the probe). Probed, the post-change
    slope of measured on model current is the share left whatever the hit scaled: every
    surface, the rudder included, graded 0.5 within 0.35 s, once; no output healthy."""
    tables, actuators = tables_actuators
    hit = lambda t: 1.0 if t < 5.0 else 0.5  # noqa: E731
    unprobed = _fly_probed(model, tables, actuators, hit, probe=False)
    assert max(g for _, s, _, g in unprobed if s < 4) > 0.55
    assert _fly_probed(model, tables, actuators, lambda t: 1.0, probe=True) == []
    out = _fly_probed(model, tables, actuators, hit, probe=True)
    for s in range(len(SURFACES)):
        (t, g), = grades(out, s)
        assert g == pytest.approx(0.5)
        assert 0.0 < t - 5.0 <= 0.35
    # grade_from_slope: false, the jam probe's choice: the same probed flight graded from the
    # ratio, which swings with the potentiometer's error (first grades 0.6 here)
    ratio = _fly_probed(model, tables, actuators, hit, probe=True, slope=False)
    assert max(g for _, s, _, g in ratio if s < 4) > 0.55


@pytest.mark.parametrize("loss", [0.1, 0.5])
def test_a_hit_before_the_first_decision_is_a_step_not_noise(model, ih, loss) -> None:
    """A hit 0.3 s after the calibration's end, before decisions begin (NOISE_TAU_S later),
    lands while the change test's noise is being learnt: it must not be learnt as noise.
    Measured before the noise's warm-up truncation (NOISE_WARM_S): the spread took the step
    (3 sigma above resolve_step, so the allowance doubled) and the 0.1 loss was never graded;
    the same in flight, sweep_damage's rudder at 1000 m, left a 0.9 loss to be named
    floating."""
    from ucav_jsb.detector.robust import NOISE_TAU_S

    t_hit = ROBUST.robust.calibration_s + 0.3
    assert t_hit < ROBUST.robust.calibration_s + NOISE_TAU_S
    _, out = fly_synthetic(model, ih, lambda t: 1.0 if t < t_hit else 1.0 - loss, 4.0)
    for s in range(len(SURFACES)):
        (t, g), = grades(out, s)
        assert g == pytest.approx(loss)
        # graded once decisions begin, at most the acceptance later
        assert t - t_hit <= NOISE_TAU_S


def _retrim(model, tables, actuators, k_hit, span_deg, friction_nm=0.0, base_deg=1.5,
            n_s=6.0):
    """Held at base_deg (1.5 deg: 0.18-0.33 A of hinge current, growing with deflection, as
    a level-flying elevator carries ~0.2 A), then from 3 s a loss k_hit and a move of
    span_deg over 0.4 s (smoothstep), as a surface re-trims after a hit. The plant's Coulomb
    friction (motor side) draws friction_nm / C_m in the direction of motion. Returns the
    graded outputs."""
    det = FailureDetector(ROBUST, model, DT)
    fs = flight_state()
    inertia = np.array([m.j_eq_kgm2 * m.gear_ratio / m.cm_nm_per_a for m in model.motors])
    fric_a = np.array([friction_nm / m.cm_nm_per_a for m in model.motors])
    noise = np.random.default_rng(2).normal(0.0, 0.002, (round(n_s / DT), len(SURFACES)))
    for j in range(noise.shape[0]):
        t = j * DT
        x = min(max((t - T_HIT_S) / 0.4, 0.0), 1.0)
        d_deg = base_deg + span_deg * (3.0 * x * x - 2.0 * x ** 3)
        rate = span_deg * 6.0 * x * (1.0 - x) / 0.4
        acc = math.radians(span_deg) * (6.0 - 12.0 * x) / 0.16 if 0.0 < x < 1.0 else 0.0
        k = k_hit if t >= T_HIT_S else 1.0
        ih = healthy_hinge_current(tables, actuators, d_deg)
        det.update(k * ih + inertia * acc + fric_a * np.sign(rate) + noise[j],
                   np.full(len(SURFACES), math.radians(d_deg)), fs)
    return det.outputs


def test_friction_reads_as_loss_only_when_the_surface_moves_with_its_load(
        model, tables_actuators) -> None:
    """Coulomb friction opposes motion, so the current it adds (c >= 0, which a surface
    calibrated held still knows only from its prior, sd 0.03 N m) has the sign of the
    motion: it reads as more loss only while the surface moves with its aerodynamic load
    (towards unloading), as less while it moves against it — as a surface does re-trimming
    after a loss. The change test allows for the line's friction uncertainty on that side
    only. A 0.1 loss with a 0.4 deg re-trim against the load: graded 0.1 on every surface
    within 0.30 s (0.27 s; with the allowance on both sides, before: 0.39-0.60 s). A healthy
    surface on a plant with 0.03 N m of friction moving 0.4 deg with its load (the side where
    friction reads as loss) or against it: no output."""
    tables, actuators = tables_actuators
    out = _retrim(model, tables, actuators, 0.9, 0.4)
    for s in range(len(SURFACES)):
        (t, g), = grades(out, s)
        assert g == pytest.approx(0.1)
        assert 0.0 < t - T_HIT_S <= 0.30
    for span_deg in (-0.4, 0.4):
        assert _retrim(model, tables, actuators, 1.0, span_deg, friction_nm=0.03) == []


# sweep_damage_robust's level-flight aileron cases that ordinary least squares graded wrong
# once the front end's pre-filter was in: (case, surface, failure rate, altitude m, airspeed
# m/s, the case's sensor seed)
_HELD_STILL_AILERON_CASES = [
    (82, "aileron_left", 0.3, 6000.0, 200.0, 309650428),
    (94, "aileron_left", 0.6, 6000.0, 200.0, 2643861986),
    (130, "aileron_right", 0.6, 6000.0, 200.0, 2642011345),
    (142, "aileron_right", 0.9, 6000.0, 200.0, 3935144854),
]


@pytest.mark.parametrize("case, surface, failure_rate, altitude_m, airspeed_mps, seed",
                         _HELD_STILL_AILERON_CASES)
def test_a_held_still_surface_does_not_calibrate_on_its_potentiometers_noise(
        case, surface, failure_rate, altitude_m, airspeed_mps, seed) -> None:
    """In level flight an aileron is held still at ~30 mA of hinge current: the variation of
    its calibration's regressors (the model hinge current from the potentiometer, the
    friction sign from its rate) is mostly the potentiometer's noise, which the measured
    current shares (the servo loop answers it; the inertial estimate is made of it). Fitted
    by ordinary least squares on the pre-filtered front end these cases were graded 0.4, 0.5,
    0.7 and 0.8 (the line's slope / offset split off: 0.92 / +2.6 mA for 1.00 / 0 on case
    82, an ideal plant). Instrumented by the regressors 50 ms earlier, where that noise has
    decorrelated, each is graded right, with no other output — but for the 0.3 loss: at
    rest its shaft may hold the prior's 3 sigma of friction, 19 mA, more than the 9 mA the
    loss takes from this aileron's load, so the change test allows for it and gives no
    output at all (a miss, never a wrong grade)."""
    run = ucav_jsb.simulate({
        "name": f"held-still-{case}", "aircraft": "ucav", "duration_s": 9.0,
        "initial": {"altitude_m": altitude_m, "airspeed_mps": airspeed_mps,
                    "heading_deg": 0.0},
        "commands": {}, "turbulence": "none", "sensors": {"seed": seed},
        "damage": [{"at_s": 3.0, "surface": surface, "failure_rate": failure_rate}],
        "output": {"rate_hz": 10}, "detector": {"method": "robust"}})
    (event,) = run.summary["events"]
    assert run.summary["false_alarms"] == []
    if failure_rate < 0.5:
        assert (event["outcome"], event["detected_grade"]) == ("missed", None), event
        return
    assert event["outcome"] == "detected", event
    assert event["detected_grade"] == pytest.approx(failure_rate)


@pytest.mark.parametrize("failure_rate, seed", [(0.8, 4051236247), (0.9, 3826081786)])
def test_a_rudder_hit_before_its_calibration_ends_is_graded(failure_rate, seed) -> None:
    """sweep_damage_robust's cases 175 and 179: the rudder, unloaded until the bank sine
    loads it (observable from 2.24 s), is hit at 3 s, 0.24 s before its calibration ends.
    Fitted on the whole window the hit went into slope, offset and friction (a = 0.805,
    b = -4.1 mA, c = -4.4 mA on case 175), the ratio swung with the motion's sign, that swing
    was learnt as noise and the floating test named both floating. Now graded right."""
    run = ucav_jsb.simulate({
        "name": f"rudder-in-calibration-{failure_rate}", "aircraft": "ucav",
        "duration_s": 9.0,
        "initial": {"altitude_m": 6000.0, "airspeed_mps": 200.0, "heading_deg": 0.0},
        "commands": {"roll_deg": {"kind": "sine", "amplitude": 15.0, "period_s": 6.0,
                                  "start_s": 0.5}},
        "turbulence": "none", "sensors": {"seed": seed},
        "damage": [{"at_s": 3.0, "surface": "rudder", "failure_rate": failure_rate}],
        "output": {"rate_hz": 10}, "detector": {"method": "robust"}})
    (event,) = run.summary["events"]
    assert event["outcome"] == "detected", event
    assert event["detected_grade"] == pytest.approx(failure_rate)
    assert run.summary["false_alarms"] == []
