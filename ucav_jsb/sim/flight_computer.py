"""The flight computer's command path under ``control.allocation: wls``: the control law's
demand re-allocated over the surfaces, and the allocation reshaped by the diagnosis.

Virtual demand. The control law of the aircraft's XML ends in its mixer, one command per
surface, ``u_law``. The demand is the moment that command would give the *healthy* aircraft,
``v = B u_law`` (roll, pitch, yaw; N m), with ``B`` the onboard control-effectiveness matrix
(``ucav_jsb.control.ControlEffectiveness``: the design tables at the flight computer's own
air data — q-bar and Mach from its ISA and the measured altitude and airspeed, or from the
pitot-static probe as the detector's ``qbar_source`` says, and the measured alpha and beta;
never the plant's truth). The allocator (``ucav_jsb.control.WlsAllocator``) then solves

    min ||D (B_r u - v)||^2 + EPSILON ||u - u_law||^2,   lo <= u <= hi

where ``B_r`` is ``B`` as the diagnosis leaves it and ``D`` weighs each axis by the inverse of
the aircraft's design moment of inertia about it (the XML's ``<mass_balance>``), so what is
minimised is the error in angular acceleration: a yaw moment short costs what it does to the
flight, not what it is against the weakest axis's surfaces. ``D`` is scaled as a whole so that
``D B`` is of order one per radian (its largest entry 1), which makes EPSILON dimensionless.
The box is each surface's allocation travel intersected with what its servo reaches in
one step at its design no-load rate (``step_limits``' rule). With nothing diagnosed and
``u_law`` inside the box both terms vanish at ``u = u_law``, the unique optimum of a strictly
convex problem: the command is the mixer's, and the solver is not called.

B is rebuilt at B_SCHEDULE_HZ from the latest sample, at the current command (the slope of
a surface whose moment is not linear in its deflection, a drag rudder's, is taken there);
the allocation's matrices follow the diagnosis the step after it changes. The allocation
runs every lockstep step, between the control law and the servos, so the command the
servos, the detector and the record see is the allocator's.

Reconfiguration (``control.reconfigure``), per surface:

- loss f: the column of B is scaled by 1 - f;
- stuck, hard-over: the surface leaves the allocation, its bounds pinned at its measured
  position (the potentiometer's latest sample), so its moment ``B_i delta`` is fed forward
  (for a surface not linear in its deflection, the onboard model's moment itself:
  ``FlightComputer._pin_correction``);
- floating: leaves the allocation with its column zeroed (its moment is unknown, taken as
  zero mean), its command held where it was; so does no_authority, the detector's class for
  a surface whose current shows no hinge load (floating, or a loss of all of it);
- oscillatory: leaves the allocation, its command held where it was when diagnosed, so the
  mean of the oscillation about that command is a known moment fed forward;
- motor: the rate limit times the winding's remaining torque constant (from the truth, or
  1 / (1 - f) of the detector's running estimate f < 0 when it names the kind).

``detector`` follows the detector's outputs once given (its graded output and the kinds it
names, ``grade`` and ``fault_kind``), rebuilding only when they change; ``detector_raw``
follows its running estimate ``failure_est`` every sample, ungraded (and the kinds it names);
``truth`` the scenario's faults ``latency_s`` after each. The diagnosis of a sample acts on
the next step's command; so does a true fault at latency 0 (it strikes after the step's
command is out). The flight computer sees the sensors' samples and the detector's
outputs only; the truth reaches it in ``truth`` mode alone, through ``truth_event``.

Each change of what the allocation assumes about a surface is logged in ``reallocations``
(time, surface, kind, failure rate); under ``detector_raw`` only the kinds' changes are, the
estimate moving every sample (the record's ``<s>_alloc_effectiveness`` shows it).
"""

from __future__ import annotations

import math
import sys
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from ucav_jsb.control import ControlEffectiveness, WlsAllocator
from ucav_jsb.control.allocation import allocate_step
from ucav_jsb.control.effectiveness import (N_AXES_OUT, N_FLIGHT_INPUTS, Program,
                                            evaluate_inline)
from ucav_jsb.detector.airdata import pitot_mach, pitot_qbar
from ucav_jsb.detector.isa import GAMMA, R_AIR, isa_density, isa_temperature_pressure
from ucav_jsb.faults import DIAGNOSIS_CODE, DIAGNOSIS_KINDS, FAULT_CODE
from ucav_jsb.units import FTLBF_TO_NM, PSF_TO_PA, SLUGFT2_TO_KGM2

from .packed import pack, unpack, view1, view2

_PSF_PER_PA = 1.0 / PSF_TO_PA

# How often B follows the flight condition: several times the airframe's short-period and
# Dutch-roll frequencies (1-3 Hz), so the schedule lags the q-bar and alpha it follows by
# 50 ms at most.
B_SCHEDULE_HZ = 20.0
# The secondary objective's weight, against axis errors scaled to one per radian of the most
# effective surface: a demand is met whenever the box allows, and the mixer's command is the
# tie-break among the ways to meet it.
EPSILON = 1e-6
# A weak winding lowers a surface's rate limit by its remaining torque constant, down to this
# share of the design rate (a winding estimated weaker than that is held at it).
MOTOR_RATE_FLOOR = 0.1
# The part of a surface's travel the allocation may use: where the onboard model's moment of
# the surface still changes with its deflection, on a grid this fine [rad] (a split drag
# rudder opens one way: below closed its moment is flat).
TRAVEL_GRID_RAD = math.radians(1.0)
FLAT_RTOL = 1e-9

