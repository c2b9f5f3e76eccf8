"""The generic flight-control law (``control.law: generic``): its design against python-control's
own closed loop and against JSBSim's response, and flights of the ucav and of JSBSim's A-4."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner
from scipy.linalg import expm

import ucav_jsb
from ucav_jsb.aircraft import aircraft_root
from ucav_jsb.cli import main
from ucav_jsb.design import flight_law as fl

UCAV = aircraft_root() / "ucav"
A4 = aircraft_root() / "A4"
SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
LEVEL = {"aircraft": "ucav", "duration_s": 8.0,
         "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0, "heading_deg": 0.0},
         "control": {"law": "generic"}, "sensors": {"seed": 1}, "turbulence": "none"}


@pytest.fixture(scope="module", params=["ucav", "A4"])
def designed(request):
    return (request.param, *fl.design_schedule(aircraft_root() / request.param, 3000.0,
                                               180.0))


def test_design_poles_are_the_closed_loops_eigenvalues(designed) -> None:
    """The poles the design states are python-control's poles of A - B K for the plant it
    designed on; every one is within the bandwidth and damping the design promises."""
    import control

    _, schedule, models = designed
    assert len(schedule.points) == len(fl.SCHEDULE_SPEED_FACTORS)
    for point, model in zip(schedule.points, models):
        a_lon, b_lon, a_lat, b_lat = fl.augmented(model)
        for a, b, k, stated in ((a_lon, b_lon, point.k_lon, point.poles_lon),
                                (a_lat, b_lat, point.k_lat, point.poles_lat)):
            closed = control.ss(a - b @ k, np.zeros((a.shape[0], 1)), np.eye(a.shape[0]), 0)
            poles = control.poles(closed)
            assert np.sort_complex(poles) == pytest.approx(np.sort_complex(stated), rel=1e-6)
            wn, zeta, _ = control.damp(closed, doprint=False)
            assert np.all(np.real(poles) < 0.0)
            assert np.min(zeta) >= fl.MIN_DAMPING
            assert np.max(wn) <= fl.MAX_POLE_RAD_S * (1 + 1e-9)


def test_the_schedule_table_is_laid_out_as_the_kernel_reads_it(designed) -> None:
    """Each row of LawSchedule.table holds TABLE_FIELDS at the kernel's offsets."""
    from ucav_jsb.control import law

    _, schedule, _ = designed
    table = schedule.table()
    for point, row in zip(schedule.points, table):
        assert len(row) == law.O_SURFACES + len(schedule.surfaces)
        assert row[law.O_ALPHA] == point.alpha_rad and row[law.O_THROTTLE] == point.throttle
        assert row[law.O_HEADING] == point.heading_gain
        assert row[law.O_RANGE:law.O_K_LON].tolist() == point.input_range.tolist()
        assert row[law.O_K_LON:law.O_K_LAT].tolist() == point.k_lon.ravel().tolist()
        assert row[law.O_K_LAT:law.O_SURFACES].tolist() == point.k_lat.ravel().tolist()
        assert row[law.O_SURFACES:].tolist() == point.surfaces_rad.tolist()


def test_rotational_rows_are_the_inverse_inertia(designed) -> None:
    """Through the allocator a roll, pitch or yaw moment demand of 1 N m gives JSBSim's angular
    accelerations of 1 N m about that axis: the onboard B agrees with JSBSim's aerodynamics
    (the design's input is the moment it asks for)."""
    from ucav_jsb.sim.airframe import Airframe
    from ucav_jsb.units import SLUGFT2_TO_KGM2

    name, _, models = designed
    af = Airframe(aircraft_root() / name, law="generic")
    af.trim(3000.0, 180.0)  # JSBSim's inertia is there once the model is initialised
    j = np.array([[af.fdm["inertia/ixx-slugs_ft2"], 0.0, -af.fdm["inertia/ixz-slugs_ft2"]],
                  [0.0, af.fdm["inertia/iyy-slugs_ft2"], 0.0],
                  [-af.fdm["inertia/ixz-slugs_ft2"], 0.0, af.fdm["inertia/izz-slugs_ft2"]]])
    expected = np.linalg.inv(j * SLUGFT2_TO_KGM2)
    for model in models:
        rows = model.b_moment[[fl.S_P, fl.S_Q, fl.S_R]]
        scale = np.max(np.abs(expected))
        assert np.max(np.abs(rows - expected)) < 0.1 * scale, (rows, expected)


