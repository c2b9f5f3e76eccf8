"""Fault isolation: which kind of actuator fault a surface has, beside the failure-rate
estimator (whichever method is configured), from the same sampled signals plus the flight
computer's own position command.

The estimator answers "how much of the hinge load is gone"; that is the right question only
for a damaged surface (``loss``). The other kinds leave their own signatures in the servo's
signals, read here per surface from normalised quantities of the loop (design constants of
the onboard model only):

    e     = delta_cmd - delta_meas          tracking error (command clipped to the travel,
                                            as the servo clips it)
    nu    = delta_meas' sign(e) / w0        rate towards the command, w0 = U_s / (C_e N) the
                                            design no-load surface rate
    kappa = (I_meas - I_model) sign(e) / I0 current beyond the onboard model's healthy current
                                            (hinge + inertia), towards the command; I0 = U_s /
                                            R_a the loop's stall current (its limit)

A healthy loop with |e| well outside its noise is driving towards the command: its armature
equation U = R_a I + C_e N delta' with U - R_a I_hold = Kp e gives kappa + nu = Kp |e| / U_s,
at least 0.1 at |e| = 0.5 deg on every surface of the ucav (linear ranges 1.6 .. 5 deg), and
it moves within milliseconds (the mechanical time constant is ~4 ms). Hence:

- ``stuck``: the motor fights and nothing moves: |e| >= STUCK_ERROR_DEG, |nu| < STUCK_RATE
  (the rate over STILL_RATE_TAU_S, so the potentiometer's noise is averaged), kappa >
  FIGHT_CURRENT, for STUCK_CONFIRM_S without a break; or, when the command has hardly moved
  from the jam, the loop's integrator winding the current up against it: the position still,
  off the stops, the current beyond the model of one sign and above CREEP_MIN_A and
  CREEP_RATIO times the model current (towards the command once |e| >= CREEP_ERROR_DEG, below
  which the error's sign is the pot's noise), for CREEP_CONFIRM_S; or, the position
  still (within FROZEN_STILL_DEG), either the load moving while the current does not (least
  squares over FROZEN_TAU_S of the smoothed measured on the smoothed model current: slope <
  FROZEN_SLOPE with the mean ratio above 0.7), or, with the command within the pot's step of
  the jam, the current beyond the model drifting one way over four DRIFT_WINDOW_S windows
  (three steps of one sign, each DRIFT_STEP_A or more, within a factor 3 of each other)
  while the load stays (the integrator winds on a sub-resolution error; a loss is one step,
  which a window boundary splits in two at most; a healthy current follows its load). A
  healthy shaft at rest holds any friction within +-F (Coulomb friction is set-valued at
  rest), its current wandering with the integrator within that band whatever the load does:
  with the robust method (its stated friction uncertainty, F = 3 friction_prior_nm / C_m)
  the load's swing must exceed F for the first of those tests and the drift must exceed 2 F
  for the second;
- ``hardover``: the surface runs away from the command near the full rate (nu < -RUNAWAY_RATE
  with |e| >= JAM_ERROR_DEG) for RUNAWAY_CONFIRM_S, or sits at its travel stop with the
  command inside the travel and the motor not fighting back (kappa <= FIGHT_CURRENT): the
  loop's own PID would pull it off the stop;
- ``floating``: the hinge load is gone entirely: the estimator's running failure rate at or
  above FLOAT_FAILURE, steady within max_change, observable, tracking and off the stops
  (LOAD_STOP_MARGIN_DEG), for FLOAT_CONFIRM_S, on a surface that holds no loss grade (a
  further loss is the estimator's regrade), with an estimate that resolves it (the
  robust method's 3 sigma uncertainty at most FLOAT_MAX_NOISE, or a load well above a
  rigging offset's current, FLOAT_OFFSET_*). The potentiometer sits on the gear output,
  which goes on following the command with no load; what is left is the motor's and the
  gear's own inertia current. To the servo a surface shot away entirely (a loss of 1) is
  the same, so with the robust method (robust.no_authority) the naming is ``no_authority``,
  the class whose candidates are floating and loss (the allocator takes the surface out
  either way), not a confident floating; the paper method names it floating;
- ``oscillatory``: an oscillation in position and current that the command does not explain.
  The servo's own armature equation is mirrored: u = Kp e + Ki z (the design PID on the
  command and the measured position, clipped to the supply and integrating conditionally as
  the servo does; the mirror's integrator starts on the trim load and is pulled onto the
  servo's by the slow part of the residual, OBSERVER_TAU_S, so a sensor offset cannot make it
  drift), and v = u - R_a I - C_e N delta' - L I' is that equation's residual, smoothed over
  RESIDUAL_TAU_S, its slow part (OSC_BASELINE_S) removed, in degrees (r = v / Kp). Any
  healthy, damaged (loss) or jammed loop satisfies the equation, whatever the command does;
  an oscillation injected into the loop does not. Alternating half cycles of r with peak
  |r| >= OSC_AMPLITUDE_DEG, in which the position itself swings by at least half the peak
  and the measured current by OSC_CURRENT_A (a floating surface swings without current),
  OSC_HALF_CYCLES of them in a row of consistent length (ratio <= 1.6), name it: two periods
  after the onset, inside the three the targets allow;
- ``motor``: the estimator's running failure rate f = 1 - I_meas/I_model (under the probe
  smoothed over MOTOR_SMOOTH_S) is negative (more current than the model for the same
  deflection: the torque constant is down), below -max(grade_step/2 + hysteresis,
  MOTOR_MIN_FAILURE), steady within max(max_change, 25 % of |f|), over window_s of
  observable samples (unobservable ones skipped), tracking (|e|, under the probe smoothed the
  same way, < TRACKING_ERROR_DEG), off the stops (a stop takes load the current does not
  carry) and below 0.8 of the stall current throughout, and (the robust method) beyond the
  estimate's own 3 sigma uncertainty, its largest in the window: the model error its
  calibration did not take up and the friction a resting shaft holds, which read as a
  stronger current as much as a weak winding does. Where a surface's inertial current
  exceeds its hinge current (the ucav's rudder under a 2 Hz probe), the hinge ratio reads the
  inertial current the estimator removes at its healthy size, and a weak winding can read as
  a loss: with a single-tone excitation and no trim load the two scale factors cannot be
  separated;
- ``loss``: the estimator's graded output above 0, as today.

Once a kind other than loss is named on a surface it stays (a latched monitor: one output,
no regrades); loss grades given on that surface afterwards are not diagnoses. Kinds are
coded as in ``ucav_jsb.faults``.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ucav_jsb.faults import DIAGNOSIS_CODE, FAULT_CODE, FAULT_KINDS

from .config import DetectorConfig
from .model import OnboardModel

STUCK_ERROR_DEG = 0.25
TRACKING_ERROR_DEG = 0.5  # the loop tracks (motor and floating tests)
JAM_ERROR_DEG = 1.0
STUCK_RATE = 0.03
STILL_RATE_TAU_S = 0.02  # the rate a still-position test reads: the pot's noise averaged
FIGHT_CURRENT = 0.08
STUCK_CONFIRM_S = 0.04
CREEP_ERROR_DEG = 0.03  # 2.5 potentiometer steps of the ucav's 12-bit pot over +-25 deg
# The plant's healthy departures from the model while a surface holds still are tens of mA
# (a 3 N m hinge offset is 15-46 mA on the ucav's gears, 0.05 N m of motor friction 11 mA);
# a jam's integrator winds a sub-degree error into amperes within tenths of a second
# (measured: a rudder jammed in the bank sine, 1.2 A beyond its 0.03 A model 0.4 s on).
CREEP_MIN_A = 0.25
CREEP_RATIO = 1.5  # above a weakened winding's 1/0.6 - 1 = 0.67 and a 30 % stronger load's
CREEP_CONFIRM_S = 0.1
FROZEN_TAU_S = 2.0
FROZEN_MIN_STD_A = 0.006
FROZEN_SMOOTH_S = 0.3
FROZEN_SLOPE = 0.3
FROZEN_CONFIRM_S = 0.2
# After a graded loss the load fit restarts (restart_load_fit) and waits this long: the
# smoothed currents it fits still carry the hit's step for a few FROZEN_SMOOTH_S, the model
# current rising to the re-trimmed deflection's load while the measured one falls to the
# share left, which reads as a load the current does not follow (measured: the flying
# wing's drag rudder, 0.3 loss graded by the robust method 0.2 s after the hit, named stuck
# 1.7 s later; a grade 0.8 s after the hit, the paper's, came after the transient).
FROZEN_SETTLE_S = 3.0 * FROZEN_SMOOTH_S
FROZEN_STILL_DEG = 0.04  # ~3 steps of the 12-bit pot: "has not moved"
DRIFT_WINDOW_S = 0.6
DRIFT_STEP_A = 0.0012
RUNAWAY_RATE = 0.5
RUNAWAY_CONFIRM_S = 0.02
STOP_MARGIN_DEG = 0.5
STOP_CONFIRM_S = 0.04
MOTOR_MIN_FAILURE = 0.1  # a 10 % weaker winding: below, model errors (a 5 % q-bar) would do
MOTOR_SMOOTH_S = 0.2  # a 2-3 Hz swing of the ratio (a probe) attenuated 2.7-3.9 times
FLOAT_FAILURE = 0.96
FLOAT_FAILURE_MAX = 1.2  # far above 1 the current opposes the load: not a missing load
FLOAT_CONFIRM_S = 0.05
# The floating test needs an estimate that can tell "all of the load gone" from a healthy
# surface: with the robust method, 3 sigma of its measured estimate noise at most
# FLOAT_MAX_NOISE, or a smoothed model hinge current of at least FLOAT_OFFSET_LOADS times the
# current of a FLOAT_OFFSET_NM rigging offset (which damage does not scale and a ratio cannot
# tell from a missing load). Measured on sweep_uncertainty_robust: the floating namings on
# healthy, level-flying ailerons (30-75 mA against the 46 mA of 3 N m) had 3 sigma 0.38-2.4;
# every floating event of sweep_faults 0.005-0.04, except the rudder's in the bank sine
# (3 sigma 1.2-1.4, 55-84 mA against its 15 mA of 3 N m). The paper's method measures no
# noise (NaN): no gate.
FLOAT_MAX_NOISE = 0.3
FLOAT_OFFSET_NM = 3.0
FLOAT_OFFSET_LOADS = 2.0
LOAD_STOP_MARGIN_DEG = 1.0
OSC_AMPLITUDE_DEG = 0.3
OSC_CURRENT_A = 0.01
OSC_HALF_CYCLES = 4
OSC_MAX_HALF_S = 1.5
OSC_BASELINE_S = 3.0
OBSERVER_TAU_S = 3.0
RESIDUAL_TAU_S = 0.01
SIGNAL_TAU_S = 0.005  # first-order smoothing of measured current and position rate

_NONE, _LOSS, _STUCK, _HARD, _FLOAT, _OSC, _MOTOR = (FAULT_CODE[k] for k in FAULT_KINDS)
_NO_AUTHORITY = DIAGNOSIS_CODE["no_authority"]

# state rows
(_PPOS, _RATE, _CURF, _POSF, _CPREV, _Z, _UPREV, _IPREV, _VF, _VSLOW, _PPREV2, _NAMED,
 _T_STUCK, _T_RUN, _T_STOP, _T_FLOAT, _FSIGN, _OSIGN, _OPEAK, _OPMAX, _OPMIN, _OIMAX, _OIMIN,
 _OSTART, _OCOUNT, _ULO, _OMINH, _OMAXH, _MN, _MSUM, _MMIN, _MMAX, _UHI, _T_CREEP, _RATES,
 _FW, _FX, _FY, _FXX, _FXY, _T_FROZEN, _ANCHOR, _XS, _YS, _DN, _DSUM, _XSUM, _D1, _D2, _D3,
 _X1, _X2, _X3, _NWIN, _D0, _MFS, _MES, _MPROBED, _FHOLD, _MUNC) = range(60)
_N_STATE = 60


@njit(cache=True, nogil=True, error_model="numpy")
def _start_half_cycle(st, i, sign, r, p, t_now):
    """The oscillation test's next half cycle of residual sign ``sign`` starts now."""
    st[_OSIGN, i] = sign
    st[_OPEAK, i] = abs(r)
    st[_OPMAX, i] = p
    st[_OPMIN, i] = p
    st[_OIMAX, i] = st[_CURF, i]
    st[_OIMIN, i] = st[_CURF, i]
    st[_OSTART, i] = t_now