# how a surface out of the allocation is held: not at all, at its measured position, at the
# command it had when it left
PIN_NONE = 0
PIN_MEASURED = 1
PIN_HELD = 2

# The per-step kernel's vectors, one row each of two arrays (one argument per array: numba
# unboxes each array argument from Python separately, a fixed cost per argument that would
# otherwise be most of the step's): per surface ...
S_U_LAW = 0  # the control law's command [rad]
S_TRAVEL_LO = 1  # the allocation travel [rad]
S_TRAVEL_HI = 2
S_REACH = 3  # how far the servo gets in one step [rad]
S_PIN = 4  # where a surface out of the allocation is held [rad]
S_LO = 5  # this step's box [rad]
S_HI = 6
S_CANDIDATE = 7  # the interior optimum tried before the solver [rad]
N_SURFACE_ROWS = 8
# ... and per axis (roll, pitch, yaw)
A_SCALE = 0  # D [1/(N m)]
A_CORRECTION = 1  # the held surfaces' moments beyond B's slope [N m]
A_DEMAND = 2  # D (B u_law + correction) [-]
A_RESIDUAL = 3  # the demand the free surfaces must make up [-]
N_AXIS_ROWS = 4

_LOSS = FAULT_CODE["loss"]
_PIN_OF_KIND = {FAULT_CODE["stuck"]: PIN_MEASURED, FAULT_CODE["hardover"]: PIN_MEASURED,
                FAULT_CODE["floating"]: PIN_HELD, FAULT_CODE["oscillatory"]: PIN_HELD,
                DIAGNOSIS_CODE["no_authority"]: PIN_HELD}
# kinds whose surface keeps no authority: its column zeroed (no_authority is floating's
# treatment, the one safe for both of its candidate kinds)
_NO_MOMENT = (FAULT_CODE["floating"], DIAGNOSIS_CODE["no_authority"])
_MOTOR = FAULT_CODE["motor"]
_JIT = {"cache": True, "nogil": True, "error_model": "numpy"}


@njit(**_JIT)
def _prepare(b_healthy, b_scaled, gain, axis, surf, u_prev, pin, measured_rad, command,
             healthy):
    """One step of allocation, as far as it goes without the solver: the law's ``command``
    kept in ``surf[S_U_LAW]``, the scaled demand D (B u_law + correction) into
    ``axis[A_DEMAND]``, the box into ``surf[S_LO]``/``surf[S_HI]`` (travel within reach of
    the previous command ``u_prev``, ``step_limits``' rule; a held surface's box is its pin,
    which for PIN_MEASURED follows ``measured_rad``). Then the optimum without the box's
    bounds, the held surfaces at their pins (``gain`` is its linear map, see
    ``_allocation_matrices``): when it lies inside the box it is the optimum with them, the
    problem being strictly convex, and it becomes ``command`` and ``u_prev``. Under the
    healthy allocation (``healthy[0]``) that optimum is ``u_law`` itself, taken as it is so
    that the command is the law's to the bit. Returns whether the step is done (else the
    solver is needed)."""
    m, n = b_healthy.shape
    u_law = surf[S_U_LAW]
    lo = surf[S_LO]
    hi = surf[S_HI]
    for j in range(n):
        u_law[j] = command[j]
        if pin[j] == PIN_MEASURED:
            surf[S_PIN, j] = measured_rad[j]
    for i in range(m):
        s = 0.0
        for j in range(n):
            s += b_healthy[i, j] * u_law[j]
        axis[A_DEMAND, i] = axis[A_SCALE, i] * (s + axis[A_CORRECTION, i])
    inside = True
    for j in range(n):
        if pin[j] != PIN_NONE:
            lo[j] = surf[S_PIN, j]
            hi[j] = surf[S_PIN, j]
        else:
            reach = surf[S_REACH, j]
            lo[j] = min(max(u_prev[j] - reach, surf[S_TRAVEL_LO, j]), surf[S_TRAVEL_HI, j])
            hi[j] = min(max(u_prev[j] + reach, surf[S_TRAVEL_LO, j]), surf[S_TRAVEL_HI, j])
        if u_law[j] < lo[j] or u_law[j] > hi[j]:
            inside = False
    if healthy[0] and inside:
        for j in range(n):
            u_prev[j] = u_law[j]
        return True
    cand = surf[S_CANDIDATE]
    for j in range(n):
        cand[j] = surf[S_PIN, j] if pin[j] != PIN_NONE else u_law[j]
    for i in range(m):
        r = axis[A_DEMAND, i]
        for j in range(n):
            r -= b_scaled[i, j] * cand[j]
        axis[A_RESIDUAL, i] = r
    for j in range(n):
        if pin[j] == PIN_NONE:
            step = 0.0
            for i in range(m):
                step += gain[j, i] * axis[A_RESIDUAL, i]
            cand[j] += step
            if cand[j] < lo[j] or cand[j] > hi[j]:
                return False
    for j in range(n):
        command[j] = cand[j]
        u_prev[j] = cand[j]
    return True


