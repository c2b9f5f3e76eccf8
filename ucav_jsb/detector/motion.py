"""The motion-based effectiveness estimator: ``detector: {method: motion}``.

Where the paper's and the robust method read each surface's load in its servo's current, this
one reads each surface's *effect* in the aircraft's motion, the usual choice of a guidance and
control engineer: per surface, its remaining effectiveness k (1 healthy, 0 gone) from the
rigid body's moment equations, with the onboard aerodynamic model and no current at all. What
it reads per sample: the rate gyro (``sensors.gyro``), the air data (altitude, true airspeed,
alpha, beta; q-bar from the onboard ISA or the pitot-static probe, as ``qbar_source`` says),
and each surface's measured deflection. The gyro gives the angular acceleration (its
constant bias cancels in the derivative); the moment terms that need the rates themselves
(damping, w x J w) take the flight state's, the navigation solution's, which carry no bias.

The equation
------------
Euler's equations about the centre of gravity, body axes, with the design inertia J::

    J w' + w x (J w) = M_rest(q, Mach, alpha, beta, w, alpha') + sum_i k_i M_i(q, ..., d_i)

M_i is surface i's moment at its measured deflection d_i with the design surface (every term
of the XML's ROLL, PITCH and YAW axes that depends on that surface, its ``effectiveness``
property 1), M_rest every term that depends on no surface (static stability, damping,
alpha-dot). Damage scales a surface's terms (the XML multiplies each by the surface's
effectiveness), so k enters linearly even where M_i is not linear in d_i (a drag rudder's
table). Premultiplied by J^-1, every axis is in angular acceleration, where the gyro's noise
is the same on all three::

    y = w' + J^-1 (w x J w - M_rest) = sum_i k_i J^-1 M_i = Phi k      (3 rows, n unknowns)

w' is the derivative of the gyro rates through a second-order low-pass (``motion.filter_hz``,
zeta 0.7, exact ZOH); the same low-pass filters every moment of the equation, so the equation
still holds exactly for the filtered signals while the filter removes noise (the current
methods' identical-filter rule). alpha' comes from the same low-pass on the measured alpha.

The estimator
-------------
Exponentially weighted least squares on the three rows per sample (recursive least squares
with exponential forgetting: Astrom & Wittenmark, *Adaptive Control*, 2nd ed., 1995, ch. 2;
Ljung & Soderstrom, *Theory and Practice of Recursive Identification*, 1983), in information
form, and where it departs from the textbook:

1. **Forgetting towards a prior** instead of plain forgetting (Kulhavy & Zarrop, "On a general
   concept of forgetting", Int. J. Control 58, 1993): the information decays towards the
   prior's, not to nothing::

       L <- lam L + (1 - lam) L0 + w sum_j phi_j phi_j' / s_j^2
       b <- lam b + (1 - lam) L0 1 + w sum_j phi_j y_j / s_j^2,   k = L^-1 b,   P = L^-1

   with lam = exp(-T / estimator_tau_s), L0 = I / prior_sd^2 about k = 1. A direction the
   motion does not excite (a surface held at zero, or two surfaces that only ever move
   together, as the ailerons do in roll) relaxes to the prior instead of winding the
   covariance up, and its posterior variance P_ii stays at the prior's: such a surface is
   reported unobservable, "cannot tell" rather than "healthy".
2. **A hit forgets one surface.** A long memory separates surfaces that move alike for a
   while (in a coordinated turn every deflection follows the bank), but after an abrupt
   change it would spread the change over every surface, confidently. So when a residual
   leaves ``change_gate`` standard deviations of its axis, the surface whose moment best
   explains the residual vector (one change c phi_i fitted over the three axes, the largest
   drop of the weighted squared residual: a one-sample generalised likelihood ratio,
   Willsky & Jones, IEEE Trans. Autom. Control 21, 1976) is marginalised out of the
   information (its Schur complement: what was learnt of the others only together with it
   goes too) and restarts from the prior, while every other surface keeps its estimate and
   what was learnt of it alone. The three rows then pin the changed surface within a few
   samples; a surface its pair cannot be told from (the ailerons, whose rows are one) stays
   unobservable.
3. **Measured noise, in angular acceleration.** Each axis's row is weighted by its residual
   variance s_j^2 (memory ``noise_tau_s``, learnt from the first sample, and after
   ``warmup_s`` only from residuals within 4 s_j: a hit is not learnt as noise; floor
   ``noise_floor_rad_s2``). The low-passed residual is correlated, so a sample counts as
   w = omega_c T / (4 zeta) independent ones (twice the filter's noise-equivalent bandwidth
   times T).
4. **Errors in the deflections.** A potentiometer's offset of ``position_sd_deg`` makes an
   error of dM_i/dd x sd in surface i's moment: relative to the moment itself (over the same
   memory) it adds k_i^2 sd^2 sum (dM_i/dd)^2 / sum M_i^2 to the estimate's variance. A
   surface held near zero deflection is then not graded on its offset. The estimate's
   standard deviation, this included, is reported as ``noise_3sigma`` (3 sigma), and a
   surface is observable while it is at most ``observable_sd``.
5. **No state estimation.** The two-stage Kalman filter of Wu, Zhang & Zhou (2000) estimates
   the state and the effectiveness together from a linear state-space model; here the rates
   are measured and the moment equation is algebraic per sample, so only the effectiveness is
   estimated, from the measured (not the commanded) deflections and the full nonlinear
   onboard model.

f = 1 - k then goes through the paper's stability rule and grading (``window_s``,
``max_change``, ``block_samples``, ``grade_step``, ``hysteresis``: the estimator's step 5),
so its outputs are graded, held and scored as the other methods' are. Nothing is observable
for the first ``warmup_s``. It names no kind but loss (the kind of a graded surface): jams,
runaways, floating surfaces and weak motors keep the moment a surface makes at its measured
deflection, which is all this method reads.

Accuracy. Noise-free, the equation holds for the filtered signals up to the sampling (the held
rates and the held moments lag alike by half a sample, so the error is of second order in
f T at an excitation frequency f), and the estimate is within its own 3 sigma of the truth
plus the prior's pull, P_ii / prior_sd^2 times (1 - k_i), negligible for a surface that is
excited (tests/test_motion.py checks both on a synthetic moment equation).

What it does not know. It trusts the onboard aerodynamic model and inertia: a wrong
derivative reads as damage, as a wrong hinge table does to the paper's method. In this
simulator the plant's aerodynamics *are* the design XML (no plant block departs from them),
so its figures here are those of a perfect aerodynamic model. A surface it cannot separate
from another (left and right ailerons deflected antisymmetrically) it reports unobservable.

The model's sources: the moment terms from the aircraft XML's ``<aerodynamics>`` through the
control side's interpreter (``ucav_jsb.control.effectiveness.moment_terms`` and its compiled
``run_nodes``, evaluated over what the flight computer knows, with the body rates,
``aero/bi2vel``, ``aero/ci2vel`` and ``aero/alphadot-rad_sec`` added as inputs); the inertia
from the XML's ``<mass_balance>`` (JSBSim's sign convention for the products of inertia,
``FGMassBalance::Load``), the point masses and the tanks' initial contents added about the
design CG (``design_masses``). An aircraft whose
aerodynamic reference point is off the design CG, or whose thrust line misses it, is refused.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numba import njit

from ucav_jsb.faults import FAULT_CODE

from ..aircraft import AircraftError
from ..control import effectiveness as eff
from ..units import FT_TO_M, FTLBF_TO_NM, PSF_TO_PA, SLUGFT2_TO_KGM2
from . import bundles
from .airdata import QBAR_SOURCES, onboard_qbar, pitot_mach
from .config import DetectorConfig
from .estimator import (grown_event_log, _BMAX, _BMIN, _GRADE, _N_STATE, INITIAL_OUTPUT_ROWS, N_OUT,
                        _filter_coefficients, _stability_and_grade)
from .isa import GAMMA, R_AIR, isa_temperature_pressure

# The flight inputs the moment terms read beyond the control side's (q-bar, Mach, alpha,
# beta, the surfaces' positions): their properties, in the order of their input slots after
# the surfaces'.
EXTRA_INPUTS = ("velocities/p-rad_sec", "velocities/q-rad_sec", "velocities/r-rad_sec",
                "aero/bi2vel", "aero/ci2vel", "aero/alphadot-rad_sec", "velocities/vt-fps")
X_P, X_Q, X_R, X_BI2VEL, X_CI2VEL, X_ALPHADOT, X_VT_FPS = range(len(EXTRA_INPUTS))
_AXES = 3
ZETA = 0.7  # the low-pass's damping, as the current front end's
NOISE_GATE = 4.0  # residuals beyond this many s_j are not learnt as noise after the warm-up
_MPS_TO_FPS = 1.0 / FT_TO_M
_FS_P = 7  # where the flight state's body rates p, q, r begin (its FLIGHT_STATE_FIELDS order)

# The kernel's parameters, by name (``motion_parameters`` builds them in this order).
PARAMETERS = ("ad00", "ad01", "ad10", "ad11", "bd0", "bd1", "lam", "lam_noise", "weight",
              "prior_info", "observable_var", "position_var", "floor_var", "warmup_samples",
              "change_gate2", "block", "n_window_blocks", "max_change", "grade_step",
              "hysteresis", "sample_dt", "span_ft", "chord_ft")
(P_AD00, P_AD01, P_AD10, P_AD11, P_BD0, P_BD1, P_LAM, P_LAM_NOISE, P_WEIGHT, P_PRIOR_INFO,
 P_OBS_VAR, P_POS_VAR, P_FLOOR_VAR, P_WARMUP, P_CHANGE_GATE2, P_BLOCK, P_NW, P_MAX_CHANGE,
 P_STEP, P_HYST, P_DT, P_SPAN_FT, P_CHORD_FT) = range(len(PARAMETERS))

# Signals through the low-pass, by block: the gyro rates (their filtered derivative is w'),
# w x J w, M_rest, alpha, then the surfaces' moments axis by axis (column F_SURF + j n + i).
F_RATE = 0
F_CROSS = F_RATE + _AXES
F_REST = F_CROSS + _AXES
F_ALPHA = F_REST + _AXES
F_SURF = F_ALPHA + 1

# Slots of the float buffer and of the int buffer (the program's integer arrays)
(M_ST, M_RING, M_OUT, M_AIR, M_FILT, M_INFO, M_RHS, M_THETA, M_CHOL, M_PVAR, M_NOISE,
 M_INPUTS, M_VAL, M_GRAD, M_MOM, M_SLOPE, M_POS, M_WORK, M_JINV, M_J, M_KINDS, M_CONST,
 M_KEYS, M_DATA, M_PAR, M_COUNT) = range(26)
(I_OP, I_ARG, I_KID_START, I_KID_COUNT, I_KIDS, I_ROW_START, I_N_ROWS, I_COL_START, I_N_COLS,
 I_DATA_START, I_TERM_ROOT, I_TERM_AXIS, I_TERM_SURF) = range(13)

_LOSS = FAULT_CODE["loss"]
_NONE = FAULT_CODE["none"]


@dataclass(frozen=True)
class MotionModel:
    """The onboard model the motion method needs: every moment term of the aircraft XML as one
    program (``ucav_jsb.control.effectiveness.Program``), which surface each term belongs to
    (-1: none), the design inertia and the reference lengths of ``aero/bi2vel`` and
    ``aero/ci2vel``."""

    surfaces: tuple[str, ...]
    program: eff.Program
    term_surface: np.ndarray  # (terms,) int: the surface of each term, -1 for M_rest
    inertia_kgm2: np.ndarray  # (3, 3), body axes, about the design CG
    span_ft: float
    chord_ft: float
    terms: dict[str, tuple[str, ...]]  # the XML functions of each surface, and "rest"

    @property
    def n_inputs(self) -> int:
        """Input slots beyond the flight inputs: the surfaces', then EXTRA_INPUTS."""
        return len(self.surfaces) + len(EXTRA_INPUTS)

    @classmethod
    def from_aircraft(cls, aircraft_dir: str | Path) -> MotionModel:
        """Parse ``aircraft_dir``'s XML: its ROLL, PITCH and YAW terms and its mass balance.

        Raises
        ------
        AircraftError
            The manifest or the XML cannot be read, a term uses what the onboard model does not
            evaluate or depends on two surfaces (named), or the aircraft's aerodynamic
            reference point or thrust line is off its design CG.
        """
        mt = eff.moment_terms(aircraft_dir, EXTRA_INPUTS)
        xml, root, surfaces = mt.xml, mt.root, mt.surfaces
        n = len(surfaces)
        if np.any(np.abs(eff.design_arm_ft(root, xml)) > 1e-9):
            raise AircraftError(f"{xml}: the aerodynamic reference point is off the design CG; "
                                "the motion method's moment model takes the moments at the CG")
        _check_thrust_line(root, xml)
        owner = []
        named: dict[str, list[str]] = {s: [] for s in (*surfaces, "rest")}
        problems = []
        for fname, axis, slots, unknown in zip(mt.names, mt.program.term_axis, mt.depends_on,
                                               mt.unknown):
            axis_name = ("ROLL", "PITCH", "YAW")[axis]
            mine = sorted(j for j in slots if j < n)
            if unknown:
                problems.append(f"{xml}: {fname} ({axis_name}) uses "
                                f"{', '.join(sorted(unknown))}, which the motion "
                                "method's onboard model does not evaluate")
            elif len(mine) > 1:
                problems.append(f"{xml}: {fname} ({axis_name}) depends on "
                                f"{', '.join(surfaces[j] for j in mine)} together; the "
                                "motion method needs each term to belong to one surface")
            else:
                owner.append(mine[0] if mine else -1)
                named[surfaces[mine[0]] if mine else "rest"].append(fname)
        if problems:
            raise AircraftError("\n".join(problems))
        return cls(surfaces, mt.program, np.asarray(owner, dtype=np.int64),
                   design_inertia_kgm2(root, xml), mt.metrics["metrics/bw-ft"],
                   mt.metrics["metrics/cbarw-ft"], {k: tuple(v) for k, v in named.items()})