@njit(cache=True, nogil=True, error_model="numpy")
def _isolate_step(st, kinds, events, n_events, k, cur, pos, cmd, i_model, f_est, observable,
                  grade, noise, probing, meta, par):
    """One sample for every surface. meta rows: travel (rad), no-load rate w0 (rad/s),
    stall current I0 (A), Kp (V/rad), Ki (V/(rad s)), supply (V), R_a (ohm), C_e N (V s/rad),
    L (H), the floating test's offset-load current (A), the friction current a resting
    shaft may hold (A). ``noise``: the estimator's 3 sigma uncertainty of its estimate per
    surface (the robust method's ``uncertainty``; NaN: not measured). ``probing``: 1 where
    the flight computer's probe excites the surface this sample. Returns the new count of
    naming events (time, surface, code)."""
    dt = par[0]
    a_sig = par[1]
    a_base = par[2]
    a_sig2 = par[3]
    thr_motor = par[4]
    max_change = par[5]
    n_motor = par[6]
    for i in range(cur.shape[0]):
        trav = meta[0, i]
        w0 = meta[1, i]
        i0 = meta[2, i]
        c = min(max(cmd[i], -trav), trav)
        p = pos[i]
        if k == 0:
            st[_PPOS, i] = p
            st[_CURF, i] = cur[i]
            st[_POSF, i] = p
            st[_CPREV, i] = c
            st[_PPREV2, i] = p
            st[_ANCHOR, i] = p
            st[_XS, i] = i_model[i] if math.isfinite(i_model[i]) else 0.0
            st[_YS, i] = cur[i]
        # smoothed signals: position rate, current, position
        st[_RATE, i] += a_sig * ((p - st[_PPOS, i]) / dt - st[_RATE, i])
        st[_RATES, i] += par[29] * ((p - st[_PPOS, i]) / dt - st[_RATES, i])
        st[_PPOS, i] = p
        st[_CURF, i] += a_sig * (cur[i] - st[_CURF, i])
        st[_POSF, i] += a_sig * (p - st[_POSF, i])
        st[_CPREV, i] = c
        e = c - st[_POSF, i]
        if st[_NAMED, i] != 0.0:
            kinds[i] = st[_NAMED, i]
            continue
        sgn = 1.0 if e >= 0.0 else -1.0
        ae = abs(e)
        nu = st[_RATE, i] * sgn / w0
        ik = i_model[i]
        if not math.isfinite(ik):
            ik = 0.0
        kap = (st[_CURF, i] - ik) * sgn / i0
        nus = abs(st[_RATES, i]) / w0  # slower: the still-position tests
        off_stop = abs(p) < trav - par[25]
        tracking = ae < par[30]
        # the load's share the current carries, over FROZEN_TAU_S: least squares of the
        # measured current on the model current
        lf = par[31]
        # smoothed over FROZEN_SMOOTH_S: the model current jitters with the potentiometer's
        # steps (the hinge moment is steep in delta) while the true load does not; only a
        # drift of the flight state moves it for real
        st[_XS, i] += par[38] * (ik - st[_XS, i])
        st[_YS, i] += par[38] * (st[_CURF, i] - st[_YS, i])
        x = st[_XS, i]
        y = st[_YS, i]
        settling = st[_FHOLD, i] > 0.0  # after a graded loss (restart_load_fit)
        if settling:
            st[_FHOLD, i] -= dt
        if abs(st[_POSF, i] - st[_ANCHOR, i]) > par[37] or not off_stop or settling:
            st[_ANCHOR, i] = st[_POSF, i]
            # only the record since the surface last moved counts: a moving one's current and
            # model current go through different filters, and a jam holds the surface still
            st[_FW, i] = 0.0
            st[_FX, i] = 0.0
            st[_FY, i] = 0.0
            st[_FXX, i] = 0.0
            st[_FXY, i] = 0.0
            st[_DN, i] = 0.0
            st[_DSUM, i] = 0.0
            st[_XSUM, i] = 0.0
            st[_NWIN, i] = 0.0
        # creep: window means of the current beyond the model, d = I - I_model, while still
        st[_DN, i] += 1.0
        st[_DSUM, i] += st[_CURF, i] - ik
        st[_XSUM, i] += ik
        creep = False
        if st[_DN, i] >= par[39]:
            st[_D0, i], st[_D1, i], st[_D2, i] = st[_D1, i], st[_D2, i], st[_D3, i]
            st[_X1, i], st[_X2, i] = st[_X2, i], st[_X3, i]
            st[_D3, i] = st[_DSUM, i] / st[_DN, i]
            st[_X3, i] = st[_XSUM, i] / st[_DN, i]
            st[_DN, i] = 0.0
            st[_DSUM, i] = 0.0
            st[_XSUM, i] = 0.0
            st[_NWIN, i] += 1.0
            if st[_NWIN, i] >= 4.0:
                # three equal-signed, similar steps: a ramp (a loss is one step, which a
                # window boundary can split in two, never in three)
                s1 = st[_D1, i] - st[_D0, i]
                s2 = st[_D2, i] - st[_D1, i]
                s3 = st[_D3, i] - st[_D2, i]
                lo = min(abs(s1), abs(s2), abs(s3))
                hi = max(abs(s1), abs(s2), abs(s3))
                # (and beyond what a resting shaft's friction can hold: its current moves
                # within +-F of the load's, wherever the integrator leaves it, meta row 10)
                creep = (lo >= par[40] and hi <= 3.0 * lo and s1 * s2 > 0.0 and s2 * s3 > 0.0
                         and abs(st[_X3, i] - st[_X1, i]) < abs(st[_D3, i] - st[_D1, i]) / 3.0
                         and abs(st[_D3, i] - st[_D0, i]) > 2.0 * meta[10, i])
        named = _STUCK if creep else 0.0
        st[_FW, i] = lf * st[_FW, i] + 1.0
        st[_FX, i] = lf * st[_FX, i] + x
        st[_FY, i] = lf * st[_FY, i] + y
        st[_FXX, i] = lf * st[_FXX, i] + x * x
        st[_FXY, i] = lf * st[_FXY, i] + x * y
        # stuck: the motor fights, nothing moves
        if ae >= par[8] and nus < par[9] and kap > par[10]:
            st[_T_STUCK, i] += dt
            if st[_T_STUCK, i] >= par[11]:
                named = _STUCK
        else:
            st[_T_STUCK, i] = 0.0
        # ... or, with an error too small for that (the command hardly moved), the loop's
        # integrator winds the current up against the jam: the same signature, sustained
        # (the current beyond the model, towards the command, above CREEP_MIN_A and
        # CREEP_RATIO times the model current: a healthy, damaged or weakened loop that holds
        # still carries its load's current, within the plant's offsets and 1/scale)
        # The excess's own sign is the one held: below CREEP_ERROR_DEG (a few pot steps) the
        # error's sign is the potentiometer's noise; above, it must agree (towards the
        # command). Off the stops: a surface pressed onto its stop is held by it.
        excess = st[_CURF, i] - ik
        sx = 1.0 if excess >= 0.0 else -1.0
        if (off_stop and nus < par[9] and abs(excess) > max(par[27], par[42] * abs(ik))
                and (ae < par[26] or sx == sgn)
                and (st[_T_CREEP, i] == 0.0 or st[_FSIGN, i] == sx)):
            st[_T_CREEP, i] += dt
            st[_FSIGN, i] = sx
            if st[_T_CREEP, i] >= par[28] and named == 0.0:
                named = _STUCK
        else:
            st[_T_CREEP, i] = 0.0
        # ... or the load moves and the current does not: the jam holds what changes (a loss
        # scales the current with the load, a healthy or weakened motor follows it)
        w = st[_FW, i]
        mx = st[_FX, i] / w
        my = st[_FY, i] / w
        vx = st[_FXX, i] / w - mx * mx
        frozen = False
        # the load must swing by more than FROZEN_MIN_STD_A and than the friction a resting
        # shaft holds (which the current need not follow)
        min_sd = max(par[32], meta[10, i])
        if (w >= par[36] and vx > min_sd * min_sd and abs(mx) >= par[34]):
            slope = (st[_FXY, i] / w - mx * my) / vx
            frozen = slope < par[33] and my / mx > 0.7
        if frozen:
            st[_T_FROZEN, i] += dt
            if st[_T_FROZEN, i] >= par[35] and named == 0.0:
                named = _STUCK
        else:
            st[_T_FROZEN, i] = 0.0
        # hardover: running away from the command near full rate ...
        if ae >= par[12] and nu < -par[13]:
            st[_T_RUN, i] += dt
            if st[_T_RUN, i] >= par[14] and named == 0.0:
                named = _HARD
        else:
            st[_T_RUN, i] = 0.0
        # ... or held on a stop the command is away from, the motor not fighting back
        at_stop = abs(p) >= trav - par[15] and p * e < 0.0
        if at_stop and ae >= par[12] and kap <= par[10] and nus < par[9]:
            st[_T_STOP, i] += dt
            if st[_T_STOP, i] >= par[16] and named == 0.0:
                named = _HARD
        else:
            st[_T_STOP, i] = 0.0
        # floating: the load is gone entirely while the loop tracks (the potentiometer is on
        # the gear output, which goes on following the command; only the hinge current
        # vanishes, leaving the motor's and gear's own inertia current)
        fe = f_est[i]
        resolves = not (noise[i] > par[43]) or abs(st[_XS, i]) >= meta[9, i]
        # Only on a surface that holds no loss grade: one graded a partial loss that later
        # reads "all gone" without a new change is its estimate moving with the load by an
        # error the hit scaled (measured on sweep_uncertainty_robust: 0.9 losses in the bank
        # sine read 0.92 at 390 mA and 1.0 at 80 mA of model load, named floating 0.5-1 s
        # after the right grade); a further loss is a change, regraded by the estimator,
        # whose grade path names floating when its accepted value is FLOAT_FAILURE or more.
        # (and a load beyond the friction a resting shaft holds, which can carry that much
        # load with no current: meta row 10)
        if (observable[i] > 0.5 and math.isfinite(fe) and par[17] <= fe <= par[18]
                and tracking and off_stop and resolves and grade[i] == 0.0
                and abs(st[_XS, i]) >= meta[10, i]):
            if st[_T_FLOAT, i] == 0.0:
                st[_ULO, i] = fe
                st[_UHI, i] = fe
            st[_T_FLOAT, i] += dt
            st[_ULO, i] = min(st[_ULO, i], fe)
            st[_UHI, i] = max(st[_UHI, i], fe)
            if st[_UHI, i] - st[_ULO, i] > max_change:
                st[_T_FLOAT, i] = 0.0
            elif st[_T_FLOAT, i] >= par[19] and named == 0.0:
                named = par[44]  # floating, or no_authority (its code, see FaultIsolator)
        else:
            st[_T_FLOAT, i] = 0.0
        # oscillatory: the residual of the servo's own armature equation, u_mirror (the
        # design PID on command and measured position, clipped and integrating as the servo
        # does) - R_a I - C_e N delta' - L I', in degrees of error (/ Kp)
        kp = meta[3, i]
        r = 0.0
        if kp > 0.0:
            ki = meta[4, i]
            vmax = meta[5, i]
            if k == 0:
                # the servo's integrator holds the trim load: start the mirror there
                st[_Z, i] = (meta[6, i] * cur[i] - kp * (c - p)) / ki if ki > 0.0 else 0.0
                st[_IPREV, i] = cur[i]
                st[_UPREV, i] = meta[6, i] * cur[i]
            v = (st[_UPREV, i] - meta[6, i] * cur[i] - meta[7, i] * (p - st[_PPREV2, i]) / dt
                 - meta[8, i] * (cur[i] - st[_IPREV, i]) / dt)
            st[_IPREV, i] = cur[i]
            st[_VF, i] += a_sig2 * (v - st[_VF, i])
            st[_VSLOW, i] += a_base * (st[_VF, i] - st[_VSLOW, i])
            e_raw = c - p
            u = kp * e_raw + ki * st[_Z, i]
            if u > vmax:
                u = vmax
                if e_raw < 0.0:
                    st[_Z, i] += e_raw * dt
            elif u < -vmax:
                u = -vmax
                if e_raw > 0.0:
                    st[_Z, i] += e_raw * dt
            else:
                st[_Z, i] += e_raw * dt
                if ki > 0.0:
                    # observer: the mirror's integrator is pulled onto the servo's by the slow
                    # part of the residual (a sensor offset would otherwise make it drift)
                    st[_Z, i] -= st[_VSLOW, i] / ki * dt / par[24]
            st[_UPREV, i] = u
            r = (st[_VF, i] - st[_VSLOW, i]) / kp
        st[_PPREV2, i] = p
        amp = par[20]
        hyst = amp / 3.0
        t_now = k * dt
        s_o = st[_OSIGN, i]
        if s_o == 0.0:
            if abs(r) > hyst:
                _start_half_cycle(st, i, 1.0 if r > 0.0 else -1.0, r, p, t_now)
        elif r * s_o < -hyst:
            # a half cycle closed: was it a real swing of the position and the current?
            dur = t_now - st[_OSTART, i]
            valid = (st[_OPEAK, i] >= amp and st[_OPMAX, i] - st[_OPMIN, i] >= 0.5 * amp
                     and st[_OIMAX, i] - st[_OIMIN, i] >= par[21] and dur <= par[22])
            if valid:
                n = st[_OCOUNT, i] + 1.0
                if n >= 2.0:
                    # half cycles after the first (which starts at an arbitrary phase)
                    if n == 2.0:
                        st[_OMINH, i] = dur
                        st[_OMAXH, i] = dur
                    else:
                        st[_OMINH, i] = min(st[_OMINH, i], dur)
                        st[_OMAXH, i] = max(st[_OMAXH, i], dur)
                    if st[_OMAXH, i] > 1.6 * st[_OMINH, i]:
                        n = 1.0
                st[_OCOUNT, i] = n
                if n >= par[23] and named == 0.0:
                    named = _OSC
            else:
                st[_OCOUNT, i] = 0.0
            _start_half_cycle(st, i, -s_o, r, p, t_now)
        else:
            st[_OPEAK, i] = max(st[_OPEAK, i], abs(r))
            st[_OPMAX, i] = max(st[_OPMAX, i], p)
            st[_OPMIN, i] = min(st[_OPMIN, i], p)
            st[_OIMAX, i] = max(st[_OIMAX, i], st[_CURF, i])
            st[_OIMIN, i] = min(st[_OIMIN, i], st[_CURF, i])
            if t_now - st[_OSTART, i] > par[22]:
                st[_OCOUNT, i] = 0.0
        # motor: more current than the model, steadily, while the loop tracks off its stops
        # (samples the estimator calls unobservable are skipped, not a reason to restart).
        # Under the probe the estimate and the tracking error are read smoothed over
        # MOTOR_SMOOTH_S: the probe swings the ratio about its mean (the inertial current
        # the estimator removes at its healthy size is 1/scale larger in a weak winding).
        # Unprobed, the raw spread stays the test: smoothed, a lightly loaded aileron's
        # ratio under a hinge offset passes it (measured on sweep_uncertainty_robust: 80
        # motor false alarms smoothed, 2 raw).
        am = par[41]
        st[_MES, i] += am * (ae - st[_MES, i])
        if math.isfinite(fe):
            st[_MFS, i] += am * (fe - st[_MFS, i])
        probed = probing[i] > 0.5
        if probed != (st[_MPROBED, i] > 0.5):
            st[_MN, i] = 0.0  # the probe switched: the window restarts in the other reading
            st[_MPROBED, i] = 1.0 if probed else 0.0
        trk = st[_MES, i] < par[30] if probed else tracking
        if not (trk and off_stop and abs(st[_CURF, i]) < 0.8 * i0):
            st[_MN, i] = 0.0
        elif observable[i] > 0.5 and math.isfinite(fe):
            fs = st[_MFS, i] if probed else fe
            u = noise[i] if math.isfinite(noise[i]) else 0.0
            if st[_MN, i] == 0.0:
                st[_MMIN, i] = fs
                st[_MMAX, i] = fs
                st[_MSUM, i] = 0.0
                st[_MUNC, i] = u
            st[_MN, i] += 1.0
            st[_MSUM, i] += fs
            st[_MMIN, i] = min(st[_MMIN, i], fs)
            st[_MMAX, i] = max(st[_MMAX, i], fs)
            st[_MUNC, i] = max(st[_MUNC, i], u)
            if st[_MN, i] >= n_motor:
                mean = st[_MSUM, i] / st[_MN, i]
                spread = st[_MMAX, i] - st[_MMIN, i]
                # beyond what the estimate's own uncertainty (its largest in the window) can
                # read as a stronger current, a model error the calibration did not take up,
                # and beyond the friction a resting shaft may hold against this load
                fr = meta[10, i] / max(abs(st[_XS, i]), 1e-9)
                weak = (mean < -max(thr_motor, st[_MUNC, i], fr)
                        and spread <= max(max_change, 0.25 * abs(mean)))
                if weak and named == 0.0:
                    named = _MOTOR
                st[_MN, i] = 0.0  # the next window starts
        if named != 0.0:
            st[_NAMED, i] = named
            events[n_events, 0] = t_now
            events[n_events, 1] = i
            events[n_events, 2] = named
            n_events += 1
            kinds[i] = named
        else:
            kinds[i] = _LOSS if grade[i] > 0.0 else _NONE
    return n_events