# The per-step arrays of the flight computer and of its allocator in one buffer (see
# ucav_jsb.sim.packed), so that a step, B's rebuild among them, is one compiled call with it,
# the latest sample and the command: slots in the order FlightComputer packs them. The
# allocator's working set and the onboard model's program (``effectiveness.Program``, its
# fields in their order from F_PROGRAM on) are kept as float64 there (their integers, codes
# and indices, exactly).
(F_B, F_B_SCALED, F_GAIN, F_AXIS, F_SURF, F_U, F_PIN, F_HEALTHY, F_ACTIVE, F_A, F_RHS,
 F_RESIDUAL, F_QR, F_Y, F_DIAG, F_STEP, F_AXIS_WEIGHTS, F_SURFACE_WEIGHTS, F_PAR,
 F_USED, F_SCALE, F_RATE_SCALE, F_PINNED, F_INERTIA_WEIGHT, F_ARM, F_MOMENT, F_B_WORK,
 F_INPUTS, F_VAL, F_GRAD, F_SUMS, F_SUMS_GRAD) = range(32)
F_PROGRAM = 32
N_F_SLOTS = F_PROGRAM + len(Program._fields)
# F_PAR's entries: the solver's; B's schedule (steps between rebuilds) and the air data's
# source (1: the pitot-static probe); the flight condition B was last built at; whether a
# surface is held and whether the correction holds a held surface's term
(P_EPSILON, P_MAX_ITERATIONS, P_ITERATIONS, P_SCHEDULE_STEPS, P_PITOT, P_QBAR_PA, P_MACH,
 P_ALPHA_RAD, P_BETA_RAD, P_ANY_HELD, P_CORRECTED) = range(11)
N_PAR = 11


@njit(**_JIT)
def _allocate(fbuf, measured_rad, command):
    """One step of allocation in one call: ``_prepare``, and when its shortcut does not hold
    the allocator's solve (``WlsAllocator.solve``'s problem, preferring the law's command),
    whose answer becomes ``command``. Returns whether the solver ran."""
    surf = view2(fbuf, F_SURF)
    axis = view2(fbuf, F_AXIS)
    u = view1(fbuf, F_U)
    if _prepare(view2(fbuf, F_B), view2(fbuf, F_B_SCALED), view2(fbuf, F_GAIN), axis, surf,
                u, view1(fbuf, F_PIN), measured_rad, command, view1(fbuf, F_HEALTHY)):
        return False
    par = view1(fbuf, F_PAR)
    par[P_ITERATIONS] = allocate_step(
        view2(fbuf, F_B_SCALED), axis[A_DEMAND], surf[S_U_LAW], surf[S_LO], surf[S_HI],
        view1(fbuf, F_AXIS_WEIGHTS), view1(fbuf, F_SURFACE_WEIGHTS), par[P_EPSILON],
        int(par[P_MAX_ITERATIONS]), u, view1(fbuf, F_ACTIVE), view2(fbuf, F_A),
        view1(fbuf, F_RHS), view1(fbuf, F_RESIDUAL), view2(fbuf, F_QR), view1(fbuf, F_Y),
        view1(fbuf, F_DIAG), view1(fbuf, F_STEP))
    for j in range(command.shape[0]):
        command[j] = u[j]
    return True


@njit(**_JIT)
def _changed(a, seen):
    """Whether ``a`` differs from ``seen`` (NaN equal to NaN); copies it into ``seen`` when
    it does."""
    diff = False
    for j in range(a.shape[0]):
        if not (a[j] == seen[j] or (a[j] != a[j] and seen[j] != seen[j])):
            diff = True
            seen[j] = a[j]
    return diff


@njit(**_JIT, inline="always")
def _inverse_3x3(a):
    """The inverse of a symmetric positive definite 3 x 3 matrix, by its cofactors (epsilon
    on the diagonal keeps it away from singular)."""
    c = np.empty((3, 3))
    c[0, 0] = a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1]
    c[0, 1] = a[0, 2] * a[2, 1] - a[0, 1] * a[2, 2]
    c[0, 2] = a[0, 1] * a[1, 2] - a[0, 2] * a[1, 1]
    c[1, 0] = a[1, 2] * a[2, 0] - a[1, 0] * a[2, 2]
    c[1, 1] = a[0, 0] * a[2, 2] - a[0, 2] * a[2, 0]
    c[1, 2] = a[0, 2] * a[1, 0] - a[0, 0] * a[1, 2]
    c[2, 0] = a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0]
    c[2, 1] = a[0, 1] * a[2, 0] - a[0, 0] * a[2, 1]
    c[2, 2] = a[0, 0] * a[1, 1] - a[0, 1] * a[1, 0]
    det = a[0, 0] * c[0, 0] + a[0, 1] * c[1, 0] + a[0, 2] * c[2, 0]
    for i in range(3):
        for k in range(3):
            c[i, k] /= det
    return c