def _check_thrust_line(root: ET.Element, xml: Path) -> None:
    """Refuse a thruster whose thrust makes a moment about the design CG (the motion model
    has no propulsion term): off the CG's y and z, or turned in pitch or yaw."""
    cg = eff.design_cg_in(root, xml)
    for th in root.iter("thruster"):
        loc = th.find("location")
        if loc is not None:
            r = eff.location_in(loc, f"{xml}: thruster")
            if abs(r[1] - cg[1]) > 1e-6 or abs(r[2] - cg[2]) > 1e-6:
                raise AircraftError(f"{xml}: a thruster's line misses the design CG; the motion "
                                    "method's moment model has no thrust moment")
        orient = th.find("orient")
        if orient is not None and any(abs(float(orient.findtext(a, "0"))) > 1e-9
                                      for a in ("pitch", "yaw")):
            raise AircraftError(f"{xml}: a thruster is turned in pitch or yaw; the motion "
                                "method's moment model has no thrust moment")


def design_inertia_kgm2(root: ET.Element, xml: Path) -> np.ndarray:
    """The design inertia about the design CG, body axes (kg m^2): the XML's base inertia
    (``<mass_balance>`` ixx ... iyz, slug ft^2 unless a unit says kg m^2) in JSBSim's sign
    convention, plus the point masses and the tanks' initial contents about that CG."""
    mb = root.find("mass_balance")
    if mb is None:
        raise AircraftError(f"{xml}: no <mass_balance>")

    def inertia(tag: str) -> float:
        e = mb.find(tag)
        if e is None or e.text is None:
            return 0.0
        unit = (e.get("unit") or "SLUG*FT2").upper()
        per = {"SLUG*FT2": SLUGFT2_TO_KGM2, "KG*M2": 1.0}
        if unit not in per:
            raise AircraftError(f"{xml}: mass_balance/{tag}: unit {unit!r} not known "
                                f"({', '.join(per)})")
        return float(e.text) * per[unit]

    ixx, iyy, izz = inertia("ixx"), inertia("iyy"), inertia("izz")
    ixy, ixz, iyz = inertia("ixy"), inertia("ixz"), inertia("iyz")
    j = np.array([[ixx, -ixy, ixz], [-ixy, iyy, -iyz], [ixz, -iyz, izz]])
    masses = eff.design_masses(root, xml)
    cg = eff.design_cg_in(root, xml)
    lb_to_kg = 0.45359237
    for w, r in masses[1:]:
        # inches, structural (x aft, y right, z up) to metres, body (x forward, z down)
        d = (r - cg) * (FT_TO_M / 12.0) * np.array([-1.0, 1.0, -1.0])
        j += w * lb_to_kg * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    return j