class FaultIsolator:
    """Streaming fault isolation for all surfaces, fed after the estimator each sample.

    ``update`` takes the sample's measured current and position, the flight computer's
    position command (rad) and the estimator's outputs of this sample; it returns the kind
    code per surface. ``events`` lists the namings (time_s, surface index, code)."""

    def __init__(self, config: DetectorConfig, model: OnboardModel, sample_dt_s: float,
                 n_surfaces: int | None = None):
        if n_surfaces is None:  # one per surface of the onboard model
            n_surfaces = len(model.motors)
        dt = float(sample_dt_s)
        self.sample_dt_s = dt
        # What a missing hinge load is named: with the robust method's robust.no_authority,
        # no_authority (the current cannot tell a floating surface from a loss of all of it);
        # else floating, the paper method's
        self.float_code = (_NO_AUTHORITY if config.method == "robust"
                           and config.robust.no_authority else _FLOAT)
        # The still-position tests read the friction a resting shaft may hold (Coulomb
        # friction is set-valued at rest: within +-F the current follows the servo's
        # integrator, not the load), F the robust method's stated friction uncertainty, 3
        # friction_prior_nm, motor side; the paper method states none (0)
        friction_a = 1.0 if config.method == "robust" else 0.0
        self._st = np.zeros((_N_STATE, n_surfaces))
        self._kinds = np.zeros(n_surfaces)
        self._probing = np.zeros(n_surfaces)
        self._events = np.zeros((n_surfaces + 1, 3))
        motors = model.motors
        self._meta = np.array([[m.travel_rad for m in motors],
                               [m.supply_v / (m.ce_v_s_per_rad * m.gear_ratio) for m in motors],
                               [m.supply_v / m.ra_ohm for m in motors],
                               [m.kp_v_per_rad for m in motors],
                               [m.ki_v_per_rad_s for m in motors],
                               [m.supply_v for m in motors],
                               [m.ra_ohm for m in motors],
                               [m.ce_v_s_per_rad * m.gear_ratio for m in motors],
                               [m.inductance_h for m in motors],
                               [FLOAT_OFFSET_LOADS * FLOAT_OFFSET_NM
                                / (m.gear_ratio * m.cm_nm_per_a) for m in motors],
                               [friction_a * (3.0 * config.robust.friction_prior_nm
                                              / m.cm_nm_per_a) for m in motors]],
                              dtype=np.float64)
        self._par = np.array([
            dt, 1.0 - math.exp(-dt / SIGNAL_TAU_S), 1.0 - math.exp(-dt / OSC_BASELINE_S),
            1.0 - math.exp(-dt / RESIDUAL_TAU_S),
            max(0.5 * config.grade_step + config.hysteresis, MOTOR_MIN_FAILURE),
            config.max_change, max(1, round(config.window_s / dt)), 0.0,
            math.radians(STUCK_ERROR_DEG), STUCK_RATE, FIGHT_CURRENT, STUCK_CONFIRM_S,
            math.radians(JAM_ERROR_DEG), RUNAWAY_RATE, RUNAWAY_CONFIRM_S,
            math.radians(STOP_MARGIN_DEG), STOP_CONFIRM_S, FLOAT_FAILURE, FLOAT_FAILURE_MAX,
            FLOAT_CONFIRM_S, math.radians(OSC_AMPLITUDE_DEG), OSC_CURRENT_A, OSC_MAX_HALF_S,
            OSC_HALF_CYCLES, OBSERVER_TAU_S, math.radians(LOAD_STOP_MARGIN_DEG),
            math.radians(CREEP_ERROR_DEG), CREEP_MIN_A, CREEP_CONFIRM_S,
            1.0 - math.exp(-dt / STILL_RATE_TAU_S), math.radians(TRACKING_ERROR_DEG),
            math.exp(-dt / FROZEN_TAU_S), FROZEN_MIN_STD_A, FROZEN_SLOPE,
            config.min_current_a, FROZEN_CONFIRM_S,
            0.5 / (1.0 - math.exp(-dt / FROZEN_TAU_S)), math.radians(FROZEN_STILL_DEG),
            1.0 - math.exp(-dt / FROZEN_SMOOTH_S), max(1, round(DRIFT_WINDOW_S / dt)),
            DRIFT_STEP_A, 1.0 - math.exp(-dt / MOTOR_SMOOTH_S), CREEP_RATIO, FLOAT_MAX_NOISE,
            float(self.float_code)],
            dtype=np.float64)
        self._no_noise = np.full(n_surfaces, np.nan)
        from .bundles import isolate_sample, pack

        # the arrays every sample's kernel call needs, in one buffer (see bundles); the
        # attributes become views of it (the counters: namings so far, samples so far)
        self._buf, (self._st, self._kinds, self._events, self._meta, self._par,
                    self._probing, self._count) = pack([
                        self._st, self._kinds, self._events, self._meta, self._par,
                        self._probing, np.zeros(2)])
        self._kernel = isolate_sample

    def update(self, current_a: np.ndarray, position_rad: np.ndarray, command_rad: np.ndarray,
               estimate: dict[str, np.ndarray], probing: np.ndarray | None = None
               ) -> np.ndarray:
        """Consume one sample; returns the (reused) kind codes per surface. ``probing``: the
        surfaces the probe excites this sample (None: none)."""
        if probing is not None:
            np.copyto(self._probing, probing)
        self._kernel(self._buf, current_a, position_rad, command_rad,
                     estimate["current_model_a"], estimate["failure_est"],
                     estimate["observable"], estimate["grade"],
                     estimate.get("uncertainty", estimate.get("noise_3sigma", self._no_noise)))
        return self._kinds

    @property
    def _n(self) -> int:
        """Namings so far."""
        return int(self._count[0])

    @property
    def events(self) -> list[tuple[float, int, int]]:
        return [(float(t), int(i), int(c)) for t, i, c in self._events[:self._n]]

    def restart_load_fit(self, surface: int) -> None:
        """Forget the load fit of the frozen-load test on ``surface``: a loss just graded
        there changed the ratio of current to load at its hit, and a fit over both sides of
        that step reads the step as a load the current does not follow (a jam); and so
        does one over the smoothed currents' settling after it (FROZEN_SETTLE_S)."""
        for row in (_FW, _FX, _FY, _FXX, _FXY, _T_FROZEN):
            self._st[row, surface] = 0.0
        self._st[_FHOLD, surface] = FROZEN_SETTLE_S

    def latch(self, surface: int, code: int) -> None:
        """Hold ``code`` on a surface from now on, as if named here (no event of its own)."""
        self._st[_NAMED, surface] = code
        self._kinds[surface] = code