@njit(**_JIT)
def _allocation_matrices(b, inertia_weight, axis, scale, pin, reach_scale, rescale, epsilon,
                         pinned, used, b_scaled, gain):
    """The allocation's matrices after a change of B or of the diagnosis: with ``rescale``
    the axis scaling D into ``axis[A_SCALE]`` (``inertia_weight``, scaled so that D B's
    largest entry is 1); then ``b_scaled`` = D B with the columns scaled, ``pinned``, the
    recorded ``used`` effectiveness, and ``gain`` (n x 3), the map from the demand the free
    surfaces must make up, r, to their step from ``u_law`` at the optimum without bounds:
    argmin ||B_F x - r||^2 + epsilon ||x||^2 = B_F' (B_F B_F' + epsilon I)^-1 r (the 3 x 3
    form of the normal equations; zero rows for the held surfaces). Returns whether the
    allocation is the healthy one (nothing scaled, held or slowed) and whether a surface is
    held."""
    m, n = b.shape  # m is 3: roll, pitch, yaw
    if rescale:
        top = 0.0
        for i in range(m):
            for j in range(n):
                top = max(top, inertia_weight[i] * abs(b[i, j]))
        for i in range(m):
            axis[A_SCALE, i] = inertia_weight[i] / top if top > 0.0 else inertia_weight[i]
    healthy = True
    held = False
    for j in range(n):
        p = pin[j] != PIN_NONE
        pinned[j] = 1.0 if p else 0.0
        held = held or p
        used[j] = 0.0 if p else scale[j]
        if p or scale[j] != 1.0 or reach_scale[j] != 1.0:
            healthy = False
        for i in range(m):
            b_scaled[i, j] = axis[A_SCALE, i] * b[i, j] * scale[j]
    normal = np.zeros((3, 3))
    for i in range(3):
        normal[i, i] = epsilon
        for k in range(3):
            for j in range(n):
                if pinned[j] == 0.0:
                    normal[i, k] += b_scaled[i, j] * b_scaled[k, j]
    inverse = _inverse_3x3(normal)
    for j in range(n):
        for i in range(m):
            g = 0.0
            if pinned[j] == 0.0:
                for k in range(m):
                    g += b_scaled[k, j] * inverse[k, i]
            gain[j, i] = g
    return healthy, held


@njit(**_JIT)
def _evaluate_onboard(fbuf, positions_rad, b_nm):
    """The onboard model (``effectiveness.evaluate_inline``) at the condition in F_PAR and the
    surfaces at ``positions_rad``: its derivatives into ``b_nm``, its moments into F_MOMENT."""
    par = view1(fbuf, F_PAR)
    p = F_PROGRAM
    evaluate_inline(view1(fbuf, p).astype(np.int64), view1(fbuf, p + 1),
                    view1(fbuf, p + 2).astype(np.int64), view1(fbuf, p + 3).astype(np.int64),
                    view1(fbuf, p + 4).astype(np.int64), view1(fbuf, p + 5).astype(np.int64),
                    view1(fbuf, p + 6).astype(np.int64), view1(fbuf, p + 7).astype(np.int64),
                    view1(fbuf, p + 8).astype(np.int64), view1(fbuf, p + 9).astype(np.int64),
                    view1(fbuf, p + 10).astype(np.int64), view1(fbuf, p + 11),
                    view1(fbuf, p + 12), view1(fbuf, p + 13).astype(np.int64),
                    view1(fbuf, p + 14).astype(np.int64), par[P_QBAR_PA], par[P_MACH],
                    par[P_ALPHA_RAD], par[P_BETA_RAD], positions_rad, view1(fbuf, F_ARM),
                    _PSF_PER_PA, FTLBF_TO_NM, view1(fbuf, F_INPUTS), view1(fbuf, F_VAL),
                    view2(fbuf, F_GRAD), view1(fbuf, F_SUMS), view2(fbuf, F_SUMS_GRAD),
                    view1(fbuf, F_MOMENT), b_nm)


@njit(**_JIT)
def _refresh_matrices(fbuf, rescale):
    """The allocation's matrices (``_allocation_matrices``) after a change of B or of the
    diagnosis, with whether the allocation is the healthy one and whether a surface is held."""
    par = view1(fbuf, F_PAR)
    healthy, held = _allocation_matrices(
        view2(fbuf, F_B), view1(fbuf, F_INERTIA_WEIGHT), view2(fbuf, F_AXIS),
        view1(fbuf, F_SCALE), view1(fbuf, F_PIN), view1(fbuf, F_RATE_SCALE), rescale,
        par[P_EPSILON], view1(fbuf, F_PINNED), view1(fbuf, F_USED), view2(fbuf, F_B_SCALED),
        view2(fbuf, F_GAIN))
    view1(fbuf, F_HEALTHY)[0] = 1.0 if healthy else 0.0
    par[P_ANY_HELD] = 1.0 if held else 0.0


@njit(**_JIT)
def _pin_correction(fbuf):
    """The held surfaces' moments exactly rather than through B, which is the slope at the
    current command: a surface whose moment is not linear in its deflection (a drag rudder)
    held far from the law's command would be fed forward wrongly. For each held surface j of
    column scale s_j, with the moments M of the onboard model at the law's command u_law, at
    u_law with j at its pin and with j neutral (a, b, c), the demand gains
    s_j B_j pin_j - B_j u_law_j - s_j (b - c) + (a - c): zero for a linear surface, and with
    it the free surfaces make up exactly the difference between the moment the law asked of
    j and the one j gives."""
    par = view1(fbuf, F_PAR)
    correction = view2(fbuf, F_AXIS)[A_CORRECTION]
    if par[P_ANY_HELD] == 0.0:
        if par[P_CORRECTED] != 0.0:  # the last held surface is back
            correction[:] = 0.0
            par[P_CORRECTED] = 0.0
        return
    par[P_CORRECTED] = 1.0
    correction[:] = 0.0
    surf = view2(fbuf, F_SURF)
    u_law = surf[S_U_LAW]
    pin_rad = surf[S_PIN]
    b = view2(fbuf, F_B)
    work = view2(fbuf, F_B_WORK)
    moment = view1(fbuf, F_MOMENT)
    pinned = view1(fbuf, F_PINNED)
    scale = view1(fbuf, F_SCALE)
    _evaluate_onboard(fbuf, u_law, work)
    a = moment.copy()
    pos = u_law.copy()
    for j in range(u_law.shape[0]):
        if pinned[j] == 0.0:
            continue
        pos[j] = pin_rad[j]
        _evaluate_onboard(fbuf, pos, work)
        m_pin = moment.copy()
        pos[j] = 0.0
        _evaluate_onboard(fbuf, pos, work)
        m_zero = moment.copy()
        pos[j] = u_law[j]
        s = scale[j]
        for i in range(correction.shape[0]):
            correction[i] += ((b[i, j] * (s * pin_rad[j] - u_law[j]) - s * (m_pin[i] - m_zero[i]))
                              + (a[i] - m_zero[i]))