def motion_parameters(config: DetectorConfig, model: MotionModel, sample_dt_s: float,
                      window_blocks: int) -> np.ndarray:
    """The kernel's parameters in PARAMETERS order."""
    mc = config.motion
    filt = _filter_coefficients(mc.filter_hz, sample_dt_s, ZETA)
    omega_c = 2.0 * math.pi * mc.filter_hz
    values = {
        "ad00": filt[0], "ad01": filt[1], "ad10": filt[2], "ad11": filt[3], "bd0": filt[4],
        "bd1": filt[5],
        "lam": math.exp(-sample_dt_s / mc.estimator_tau_s),
        "lam_noise": math.exp(-sample_dt_s / mc.noise_tau_s),
        "weight": min(1.0, omega_c * sample_dt_s / (4.0 * ZETA)),
        "prior_info": 1.0 / mc.prior_sd ** 2,
        "observable_var": mc.observable_sd ** 2,
        "position_var": math.radians(mc.position_sd_deg) ** 2,
        "floor_var": mc.noise_floor_rad_s2 ** 2,
        "warmup_samples": float(round(mc.warmup_s / sample_dt_s)),
        "change_gate2": mc.change_gate ** 2,
        "block": float(config.block_samples), "n_window_blocks": float(window_blocks),
        "max_change": config.max_change, "grade_step": config.grade_step,
        "hysteresis": config.hysteresis, "sample_dt": sample_dt_s,
        "span_ft": model.span_ft, "chord_ft": model.chord_ft}
    assert tuple(values) == PARAMETERS
    return np.array([values[k] for k in PARAMETERS], dtype=np.float64)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _lowpass(filt, c, u, par):
    """One exact-ZOH second-order low-pass step of signal c (states filt[0, c], filt[1, c]);
    returns the filtered value and its rate."""
    x1, x2 = filt[0, c], filt[1, c]
    y1 = par[P_AD00] * x1 + par[P_AD01] * x2 + par[P_BD0] * u
    y2 = par[P_AD10] * x1 + par[P_AD11] * x2 + par[P_BD1] * u
    filt[0, c] = y1
    filt[1, c] = y2
    return y1, y2


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _moments(prog_i, const, keys, data, inputs, n_in, val, grad, mom, slope, n_s):
    """Every moment term evaluated (ft lbf) and summed by axis into ``mom`` (3 x (n + 1)):
    column i surface i's, column n M_rest; ``slope`` (3 x n) each surface's moment's
    derivative over its deflection (ft lbf/rad)."""
    eff.run_nodes(prog_i[I_OP], const, prog_i[I_ARG], prog_i[I_KID_START],
                  prog_i[I_KID_COUNT], prog_i[I_KIDS], prog_i[I_ROW_START],
                  prog_i[I_N_ROWS], prog_i[I_COL_START], prog_i[I_N_COLS],
                  prog_i[I_DATA_START], keys, data, inputs, n_in, val, grad)
    mom[:, :] = 0.0
    slope[:, :] = 0.0
    roots, axes, owner = prog_i[I_TERM_ROOT], prog_i[I_TERM_AXIS], prog_i[I_TERM_SURF]
    for t in range(roots.shape[0]):
        col = owner[t] if owner[t] >= 0 else n_s
        mom[axes[t], col] += val[roots[t]]
        if owner[t] >= 0:
            slope[axes[t], col] += grad[roots[t], col]


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _solve(info, rhs, chol, theta, pvar):
    """theta = info^-1 rhs and pvar = diag(info^-1), by Cholesky: chol[0] = L (info = L L'),
    chol[1] = L^-1, whose column sums of squares are diag(info^-1). info is positive
    definite (the prior's part alone is)."""
    n = info.shape[0]
    low, inv = chol[0], chol[1]
    for i in range(n):
        for j in range(i + 1):
            s = info[i, j]
            for q in range(j):
                s -= low[i, q] * low[j, q]
            if i == j:
                low[i, i] = math.sqrt(s)
            else:
                low[i, j] = s / low[j, j]
    for i in range(n):
        s = rhs[i]
        for q in range(i):
            s -= low[i, q] * theta[q]
        theta[i] = s / low[i, i]
    for i in range(n - 1, -1, -1):
        s = theta[i]
        for q in range(i + 1, n):
            s -= low[q, i] * theta[q]
        theta[i] = s / low[i, i]
    for c in range(n):
        inv[c, c] = 1.0 / low[c, c]
        acc = inv[c, c] * inv[c, c]
        for i in range(c + 1, n):
            s = 0.0
            for q in range(c, i):
                s -= low[i, q] * inv[q, c]
            inv[i, c] = s / low[i, i]
            acc += inv[i, c] * inv[i, c]
        pvar[c] = acc


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _forget_the_changed(info, rhs, theta, phi, resid, noise, prior_info):
    """The motion no longer fits the estimate: the surface whose moment best explains the
    residual (the largest drop of the weighted squared residual, one change c phi_i fitted
    over the three axes) loses what was learnt of it, back to the prior, while every other
    surface keeps its estimate and what was learnt of it alone. Returns the surface, -1 for
    none."""
    n_s = theta.shape[0]
    best, best_drop = -1, 0.0
    for i in range(n_s):
        num, den = 0.0, 0.0
        for a in range(_AXES):
            num += phi[a, i] * resid[a] / noise[a]
            den += phi[a, i] * phi[a, i] / noise[a]
        if den > 0.0 and num * num / den > best_drop:
            best, best_drop = i, num * num / den
    if best < 0:
        return best
    # marginalise it out (the Schur complement: what was learnt of the others only together
    # with it, as of an aileron pair's sum, goes with it), then give it the prior alone
    pivot = info[best, best]
    for i in range(n_s):
        for j in range(n_s):
            if i != best and j != best:
                info[i, j] -= info[i, best] * info[best, j] / pivot
    for j in range(n_s):
        info[best, j] = 0.0
        info[j, best] = 0.0
    info[best, best] = prior_info
    for i in range(n_s):
        s = 0.0
        for j in range(n_s):
            s += info[i, j] * (1.0 if j == best else theta[j])
        rhs[i] = s
    return best


