"""The control-effectiveness matrix B from the onboard model (ucav_jsb/control/effectiveness.py).

Independent references:
- JSBSim's own aerodynamic moments (``moments/{l,m,n}-aero-lbsft``, ft*lbf about the CG, body
  axes) under a small deflection of one surface at a time, at the same flight state, for the
  ucav and the flying wing, trimmed and manoeuvring; B is evaluated from the XML by the
  module's own interpreter at the q-bar, Mach, alpha and beta JSBSim reports for that step;
- exact unit definitions written out here (1 ft = 0.3048 m, 1 lbf = 4.4482216152605 N);
- central differences of the module's moments against its forward-mode B (the derivative
  code against the value code).

"Same flight state": as in tests/test_airframe.py, each configuration is flown from the same
deterministic trim (and the same manoeuvre after it), then one step with the chosen
positions. JSBSim integrates that step with the previous accelerations before it evaluates
the aerodynamics, so alpha, q-bar, the rates and alpha-dot are the same for every
configuration and a moment difference is the surfaces' alone.

The boundary: the control package imports nothing of the simulation, configuration or
results side, checked as tests/test_detector.py checks the detector.
"""

from __future__ import annotations

import inspect
import math
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from import_scan import imported_modules

from ucav_jsb.aircraft import aircraft_root
from ucav_jsb.control.effectiveness import (N_FLIGHT_INPUTS, ROWS, ControlEffectiveness,
                                            EffectivenessError, Program, controllability_of,
                                            evaluate, moment_terms, run_nodes)

REPO = Path(__file__).resolve().parents[1]
CONTROL_DIR = REPO / "ucav_jsb" / "control"

FT = 0.3048
LBF = 4.4482216152605
PSF_TO_PA = LBF / FT**2
FTLBF_TO_NM = LBF * FT
DT = 0.001


# ------------------------------------------------------------------------------------------
# The boundary
# ------------------------------------------------------------------------------------------

FORBIDDEN_MODULES = ("jsbsim", "ucav_jsb.sim", "ucav_jsb.config", "ucav_jsb.results",
                     "ucav_jsb.batch", "ucav_jsb.api", "ucav_jsb.viz", "ucav_jsb.cli",
                     "ucav_jsb.live")


