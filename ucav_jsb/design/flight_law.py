"""The generic flight-control law's design (``control.law: generic``), from the aircraft's
own trim and linearisation: the gains ``ucav_jsb.control.law.GenericLaw`` flies.

At each design point, a level trim at the scenario's altitude and one of
SCHEDULE_SPEED_FACTORS times its airspeed (JSBSim's own trim, on the design model: no plant
departure, the standard day, the aircraft's own flight control disengaged):

1. JSBSim's linearisation (``jsbsim.FGLinearization``) about the trim, the surfaces held by
   the Python servos' inputs (``actuators/external`` 1), gives the state matrix ``A`` over
   ``[V, alpha, theta, q, beta, phi, p, psi, r]`` and the throttle's column;
2. each surface's column, by central finite differences of JSBSim's accelerations
   (``accelerations/{u,v,w}dot-ft_sec2``, ``{p,q,r}dot-rad_sec2``) at the trim, the
   integration suspended so the state stays, the surface's servo input moved +-SURFACE_STEP_RAD;
3. the law's inputs are moments through the allocator: ``B_v = B_surface P`` with ``P`` the
   weighted pseudo-inverse the allocator applies about the trim (found by calling it);
4. per axis an LQR (python-control's ``lqr``) with Bryson's weights (Bryson & Ho, *Applied
   Optimal Control*, 1975, sec. 5.4: each state and input weighted by the inverse square of
   its acceptable size, LON_SCALES and LAT_SCALES, the inputs INPUT_SHARE of the moment the
   surfaces reach at the point): longitudinal ``[V, alpha, q, theta, int theta, int V]``
   with pitch moment and throttle, lateral ``[beta, p, r, phi, int phi]`` with roll and yaw
   moment. The servos and the sampling are left out of the design model, so the inputs'
   weights are raised (x4 at a time) until every closed-loop pole is within
   MAX_POLE_RAD_S, a third of the servos' 10 Hz bandwidth;
5. the heading hold is an outer loop on bank, ``phi_cmd = K_psi (psi_cmd - psi)``, whose
   turn-rate time constant ``V / (g K_psi)`` is HEADING_SEPARATION times the slowest
   closed-loop bank mode's (at least MIN_HEADING_TAU_S).

Every closed-loop pole must be stable with a damping ratio of at least MIN_DAMPING, or the
design is refused (``LawDesignError``, naming the point).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from ucav_jsb.control.law import (LAT_PHI, LON_THETA, LON_V, N_LAT, N_LON, PITCH, ROLL, YAW,
                                  LawPoint, LawSchedule)
from ucav_jsb.units import FT_TO_M, SLUGFT2_TO_KGM2

SCHEDULE_SPEED_FACTORS = (0.8, 1.0, 1.25)
SURFACE_STEP_RAD = math.radians(0.5)
# Bryson's acceptable sizes: V [m/s], alpha [rad], q [rad/s], theta [rad], int theta
# [rad s], int V [m s]; beta, p, r, phi [rad, rad/s], int phi [rad s]
LON_SCALES = (2.0, math.radians(2.0), math.radians(5.0), math.radians(1.0),
              math.radians(1.0), 4.0)
LAT_SCALES = (math.radians(1.0), math.radians(10.0), math.radians(3.0), math.radians(2.0),
              math.radians(2.0))
INPUT_SHARE = 0.25  # of each axis's moment with every surface at full travel
THROTTLE_SCALE = 0.25
MAX_POLE_RAD_S = 2.0 * math.pi * 10.0 / 3.0
MIN_DAMPING = 0.3
HEADING_SEPARATION = 5.0
MIN_HEADING_TAU_S = 3.0
# FGLinearization's states, in its order; the 9 used
JSBSIM_STATES = ("Vt", "Alpha", "Theta", "Q", "Beta", "Phi", "P", "Psi", "R")
S_V, S_ALPHA, S_THETA, S_Q, S_BETA, S_PHI, S_P, S_PSI, S_R = range(9)
LON_STATES = (S_V, S_ALPHA, S_Q, S_THETA)  # the law's x_lon order
LAT_STATES = (S_BETA, S_P, S_R, S_PHI)


class LawDesignError(Exception):
    """The generic law cannot be designed for this aircraft (the reason named)."""


@dataclass(frozen=True)
class LinearModel:
    """The linearisation about one trim, SI: ``a`` (9 x 9) over JSBSIM_STATES (V in m/s),
    ``b_throttle`` (9,), ``b_surface`` (9 x n) per radian, ``b_moment`` (9 x 3) per N m of
    roll, pitch and yaw demand through the allocator, and the trim."""

    a: np.ndarray
    b_throttle: np.ndarray
    b_surface: np.ndarray
    b_moment: np.ndarray
    trim: object
    moment_range_nm: np.ndarray  # (3,) each axis's moment with every surface at full travel


def _accelerations(fdm) -> np.ndarray:
    """[Vdot m/s^2, alphadot, betadot, pdot, qdot, rdot] of the current state, the
    integration suspended for the evaluation."""
    fdm.suspend_integration()
    try:
        fdm.run()
    finally:
        fdm.resume_integration()
    u, v, w = (fdm[f"velocities/{c}-fps"] for c in "uvw")
    ud, vd, wd = (fdm[f"accelerations/{c}dot-ft_sec2"] for c in "uvw")
    vt = math.sqrt(u * u + v * v + w * w)
    vtd = (u * ud + v * vd + w * wd) / vt
    alphad = (u * wd - w * ud) / (u * u + w * w)
    betad = (vd * vt - v * vtd) / (vt * math.sqrt(u * u + w * w))
    return np.array([vtd * FT_TO_M, alphad, betad, fdm["accelerations/pdot-rad_sec2"],
                     fdm["accelerations/qdot-rad_sec2"], fdm["accelerations/rdot-rad_sec2"]])


def surface_columns(af, step_rad: float = SURFACE_STEP_RAD) -> np.ndarray:
    """d(xdot)/d(delta) (9 x n, SI per rad) of each surface at the current state, by central
    differences of JSBSim's accelerations, the servo inputs moved one at a time."""
    pos = np.array(af.surface_positions_rad())
    out = np.zeros((9, len(pos)))
    rows = (S_V, S_ALPHA, S_BETA, S_P, S_Q, S_R)
    for j in range(len(pos)):
        acc = []
        for sign in (1.0, -1.0):
            p = pos.copy()
            p[j] += sign * step_rad
            af.write_positions_rad(p)
            acc.append(_accelerations(af.fdm))
        af.write_positions_rad(pos)
        out[list(rows), j] = (acc[0] - acc[1]) / (2.0 * step_rad)
    _accelerations(af.fdm)
    return out