def _fly_step(af, surface: int, step_rad: float, t_s: float) -> np.ndarray:
    """JSBSim's state [V, alpha, theta, q, beta, phi, p, psi, r] after t_s with one surface's
    servo input moved by step_rad from the trim and held (SI)."""
    from ucav_jsb.units import FT_TO_M

    af.trim(3000.0, 180.0)
    af.use_external_actuators(True)
    pos = np.array(af.surface_positions_rad())
    pos[surface] += step_rad
    af.write_positions_rad(pos)
    for _ in range(round(t_s / af.dt_s)):
        af.run()
    f = af.fdm
    return np.array([f["velocities/vt-fps"] * FT_TO_M, f["aero/alpha-rad"],
                     f["attitude/theta-rad"], f["velocities/q-rad_sec"], f["aero/beta-rad"],
                     f["attitude/phi-rad"], f["velocities/p-rad_sec"], f["attitude/psi-rad"],
                     f["velocities/r-rad_sec"]])


@pytest.mark.parametrize("name", ["ucav", "A4"])
def test_linearisation_predicts_jsbsims_response_to_a_small_step(name) -> None:
    """Each surface stepped 0.5 deg at the trim: JSBSim's change of the state after 0.3 s,
    against the linear model's, x(t) = int_0^t exp(A s) ds B du."""
    from ucav_jsb.control import ControlEffectiveness
    from ucav_jsb.sim.airframe import Airframe
    from ucav_jsb.sim.lockstep import load_actuators_for

    d = aircraft_root() / name
    af = Airframe(d, 0.001, law="generic")
    trim = af.trim(3000.0, 180.0)
    travel = np.array([p.travel_rad for p in load_actuators_for(d)])
    model, _ = fl.linearise(af, ControlEffectiveness.from_aircraft(d), travel, trim)
    t, du = 0.3, math.radians(0.5)
    m = np.zeros((10, 10))
    m[:9, :9] = model.a
    base = _fly_step(af, 0, 0.0, t)
    for j in range(model.b_surface.shape[1]):
        m[:9, 9] = model.b_surface[:, j]
        predicted = expm(m * t)[:9, 9] * du
        flown = _fly_step(af, j, du, t) - base
        # the rate of the axis the surface moves most to within 5 % of the prediction, the
        # other two rates and alpha, beta to within 5 % of that rate (per second)
        rates = [fl.S_P, fl.S_Q, fl.S_R]
        main_axis = rates[int(np.argmax(np.abs(predicted[rates])))]
        top = abs(predicted[main_axis])
        assert flown[main_axis] == pytest.approx(predicted[main_axis], rel=0.05), j
        for s in (fl.S_P, fl.S_Q, fl.S_R, fl.S_ALPHA, fl.S_BETA):
            assert abs(flown[s] - predicted[s]) <= 0.05 * top, (j, s, flown[s], predicted[s])


def test_ucav_with_the_generic_law_holds_attitude_through_a_loss() -> None:
    """Level flight, half of elevator_left lost at 3 s: pitch within 0.5 deg of its command,
    wings within 1 deg of level, sideslip under 0.5 deg, airspeed within 1 m/s, and the loss
    graded right."""
    d = {**LEVEL, "damage": [{"at_s": 3.0, "surface": "elevator_left",
                              "failure_rate": 0.5}]}
    res = ucav_jsb.simulate(ucav_jsb.load_scenario(d))
    ts = res.timeseries
    assert res.summary["completed"]
    assert (ts["theta_deg"] - ts["pitch_cmd_deg"]).abs().max() < 0.5
    assert ts["phi_deg"].abs().max() < 1.0
    assert ts["beta_deg"].abs().max() < 0.5
    assert (ts["airspeed_mps"] - 180.0).abs().max() < 1.0
    assert res.summary["events"][0]["outcome"] == "detected"
    assert res.summary["events"][0]["detected_grade"] == pytest.approx(0.5)


def test_ucav_generic_law_tracks_a_pitch_step_and_a_bank() -> None:
    """Pitch 2 deg above the trim and a 10 deg bank held for 6 s: within 0.5 deg and 1 deg of
    each at the end (the heading hold is off with a bank command and no heading)."""
    d = {**LEVEL, "commands": {"pitch_deg": 3.0, "roll_deg": 10.0}}
    res = ucav_jsb.simulate(ucav_jsb.load_scenario(d))
    ts = res.timeseries
    end = ts[ts.index >= 6.0]
    assert (end["theta_deg"] - 3.0).abs().max() < 0.5
    assert (end["phi_deg"] - 10.0).abs().max() < 1.0