@njit(cache=True, nogil=True, error_model="numpy")
def motion_step(st, ring, out, events, n_events, k, pos, fs, gyro, air, filt, info, rhs,
                theta, chol, pvar, noise, inputs, val, grad, mom, slope, posv, work, jinv, jm,
                kinds, prog_i, const, keys, data, par):
    """One sample for every surface (see the module docstring); returns the new event
    count."""
    n_s = pos.shape[0]
    n_in = grad.shape[1]
    # -- the onboard model's inputs
    qbar = onboard_qbar(fs, air)
    v = fs[1]
    if air[0] == 1.0:
        mach = pitot_mach(air[1], air[2])
    else:
        t_k, _ = isa_temperature_pressure(fs[0])
        mach = v / math.sqrt(GAMMA * R_AIR * t_k)
    if k == 0:  # filters settled on the first sample
        filt[0, F_ALPHA] = fs[2]
        filt[1, F_ALPHA] = 0.0
    alphadot = _lowpass(filt, F_ALPHA, fs[2], par)[1]
    v_fps = v * _MPS_TO_FPS
    inputs[eff.IN_QBAR_PSF] = qbar / PSF_TO_PA
    inputs[eff.IN_MACH] = mach
    inputs[eff.IN_ALPHA_RAD] = fs[2]
    inputs[eff.IN_BETA_RAD] = fs[3]
    x0 = eff.N_FLIGHT_INPUTS
    for i in range(n_s):
        inputs[x0 + i] = pos[i]
    x0 += n_s
    # the rates themselves from the navigation solution (bias-free); the gyro's bias cancels
    # only in its derivative
    p, q, r = fs[_FS_P], fs[_FS_P + 1], fs[_FS_P + 2]
    inputs[x0 + X_P] = p
    inputs[x0 + X_Q] = q
    inputs[x0 + X_R] = r
    inputs[x0 + X_BI2VEL] = par[P_SPAN_FT] / (2.0 * v_fps)
    inputs[x0 + X_CI2VEL] = par[P_CHORD_FT] / (2.0 * v_fps)
    inputs[x0 + X_ALPHADOT] = alphadot
    inputs[x0 + X_VT_FPS] = v_fps
    _moments(prog_i, const, keys, data, inputs, n_in, val, grad, mom, slope, n_s)
    # -- w x J w, then every signal through the low-pass (N m from here)
    jw0 = jm[0, 0] * p + jm[0, 1] * q + jm[0, 2] * r
    jw1 = jm[1, 0] * p + jm[1, 1] * q + jm[1, 2] * r
    jw2 = jm[2, 0] * p + jm[2, 1] * q + jm[2, 2] * r
    cross = (q * jw2 - r * jw1, r * jw0 - p * jw2, p * jw1 - q * jw0)
    if k == 0:
        for a in range(_AXES):
            filt[0, F_RATE + a] = gyro[a]
            filt[0, F_CROSS + a] = cross[a]
            filt[0, F_REST + a] = mom[a, n_s] * FTLBF_TO_NM
            for i in range(n_s):
                filt[0, F_SURF + a * n_s + i] = mom[a, i] * FTLBF_TO_NM
            filt[1, F_RATE + a] = 0.0
            filt[1, F_CROSS + a] = 0.0
            filt[1, F_REST + a] = 0.0
            for i in range(n_s):
                filt[1, F_SURF + a * n_s + i] = 0.0
    wdot, torque = work[0], work[1]  # w' and w x J w - M_rest, filtered
    for a in range(_AXES):
        wdot[a] = _lowpass(filt, F_RATE + a, gyro[a], par)[1]
        torque[a] = (_lowpass(filt, F_CROSS + a, cross[a], par)[0]
                     - _lowpass(filt, F_REST + a, mom[a, n_s] * FTLBF_TO_NM, par)[0])
        for i in range(n_s):
            _lowpass(filt, F_SURF + a * n_s + i, mom[a, i] * FTLBF_TO_NM, par)
    # -- the rows in angular acceleration, over the raw moments (no longer needed):
    # y = w' + J^-1 (w x J w - M_rest) in column n, Phi = J^-1 M_i in columns 0 .. n-1
    phi = mom
    for a in range(_AXES):
        phi[a, n_s] = (wdot[a] + jinv[a, 0] * torque[0] + jinv[a, 1] * torque[1]
                       + jinv[a, 2] * torque[2])
        for i in range(n_s):
            phi[a, i] = (jinv[a, 0] * filt[0, F_SURF + i]
                         + jinv[a, 1] * filt[0, F_SURF + n_s + i]
                         + jinv[a, 2] * filt[0, F_SURF + 2 * n_s + i])
    # -- noise, then the information update
    warm = k >= par[P_WARMUP]
    lam_n = par[P_LAM_NOISE]
    changed = False
    resid = work[2]
    for a in range(_AXES):
        e = phi[a, n_s]
        for i in range(n_s):
            e -= phi[a, i] * theta[i]
        resid[a] = e
        e2 = e * e
        changed |= warm and e2 > par[P_CHANGE_GATE2] * noise[a]
        if k == 0:
            noise[a] = e2
        elif not warm or e2 < NOISE_GATE * NOISE_GATE * noise[a]:
            noise[a] = lam_n * noise[a] + (1.0 - lam_n) * e2
        if noise[a] < par[P_FLOOR_VAR]:
            noise[a] = par[P_FLOOR_VAR]
    if warm:
        lam = par[P_LAM]
        w = par[P_WEIGHT]
        if changed:
            _forget_the_changed(info, rhs, theta, phi, resid, noise, par[P_PRIOR_INFO])
        prior = (1.0 - lam) * par[P_PRIOR_INFO]
        for i in range(n_s):
            for j in range(i + 1):
                s = 0.0
                for a in range(_AXES):
                    s += phi[a, i] * phi[a, j] / noise[a]
                info[i, j] = lam * info[i, j] + w * s + (prior if i == j else 0.0)
                info[j, i] = info[i, j]
            s = 0.0
            for a in range(_AXES):
                s += phi[a, i] * phi[a, n_s] / noise[a]
            rhs[i] = lam * rhs[i] + w * s + prior
        _solve(info, rhs, chol, theta, pvar)
        # what a deflection error of position_sd would make of each surface's moment,
        # relative to the moment itself, over the same memory: an errors-in-variables
        # variance k^2 sd^2 (sum dM/dd^2) / (sum M^2) added to the estimate's
        for i in range(n_s):
            num, den = 0.0, 0.0
            for a in range(_AXES):
                b = (jinv[a, 0] * slope[0, i] + jinv[a, 1] * slope[1, i]
                     + jinv[a, 2] * slope[2, i]) * FTLBF_TO_NM
                num += b * b / noise[a]
                den += phi[a, i] * phi[a, i] / noise[a]
            posv[0, i] = lam * posv[0, i] + num
            posv[1, i] = lam * posv[1, i] + den
    # -- outputs, the stability rule and grading, per surface
    block = int(par[P_BLOCK])
    end_of_block = (k + 1) % block == 0
    for i in range(n_s):
        f_est = 1.0 - theta[i]
        var = pvar[i]
        if posv[1, i] > 0.0:
            var += theta[i] * theta[i] * par[P_POS_VAR] * posv[0, i] / posv[1, i]
        else:
            var = np.inf  # never moved: nothing known of it
        observable = warm and var <= par[P_OBS_VAR]
        out[0, i] = np.nan  # no current model: this method reads none
        out[1, i] = f_est
        out[3, i] = 1.0 if observable else 0.0
        out[4, i] = 3.0 * math.sqrt(var)
        n_events = _stability_and_grade(st, ring, events, n_events, i, f_est, observable,
                                        end_of_block, k, block, int(par[P_NW]),
                                        par[P_MAX_CHANGE], par[P_STEP], par[P_HYST], par[P_DT])
        out[2, i] = st[_GRADE, i]
        kinds[i] = _LOSS if st[_GRADE, i] > 0.0 else _NONE
    return n_events