def jsbsim_linearisation(af) -> tuple[np.ndarray, np.ndarray]:
    """JSBSim's own A (9 x 9, SI) over JSBSIM_STATES and the throttle's column (9,)."""
    import jsbsim

    dt = af.fdm.get_delta_t()
    lin = jsbsim.FGLinearization(af.fdm)
    # it leaves the integration suspended, its saved step zero (jsbsim 1.3.3)
    af.fdm.set_dt(dt)
    names = tuple(lin.x_names)
    if names[:9] != JSBSIM_STATES:
        raise LawDesignError(f"JSBSim's linearisation has states {names}, expected "
                             f"{JSBSIM_STATES} first")
    a = np.array(lin.system_matrix)[:9, :9]
    b = np.array(lin.input_matrix)[:9, list(lin.u_names).index("ThtlCmd")]
    t = np.ones(9)
    t[S_V] = FT_TO_M
    return a * t[:, None] / t[None, :], b * t


def allocator_map(b_matrix: np.ndarray, axis_weights: np.ndarray, preferred: np.ndarray
                  ) -> np.ndarray:
    """P (n x 3): the allocator's surface change per N m of demand about ``preferred``,
    unsaturated, by calling it (the law's WlsAllocator, its epsilon)."""
    from ucav_jsb.control.law import EPSILON
    from ucav_jsb.control import WlsAllocator

    n = b_matrix.shape[1]
    alloc = WlsAllocator(n, 3, axis_weights, 1.0, EPSILON)
    lo, hi = np.full(n, -1e3), np.full(n, 1e3)
    v0 = b_matrix @ preferred
    out = np.zeros((n, 3))
    for i in range(3):
        h = 1.0 / max(axis_weights[i], 1e-300) * 1e-3
        v = v0.copy()
        v[i] += h
        alloc.reset(preferred)
        out[:, i] = (alloc.solve(b_matrix, v, lo, hi, preferred) - preferred) / h
    return out