@njit(**_JIT)
def _air_data(flight_state, pitot_pa, use_pitot):
    """(q-bar [Pa], Mach) of ``onboard_air_data``: the probe's when ``use_pitot`` and its
    pressures are finite, else the ISA's at the measured altitude and airspeed."""
    if use_pitot and math.isfinite(pitot_pa[0]) and math.isfinite(pitot_pa[1]):
        return pitot_qbar(pitot_pa[0], pitot_pa[1]), pitot_mach(pitot_pa[0], pitot_pa[1])
    h, v = flight_state[0], flight_state[1]
    t, _ = isa_temperature_pressure(h)
    return 0.5 * isa_density(h) * v * v, v / math.sqrt(GAMMA * R_AIR * t)


@njit(**_JIT)
def _rebuild(fbuf, flight_state, pitot_pa):
    """B at the latest sample (``flight_state``, ``pitot_pa``: the onboard air data, see
    ``onboard_air_data``), at the previous command, and the allocation's matrices and held
    surfaces' correction with it."""
    par = view1(fbuf, F_PAR)
    par[P_QBAR_PA], par[P_MACH] = _air_data(flight_state, pitot_pa, par[P_PITOT] == 1.0)
    par[P_ALPHA_RAD] = flight_state[2]
    par[P_BETA_RAD] = flight_state[3]
    _evaluate_onboard(fbuf, view1(fbuf, F_U), view2(fbuf, F_B))
    _refresh_matrices(fbuf, True)
    _pin_correction(fbuf)


@njit(**_JIT)
def _allocate_scheduled(fbuf, k, flight_state, pitot_pa, measured_rad, command):
    """The lockstep kernel's step of the allocation: B rebuilt on the schedule's steps
    (``_rebuild``), then ``_allocate``."""
    if k % int(view1(fbuf, F_PAR)[P_SCHEDULE_STEPS]) == 0:
        _rebuild(fbuf, flight_state, pitot_pa)
    return _allocate(fbuf, measured_rad, command)


@njit(**_JIT)
def _raw_scales(failure_est, kinds, scale):
    """detector_raw: 1 - f of the running estimate (clipped to 0..1; NaN: healthy) on every
    surface the detector names no kind but loss on. Returns whether any scale changed."""
    changed = False
    for j in range(failure_est.shape[0]):
        if kinds[j] != 0.0 and kinds[j] != _LOSS:
            continue
        f = failure_est[j]
        k = 1.0 if f != f else 1.0 - min(max(f, 0.0), 1.0)
        if k != scale[j]:
            scale[j] = k
            changed = True
    return changed


def onboard_air_data(flight_state: np.ndarray, pitot_pa: np.ndarray | None,
                     qbar_source: str) -> tuple[float, float]:
    """q-bar (Pa) and Mach as the flight computer measures them: from its ISA at the measured
    altitude and true airspeed, or (``pitot``) from the probe's static and total pressure
    (the ISA when the sample carries none). ``_air_data``, called from Python."""
    pitot = np.full(2, np.nan) if pitot_pa is None else np.asarray(pitot_pa, dtype=np.float64)
    return _air_data(np.asarray(flight_state, dtype=np.float64), pitot, qbar_source == "pitot")


def axis_inertia(aircraft_dir: str | Path) -> np.ndarray:
    """The design moments of inertia about the roll, pitch and yaw axes (kg m^2) from the
    aircraft XML's ``<mass_balance>`` (ixx, iyy, izz), ones when it gives none."""
    try:
        root = ET.parse(Path(aircraft_dir) / f"{Path(aircraft_dir).name}.xml").getroot()
    except (OSError, ET.ParseError):
        return np.ones(3)
    mb = root.find("mass_balance")
    out = []
    for tag in ("ixx", "iyy", "izz"):
        e = None if mb is None else mb.find(tag)
        try:
            value = float(e.text)  # type: ignore[union-attr]
        except (AttributeError, TypeError, ValueError):
            return np.ones(3)
        unit = (e.get("unit") or "SLUG*FT2").upper()
        out.append(value * (SLUGFT2_TO_KGM2 if unit == "SLUG*FT2" else 1.0))
    return np.array(out) if all(v > 0.0 for v in out) else np.ones(3)