def test_the_default_law_is_the_aircrafts_bit_for_bit() -> None:
    """Paper Fig. 7 (to 10 s, through its first hit) with control.law aircraft written out is
    the default flight, to the bit."""
    data = yaml.safe_load((SCENARIOS / "paper_fig7_constant.yaml").read_text())
    data["duration_s"] = 10.0
    data["damage"] = [e for e in data["damage"] if e["at_s"] < data["duration_s"]]
    plain = ucav_jsb.simulate(ucav_jsb.load_scenario(data, base_dir=SCENARIOS))
    data["control"] = {"law": "aircraft"}
    given = ucav_jsb.simulate(ucav_jsb.load_scenario(data, base_dir=SCENARIOS))
    assert np.array_equal(plain.to_pandas().to_numpy(), given.to_pandas().to_numpy(),
                          equal_nan=True)


def _validate(tmp_path: Path, data: dict) -> tuple[int, str]:
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump(data))
    res = CliRunner().invoke(main, ["validate", str(f)])
    return res.exit_code, res.stderr


def test_bad_law_exits_2_naming_the_key(tmp_path) -> None:
    code, err = _validate(tmp_path, {**LEVEL, "control": {"law": "generik"}})
    assert code == 2 and ": control.law:" in err and "did you mean 'generic'" in err, err
    a4 = {**LEVEL, "aircraft": "A4", "control": {}}
    code, err = _validate(tmp_path, a4)
    line = next(ln for ln in err.splitlines() if ": control.law:" in ln)
    assert code == 2 and "fly it with control: {law: generic}" in line, err
    assert _validate(tmp_path, {**a4, "control": {"law": "generic"}})[0] == 0


def test_a4_flies_its_shipped_damage_scenario() -> None:
    """JSBSim's A-4, no law of its own, through scenarios/a4_generic_damage.yaml: the loss
    graded right, the flight completed without a false alarm."""
    res = ucav_jsb.simulate(ucav_jsb.load_scenario(SCENARIOS / "a4_generic_damage.yaml"))
    assert res.summary["completed"], res.summary["error"]
    ev = res.summary["events"][0]
    assert ev["outcome"] == "detected" and ev["detected_grade"] == pytest.approx(0.5)
    assert res.summary["false_alarms"] == []


def test_shipped_a4_is_what_derive_a4_writes() -> None:
    """aircraft/A4 is scripts/derive_a4.py's output on the installed JSBSim's A-4, licence
    and notice included."""
    import subprocess
    import sys

    repo = Path(__file__).resolve().parents[1]
    res = subprocess.run([sys.executable, str(repo / "scripts" / "derive_a4.py"), "--check"],
                         capture_output=True, text=True, timeout=300, check=False)
    assert res.returncode == 0, res.stdout + res.stderr
    head = (A4 / "A4.xml").read_text()[:2000]
    assert "GNU Lesser General Public License 2.1" in head
    assert "GNU LESSER GENERAL PUBLIC LICENSE" in (A4 / "LICENSE-JSBSim.txt").read_text()


def test_generic_law_through_the_reconfiguring_allocator() -> None:
    """The generic law's command re-allocated by the flight computer (allocation wls,
    reconfigure truth): 80 % of elevator_left lost at 3 s, the flight holds pitch within
    0.5 deg and the allocation logs the loss at the fault."""
    d = {**LEVEL, "control": {"law": "generic", "allocation": "wls", "reconfigure": "truth"},
         "detector": {"method": "none"},
         "damage": [{"at_s": 3.0, "surface": "elevator_left", "failure_rate": 0.8}]}
    res = ucav_jsb.simulate(ucav_jsb.load_scenario(d))
    ts = res.timeseries
    assert res.summary["completed"], res.summary["error"]
    assert (ts["theta_deg"] - ts["pitch_cmd_deg"]).abs().max() < 0.5
    assert [(r["surface"], r["failure_rate"]) for r in res.summary["reallocations"]] == [
        ("elevator_left", pytest.approx(0.8))]


def test_generic_law_on_an_aircraft_with_an_unmoved_axis_exits_2(tmp_path) -> None:
    """The generic law allocates moments: an aircraft whose surfaces move no yaw (the ucav
    without their yawing moments) is refused, naming control.law and the axis."""
    from ucav_surfaces import yawless_ucav

    craft = yawless_ucav(tmp_path)
    code, err = _validate(tmp_path, {**LEVEL, "aircraft": str(craft)})
    line = next(ln for ln in err.splitlines() if ": control.law:" in ln)
    assert code == 2 and "yaw" in line, err
