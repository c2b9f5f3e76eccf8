"""The flight computer acting on the diagnosis: the control block's checks, the allocating
command path (``ucav_jsb.sim.flight_computer``) and the recovery figures of each event
(``ucav_jsb.results.recovery``)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

import ucav_jsb
from ucav_jsb.aircraft import aircraft_root
from ucav_jsb.cli import main
from ucav_jsb.control import ControlEffectiveness, WlsAllocator
from ucav_jsb.results import recovery as rc
from ucav_jsb.results.columns import column_names
from ucav_jsb.sim.flight_computer import EPSILON, FlightComputer
from ucav_jsb.sim.lockstep import load_actuators_for
from ucav_surfaces import yawless_ucav

UCAV = aircraft_root() / "ucav"
# The manoeuvre: the ucav at 3000 m / 180 m/s in a 20 deg bank sine, no detector.
BANK_SINE = {
    "aircraft": "ucav", "duration_s": 13.0,
    "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0, "heading_deg": 0.0},
    "commands": {"roll_deg": {"kind": "sine", "amplitude": 20.0, "period_s": 10.0}},
    "sensors": {"seed": 1}, "detector": {"method": "none"},
}


def fly(control: dict, damage: list | None = None, **changes) -> ucav_jsb.RunResult:
    d = {**BANK_SINE, **changes, "control": control, "damage": damage or []}
    return ucav_jsb.simulate(ucav_jsb.load_scenario(d))


# -- the control block ---------------------------------------------------------------------

def _validate(tmp_path: Path, control: dict, aircraft: str = "ucav") -> tuple[int, str]:
    f = tmp_path / "s.yaml"
    f.write_text(yaml.safe_dump({**BANK_SINE, "aircraft": aircraft, "control": control}))
    res = CliRunner().invoke(main, ["validate", str(f)])
    return res.exit_code, res.stderr


@pytest.mark.parametrize("control, key, words", [
    ({"allocation": "wsl"}, "control.allocation", "did you mean 'wls'"),
    ({"allocation": "wls", "reconfigure": "oracle"}, "control.reconfigure", "one of: none"),
    ({"allocation": "wls", "reconfigure": "truth", "latency_s": -0.1}, "control.latency_s",
     ">= 0"),
    ({"allocation": "wls", "reconfigure": "detector", "latency_s": 0.2}, "control.latency_s",
     "truth alone"),
    ({"reconfigure": "truth"}, "control.reconfigure", "needs allocation: wls"),
    ({"allocation": "wls", "reconfigure": "detector"}, "control.reconfigure",
     "detector.method is 'none'"),
])
def test_bad_control_exits_2_naming_the_key(tmp_path, control, key, words) -> None:
    code, err = _validate(tmp_path, control)
    assert code == 2
    line = next(ln for ln in err.splitlines() if f": {key}:" in ln)
    assert words in line, err


def test_wls_on_an_aircraft_with_an_unmoved_axis_exits_2(tmp_path) -> None:
    craft = yawless_ucav(tmp_path)  # nothing moves yaw
    assert ControlEffectiveness.from_aircraft(craft).at(1.0e4, 0.5)[2].tolist() == [0.0] * 5
    code, err = _validate(tmp_path, {"allocation": "wls"}, aircraft=str(craft))
    assert code == 2
    assert ": control.allocation:" in err and "yaw" in err, err
    assert _validate(tmp_path, {"allocation": "mixer"}, aircraft=str(craft))[0] == 0


def test_a_default_control_block_leaves_the_scenario_as_it_was() -> None:
    plain = ucav_jsb.load_scenario(BANK_SINE)
    given = ucav_jsb.load_scenario({**BANK_SINE, "control": {"allocation": "mixer",
                                                             "reconfigure": "none"}})
    assert "control" not in plain.to_dict() and plain.to_dict() == given.to_dict()
    wls = ucav_jsb.load_scenario({**BANK_SINE, "control": {"allocation": "wls"}})
    assert wls.to_dict()["control"]["allocation"] == "wls"
    assert ucav_jsb.load_scenario(wls.to_dict()) == wls


# -- the command path ----------------------------------------------------------------------

def test_mixer_flight_is_the_flight_without_a_control_block() -> None:
    short = {**BANK_SINE, "duration_s": 2.0}
    plain = ucav_jsb.simulate(ucav_jsb.load_scenario(short))
    mixer = fly({"allocation": "mixer"}, duration_s=2.0)
    assert plain.timeseries.equals(mixer.timeseries)
    assert ["time_s", *plain.timeseries.columns] == column_names(False, plain.surfaces)
    assert "reallocations" not in plain.summary


@pytest.fixture(scope="module")
def healthy_pair() -> tuple[ucav_jsb.RunResult, ucav_jsb.RunResult]:
    return fly({"allocation": "mixer"}, duration_s=6.0), fly({"allocation": "wls"},
                                                              duration_s=6.0)


def test_wls_without_a_fault_flies_the_mixers_command(healthy_pair) -> None:
    mixer, wls = healthy_pair
    for s in mixer.surfaces:
        # within the solver's tolerance (the allocator's answer is the law's when it can be)
        assert np.max(np.abs(wls[f"{s}_cmd_deg"] - mixer[f"{s}_cmd_deg"])) < 1e-9, s
        assert np.array_equal(wls[f"{s}_cmd_law_deg"], wls[f"{s}_cmd_deg"]), s
        assert np.all(wls[f"{s}_alloc_effectiveness"] == 1.0)
    assert wls.summary["reallocations"] == []


def test_the_flying_wings_elevon_mixing_goes_through_the_same_allocator() -> None:
    # its mixer's pseudo-inverse elevon command is the law's command the allocator starts
    # from; healthy, the allocator gives it back, the one-way drag rudders within the part
    # of their travel that moves them
    wing = {"aircraft": "flying_wing", "duration_s": 3.0}
    mixer, wls = (fly({"allocation": a}, **wing) for a in ("mixer", "wls"))
    for s in mixer.surfaces:
        assert np.max(np.abs(wls[f"{s}_cmd_deg"] - mixer[f"{s}_cmd_deg"])) < 1e-9, s
    design = load_actuators_for(aircraft_root() / "flying_wing")
    fc = FlightComputer(ControlEffectiveness.from_aircraft(aircraft_root() / "flying_wing"),
                        [p.travel_rad for p in design], [p.no_load_rate_rad_s for p in design],
                        0.001, "none", 0.0, "isa", (3000.0, 180.0), np.zeros(6))
    assert fc.travel_lo[4:].tolist() == [0.0, 0.0]  # a drag rudder opens one way
    assert np.allclose(fc.travel_lo[:4], -np.array([p.travel_rad for p in design[:4]]))


def _flight_computer(mode: str = "truth") -> FlightComputer:
    design = load_actuators_for(UCAV)
    return FlightComputer(ControlEffectiveness.from_aircraft(UCAV),
                          [p.travel_rad for p in design], [p.no_load_rate_rad_s for p in design],
                          0.001, mode, 0.0, "isa", (3000.0, 180.0), np.zeros(5))


def test_the_solver_returns_the_law_command_on_the_healthy_model() -> None:
    # the allocator itself, on the flight computer's own scaled B and demand, with no short
    # cut: u_law inside a wide box comes back to the solver's round-off
    fc = _flight_computer()
    rng = np.random.default_rng(3)
    alloc = WlsAllocator(5, 3, 1.0, 1.0, EPSILON)
    for _ in range(20):
        u = rng.uniform(-0.3, 0.3, 5)
        demand = fc._axis_scale * (fc._b @ u)
        got = alloc.solve(fc._b_scaled, demand, fc.travel_lo, fc.travel_hi, u)
        assert np.max(np.abs(got - u)) < 1e-12


def test_a_known_loss_makes_up_the_lost_moment() -> None:
    # truth: elevator_left lost 60 %; the allocation gives the healthy model's moment with
    # the damaged column whenever the box allows it
    fc = _flight_computer()
    law = np.array([-0.05, -0.05, 0.02, -0.02, 0.01])
    fc.u_prev[:] = law
    fc.reach[:] = fc._rate_dt[:] = 1.0  # no rate limit in this check
    fc.truth_event(0.0, 0, "loss", True, 0.6)
    cmd = law.copy()
    fc.step(0, cmd, None)
    damaged = fc._axis_scale[:, None] * fc._b * np.array([0.4, 1.0, 1.0, 1.0, 1.0])
    demand = fc._axis_scale * (fc._b @ law)
    residual = damaged @ cmd - demand
    # interior optimum of ||D (B_r u - v)||^2 + eps ||u - u_law||^2: its gradient vanishes,
    # so the moment missed is eps-small against the moment the loss took
    assert np.all((cmd > fc._lo) & (cmd < fc._hi))
    assert np.allclose(damaged.T @ residual + EPSILON * (cmd - law), 0.0, atol=1e-15)
    lost = np.linalg.norm(demand - damaged @ law)
    assert np.linalg.norm(residual) < 1e-4 * lost
    assert fc.reallocations == [{"time_s": 0.0, "surface": "elevator_left", "kind": "loss",
                                 "failure_rate": 0.6}]


def test_the_step_without_the_solver_is_the_solvers_answer() -> None:
    # a loss and a surface held: the optimum without bounds, taken when it is inside the box,
    # against the allocator solving the same problem from scratch; a step whose optimum
    # leaves the box goes to the solver
    fc = _flight_computer()
    fc.truth_event(0.0, 0, "loss", True, 0.5)
    fc.truth_event(0.0, 2, "stuck", True)
    rng = np.random.default_rng(7)
    law = np.array([-0.03, -0.03, 0.0, 0.0, 0.0])
    fc.u_prev[:] = law
    calls = []
    for k in range(400):
        law = law + rng.normal(0.0, 2e-4, 5)
        if k == 300:
            law[1] = 0.5  # beyond the right elevator's travel and reach: saturated
        cmd = law.copy()
        before = fc.solver_calls
        fc.step(k, cmd, None)
        calls.append(fc.solver_calls - before)
        reference = WlsAllocator(5, 3, 1.0, 1.0, EPSILON).solve(
            fc._b_scaled, fc._demand, fc._lo, fc._hi, fc.u_law)
        assert np.max(np.abs(cmd - reference)) < 1e-9, k
    # after the first steps' rate-limited transient to the new allocation, no solver until
    # the saturation
    assert sum(calls[20:300]) == 0 and calls[300] == 1


@pytest.mark.parametrize("source", ["isa", "pitot"])
def test_b_rebuilt_in_the_kernel_is_the_onboard_models(source) -> None:
    # the compiled rebuild against the onboard model's own Python entry at the air data
    # computed apart: the ISA at the measured altitude and airspeed, or the probe's pressures
    from ucav_jsb.detector.airdata import pitot_mach, pitot_qbar
    from ucav_jsb.detector.isa import isa

    design = load_actuators_for(UCAV)
    ce = ControlEffectiveness.from_aircraft(UCAV)
    fc = FlightComputer(ce, [p.travel_rad for p in design],
                        [p.no_load_rate_rad_s for p in design], 0.001, "truth", 0.0, source,
                        (3000.0, 180.0), np.zeros(5))
    fc._flight_state = np.array([6500.0, 205.0, 0.06, -0.02, 0, 0, 0, 0, 0, 0], float)
    fc._pitot = np.array([44000.0, 71000.0])
    fc.u_prev[:] = [0.05, -0.02, 0.1, -0.1, 0.03]
    fc._build_b()
    if source == "pitot":
        qbar, mach = pitot_qbar(44000.0, 71000.0), pitot_mach(44000.0, 71000.0)
    else:
        air = isa(6500.0)
        qbar = 0.5 * air["density_kgm3"] * 205.0**2
        mach = 205.0 / air["speed_of_sound_mps"]
    expected = ce.at(qbar, mach, 0.06, -0.02, fc.u_prev.copy())
    assert np.allclose(fc._b, expected, rtol=1e-12, atol=0.0)


def test_the_kernels_allocation_is_the_python_flight_computers() -> None:
    # an on_sample watcher sends every step through FlightComputer.step in Python; without
    # it the step kernel rebuilds B and allocates, and Python runs only where a change
    # waits for its latency: the same flight to the bit, a held surface's correction included
    d = {**BANK_SINE, "duration_s": 4.0, "detector": {"method": "none", "qbar_source": "pitot"},
         "control": {"allocation": "wls", "reconfigure": "truth", "latency_s": 0.0137},
         "damage": [{"at_s": 1.0, "surface": "elevator_left", "failure_rate": 0.5},
                    {"at_s": 2.0021, "surface": "aileron_right", "kind": "stuck"}]}
    kernel = ucav_jsb.simulate(ucav_jsb.load_scenario(d))
    python = ucav_jsb.simulate(ucav_jsb.load_scenario(d), on_sample=lambda s, o: None)
    assert kernel.completed and python.completed
    assert np.array_equal(kernel.timeseries.to_numpy(), python.timeseries.to_numpy(),
                          equal_nan=True)
    assert kernel.summary["reallocations"] == python.summary["reallocations"]


def test_no_authority_is_allocated_as_a_floating_surface() -> None:
    # the detector's no_authority (floating, or a loss of all of it): the surface leaves the
    # allocation, its column zeroed and its command held, as the truth's floating surface does
    # under reconfigure truth; both flight computers then command the same
    from ucav_jsb.faults import DIAGNOSIS_CODE

    law = np.array([-0.04, -0.03, 0.02, -0.02, 0.01])
    truth = _flight_computer("truth")
    det = _flight_computer("detector")
    for fc in (truth, det):
        fc.u_prev[:] = law
        fc.reach[:] = fc._rate_dt[:] = 1.0
    truth.truth_event(0.0, 2, "floating", True)
    kinds = np.zeros(5)
    kinds[2] = DIAGNOSIS_CODE["no_authority"]
    det.diagnose(0, {"fault_kind": kinds, "grade": np.zeros(5), "failure_est": np.zeros(5)})
    for k in range(3):
        cmd_t, cmd_d = law.copy(), law.copy()
        truth.step(k, cmd_t, None)
        det.step(k, cmd_d, None)
        assert np.array_equal(cmd_t, cmd_d)
    assert det.scale[2] == 0.0 and truth.scale[2] == 0.0
    assert det.pin[2] == truth.pin[2]
    assert det.reallocations == [{"time_s": 0.0, "surface": "aileron_left",
                                  "kind": "no_authority", "failure_rate": 0.0}]


@pytest.fixture(scope="module")
def aileron_hardover() -> dict[str, ucav_jsb.RunResult]:
    dmg = [{"at_s": 3.0, "surface": "aileron_left", "kind": "hardover", "direction": 1}]
    return {m: fly(c, dmg) for m, c in (
        ("none", {"allocation": "mixer"}),
        ("truth", {"allocation": "wls", "reconfigure": "truth"}))}


def test_an_aileron_hardover_is_survived_with_reconfiguration_only(aileron_hardover) -> None:
    none = aileron_hardover["none"].summary["events"][0]
    truth = aileron_hardover["truth"].summary["events"][0]
    assert none["recovery"]["recoverable"] and truth["recovery"]["recoverable"]
    assert not none["recovery"]["survived"]
    assert truth["recovery"]["survived"]
    assert truth["recovery"]["peak_attitude_error_deg"] < 0.2 * none["recovery"][
        "peak_attitude_error_deg"]
    # the elevators, which roll the aircraft too, are used differentially
    ts = aileron_hardover["truth"].timeseries
    late = ts.index > 4.0
    assert np.max(np.abs(ts.elevator_left_cmd_deg - ts.elevator_right_cmd_deg)[late]) > 2.0
    assert truth["reallocation_time_s"] == pytest.approx(0.001)  # the next step's command
    assert aileron_hardover["truth"].summary["reallocations"][0]["kind"] == "hardover"


def test_an_elevator_hardover_trailing_edge_down_is_beyond_the_remaining_surfaces() -> None:
    # The left elevator at its +25 deg stop (nose down) against the right one at its -25 deg
    # stop leaves no nose-up moment for the trim: no allocation can hold the aircraft, and
    # the attainable-set test says so before the flight shows it.
    dmg = [{"at_s": 3.0, "surface": "elevator_left", "kind": "hardover", "direction": 1}]
    for control in ({"allocation": "mixer"}, {"allocation": "wls", "reconfigure": "truth"}):
        ev = fly(control, dmg).summary["events"][0]["recovery"]
        assert ev["recoverable"] is False and ev["survived"] is False
        assert ev["altitude_lost_m"] > 300.0


# -- the recovery figures ------------------------------------------------------------------

def _synthetic_record() -> dict[str, np.ndarray]:
    t = np.arange(2001) * 0.01  # 0 .. 20 s at 100 Hz
    zero = np.zeros_like(t)
    theta, phi = np.full_like(t, 2.0), zero.copy()
    theta[500:700] += 6.0  # 6 deg pitch error for 2 s from the fault at 5 s
    phi[700:800] = 3.0  # then 3 deg of bank error for 1 s
    alt = np.full_like(t, 3000.0)
    alt[500:801] = 3000.0 - 50.0 * np.sin(np.pi * np.arange(301) / 300)  # down 50 m, back
    return {"time_s": t, "theta_deg": theta, "pitch_cmd_deg": np.full_like(t, 2.0),
            "phi_deg": phi, "roll_cmd_deg": zero, "psi_deg": zero, "heading_cmd_deg": zero,
            "altitude_m": alt}


def test_recovery_figures_of_a_synthetic_record_by_hand() -> None:
    r = _synthetic_record()
    err = rc.attitude_error_deg(r["theta_deg"], r["pitch_cmd_deg"], r["phi_deg"],
                                r["roll_cmd_deg"], r["psi_deg"], r["heading_cmd_deg"], True)
    got = rc.assess(r["time_s"], err, r["altitude_m"], r["phi_deg"], r["theta_deg"], 5.0,
                    10.0, None)
    # window 5.00 .. 15.00 s: 1001 samples, 200 at 6 deg, 100 at 3 deg, the rest 0
    assert got["rms_attitude_error_deg"] == pytest.approx(math.sqrt((200 * 36 + 100 * 9)
                                                                    / 1001), rel=1e-12)
    assert got["peak_attitude_error_deg"] == 6.0
    assert got["recovery_time_s"] == pytest.approx(2.0)  # the last sample above 5 deg: 6.99 s
    assert got["altitude_lost_m"] == pytest.approx(50.0)
    assert got["assessed_s"] == pytest.approx(10.0)
    assert got["survived"] is True
    # failing inside the window, or still outside the band at its end, is not surviving
    assert rc.assess(r["time_s"], err, r["altitude_m"], r["phi_deg"], r["theta_deg"], 5.0,
                     10.0, 12.0)["survived"] is False
    late = rc.assess(r["time_s"], err, r["altitude_m"], r["phi_deg"], r["theta_deg"], 5.0,
                     1.5, None)
    assert late["recovery_time_s"] is None and late["survived"] is False


def test_the_heading_error_counts_wrapped_and_only_when_held() -> None:
    one = np.ones(1)
    assert rc.attitude_error_deg(one * 0, one * 0, one * 0, one * 0, one * 359.0, one * 1.0,
                                 True)[0] == pytest.approx(2.0)
    assert rc.attitude_error_deg(one * 3, one * 0, one * 4, one * 0, one * 90.0, one * 0.0,
                                 False)[0] == pytest.approx(5.0)


def test_attainable_demands_of_a_hand_solved_case() -> None:
    # three surfaces, one per axis, travel +-1: the set is the cube [-1, 1]^3
    b = np.eye(3)
    lo, hi = -np.ones(3), np.ones(3)
    stop = np.ones(3)
    names = ("a", "b", "c")
    inside = np.array([[0.7, 0.3, -0.9], [0.0, 0.0, 0.0]])
    assert rc.demands_inside(b, lo, hi, inside)
    # a 50 % loss of a: roll within +-0.5 only
    faults = rc.faults_in_force([{"surface": "a", "at_s": 1.0, "kind": "loss",
                                  "failure_rate": 0.5}], 1.0)
    b2, lo2, hi2 = rc.remaining_surfaces(b, names, faults, lo, hi, stop, np.zeros(3),
                                         np.zeros(3))
    assert not rc.demands_inside(b2, lo2, hi2, inside)
    assert rc.demands_inside(b2, lo2, hi2, inside * [0.5 / 0.7, 1, 1])
    # b stuck at 0.3 rad: pitch is 0.3, nothing else
    faults = rc.faults_in_force([{"surface": "b", "at_s": 1.0, "kind": "stuck"}], 1.0)
    b3, lo3, hi3 = rc.remaining_surfaces(b, names, faults, lo, hi, stop,
                                         np.array([0.0, 0.3, 0.0]), np.zeros(3))
    assert rc.demands_inside(b3, lo3, hi3, inside[:1])
    assert not rc.demands_inside(b3, lo3, hi3, np.array([[0.7, 0.2, -0.9]]))
    # a fault that cleared before the time asked about is not in force
    assert rc.faults_in_force([{"surface": "b", "at_s": 1.0, "kind": "stuck", "end_s": 2.0}],
                              3.0) == {}


@pytest.mark.parametrize("n, pinned", [(5, 0), (6, 2), (3, 1), (2, 0)])
def test_demands_inside_agrees_with_attainable_point_by_point(n, pinned) -> None:
    from ucav_jsb.control import attainable

    rng = np.random.default_rng(n * 10 + pinned)
    seen = set()
    for _ in range(5):
        b = rng.normal(size=(3, n)) * [[1e5], [3e5], [2e5]]
        lo, hi = -rng.uniform(0.1, 0.5, n), rng.uniform(0.1, 0.5, n)
        lo[:pinned] = hi[:pinned] = rng.uniform(-0.1, 0.1, pinned)  # held surfaces
        u = rng.uniform(1.3 * lo, 1.3 * hi, (40, n))
        u[::2, :pinned] = lo[:pinned]  # half the points with the held surfaces where held
        pts = u @ b.T
        each = [attainable(b, lo, hi, p) for p in pts]
        seen.update(each)
        assert [rc.demands_inside(b, lo, hi, p[None, :]) for p in pts] == each
        assert rc.demands_inside(b, lo, hi, pts[np.array(each, dtype=bool)])
        assert rc.demands_inside(b, lo, hi, pts) == all(each)
    assert seen == {True, False}  # both kinds of point were tested


def test_recovery_reaches_the_events_frame_and_the_sweep_columns(aileron_hardover) -> None:
    from ucav_jsb.results.sweep_summary import summary_rows

    res = aileron_hardover["truth"]
    frame = res.events
    for key in (*rc.RECOVERY_KEYS, "reallocation_time_s"):
        assert key in frame.columns
    assert bool(frame.loc[0, "survived"]) is True
    row = summary_rows([{"index": 0, "case_id": "x", "status": "ok", "values": {},
                         "summary": res.summary}], [])[0]
    assert row["survived"] is True and row["recovery_time_s"] == frame.loc[0,
                                                                           "recovery_time_s"]


def _one_axis_record(t: np.ndarray, u_deg: np.ndarray) -> dict:
    zero = np.zeros_like(t)
    return {"time_s": t, "theta_deg": zero, "pitch_cmd_deg": zero, "phi_deg": zero,
            "roll_cmd_deg": zero, "psi_deg": zero, "heading_cmd_deg": zero,
            "altitude_m": zero + 1000.0, "airspeed_mps": zero + 150.0, "alpha_deg": zero,
            "beta_deg": zero, "s_pos_deg": u_deg, "s_cmd_deg": u_deg}


def test_the_recoverable_window_leaves_out_the_start_up() -> None:
    # one surface moving one axis by 1 N m per rad; a loss of 0.5 halves its reach of
    # +-0.2 rad to +-0.1 N m. The law asked 0.15 rad in the first second only, 0.05 after.
    t = np.arange(0.0, 8.0, 0.01)
    u_deg = np.where(t < rc.STARTUP_S, math.degrees(0.15), math.degrees(0.05))
    rec = _one_axis_record(t, u_deg)
    lo, hi = np.array([-0.2]), np.array([0.2])
    ev = {"at_s": 4.0, "surface": "s", "failure_rate": 0.5}
    got = rc.event_recovery(ev, [ev], rec, ["s"], False, 10.0, None,
                            lambda *a: np.array([[1.0], [0.0], [0.0]]), lo, hi, hi)
    assert got["recoverable"] is True  # 0.05 < 0.1: the start-up's 0.15 is not asked
    late = dict(ev, at_s=4.5)  # a window of 3 s, [1.5, 4.5] s: the same
    assert rc.event_recovery(late, [late], rec, ["s"], False, 3.0, None,
                             lambda *a: np.array([[1.0], [0.0], [0.0]]), lo, hi,
                             hi)["recoverable"] is True
    # a fault inside the start-up is judged by the demand at the fault alone
    early = dict(ev, at_s=0.5)
    assert rc.event_recovery(early, [early], rec, ["s"], False, 3.0, None,
                             lambda *a: np.array([[1.0], [0.0], [0.0]]), lo, hi,
                             hi)["recoverable"] is False  # 0.15 > 0.1
    rec_low = _one_axis_record(t, np.where(t <= 0.5 + 1e-9, math.degrees(0.05),
                                           math.degrees(0.15)))
    assert rc.event_recovery(early, [early], rec_low, ["s"], False, 3.0, None,
                             lambda *a: np.array([[1.0], [0.0], [0.0]]), lo, hi,
                             hi)["recoverable"] is True