def allocation_travel(effectiveness: ControlEffectiveness, travel_rad: Sequence[float],
                      qbar_pa: float, mach: float) -> tuple[np.ndarray, np.ndarray]:
    """Each surface's allocation travel (lo, hi; rad): its servo travel +-``travel_rad``
    without the ends over which the onboard model's moment of the surface does not change
    (a split drag rudder pushed below closed), found on a TRAVEL_GRID_RAD grid at one flight
    condition, the other surfaces neutral."""
    n = len(effectiveness.surfaces)
    lo, hi = np.empty(n), np.empty(n)
    for j, travel in enumerate(travel_rad):
        grid = np.linspace(-travel, travel, 2 * math.ceil(travel / TRAVEL_GRID_RAD) + 1)
        pos = np.zeros(n)
        moments = []
        for x in grid:
            pos[j] = x
            moments.append(effectiveness.moments_nm(qbar_pa, mach, 0.0, 0.0, pos))
        m = np.array(moments)
        size = float(np.max(np.abs(m - m[0]))) or float(np.max(np.abs(m))) or 1.0
        # flat runs at the two ends: the moment equal to the end's value
        flat_lo = np.all(np.abs(m - m[0]) <= FLAT_RTOL * size, axis=1)
        flat_hi = np.all(np.abs(m - m[-1]) <= FLAT_RTOL * size, axis=1)
        a = int(np.argmin(flat_lo)) - 1 if not flat_lo.all() else 0
        b = len(grid) - int(np.argmin(flat_hi[::-1])) if not flat_hi.all() else len(grid) - 1
        lo[j], hi[j] = grid[max(a, 0)], grid[min(b, len(grid) - 1)]
    return lo, hi