class DiagnosingDetector:
    """The estimator and the isolator flown together: one diagnosis stream per surface.

    A diagnosis is (time_s, surface index, accepted value, grade, kind code). It changes when
    the estimator's grade changes on a surface that has no other kind named (kind loss, or
    none at grade 0; floating when the accepted value is FLOAT_FAILURE or more: the load is
    gone, which is the isolator's floating test) and when the isolator names a kind (value
    NaN, the grade then held).
    With no kind but loss ever named, the stream is the estimator's outputs, unchanged."""

    def __init__(self, estimator, isolator: FaultIsolator):
        self.estimator = estimator
        self.isolator = isolator
        self._seen_est = 0
        self._seen_iso = 0
        self._diagnoses: list[tuple[float, int, float, float, int]] = []
        self._cmd_probed: np.ndarray | None = None  # the servo's command while probing
        self.view = dict(estimator.view)
        self.view["fault_kind"] = isolator._kinds
        # Both kernels in one compiled call per sample (see bundles), for this package's
        # estimator when it does not probe (the probe's offset is set between the two).
        self._flown = None
        self._ebuf = getattr(estimator, "_buf", None)
        self._ibuf = getattr(isolator, "_buf", None)
        from .estimator import FailureDetector

        if (isinstance(estimator, FailureDetector) and estimator.probe_rad is None
                and isinstance(isolator, FaultIsolator)):
            from . import bundles

            self._flown = bundles.flown_robust if estimator._robust else bundles.flown_paper

    def update(self, current_a: np.ndarray, position_rad: np.ndarray, command_rad: np.ndarray,
               flight_state: np.ndarray, pitot_pa: np.ndarray | None = None
               ) -> dict[str, np.ndarray]:
        if self._flown is not None:
            estimator = self.estimator
            if estimator._pitot:
                estimator._set_pressures(pitot_pa)
            # the call returns how many outputs and namings this sample added
            if self._flown(self._ebuf, self._ibuf, estimator._events, current_a, position_rad,
                           command_rad, flight_state):
                estimator._make_room()
                self._collect()
            return self.view
        estimator, isolator = self.estimator, self.isolator
        est = estimator.update(current_a, position_rad, flight_state, pitot_pa)
        probe = self.probe_rad
        if probe is not None:
            # an estimator that probes has the command path add its offset, set in this
            # update, before the servo sees the command: the servo's command is the sum
            self._cmd_probed = np.add(command_rad, probe, out=self._cmd_probed)
            command_rad = self._cmd_probed
        isolator.update(current_a, position_rad, command_rad, est,
                        getattr(estimator, "probing", None))
        if estimator._n_events != self._seen_est or isolator._n != self._seen_iso:
            self._collect()
        return self.view

    def _collect(self) -> None:
        est = self.estimator.outputs[self._seen_est:]
        iso = self.isolator.events[self._seen_iso:]
        self._seen_est += len(est)
        self._seen_iso += len(iso)
        named = {i: (t, c) for t, i, c in self.isolator.events}
        grade = {}
        for t, i, v, g in self.estimator.outputs[:self._seen_est - len(est)]:
            grade[i] = g
        # merge this sample's new entries in time order; an isolator naming at the same
        # sample as a grade wins (it is the kind; the grade is then no diagnosis)
        for t, i, v, g in est:
            grade[i] = g
            if i in named and named[i][0] <= t:
                continue
            kind = _LOSS if g > 0.0 else _NONE
            self.isolator.restart_load_fit(i)
            if v >= FLOAT_FAILURE:
                # an accepted "all of the load is gone": to the servo that is a disconnected
                # surface (the isolator's own test, accepted first by the estimator)
                kind = self.isolator.float_code
                self.isolator.latch(i, kind)
                named[i] = (t, kind)
            self._diagnoses.append((t, i, v, g, kind))
        for t, i, c in iso:
            self._diagnoses.append((t, i, math.nan, grade.get(i, 0.0), c))

    @property
    def calibration_suspect_s(self) -> np.ndarray | None:
        """The estimator's per-surface time its calibration was found suspect (NaN: not;
        None: the estimator has no such output)."""
        return getattr(self.estimator, "calibration_suspect_s", None)

    @property
    def probe_rad(self) -> np.ndarray | None:
        """The estimator's probe offset for the command path (None: it does not probe)."""
        return getattr(self.estimator, "probe_rad", None)

    @property
    def outputs(self) -> list[tuple[float, int, float, float, int]]:
        """Diagnosis changes so far: (time_s, surface index, accepted value, grade, kind)."""
        return list(self._diagnoses)