def test_importing_and_using_the_control_package_loads_no_truth_side_module() -> None:
    code = ("import sys, numpy as np\n"
            "import ucav_jsb.control as c\n"
            "from ucav_jsb.aircraft import aircraft_root\n"
            "ce = c.ControlEffectiveness.from_aircraft(aircraft_root() / 'ucav')\n"
            "b = ce.at(15000.0, 0.5, 0.02)\n"
            "c.wls_alloc(b, np.zeros(3), -np.ones(5), np.ones(5))\n"
            "bad = [m for m in sys.modules if any(m == f or m.startswith(f + '.') for f in "
            + repr(FORBIDDEN_MODULES) + ")]\n"
            "assert not bad, bad\n"
            "print('ok')\n")
    r = subprocess.run([sys.executable, "-c", code], check=False, capture_output=True,
                       text=True, cwd=str(REPO), timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "ok"


def test_control_sources_import_nothing_of_the_truth_side() -> None:
    files = sorted(CONTROL_DIR.glob("*.py"))
    assert {f.name for f in files} >= {"__init__.py", "allocation.py", "effectiveness.py"}
    for f in files:
        mods = imported_modules(f, ("ucav_jsb", "control"))
        assert mods, f"{f.name}: found no imports at all (parser broken?)"
        for m in mods:
            for bad in FORBIDDEN_MODULES:
                assert m != bad and not m.startswith(bad + "."), f"{f.name} imports {m}"
            assert "jsbsim" not in m.lower(), f"{f.name} imports {m}"
        text = f.read_text()
        for needle in ("import jsbsim", "from jsbsim", "from ..sim", "from ..config",
                       "from ..results", "from ..batch", "from ..api", "ucav_jsb.sim",
                       "ucav_jsb.config", "ucav_jsb.results", "import lockstep"):
            assert needle not in text, f"{f.name} contains {needle!r}"


def test_import_scan_resolves_the_control_packages_relative_imports() -> None:
    mods = imported_modules(CONTROL_DIR / "effectiveness.py", ("ucav_jsb", "control"))
    assert "ucav_jsb.aircraft" in mods and "ucav_jsb.units" in mods


# ------------------------------------------------------------------------------------------
# B against JSBSim
# ------------------------------------------------------------------------------------------

MOMENT_KEYS = ("roll_moment_ftlbf", "pitch_moment_ftlbf", "yaw_moment_ftlbf")
STATE_KEYS = ("qbar_psf", "mach", "alpha_rad", "beta_rad")
# A deflection step well inside one segment of every table the surfaces' terms use (the
# drag rudders' tables step by 2.5-5 deg). Every moment term is linear in its surface's
# position, or piecewise linear in it (those tables, stepped inside one segment), so the
# one-sided difference is the derivative itself, up to the round-off of the summed moments:
# 2e-16 of totals up to 1e5 ft*lbf against changes down to ~50 ft*lbf (a drag rudder's), so
# 1e-12 of the column at worst. Where no term exists, JSBSim's CG (a weighted mean) sits
# 1e-14 ft off the reference point and a drag change leaves a 1e-13 ft*lbf moment.
STEP_RAD = math.radians(0.5)
REL_TOL = 1e-11


def flown(name: str, alt_m: float, tas_mps: float, manoeuvre_steps: int):
    """A fresh Airframe, trimmed, flown ``manoeuvre_steps`` with a 20 deg bank command (0:
    left trimmed). Fresh each time: a re-trim starts JSBSim's iteration from the previous
    controls and converges to within its tolerance, not to the same bits."""
    from ucav_jsb.sim.airframe import Airframe

    af = Airframe(aircraft_root() / name, DT)
    af.trim(alt_m, tas_mps)
    if manoeuvre_steps:
        af.set_setpoints(roll_rad=math.radians(20.0))
        for _ in range(manoeuvre_steps):
            af.run()
    return af


def one_step(name: str, alt_m: float, tas_mps: float, manoeuvre_steps: int,
             positions_rad: np.ndarray) -> tuple[np.ndarray, dict[str, float]]:
    """``flown``, then one step with the surfaces at ``positions_rad``: JSBSim's aero moments
    (N m) of that step and its q-bar, Mach, alpha and beta."""
    af = flown(name, alt_m, tas_mps, manoeuvre_steps)
    af.use_external_actuators()
    af.write_positions_rad(positions_rad)
    af.run()
    moments = np.array([af.get(k) for k in MOMENT_KEYS]) * FTLBF_TO_NM
    return moments, {k: af.get(k) for k in STATE_KEYS}


# (aircraft, altitude m, true airspeed m/s, manoeuvre steps, positions set in deg)
CASES = {
    "ucav_trim": ("ucav", 3000.0, 180.0, 0, {}),
    "ucav_bank": ("ucav", 3000.0, 180.0, 1500, {}),
    "ucav_fast_low": ("ucav", 1000.0, 250.0, 0, {}),
    # drag rudders inside a segment, and on a breakpoint (B takes the segment above)
    "flying_wing_trim": ("flying_wing", 3000.0, 164.0, 0,
                         {"drag_rudder_left": 7.0, "drag_rudder_right": 10.0}),
    "flying_wing_bank": ("flying_wing", 3000.0, 164.0, 1500,
                         {"drag_rudder_left": 12.5, "drag_rudder_right": 6.0}),
}


def jsbsim_and_b(case: str) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
    name, alt_m, tas_mps, steps, set_deg = CASES[case]
    ce = ControlEffectiveness.from_aircraft(aircraft_root() / name)
    af = flown(name, alt_m, tas_mps, steps)
    assert ce.surfaces == tuple(af.surfaces)
    base = np.array(af.surface_positions_rad())  # where the autopilot has them
    for s, deg in set_deg.items():
        base[ce.surfaces.index(s)] = math.radians(deg)
    m0, state = one_step(name, alt_m, tas_mps, steps, base)
    b_fd = np.empty((3, len(ce.surfaces)))
    for j in range(len(ce.surfaces)):
        pos = base.copy()
        pos[j] += STEP_RAD
        mj, state_j = one_step(name, alt_m, tas_mps, steps, pos)
        assert state_j == state  # the same state: the difference is the surface's alone
        b_fd[:, j] = (mj - m0) / STEP_RAD
    b = ce.at(state["qbar_psf"] * PSF_TO_PA, state["mach"], state["alpha_rad"],
              state["beta_rad"], base)
    return b, b_fd, state


@pytest.mark.parametrize("case", list(CASES))
def test_b_matches_jsbsims_moment_change_under_a_small_deflection(case: str) -> None:
    b, b_fd, state = jsbsim_and_b(case)
    if case == "flying_wing_bank":
        # the drag rudders' yaw depends on beta: the turn exercises it (0.01 rad)
        assert abs(state["beta_rad"]) > 1e-3
    for j in range(b.shape[1]):
        col = np.max(np.abs(b_fd[:, j]))
        assert col > 1e3, j  # every surface moves something (N m/rad)
        np.testing.assert_allclose(b[:, j], b_fd[:, j], rtol=0, atol=REL_TOL * col,
                                   err_msg=f"{case}: column {j}")


def test_b_scales_with_qbar_and_follows_the_mach_factor() -> None:
    """The surface terms are q-bar x S x b (or c) x C x mach-factor: B is linear in q-bar,
    and its Mach dependence is the XML's mach-factor table (read here from the XML text)."""
    ce = ControlEffectiveness.from_aircraft(aircraft_root() / "ucav")
    b1 = ce.at(10000.0, 0.4)
    np.testing.assert_allclose(ce.at(25000.0, 0.4), 2.5 * b1, rtol=1e-14, atol=0)
    # mach-factor 1.05034 at M 0.4, 1.12725 at M 0.6, linear in between
    b_mid = ce.at(10000.0, 0.5)
    mf = 0.5 * (1.05034 + 1.12725)
    assert b_mid[1, 0] == pytest.approx(b1[1, 0] * mf / 1.05034, rel=1e-12)
    # the ailerons' adverse yaw has no mach-factor in the XML
    assert b_mid[2, 2] == pytest.approx(b1[2, 2], rel=1e-14)


@pytest.mark.parametrize("name", ["ucav", "flying_wing"])
def test_forward_mode_b_is_the_derivative_of_the_moments(name: str) -> None:
    """Central differences of moments_nm over each position, at random conditions and
    positions off the tables' breakpoints: B to 1e-6 (the differences' truncation is zero
    on the linear pieces; what is left is round-off over a 1e-5 rad step)."""
    ce = ControlEffectiveness.from_aircraft(aircraft_root() / name)
    rng = np.random.default_rng(7)
    n = len(ce.surfaces)
    h = 1e-5
    for _ in range(20):
        cond = (rng.uniform(5e3, 4e4), rng.uniform(0.2, 0.85), rng.uniform(-0.05, 0.15),
                rng.uniform(-0.05, 0.05))
        pos = rng.uniform(-0.3, 0.3, n)
        b = ce.at(*cond, pos)
        for j in range(n):
            up, down = pos.copy(), pos.copy()
            up[j] += h
            down[j] -= h
            fd = (ce.moments_nm(*cond, up) - ce.moments_nm(*cond, down)) / (2 * h)
            np.testing.assert_allclose(b[:, j], fd, rtol=0,
                                       atol=1e-6 * max(np.max(np.abs(b[:, j])), 1.0))


def test_at_into_a_given_array_equals_the_allocating_call_and_checks_shapes() -> None:
    ce = ControlEffectiveness.from_aircraft(aircraft_root() / "flying_wing")
    pos = np.radians([1.0, -2.0, 3.0, 0.5, 7.0, 12.0])
    out = np.zeros((3, 6))
    got = ce.at(12000.0, 0.5, 0.04, 0.01, pos, out=out)
    assert got is out
    assert np.array_equal(out, ce.at(12000.0, 0.5, 0.04, 0.01, pos.tolist()))
    with pytest.raises(ValueError, match="positions_rad"):
        ce.at(12000.0, 0.5, positions_rad=np.zeros(5))
    with pytest.raises(ValueError, match="out"):
        ce.at(12000.0, 0.5, out=np.zeros((3, 5)))


def test_the_kernel_takes_the_program_fields_in_their_order() -> None:
    # at() passes *program positionally: the kernel's first parameters are Program's fields
    params = list(inspect.signature(evaluate.py_func).parameters)
    assert params[:len(Program._fields)] == list(Program._fields)


# Every input of the ucav's moment terms beyond q-bar, Mach, alpha, beta and the surfaces'
# positions: the rate derivatives' rates and lengths, and alpha-dot.
RATE_INPUTS = ("velocities/p-rad_sec", "velocities/q-rad_sec", "velocities/r-rad_sec",
               "aero/bi2vel", "aero/ci2vel", "aero/alphadot-rad_sec")


@pytest.mark.parametrize("manoeuvre_steps", [0, 1500])
def test_moment_terms_sum_to_jsbsims_aero_moments(manoeuvre_steps: int) -> None:
    """The public entry for the whole moment model (surface terms and the rest: stability,
    damping, alpha-dot): every term of the ucav's moment axes, evaluated by ``run_nodes``
    from the properties JSBSim reports at one step, sums per axis to JSBSim's own aero
    moments of that step (the ucav's reference point is its CG: no force-axis part)."""
    from ucav_jsb.aircraft import read_manifest

    name = "ucav"
    mt = moment_terms(aircraft_root() / name, RATE_INPUTS)
    assert mt.n_slots == len(mt.surfaces) + len(RATE_INPUTS)
    assert not any(mt.unknown)
    # terms on no surface are there too, and each surface owns at least one
    assert any(not d for d in mt.depends_on)
    assert {j for d in mt.depends_on for j in d} >= set(range(len(mt.surfaces)))
    af = flown(name, 3000.0, 180.0, manoeuvre_steps)
    af.run()
    manifest = read_manifest(aircraft_root() / name)
    props = ["aero/qbar-psf", "velocities/mach", "aero/alpha-rad", "aero/beta-rad",
             *(manifest.prop("position_rad", s) for s in mt.surfaces), *RATE_INPUTS]
    inputs = np.array([af.fdm[p] for p in props])
    assert len(inputs) == N_FLIGHT_INPUTS + mt.n_slots
    n_nodes = len(mt.program.op)
    val, grad = np.zeros(n_nodes), np.zeros((n_nodes, mt.n_slots))
    run_nodes(*mt.program[:13], inputs, mt.n_slots, val, grad)
    moments = np.zeros(3)
    np.add.at(moments, mt.program.term_axis, val[mt.program.term_root])
    want = np.array([af.get(k) for k in MOMENT_KEYS])
    # trimmed, the terms balance: the sum is checked against the terms' own size
    scale = np.max(np.abs(val[mt.program.term_root]))
    assert scale > 1e3
    np.testing.assert_allclose(moments, want, rtol=0, atol=1e-12 * scale)


# ------------------------------------------------------------------------------------------
# Controllability and errors
# ------------------------------------------------------------------------------------------

def test_shipped_aircraft_are_controllable_by_the_surfaces_their_terms_name() -> None:
    for name in ("ucav", "flying_wing"):
        ce = ControlEffectiveness.from_aircraft(aircraft_root() / name)
        c = ce.controllability(15000.0, 0.5, 0.03, 0.0, np.radians(
            [5.0 if s.startswith("drag_rudder") else 0.0 for s in ce.surfaces]))
        assert c.rank == 3 and c.controllable and c.problem() is None
        c.check()
        for axis in ROWS:
            named = {s for s, terms in ce.terms.items()
                     if any(ax.lower() == axis for _, ax in terms)}
            assert set(c.movers[axis]) == named, (name, axis)
    ucav = ControlEffectiveness.from_aircraft(aircraft_root() / "ucav").controllability(
        15000.0, 0.5)
    assert ucav.movers["pitch"] == ("elevator_left", "elevator_right")


def test_losing_every_yaw_surface_is_named() -> None:
    """The diagnosis removes the columns (loss f = 1 scales a column by 0): with the rudder
    and the ailerons gone, nothing yaws and the message says so."""
    ce = ControlEffectiveness.from_aircraft(aircraft_root() / "ucav")
    b = ce.at(15000.0, 0.5)
    b[:, 2:] = 0.0
    c = controllability_of(b, ce.surfaces, ce.source)
    assert c.unmoved_axes == ("yaw",) and c.rank == 2 and not c.controllable
    with pytest.raises(EffectivenessError, match=r"ucav\.xml.*yaw axis"):
        c.check()


def test_a_rank_short_b_with_every_axis_moved_names_the_direction_no_deflection_makes():
    # two surfaces on three axes: every axis moved, rank 2
    b = np.array([[1.0, 2.0], [3.0, -1.0], [4.0, 1.0]])
    c = controllability_of(b, ("a", "b"), "x.xml")
    assert c.rank == 2 and not c.unmoved_axes and not c.controllable
    d = np.array(c.locked_direction)
    scaled = b / np.max(np.abs(b), axis=1, keepdims=True)
    np.testing.assert_allclose(scaled.T @ d, 0.0, atol=1e-12)
    assert np.linalg.norm(d) == pytest.approx(1.0)
    with pytest.raises(EffectivenessError, match="fixed proportions"):
        c.check()


def copy_aircraft(tmp_path: Path, name: str = "ucav") -> Path:
    dst = tmp_path / name
    shutil.copytree(aircraft_root() / name, dst, ignore=shutil.ignore_patterns("*.md"))
    return dst


def edit_function(xml: Path, function_name: str, old: str, new: str) -> None:
    text = xml.read_text()
    start = text.index(f'<function name="{function_name}">')
    end = text.index("</function>", start)
    body = text[start:end]
    assert old in body
    xml.write_text(text[:start] + body.replace(old, new, 1) + text[end:])


def test_an_aircraft_whose_yaw_terms_are_gone_is_refused_by_check(tmp_path: Path) -> None:
    d = copy_aircraft(tmp_path)
    xml = d / "ucav.xml"
    for f in ("Cn_aileron_left", "Cn_aileron_right", "Cn_rudder"):
        # the yaw term no longer depends on its surface
        edit_function(xml, f"aero/coefficient/{f}", f"fcs/{f[3:]}-pos-rad", "aero/alpha-rad")
    c = ControlEffectiveness.from_aircraft(d).controllability(15000.0, 0.5)
    assert c.movers["yaw"] == () and c.movers["roll"]
    with pytest.raises(EffectivenessError, match=rf"{xml}.*yaw axis"):
        c.check()


def test_a_surface_term_the_onboard_model_cannot_evaluate_is_named(tmp_path: Path) -> None:
    d = copy_aircraft(tmp_path)
    xml = d / "ucav.xml"
    edit_function(xml, "aero/coefficient/Cl_aileron_left", "<value>0.047104</value>",
                  "<property>velocities/p-rad_sec</property>")
    with pytest.raises(EffectivenessError) as exc:
        ControlEffectiveness.from_aircraft(d)
    msg = str(exc.value)
    assert str(xml) in msg and "Cl_aileron_left" in msg and "aileron_left" in msg
    assert "velocities/p-rad_sec" in msg


def test_a_malformed_number_in_a_surface_term_is_named(tmp_path: Path) -> None:
    d = copy_aircraft(tmp_path)
    xml = d / "ucav.xml"
    edit_function(xml, "aero/coefficient/Cm_elevator_left", "<value>-0.478637</value>",
                  "<value>-0.47x</value>")
    with pytest.raises(EffectivenessError, match=r"ucav\.xml.*'-0\.47x' is not a number"):
        ControlEffectiveness.from_aircraft(d)