class FlightComputer:
    """The allocating command path of one flight (see the module docstring).

    Parameters
    ----------
    effectiveness:
        The onboard model's B (``ControlEffectiveness.from_aircraft``).
    travel_rad, rate_rad_s:
        Each surface's design travel (each side of neutral) and no-load rate, in manifest
        order.
    dt_s:
        The lockstep step: the allocation's period.
    reconfigure, latency_s:
        ``control.reconfigure`` and, for ``truth``, its latency.
    qbar_source:
        The onboard air data: ``isa`` or ``pitot`` (the detector's setting).
    initial_state:
        (altitude_m, airspeed_mps) the flight computer starts from (its trim point), for B
        before the first sample.
    initial_command_rad:
        The control law's command at the start: the first rate limit's origin.
    inertia_kgm2:
        The design moments of inertia about the three axes (``axis_inertia``): the axes'
        weights. Default: equal.
    """

    def __init__(self, effectiveness: ControlEffectiveness, travel_rad: Sequence[float],
                 rate_rad_s: Sequence[float], dt_s: float, reconfigure: str,
                 latency_s: float, qbar_source: str, initial_state: tuple[float, float],
                 initial_command_rad: np.ndarray,
                 inertia_kgm2: Sequence[float] = (1.0, 1.0, 1.0)):
        self.effectiveness = effectiveness
        self.surfaces = effectiveness.surfaces
        n = len(self.surfaces)
        self.mode = reconfigure
        self.latency_s = float(latency_s)
        self.dt_s = float(dt_s)
        self.qbar_source = qbar_source
        self._alloc = WlsAllocator(n, 3, 1.0, 1.0, EPSILON)
        state = np.zeros(10)
        state[0], state[1] = initial_state
        qbar, mach = onboard_air_data(state, None, "isa")
        self._surf = np.zeros((N_SURFACE_ROWS, n))
        self._axis = np.zeros((N_AXIS_ROWS, 3))
        self._name_rows()
        self.travel_lo[:], self.travel_hi[:] = allocation_travel(effectiveness, travel_rad,
                                                                 qbar, mach)
        self._rate_dt = np.asarray(rate_rad_s, dtype=float) * self.dt_s
        self.reach[:] = self._rate_dt
        self.u_law[:] = initial_command_rad
        # The previous command is the allocator's own solution array: a solve leaves the
        # command there, the shortcut writes the law's command into it, and either is the
        # next solve's warm start (the allocator clips it into the box).
        self.u_prev = self._alloc.u
        self.u_prev[:] = self.u_law
        # the allocation's view of each surface
        self.scale = np.ones(n)  # column multiplier
        self.pin = np.zeros(n)  # PIN_*
        self.pinned = np.zeros(n)  # 1.0 for a surface out of the allocation
        self.kind = np.zeros(n, dtype=np.int64)
        self.effectiveness_used = np.ones(n)  # recorded: 0 for a surface out of it
        self.rate_scale = np.ones(n)  # share of the design rate limit
        self._healthy = np.ones(1)  # an array: a fixed argument of _prepare
        # B at the condition, its axis scaling, and B as the diagnosis leaves it, scaled
        self._b = np.zeros((3, n))
        self._inertia_weight = 1.0 / np.asarray(inertia_kgm2, dtype=float)
        self._b_scaled = np.zeros((3, n))
        self._gain = np.zeros((n, 3))
        self._schedule_steps = max(1, round(1.0 / (B_SCHEDULE_HZ * self.dt_s)))
        self._flight_state = state
        self._pitot = np.full(2, np.nan)  # none until a sample brings the probe's
        self._positions: np.ndarray | None = None
        self._bound: np.ndarray | None = None  # the command buffer the calls are bound to
        # detector outputs last seen
        self._seen_grade = np.full(n, np.nan)
        self._seen_kind = np.zeros(n)
        # truth mode: the true faults per surface, and the changes waiting for their latency
        self._truth_loss = np.zeros(n)
        self._truth_kind = np.zeros(n, dtype=np.int64)
        self._truth_motor = np.ones(n)
        self._pending: list[tuple[float, np.ndarray, np.ndarray, np.ndarray]] = []
        self.reallocations: list[dict[str, Any]] = []
        self.solver_calls = 0
        al = self._alloc
        par = np.zeros(N_PAR)
        par[P_EPSILON], par[P_MAX_ITERATIONS] = al.epsilon, al.max_iterations
        par[P_SCHEDULE_STEPS] = self._schedule_steps
        par[P_PITOT] = 1.0 if qbar_source == "pitot" else 0.0
        # the onboard model's program and its work arrays (an empty field, a model without
        # tables, kept as one unread entry: a packed array has a size)
        program = [np.asarray(a, dtype=np.float64) if a.size else np.zeros(1)
                   for a in effectiveness.program]
        nodes = len(effectiveness.program.op)
        fbuf, _ = pack([self._b, self._b_scaled, self._gain, self._axis, self._surf, al.u,
                        self.pin, self._healthy, al.active, al._a, al._rhs, al._residual,
                        al._qr, al._y, al._diag, al._step, al.axis_weights,
                        al.surface_weights, par, self.effectiveness_used, self.scale,
                        self.rate_scale, self.pinned, self._inertia_weight,
                        effectiveness.arm_ft, np.zeros(3), np.zeros((3, n)),
                        np.zeros(N_FLIGHT_INPUTS + n), np.zeros(nodes), np.zeros((nodes, n)),
                        np.zeros(N_AXES_OUT), np.zeros((N_AXES_OUT, n)), *program])
        self._move_to(fbuf)
        self._build_b()

    def _move_to(self, fbuf: np.ndarray) -> None:
        """The per-step arrays, the allocator's among them, as views of ``fbuf`` (its solve
        then works in the same arrays as the compiled step)."""
        self._fbuf = fbuf
        al = self._alloc
        (self._b, self._b_scaled, self._gain, self._axis, self._surf, al.u, self.pin,
         self._healthy, al.active, al._a, al._rhs, al._residual, al._qr, al._y, al._diag,
         al._step, al.axis_weights, al.surface_weights, _, self.effectiveness_used,
         self.scale, self.rate_scale, self.pinned,
         self._inertia_weight) = unpack(fbuf, N_F_SLOTS)[:F_ARM]
        self.u_prev = al.u
        self._name_rows()
        self._bound = None

    def _name_rows(self) -> None:
        """The per-surface and per-axis rows of ``_surf`` and ``_axis`` under their names."""
        self.u_law = self._surf[S_U_LAW]
        self.travel_lo, self.travel_hi = self._surf[S_TRAVEL_LO], self._surf[S_TRAVEL_HI]
        self.reach, self.pin_rad = self._surf[S_REACH], self._surf[S_PIN]
        self._lo, self._hi = self._surf[S_LO], self._surf[S_HI]
        self._axis_scale, self._correction = self._axis[A_SCALE], self._axis[A_CORRECTION]
        self._demand = self._axis[A_DEMAND]

    # -- B -------------------------------------------------------------------------------------

    def _build_b(self) -> None:
        _rebuild(self._fbuf, self._flight_state, self._pitot)

    # -- every step ----------------------------------------------------------------------------

    def _bind(self, command_rad: np.ndarray) -> None:
        """The per-step calls' arguments, which are the same arrays every step (the lockstep's
        command buffer and the sample's reused buffers)."""
        self._bound = command_rad
        self._measured = self.u_prev if self._positions is None else self._positions

    def step(self, k: int, command_rad: np.ndarray, sample: Any) -> None:
        """Allocate step ``k``: ``command_rad`` holds the control law's command on entry and
        the allocator's on return. ``sample`` is this step's sensor sample (None between
        samples)."""
        if sample is not None and self._positions is None:
            # the sample's arrays are reused buffers: kept once
            self._flight_state = sample.flight_state
            if sample.pitot_pa is not None:
                self._pitot = sample.pitot_pa
            self._positions = sample.position_rad
            self._bound = None
        if command_rad is not self._bound:
            self._bind(command_rad)
        if self._pending and self._pending[0][0] <= k * self.dt_s + 1e-9:
            while self._pending and self._pending[0][0] <= k * self.dt_s + 1e-9:
                _, kinds, losses, motor = self._pending.pop(0)
                self._apply(k * self.dt_s, kinds, losses, motor, log_losses=True)
        if _allocate_scheduled(self._fbuf, k, self._flight_state, self._pitot,
                               self._measured, command_rad):
            self.solver_calls += 1

    def next_python_step(self, k: int) -> int:
        """The first step after ``k`` on which ``step`` does more than the lockstep kernel's
        allocation (``_allocate_scheduled``, B's rebuilds included): the first change waiting
        for its latency; ``sys.maxsize`` when none is."""
        if not self._pending:
            return sys.maxsize
        due = self._pending[0][0]
        # the first step whose time reaches the change (``step``'s test, exactly)
        j = max(k + 1, math.ceil((due - 1e-9) / self.dt_s))
        while j > k + 1 and due <= (j - 1) * self.dt_s + 1e-9:
            j -= 1
        while due > j * self.dt_s + 1e-9:
            j += 1
        return j

    # -- the diagnosis -------------------------------------------------------------------------

    def diagnose(self, k: int, outputs: Any) -> None:
        """The detector's outputs of this step's sample (``update``'s mapping), for the next
        step's command (``detector`` and ``detector_raw`` modes; ignored otherwise)."""
        if self.mode == "detector":
            # both compared (no short cut): each call also records what it saw
            new_grade = _changed(outputs["grade"], self._seen_grade)
            if _changed(outputs["fault_kind"], self._seen_kind) or new_grade:
                self._from_detector(k * self.dt_s, outputs, graded=True)
        elif self.mode == "detector_raw":
            kinds = outputs["fault_kind"]
            if _changed(kinds, self._seen_kind):
                self._from_detector(k * self.dt_s, outputs, graded=False)
            if _raw_scales(outputs["failure_est"], kinds, self.scale):
                self._refresh()

    def _from_detector(self, t: float, outputs: Any, graded: bool) -> None:
        n = len(self.surfaces)
        kinds = np.asarray(outputs["fault_kind"]).astype(np.int64)
        losses = np.zeros(n)
        motor = np.ones(n)
        est = outputs["failure_est"]
        for j in range(n):
            if kinds[j] in (0, _LOSS):  # a loss is the estimator's: its grade, or raw value
                if graded:
                    g = float(outputs["grade"][j])
                    kinds[j], losses[j] = (_LOSS, g) if g > 0.0 else (0, 0.0)
                else:
                    losses[j] = 1.0 - self.scale[j]
            elif kinds[j] == _MOTOR and math.isfinite(est[j]) and est[j] < 0.0:
                motor[j] = 1.0 / (1.0 - float(est[j]))
        self._apply(t, kinds, losses, motor, log_losses=graded)

    def truth_event(self, t: float, surface_index: int, kind: str, starts: bool,
                    failure_rate: float = 0.0, torque_constant_scale: float = 1.0) -> None:
        """``truth`` mode: a scenario fault starts (or clears) on a surface at ``t``; the
        allocation learns it ``latency_s`` later."""
        if self.mode != "truth":
            return
        j = surface_index
        if kind == "loss":
            self._truth_loss[j] = failure_rate if starts else 0.0
        else:
            self._truth_kind[j] = FAULT_CODE[kind] if starts else 0
            self._truth_motor[j] = torque_constant_scale if (starts and kind == "motor") \
                else 1.0
        kinds = np.where(self._truth_kind > 0, self._truth_kind,
                         np.where(self._truth_loss > 0.0, _LOSS, 0))
        self._pending.append((t + self.latency_s, kinds, self._truth_loss.copy(),
                              self._truth_motor.copy()))

    def _apply(self, t: float, kinds: np.ndarray, losses: np.ndarray, motor: np.ndarray,
               log_losses: bool) -> None:
        """Reshape the allocation to a diagnosis: per surface its kind code, loss (a failure
        rate, 0..1) and remaining torque constant (motor)."""
        changed = False
        for j in range(len(self.surfaces)):
            kind = int(kinds[j])
            f = min(max(float(losses[j]), 0.0), 1.0)
            scale = 0.0 if kind in _NO_MOMENT else 1.0 - f
            pin = _PIN_OF_KIND.get(kind, PIN_NONE)
            rate = max(MOTOR_RATE_FLOOR, min(1.0, float(motor[j]))) if kind == _MOTOR else 1.0
            if (kind, scale, pin, rate) == (int(self.kind[j]), float(self.scale[j]),
                                            int(self.pin[j]), float(self.rate_scale[j])):
                continue
            kind_changed = kind != self.kind[j]
            if pin == PIN_HELD and self.pin[j] != PIN_HELD:
                self.pin_rad[j] = self.u_prev[j]
            elif pin == PIN_MEASURED and self.pin[j] != PIN_MEASURED:
                self.pin_rad[j] = (self._positions[j] if self._positions is not None
                                   else self.u_prev[j])
            self.kind[j], self.scale[j], self.pin[j] = kind, scale, pin
            self.rate_scale[j] = rate
            self.reach[j] = self._rate_dt[j] * rate
            if kind_changed or log_losses:
                self.reallocations.append({"time_s": t, "surface": self.surfaces[j],
                                           "kind": DIAGNOSIS_KINDS[kind], "failure_rate": f})
            changed = True
        if changed:
            self._refresh()
            self._pin_correction()

    def _refresh(self) -> None:
        _refresh_matrices(self._fbuf, False)

    def _pin_correction(self) -> None:
        _pin_correction(self._fbuf)