@njit(cache=True, nogil=True, error_model="numpy")
def motion_sample(fb, ib, events, pos, fs, gyro):
    """The motion method's kernel on one sample, from its packed buffers; returns the new
    output count."""
    c = bundles._v1(fb, M_COUNT)  # outputs so far, samples so far
    prog_i = (bundles._v1(ib, I_OP), bundles._v1(ib, I_ARG), bundles._v1(ib, I_KID_START),
              bundles._v1(ib, I_KID_COUNT), bundles._v1(ib, I_KIDS),
              bundles._v1(ib, I_ROW_START), bundles._v1(ib, I_N_ROWS),
              bundles._v1(ib, I_COL_START), bundles._v1(ib, I_N_COLS),
              bundles._v1(ib, I_DATA_START), bundles._v1(ib, I_TERM_ROOT),
              bundles._v1(ib, I_TERM_AXIS), bundles._v1(ib, I_TERM_SURF))
    n = motion_step(bundles._v2(fb, M_ST), bundles._v3(fb, M_RING), bundles._v2(fb, M_OUT),
                    events, int(c[0]), int(c[1]), pos, fs, gyro, bundles._v1(fb, M_AIR),
                    bundles._v2(fb, M_FILT), bundles._v2(fb, M_INFO), bundles._v1(fb, M_RHS),
                    bundles._v1(fb, M_THETA), bundles._v3(fb, M_CHOL),
                    bundles._v1(fb, M_PVAR), bundles._v1(fb, M_NOISE),
                    bundles._v1(fb, M_INPUTS), bundles._v1(fb, M_VAL),
                    bundles._v2(fb, M_GRAD), bundles._v2(fb, M_MOM), bundles._v2(fb, M_SLOPE),
                    bundles._v2(fb, M_POS), bundles._v2(fb, M_WORK),
                    bundles._v2(fb, M_JINV),
                    bundles._v2(fb, M_J), bundles._v1(fb, M_KINDS), prog_i,
                    bundles._v1(fb, M_CONST), bundles._v1(fb, M_KEYS),
                    bundles._v1(fb, M_DATA), bundles._v1(fb, M_PAR))
    c[0] = n
    c[1] += 1.0
    return n