def axis_weights_of(af, b_matrix: np.ndarray) -> np.ndarray:
    """The allocator's axis weights: the inverse design inertia about each axis, scaled so
    that the weighted B's largest entry is 1 (the flight computer's rule)."""
    fdm = af.fdm
    inertia = np.array([fdm[f"inertia/i{c}{c}-slugs_ft2"] for c in "xyz"]) * SLUGFT2_TO_KGM2
    w = 1.0 / inertia
    top = float(np.max(np.abs(w[:, None] * b_matrix)))
    return w / top if top > 0.0 else w


def _lqr(a, b, scales, input_scales, where: str):
    import control

    q = np.diag(1.0 / np.square(scales))
    r_scale = np.asarray(input_scales, dtype=float).copy()
    for _ in range(12):
        k, _, poles = control.lqr(a, b, q, np.diag(1.0 / np.square(r_scale)))
        if np.max(np.abs(poles)) <= MAX_POLE_RAD_S:
            break
        r_scale /= 2.0
    else:
        raise LawDesignError(f"{where}: no input weight keeps the closed loop within "
                             f"{MAX_POLE_RAD_S:.1f} rad/s")
    poles = np.asarray(poles)
    zeta = -poles.real / np.maximum(np.abs(poles), 1e-300)
    if np.any(poles.real >= 0.0) or np.min(zeta) < MIN_DAMPING:
        raise LawDesignError(f"{where}: closed-loop poles {np.round(poles, 3)} (damping "
                             f"{np.min(zeta):.2f} < {MIN_DAMPING})")
    return np.asarray(k), poles, r_scale