class GenericLawDriver:
    """``control.law: generic`` in the lockstep: the law (``ucav_jsb.control.law``) run on
    each sensor sample, its surface command written into the lockstep's command buffer every
    step (held between samples) and its throttle into the pilot's throttle. The setpoints
    are read where the lockstep and live mode write them (the airframe's setpoint nodes)."""

    def __init__(self, law: Any, setpoint_nodes: Sequence[Any], heading_hold_node: Any,
                 throttle_node: Any, vt_fps_to_mps: float):
        self.law = law
        self._nodes = tuple(setpoint_nodes)  # pitch, roll, heading [rad], airspeed [ft/s]
        self._hold = heading_hold_node
        self._throttle = throttle_node
        self._vt_scale = float(vt_fps_to_mps)
        self._setpoint = np.zeros(5)
        throttle_node.set_double_value(law.throttle)

    def step(self, command_rad: np.ndarray, sample: Any) -> None:
        """The law's command into ``command_rad`` (the control law's output this step)."""
        if sample is not None:
            sp = self._setpoint
            n = self._nodes
            sp[0] = n[0].get_double_value()
            sp[1] = n[1].get_double_value()
            sp[2] = n[2].get_double_value()
            sp[3] = n[3].get_double_value() * self._vt_scale
            sp[4] = self._hold.get_double_value()
            self.law.update(sample.time_s, sample.flight_state, sp)
            self._throttle.set_double_value(self.law.throttle)
        command_rad[:] = self.law.command_rad


__all__ = ["FlightComputer", "GenericLawDriver", "allocation_travel", "axis_inertia",
           "onboard_air_data", "B_SCHEDULE_HZ", "EPSILON"]