class MotionDetector:
    """Streaming motion-based detector for all of the aircraft's surfaces. Feed it samples with
    `update`; read the graded outputs from `outputs` (time_s, surface index, accepted failure
    rate, grade), as from ``FailureDetector``."""

    probe_rad = None  # it never asks the command path for a probe

    def __init__(self, config: DetectorConfig, model: MotionModel, sample_dt_s: float):
        n = len(model.surfaces)
        self.config = config
        self.model = model
        self.sample_dt_s = float(sample_dt_s)
        nw = max(1, round(config.window_s / (config.block_samples * self.sample_dt_s)))
        self.window_blocks = nw
        st = np.zeros((_N_STATE, n))
        st[_BMIN] = np.inf
        st[_BMAX] = -np.inf
        out = np.zeros((N_OUT, n))
        prior_info = 1.0 / config.motion.prior_sd ** 2
        prog = model.program
        n_in = model.n_inputs
        n_nodes = len(prog.op)
        n_sig = F_SURF + _AXES * n
        j = np.ascontiguousarray(model.inertia_kgm2, dtype=np.float64)
        self._events = np.zeros((INITIAL_OUTPUT_ROWS, 4))
        self._buf, views = bundles.pack([
            st, np.zeros((4, 2 * nw, n)), out,
            np.array([float(QBAR_SOURCES.index(config.qbar_source)), np.nan, np.nan]),
            np.zeros((2, n_sig)), np.eye(n) * prior_info, np.full(n, prior_info),
            np.ones(n), np.zeros((2, n, n)), np.full(n, 1.0 / prior_info), np.zeros(_AXES),
            np.zeros(eff.N_FLIGHT_INPUTS + n_in), np.zeros(n_nodes), np.zeros((n_nodes, n_in)),
            np.zeros((_AXES, n + 1)), np.zeros((_AXES, n)), np.zeros((2, n)),
            np.zeros((3, _AXES)), np.linalg.inv(j), j, np.zeros(n),
            prog.const, prog.keys, prog.table_data,
            motion_parameters(config, model, self.sample_dt_s, nw), np.zeros(2)])
        self._st, self._out, self._air = views[M_ST], views[M_OUT], views[M_AIR]
        self._kinds, self._count = views[M_KINDS], views[M_COUNT]
        self._theta, self._pvar, self._noise = views[M_THETA], views[M_PVAR], views[M_NOISE]
        self._ibuf, _ = bundles.pack([
            prog.op, prog.arg, prog.kid_start, prog.kid_count, prog.kids, prog.row_start,
            prog.n_rows, prog.col_start, prog.n_cols, prog.data_start, prog.term_root,
            prog.term_axis, model.term_surface], dtype=np.int64)
        self._pitot = config.qbar_source == "pitot"
        self.view = {"current_model_a": self._out[0], "failure_est": self._out[1],
                     "grade": self._out[2], "observable": self._out[3],
                     "noise_3sigma": self._out[4], "fault_kind": self._kinds,
                     "calibration_suspect": np.zeros(n)}  # it calibrates nothing
        self._room = self._events.shape[0] - n
        self._make_room()

    @property
    def _n_events(self) -> int:
        return int(self._count[0])

    def update(self, position_rad: np.ndarray, flight_state: np.ndarray,
               gyro_rad_s: np.ndarray, pitot_pa: np.ndarray | None = None
               ) -> dict[str, np.ndarray]:
        """Consume one sample (SI): measured deflections, flight state, gyro rates and, with
        ``qbar_source: pitot``, the static and total pressure. Returns views of this
        sample's outputs per surface (reused buffers: copy to keep)."""
        if self._pitot:
            if pitot_pa is None:
                raise ValueError("qbar_source 'pitot' needs the sample's pitot_pa")
            self._air[1] = pitot_pa[0]
            self._air[2] = pitot_pa[1]
        if motion_sample(self._buf, self._ibuf, self._events, position_rad, flight_state,
                         gyro_rad_s) > self._room:
            self._make_room()
        return self.view

    def _make_room(self) -> None:
        """Grow the output log when it is short of room for the next sample's outputs."""
        n = self._n_events
        if n <= self._room:
            return
        self._events, self._room = grown_event_log(self._events, n, self._out.shape[1])

    @property
    def effectiveness(self) -> np.ndarray:
        """The running estimate k of every surface (a view)."""
        return self._theta

    @property
    def posterior_var(self) -> np.ndarray:
        """Its posterior variance P_ii (a view)."""
        return self._pvar

    @property
    def residual_sd(self) -> np.ndarray:
        """Each axis's residual standard deviation s_j, rad/s^2 (a new array)."""
        return np.sqrt(self._noise)

    @property
    def outputs(self) -> list[tuple[float, int, float, float]]:
        """Graded-output changes so far: (time_s, surface index, accepted value, grade)."""
        return [(float(t), int(i), float(v), float(g))
                for t, i, v, g in self._events[:self._n_events]]