def augmented(model: LinearModel) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The design plants: (A_lon, B_lon, A_lat, B_lat) over the law's state vectors, the
    integrators appended, inputs [pitch moment, throttle] and [roll, yaw moment]."""
    a, bm, bt = model.a, model.b_moment, model.b_throttle
    il, ir = list(LON_STATES), list(LAT_STATES)
    a_lon = np.zeros((N_LON, N_LON))
    a_lon[:4, :4] = a[np.ix_(il, il)]
    a_lon[4, LON_THETA] = 1.0
    a_lon[5, LON_V] = 1.0
    b_lon = np.zeros((N_LON, 2))
    b_lon[:4, 0] = bm[il, PITCH]
    b_lon[:4, 1] = bt[il]
    a_lat = np.zeros((N_LAT, N_LAT))
    a_lat[:4, :4] = a[np.ix_(ir, ir)]
    a_lat[4, LAT_PHI] = 1.0
    b_lat = np.zeros((N_LAT, 2))
    b_lat[:4, 0] = bm[ir, ROLL]
    b_lat[:4, 1] = bm[ir, YAW]
    return a_lon, b_lon, a_lat, b_lat


def linearise(af, effectiveness, travel_rad: np.ndarray, trim) -> tuple[LinearModel,
                                                                         np.ndarray]:
    """The linear model about ``af``'s current trim, and the allocator's axis weights."""
    from ucav_jsb.detector.isa import isa

    af.use_external_actuators(True)
    b_surface = surface_columns(af)
    a, b_thr = jsbsim_linearisation(af)
    u_trim = np.radians(np.array(list(trim.surface_deg.values())))
    air = isa(trim.altitude_m)
    qbar = 0.5 * air["density_kgm3"] * trim.airspeed_mps ** 2
    mach = trim.airspeed_mps / air["speed_of_sound_mps"]
    b = effectiveness.at(qbar, mach, math.radians(trim.alpha_deg), 0.0, u_trim)
    weights = axis_weights_of(af, b)
    p = allocator_map(b, weights, u_trim)
    return LinearModel(a, b_thr, b_surface, b_surface @ p, trim,
                       np.abs(b) @ np.asarray(travel_rad)), weights


def design_point(model: LinearModel, where: str = "") -> LawPoint:
    """The gains at one linearisation (the module docstring's steps 4 and 5)."""
    a_lon, b_lon, a_lat, b_lat = augmented(model)
    rng = model.moment_range_nm * INPUT_SHARE
    k_lon, poles_lon, s_lon = _lqr(a_lon, b_lon, LON_SCALES, (rng[PITCH], THROTTLE_SCALE),
                                   f"{where} longitudinal")
    k_lat, poles_lat, s_lat = _lqr(a_lat, b_lat, LAT_SCALES, (rng[ROLL], rng[YAW]),
                                   f"{where} lateral")
    # the bank mode: the slowest closed-loop lateral pole
    sigma = float(np.min(-poles_lat.real))
    tau = max(HEADING_SEPARATION / sigma, MIN_HEADING_TAU_S)
    tr = model.trim
    g = 9.80665
    return LawPoint(
        qbar_pa=float(tr.qbar_pa), airspeed_mps=float(tr.airspeed_mps),
        alpha_rad=math.radians(tr.alpha_deg), theta_rad=math.radians(tr.theta_deg),
        throttle=float(tr.throttle),
        surfaces_rad=np.radians(np.array(list(tr.surface_deg.values()))),
        k_lon=k_lon, k_lat=k_lat, heading_gain=tr.airspeed_mps / (g * tau),
        poles_lon=poles_lon, poles_lat=poles_lat,
        input_range=np.array([s_lon[0], s_lon[1], s_lat[0], s_lat[1]]))


def design_schedule(aircraft_dir: str | Path, altitude_m: float, airspeed_mps: float,
                    travel_rad=None) -> tuple[LawSchedule, list[LinearModel]]:
    """The schedule at SCHEDULE_SPEED_FACTORS x ``airspeed_mps`` (the points that trim; the
    middle one must), and the linear models it came from.

    Raises
    ------
    LawDesignError
        The aircraft does not trim at the scenario's point, or a point's design fails.
    """
    from ucav_jsb.aircraft import AircraftError
    from ucav_jsb.control import ControlEffectiveness
    from ucav_jsb.sim.airframe import Airframe, AirframeError
    from ucav_jsb.sim.lockstep import load_actuators_for

    d = Path(aircraft_dir)
    try:
        effectiveness = ControlEffectiveness.from_aircraft(d)
        if travel_rad is None:
            travel_rad = np.array([p.travel_rad for p in load_actuators_for(d)])
        af = Airframe(d, 0.001, law="generic")
    except (AircraftError, AirframeError) as exc:
        raise LawDesignError(str(exc)) from exc
    points, models, weights = [], [], None
    for factor in SCHEDULE_SPEED_FACTORS:
        v = airspeed_mps * factor
        try:
            trim = af.trim(altitude_m, v)
        except AirframeError as exc:
            if factor == 1.0:
                raise LawDesignError(f"the design trim failed: {exc}") from exc
            continue
        model, w = linearise(af, effectiveness, travel_rad, trim)
        if factor == 1.0:
            weights = w
        points.append(design_point(model, f"at {altitude_m:g} m, {v:.1f} m/s"))
        models.append(model)
    order = np.argsort([p.qbar_pa for p in points])
    schedule = LawSchedule(tuple(points[i] for i in order), weights,
                           tuple(effectiveness.surfaces))
    return schedule, [models[i] for i in order]


def _mtime(aircraft_dir: Path) -> int:
    return max([p.stat().st_mtime_ns for p in aircraft_dir.rglob("*") if p.is_file()] or [0])


@lru_cache(maxsize=16)
def _cached(aircraft_dir: str, mtime_ns: int, altitude_m: float, airspeed_mps: float
            ) -> LawSchedule:
    return design_schedule(aircraft_dir, altitude_m, airspeed_mps)[0]


def schedule_for(aircraft_dir: str | Path, altitude_m: float, airspeed_mps: float
                 ) -> LawSchedule:
    """``design_schedule``'s schedule, kept per process for the same aircraft files and
    point (a sweep's cases share it)."""
    d = Path(aircraft_dir).resolve()
    return _cached(str(d), _mtime(d), float(altitude_m), float(airspeed_mps))


__all__ = ["LawDesignError", "LinearModel", "design_schedule", "design_point",
           "schedule_for", "linearise", "surface_columns", "jsbsim_linearisation",
           "allocator_map", "augmented", "SCHEDULE_SPEED_FACTORS", "MIN_DAMPING",
           "MAX_POLE_RAD_S"]

