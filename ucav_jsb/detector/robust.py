"""`method: robust`: the paper's current ratio, read against an in-flight calibration.

The paper's estimate f = 1 - I_meas/I_model reads every onboard-model error as damage: a hinge
table 10 % off grades a healthy surface 0.1. A model error is constant in time; a hit is a
step. So, per surface, on the same front end as the paper (model current, identical filters,
exponentially weighted least squares of the measured on the healthy hinge current, here with
a shorter memory, and the three signals first through an identical PREFILTER_HZ low-pass,
which takes the white noise out of the inertial current's estimate):

1. Gating. No diagnosis while the measured deflection is within stop_margin_deg of the design
   travel stop, or while the loop's estimated voltage R_a I + C_e N delta' (design constants,
   filtered current and rate) exceeds voltage_fraction of the supply: on a stop or with the
   voltage saturated the current no longer carries the hinge moment. After a gate the surface
   stays gated for gate_holdoff_s, while the filters and the estimate forget it. A gated or
   lightly loaded surface reports observable = 0 and its CUSUM and acceptance restart.
2. Calibration. Over the first calibration_s of observable flight each surface fits the
   healthy line y = a I_h + b + c s (the whole window, no forgetting): a absorbs a
   multiplicative error of the hinge table, the torque constant or q-bar; b an additive one
   (a rigging / tab hinge offset, which damage does not scale, a current-sensor or
   potentiometer offset); c the servo shaft's Coulomb friction, which the model lacks, with
   s = tanh(delta' / FRICTION_RATE) the sign of the motion (on the uncertain plant it was
   the largest error left: 7 - 11 mA on an elevator's 200 mA, flipping with every reversal,
   and the motor test named it a weak winding). The fit is Bayesian (_calibrate): priors a ~
   N(1, scale_prior_sd^2), b ~ N(0, (offset_prior_nm / (N C_m))^2), c ~ N(0,
   (friction_prior_nm / C_m)^2), the data weighted by their own residual, one independent
   sample per CAL_CORR_S, and fitted by two-stage least squares with x and s instrumented
   by their own values IV_LAG_S earlier (the potentiometer's noise is in the regressors and,
   through the servo loop and the inertial estimate, in y: on a surface held still ordinary
   least squares fits it). A surface held still fixes only the line's value at its load: the
   slope stays near the model's and the offset takes the difference (on an aileron in level
   flight a 3 N m offset is more than its 30 mA of aerodynamic load: a ratio-only
   calibration then hit its bound and read every gust as damage); a surface that sweeps
   fixes both. a is clamped to 1 +- calibration_bound. The fast estimate is k = sum((y - b -
   c s) I_h) / sum(I_h^2), k_cal = a. A surface hit in the calibration's second half: the
   second half's mean departs from the first half's line by more than 3 sigma of what that
   line does not know there (its covariance, the mean's noise) and by more than
   resolve_step of its load; the line is then the first half's, and the change test starts
   on a changed surface (the deviation's mean taken from its first sample: a step already
   there is a mean, not a spread). A surface damaged from the calibration's start is
   calibrated on the damaged line, which one calibration cannot tell from a model error but
   by its size: the calibration is *suspect* (calibration_suspect) when the slope, which
   damage scales, is off the design model's by calibration_bound or 3 scale_prior_sd, or
   when a step lies in its first half (the second quarter departs from the first quarter's
   line, and the second half from the first half's: no part of it is known healthy). A
   suspect surface is graded from the design model (a = 1, b = c = 0, the priors'
   covariance its line's uncertainty, the change test starting on a changed surface;
   suspect_grade design) or withheld (withhold: never observable). Observable = 0 until
   the calibration is done: "not yet known" is not "healthy". A probed surface's samples
   enter the fit smoothed over CAL_CORR_S (the white noise of the inertial current's
   estimate averages out; see robust_step).
   While the change test is quiet and the surface has no grade the fit goes on (memory
   calibration_tau_s, model errors that vary slowly with flight condition), each sample
   QUARANTINE_S to twice that after it was taken, if no alarm came since (the onset of a hit
   must not be learnt as healthy). The line's prediction at the calibration's mean load and
   motion may move at most calibration_drift of it (slope, offset and friction may trade
   freely there, that split is what the first second knew least), and the slope at most
   calibration_drift plus twice the calibration's own uncertainty of it (a load that swings
   about zero, a probed rudder's, has a mean-load prediction no slope changes): a slow
   degradation is followed that far, then read as damage. The alarm freezes the line.
3. Change test. f = 1 - k/k_cal; d = f - f_ref, f_ref being the last accepted value (0 at
   first). A two-sided CUSUM g = max(0, g + (|d| - nu) dt) with nu the larger of cusum_drift
   and 3 sqrt(sigma^2 + the line's variance at this load and motion, from the fit's
   covariance, plus (1 - |s|) F, F = |c| + 3 sd(c), the friction a shaft at rest may hold
   either way, Coulomb friction being set-valued at rest) / load alarms at
   cusum_threshold_s: a surface calibrated held still knows its line only at that load, and
   sweeping away from it is not a hit. The line's friction part
   enters each side only where friction can push d that way (it opposes the motion: more
   loss while the surface moves with its load, less while against it). sigma is learnt in
   current, as the spread of d about its own mean times the fast RMS of I_h, only while the
   CUSUM is quiet, and read back at each sample's load: the residual model error is
   additive, so the ratio's noise grows as 1 / load, and a sigma learnt at high load would
   under-read it as the load falls. (The mean is d's, in the ratio: a bias times a load that
   swings is not noise.) Once NOISE_WARM_S of samples are in, one beyond 3 sigma (bias
   corrected) is not learnt; nothing is decided before NOISE_TAU_S; a surface whose 3 sigma
   exceeds resolve_step decides only a change of twice the allowance (not a probed one,
   whose load crosses zero by design). While a surface has no grade its reference f_ref stays 0 (its
   calibration is what follows a healthy drift).
4. Acceptance. An acceptance stretch runs from the first decidable sample on (not only after
   an alarm): the samples that stayed within +-band of the stretch's own mean (band: the
   larger of accept_band and 3 sigma of d); a sample outside starts a new one. After an
   alarm the stretch is accepted once it has lasted t_acc = max(accept_s, accept_tau_s
   (3 sigma / accept_margin)^2) (at most ACCEPT_MAX_S: the stretch mean of noise sigma with
   correlation time accept_tau_s is then within accept_margin at 3 sigma), provided it is
   level (least-squares drift, slope x length, within the larger of accept_drift and
   DRIFT_SIGMAS sigma) and began at least SETTLE_PERIODS / filter_hz after the onset of the
   change (the last sample the CUSUM was zero: the front end's transient); a stretch that
   fails either starts again. So a small change that the CUSUM alarms on late is graded at
   the alarm, and a large one as soon as the front end has settled. The stretch mean is
   graded as the paper's (nearest grade_step, moving only beyond half a step plus the
   hysteresis), becomes f_ref, and the CUSUM re-arms.
5. Post-change slope. From SLOPE_SETTLE settling times after the onset, the samples after
   an alarm also fit the line z = k x + c0 (z the measured current less the healthy offset
   and friction, over the healthy slope; at least SLOPE_MIN_S of them before the fit counts):
   its slope k is the share left whatever part of the healthy line's
   offset the hit scales with the load (a potentiometer offset puts the model's load where
   the surface is not: measured on an uncertain-plant aileron, 1.5 N m of the calibrated
   offset halved with a 0.5 loss), which the ratio reads as e / load more or less loss.
   The slope resolves when its 3 sigma interval lies within accept_margin or within one
   grade. A probed surface, whose load the probe swings, waits for it up to SLOPE_WAIT_S
   after the settling and then takes it if it resolves a whole step (else the ratio's
   stretch); a grade it holds moves only on a slope that resolves; while it waits its
   failure_est is the slope's (NaN until the fit counts). Elsewhere the slope replaces the
   stretch mean when the stretch is accepted and the slope resolves. (probe.grade_from_slope
   false: a probed surface is treated as an unprobed one.)

The estimator's 3 sigma of d is reported per surface (``noise_3sigma``), and its whole 3 sigma
uncertainty at the sample (noise, line, the resting friction; ``uncertainty``): the fault
isolation's floating and motor tests read the latter to decline a surface whose estimate
cannot resolve them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .estimator import _FD2, _FI1, _front_end
from .airdata import onboard_qbar

# State rows after the front end's (0..21, shared layout with the paper's kernel)
(_SXY, _SXX, _SW, _CXY, _CXX, _CT, _KCAL, _KCAL0, _MODE, _GP, _GN, _VAR, _ATSUM, _ANCT,
 _ASUM, _ACNT, _GRADE, _FREF, _HOLD, _DMEAN, _SX, _CX, _CY, _CN, _BOFF, _BOFF0, _EW, _EX, _EY,
 _EXX, _EXY, _VCNT, _DPREV, _RESOLVED, _QUIET, _CYY, _EYY, _SSX, _FRIC, _CS, _CSS,
 _CSX, _CSY, _ES, _ESS, _ESX, _ESY, _PD, _PT, _FRIC0, _P00, _P01, _P02, _P11, _P12, _P22,
 _AD, _AFULL, _SDA0) = range(22, 81)
# Rows of the calibration's sums (n, x, y, xx, xy, yy, s, ss, sx, sy), of the monitor's, and
# of its quarantine: the batch being filled, and the aged one, which enters the fit once a
# further batch has filled without an alarm (so every sample is QUARANTINE_S to twice that
# old when it is learnt)
_CAL_SUMS = (_CN, _CX, _CY, _CXX, _CXY, _CYY, _CS, _CSS, _CSX, _CSY)
_MON_SUMS = (_EW, _EX, _EY, _EXX, _EXY, _EYY, _ES, _ESS, _ESX, _ESY)
_PEND_SUMS = tuple(range(81, 91))
_AGED_SUMS = tuple(range(91, 101))
# The post-change line's sums (n, x, z, xx, xz, zz; z the measured current less the healthy
# offset and friction, over the healthy slope), from the front end's settling after an alarm
(_QN, _QX, _QZ, _QXX, _QXZ, _QZZ) = range(101, 107)
# 1 while the flight computer probes the surface (set by FailureDetector, read here)
_PROBED = 107
# Weight of the deviation-noise average: its samples' exponential weights summed (its bias
# correction while it is young)
_VW = 108
# The line's samples smoothed over CAL_CORR_S (model hinge current, measured current less
# the inertial, friction regressor)
(_LX, _LY, _LS) = range(109, 112)
# The pre-filter's states (current, model hinge moment, deflection)
_PF = 112
# Each set of sums also holds the instruments' (z1, z3: x and s IV_LAG_S earlier): z1, z3,
# z1 z1, z3 z3, z1 z3, z1 x, z1 s, z3 x, z3 s, z1 y, z3 y
_CAL_SUMS = _CAL_SUMS + tuple(range(115, 126))
_MON_SUMS = _MON_SUMS + tuple(range(126, 137))
_PEND_SUMS = _PEND_SUMS + tuple(range(137, 148))
_AGED_SUMS = _AGED_SUMS + tuple(range(148, 159))
N_SUMS = 21
# The instruments' rings (x, s): IV_LAG_S at most IV_RING samples (above 5 kHz the lag
# shortens)
IV_RING = 256
_RX0 = 159
_RS0 = _RX0 + IV_RING
# The calibration's sums of its first half
_H1_SUMS = tuple(range(_RS0 + IV_RING, _RS0 + IV_RING + N_SUMS))
# 1 when the calibration found a step in its second half (then fitted on its first)
_SPLIT = _RS0 + IV_RING + N_SUMS
# The calibration's sums of its first quarter (where in the calibration a step lies)
_Q1_SUMS = tuple(range(_SPLIT + 1, _SPLIT + 1 + N_SUMS))
# 1 while the surface's calibration is suspect (calibration_suspect), and the time it was
# found so [s] (NaN: never)
_SUSPECT = _SPLIT + 1 + N_SUMS
_SUSPECT_T = _SUSPECT + 1
# The estimate's 3 sigma uncertainty at this sample (noise, the line's, the friction a
# resting shaft may hold), in the ratio: what the fault isolation's tests must exceed
_UNC = _SUSPECT_T + 1
N_STATE = _UNC + 1
# _WITHHELD: a suspect surface under suspect_grade withhold (no diagnosis from its current)
_CALIBRATING, _MONITOR, _CHANGED, _WITHHELD = 0.0, 1.0, 2.0, 3.0

# Indices of the robust settings appended to the paper's parameter vector
(P_LAM, P_CAL_S, P_LAM_CAL, P_DRIFT, P_BOUND, P_NU, P_H, P_ACCEPT_S, P_BAND, P_MARGIN,
 P_VFRAC, P_HOLD, P_LAM_VAR, P_SCALE_SD, P_RESOLVE, P_ACC_TAU, P_ACC_MARGIN,
 P_ACC_DRIFT, P_SETTLE, P_OFFSET_SD_NM, P_FRICTION_SD_NM, P_LAM_LINE, P_PRE_A,
 P_IV_LAG, P_WITHHOLD) = range(17, 42)
# Rows of the design data appended to the paper's meta block
M_TRAVEL, M_SUPPLY, M_RA, M_CE = 7, 8, 9, 10

# One independent sample per CAL_CORR_S weighs the calibration's data against its priors,
# and sizes the line's covariance. Chosen on recorded detector inputs (sweep_damage,
# sweep_uncertainty_robust and a third of sweep_healthy_robust, replayed): 0.01 to 0.05 s
# behave alike; 0.1 s delayed the ideal plant's grades (p95 0.39 s against 0.34 s), 0.3 s
# trusted the priors too long (52 false alarms on the third of sweep_healthy against 0).
CAL_CORR_S = 0.03
# The front end's three signals (measured current, model hinge moment, deflection) first pass
# an identical first-order low-pass at PREFILTER_HZ (the paper's method has none). The
# inertial current's estimate, the potentiometer twice differentiated through the 5 Hz
# section, is white: that second derivative passes the potentiometer's noise flat above the
# section's corner. Measured on recorded flights: 10.7 mA rms on a rudder whose hinge current
# the line explains to 0.25 mA without it, 6 mA on an elevator, 3.5 mA on an aileron; through
# 25 Hz, 2.6 and 0.9 mA (rudder, aileron). It adds ~6 ms of lag to all three alike.
PREFILTER_HZ = 25.0
# The calibration is two-stage least squares: its regressors (the model hinge current, x,
# and the friction sign, s) are instrumented by their own values IV_LAG_S earlier. Both carry
# the potentiometer's noise, and so does the measured current (the servo loop answers it; the
# inertial estimate is made of it); on a surface held still most of their variation is that
# noise, and ordinary least squares fits it: an ideal-plant elevator learnt -2.1 mA of
# friction it does not have (instrumented: +0.6 mA), and with the pre-filter's lower noise
# (the data weighed more) held-still ailerons calibrated slope / offset 0.92 / +2.6 mA for
# 1.00 / 0 (5 grades one step off). The noise is correlated over the front end's settling
# (~45 ms at 5 Hz) and is gone from an instrument that much older; the flight's slower
# variation stays in it. Replays of
# recorded inputs (sweep_damage, sweep_uncertainty_robust, half of sweep_healthy_robust),
# with the pre-filter: 0.02 s, 3 aileron grades one step off; 0.05 s, none; 0.15 s, a sweeping
# aileron's slope 3 % low on the uncertain plant (0.887 for 0.918, 4 motor false alarms in
# 5.2 h). A probed surface is instrumented by its own (smoothed) sample: ordinary least
# squares, as the probe's own excitation is what it fits.
IV_LAG_S = 0.05
# Floor of the calibration residual's standard deviation [A]: a near-perfect fit must not
# take the data as exact. It did not bind on the recorded flights (0.3 mA and 1 mA gave the
# same outcomes: the fitted residuals are larger).
CAL_NOISE_FLOOR_A = 0.001
# The shaft friction's regressor is tanh(delta' / FRICTION_RATE): the sign of the motion,
# smoothed where the filtered rate cannot tell it (the potentiometer's noise and 0.012 deg
# step give the 5 Hz rate about 0.1 deg/s of noise); on a flown uncertain plant the fit's
# residual was within 4 % of its best for 0.1 to 1 deg/s.
FRICTION_RATE = math.radians(0.3)
# A sample enters the monitor's calibration only this long after it was taken, if the change
# test has not alarmed since: the onset of a hit, which the CUSUM takes up to ~0.2 s to sum
# to its alarm (a 10 % step through the 5 Hz front end), must not be learnt as healthy. (Fit
# at once, the line took a 20 % elevator hit on the ideal plant into its friction term, the
# surface moving to its new trim: graded 0.1.)
QUARANTINE_S = 0.5

# Memory of the deviation-noise estimate: long against a hit's settling, short against a
# flight's changes of condition.
NOISE_TAU_S = 0.5
# The noise estimate truncates its samples at 3 sigma once it has this long of samples
# (five of the residual's correlation times, CAL_CORR_S); before, it takes them all. Until
# NOISE_TAU_S no decision is taken, and a hit in that time must be a step, not noise: taken
# whole, the spread learnt a 0.1 rudder loss 0.29 s after the calibration's end (3 sigma
# 0.06 -> 0.17, above resolve_step, so the allowance doubled and the loss was never graded;
# a 0.9 one in the same place was named floating).
NOISE_WARM_S = 0.15
# A stretch is level when its least-squares drift stays within the larger of accept_drift and
# this many sigma of the estimate's noise (the drift of a noisy, level stretch is of that size).
DRIFT_SIGMAS = 2.0
# Longest acceptance time the noise may ask for.
ACCEPT_MAX_S = 1.0
# No accepted stretch starts sooner than this many periods of filter_hz after the onset of
# the change (the last sample the CUSUM was zero): the front end's low-pass and least squares
# take that long to follow a step past the allowance (measured: 20 % -> 98 % of a step in
# ~0.09 s at 5 Hz), and a level stretch inside the transient is a wrong grade (seen on a
# lightly loaded aileron, accepted at 0.44 for 0.5).
SETTLE_PERIODS = 0.3
# Longest wait, after the settling, for the post-change slope of a probed surface (measured
# on sweep_uncertainty's ailerons probed 0.8 deg at 2 Hz, detected / wrong / p95: 0.2 s
# 92.2 / 6.2 % / 0.35 s, 0.25 s 95.3 / 3.1 % / 0.40 s, 0.3 s 97.7 / 0.8 % / 0.44 s, 0.4 s
# 97.7 / 0.8 % / 0.52 s).
SLOPE_WAIT_S = 0.3
# The slope's samples begin this many settling times after the onset: a fit over the front
# end's last percent of a step (its 98 % time is ~0.09 s at 5 Hz) reads the tail as slope.
SLOPE_SETTLE = 2.0
# ... and a slope needs this long a fit before its interval means anything (four of the
# residual's correlation times, CAL_CORR_S: a shorter fit of smooth, filtered residuals
# reads a tiny interval).
SLOPE_MIN_S = 0.12


def robust_parameters(cfg, base: np.ndarray, sample_dt_s: float) -> np.ndarray:
    """The paper's parameter vector with the robust settings appended (P_* order)."""
    r = cfg.robust
    return np.concatenate([base, [
        math.exp(-sample_dt_s / r.estimator_tau_s), r.calibration_s,
        math.exp(-sample_dt_s / r.calibration_tau_s), r.calibration_drift,
        r.calibration_bound, r.cusum_drift, r.cusum_threshold_s, r.accept_s, r.accept_band,
        math.radians(r.stop_margin_deg), r.voltage_fraction,
        round(r.gate_holdoff_s / sample_dt_s), math.exp(-sample_dt_s / NOISE_TAU_S),
        r.scale_prior_sd, r.resolve_step, r.accept_tau_s, r.accept_margin,
        r.accept_drift, SETTLE_PERIODS / cfg.filter_hz, r.offset_prior_nm,
        r.friction_prior_nm, math.exp(-sample_dt_s / CAL_CORR_S),
        1.0 - math.exp(-2.0 * math.pi * PREFILTER_HZ * sample_dt_s),
        min(max(round(IV_LAG_S / sample_dt_s), 1), IV_RING),
        1.0 if r.suspect_grade == "withhold" else 0.0]])



@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _new_stretch(st, i, f, sdt):
    """Surface i's acceptance stretch starts again at this sample (estimate f)."""
    st[_ANCT, i] = sdt
    st[_ASUM, i] = f
    st[_ACNT, i] = 1.0
    st[_ATSUM, i] = 0.0


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _accumulate(st, i, sums, lam, x, y, s, z1, z3):
    """Add one sample (x, y, friction regressor s; instruments z1, z3) to the sums in rows
    ``sums``, the old ones weighed by lam."""
    vals = (1.0, x, y, x * x, x * y, y * y, s, s * s, s * x, s * y,
            z1, z3, z1 * z1, z3 * z3, z1 * z3, z1 * x, z1 * s, z3 * x, z3 * s, z1 * y, z3 * y)
    for r in range(N_SUMS):
        st[sums[r], i] = lam * st[sums[r], i] + vals[r]


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _drop_pending(st, i):
    """The quarantined samples are not healthy (an alarm) or not informative (a gate)."""
    for r in range(N_SUMS):
        st[_PEND_SUMS[r], i] = 0.0
    st[_PT, i] = 0.0
    st[_AFULL, i] = 0.0


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _residual(st, i, sums, a, b, c):
    """Mean square of y - (a x + b + c s) over the samples of the sums in rows ``sums``."""
    n = st[sums[0], i]
    return (st[sums[5], i] - 2.0 * (a * st[sums[4], i] + b * st[sums[2], i]
                                    + c * st[sums[9], i])
            + a * a * st[sums[3], i] + b * b * n + c * c * st[sums[7], i]
            + 2.0 * (a * b * st[sums[1], i] + a * c * st[sums[8], i]
                     + b * c * st[sums[6], i])) / n


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _calibrate(st, i, sums, a0, b0, c0, w_n, sd_a, sd_b, sd_c):
    """The healthy line y = a x + b + c s from the sums in rows ``sums`` (n, x, y, xx, xy,
    yy, s, ss, sx, sy of n samples; x the model hinge current, y the measured, A; s the
    friction regressor), Bayesian: priors a ~ N(1, sd_a^2) (the model's multiplicative
    error), b ~ N(0, sd_b^2) (its additive error) and c ~ N(0, sd_c^2) (the shaft's Coulomb
    friction, which the model lacks), the data weighted as w_n independent samples per
    sample of noise the fit's own residual (a0, b0, c0: the last solution, which sizes it).
    The data enter as two-stage least squares: the regressors (x, 1, s) projected on the
    instruments (z1, 1, z3) of sums[10:21], so that the regressors' own noise, which the
    instruments do not share, is not fitted (X^T Z (Z^T Z)^-1 Z^T X in place of X^T X).
    With little excitation the slope stays near the model's and the offset takes the
    difference; with much the data decide. Stores the solution's covariance (rows _P00 ..
    _P22): what the line does not know yet, at loads and motions the fit has not seen."""
    n = st[sums[0], i]
    sx = st[sums[1], i]
    sy = st[sums[2], i]
    ss = st[sums[6], i]
    res = _residual(st, i, sums, a0, b0, c0)
    w = w_n / max(res, CAL_NOISE_FLOOR_A * CAL_NOISE_FLOOR_A)
    pa = 1.0 / (sd_a * sd_a)
    # normal equations M p = r of the weighted data and the priors
    # the instruments' and regressors' moments about their means (the intercept is its own
    # instrument): x_hat = mean(x) + the part of x - mean(x) that z1, z3 explain
    mx, ms, my = sx / n, ss / n, sy / n
    m1, m3 = st[sums[10], i] / n, st[sums[11], i] / n
    q11 = st[sums[12], i] - n * m1 * m1
    q33 = st[sums[13], i] - n * m3 * m3
    q13 = st[sums[14], i] - n * m1 * m3
    x1 = st[sums[15], i] - n * m1 * mx  # (x, z1)
    s1 = st[sums[16], i] - n * m1 * ms  # (s, z1)
    x3 = st[sums[17], i] - n * m3 * mx
    s3 = st[sums[18], i] - n * m3 * ms
    y1 = st[sums[19], i] - n * m1 * my
    y3 = st[sums[20], i] - n * m3 * my
    # (Z^T Z)^-1 of the centred instruments; a ridge well above the centring's round-off
    # (1e-16 of the raw moment) keeps an instrument that does not vary (a surface held still
    # on an ideal plant: exactly constant) from dividing round-off by round-off: it then
    # explains nothing, and the priors decide that direction
    q11 = max(q11, 0.0) + 1e-10 * st[sums[12], i] + 1e-30
    q33 = max(q33, 0.0) + 1e-10 * st[sums[13], i] + 1e-30
    lim13 = (1.0 - 1e-9) * math.sqrt(q11 * q33)  # Cauchy-Schwarz, which round-off can break
    q13 = min(max(q13, -lim13), lim13)
    dq = q11 * q33 - q13 * q13
    g11, g33, g13 = q33 / dq, q11 / dq, -q13 / dq
    # H = Cxz G Czx (x, s) and h = Cxz G Czy
    ax1, ax3 = x1 * g11 + x3 * g13, x1 * g13 + x3 * g33
    as1, as3 = s1 * g11 + s3 * g13, s1 * g13 + s3 * g33
    hxx = ax1 * x1 + ax3 * x3
    hxs = ax1 * s1 + ax3 * s3
    hss = as1 * s1 + as3 * s3
    hxy = ax1 * y1 + ax3 * y3
    hsy = as1 * y1 + as3 * y3
    m00 = w * (hxx + n * mx * mx) + pa
    m01 = w * sx
    m02 = w * (hxs + n * mx * ms)
    m11 = w * n + 1.0 / (sd_b * sd_b)
    m12 = w * ss
    m22 = w * (hss + n * ms * ms) + 1.0 / (sd_c * sd_c)
    r0 = w * (hxy + mx * sy) + pa
    r1 = w * sy
    r2 = w * (hsy + ms * sy)
    c00 = m11 * m22 - m12 * m12
    c01 = m02 * m12 - m01 * m22
    c02 = m01 * m12 - m02 * m11
    c11 = m00 * m22 - m02 * m02
    c12 = m02 * m01 - m00 * m12
    c22 = m00 * m11 - m01 * m01
    det = m00 * c00 + m01 * c01 + m02 * c02
    st[_P00, i] = c00 / det
    st[_P01, i] = c01 / det
    st[_P02, i] = c02 / det
    st[_P11, i] = c11 / det
    st[_P12, i] = c12 / det
    st[_P22, i] = c22 / det
    return ((r0 * c00 + r1 * c01 + r2 * c02) / det, (r0 * c01 + r1 * c11 + r2 * c12) / det,
            (r0 * c02 + r1 * c12 + r2 * c22) / det)


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def _departs(st, i, sums_a, sums_tot, w_n, sdt, par, sd_b, sd_c):
    """Whether the samples of sums_tot that are not in sums_a depart, by a step, from the
    line fitted on sums_a (beyond 3 sigma of what that line does not know at their load and
    motion and of their mean's noise, and by more than resolve_step of their load). Fits
    the line on sums_a (its covariance into rows _P00 .. _P22); returns (departs, a, b, c)."""
    a1, b1, c1 = 1.0, 0.0, 0.0
    for _ in range(2):
        a1, b1, c1 = _calibrate(st, i, sums_a, a1, b1, c1, w_n, par[P_SCALE_SD], sd_b, sd_c)
    n1 = st[sums_a[0], i]
    res1 = _residual(st, i, sums_a, a1, b1, c1) if n1 > 0.0 else 0.0
    n2 = st[sums_tot[0], i] - n1
    x2 = st[sums_tot[1], i] - st[sums_a[1], i]
    y2 = st[sums_tot[2], i] - st[sums_a[2], i]
    s2 = st[sums_tot[6], i] - st[sums_a[6], i]
    xx2 = st[sums_tot[3], i] - st[sums_a[3], i]
    if n2 <= 0.0 or n1 <= 0.0:
        return False, a1, b1, c1
    mx2, ms2 = x2 / n2, s2 / n2
    r2 = (y2 - a1 * x2 - b1 * n2 - c1 * s2) / n2
    v2 = (st[_P00, i] * mx2 * mx2 + st[_P11, i] + st[_P22, i] * ms2 * ms2
          + 2.0 * (st[_P01, i] * mx2 + st[_P02, i] * mx2 * ms2 + st[_P12, i] * ms2)
          + max(res1, 0.0) * CAL_CORR_S / (n2 * sdt))
    return (abs(r2) > 3.0 * math.sqrt(max(v2, 0.0))
            and abs(r2) > par[P_RESOLVE] * math.sqrt(max(xx2, 0.0) / n2)), a1, b1, c1


@njit(cache=True, nogil=True, error_model="numpy")
def _end_calibration(st, i, w_n, sdt, meta, par, sample_index):
    """Surface i's calibration is over: its healthy line, whether the calibration is
    suspect, and the monitor's start."""
    bound = par[P_BOUND]
    sd_a = par[P_SCALE_SD]
    sd_b = par[P_OFFSET_SD_NM] / (meta[5, i] * meta[4, i])
    sd_c = par[P_FRICTION_SD_NM] / meta[4, i]
    # A step inside the first half (the second quarter departs from the first's line): no
    # part of the calibration is known healthy.
    early, _, _, _ = _departs(st, i, _Q1_SUMS, _H1_SUMS, w_n, sdt, par, sd_b, sd_c)
    # the first half's line, and whether the second half departs from it by a step (a hit
    # before the calibration's end)
    split, a1, b1, c1 = _departs(st, i, _H1_SUMS, _CAL_SUMS, w_n, sdt, par, sd_b, sd_c)
    if split:
        # the first half is the calibration (its line and covariance, the last fitted, and
        # its sums, from which the monitor goes on)
        st[_SPLIT, i] = 1.0
        for r in range(N_SUMS):
            st[_CAL_SUMS[r], i] = st[_H1_SUMS[r], i]
        a, b, c = a1, b1, c1
    else:
        a, b, c = 1.0, 0.0, 0.0
        for _ in range(2):  # the second pass weighs the data by the first's fit
            a, b, c = _calibrate(st, i, _CAL_SUMS, a, b, c, w_n, sd_a, sd_b, sd_c)
    # Suspect: the slope, which damage scales, off the design model's by the bound or by
    # more than 3 sigma of the model's stated uncertainty of it (scale_prior_sd), or a step
    # in the calibration's first half. A damage present from the start is then what the line
    # learnt, not a model error. (An offset beyond its prior is no damage, which scales the
    # load and adds none: the calibration is there to take it up.)
    suspect = abs(a - 1.0) >= min(bound, 3.0 * sd_a) or (split and early)
    a = min(max(a, 1.0 - bound), 1.0 + bound)
    if suspect:
        st[_SUSPECT, i] = 1.0
        st[_SUSPECT_T, i] = sample_index * sdt
        # graded from the design model, with the model's stated uncertainty as what the line
        # does not know (the change test's allowance), from its first sample on
        a, b, c = 1.0, 0.0, 0.0
        st[_P00, i] = sd_a * sd_a
        st[_P11, i] = sd_b * sd_b
        st[_P22, i] = sd_c * sd_c
        st[_P01, i] = 0.0
        st[_P02, i] = 0.0
        st[_P12, i] = 0.0
        st[_SPLIT, i] = 1.0
    st[_KCAL, i] = a
    st[_KCAL0, i] = a
    st[_BOFF, i] = b
    st[_BOFF0, i] = b
    st[_FRIC, i] = c
    st[_FRIC0, i] = c
    st[_SDA0, i] = math.sqrt(st[_P00, i])
    for r in range(N_SUMS):  # the monitor's fit goes on from the calibration's
        st[_MON_SUMS[r], i] = st[_CAL_SUMS[r], i]
    st[_MODE, i] = _WITHHELD if suspect and par[P_WITHHOLD] > 0.0 else _MONITOR



@njit(cache=True, nogil=True, error_model="numpy")
def robust_step(st, out, events, n_events, sample_index, cur, pos, fs, air, delta, flow, ch,
                meta, par):
    """One sample for every surface (argument layout as the paper's kernel, without its
    window ring). Returns the new event count."""
    min_cur = par[9]
    step = par[13]
    hyst = par[14]
    sdt = par[15]
    order4 = par[16] == 4.0
    lam = par[P_LAM]
    w_n = sdt / CAL_CORR_S
    lam_l = par[P_LAM_LINE]
    qbar = onboard_qbar(fs, air)
    alpha_deg = fs[2] * 57.29577951308232
    beta_deg = fs[3] * 57.29577951308232
    lag = int(par[P_IV_LAG])
    slot = sample_index % lag  # the instruments' ring slot, IV_LAG_S old
    for i in range(cur.shape[0]):
        i_hinge, i_inertia = _front_end(st, i, sample_index, cur[i], pos[i], qbar, alpha_deg,
                                        beta_deg, delta, flow, ch, meta, par, order4,
                                        _PF, par[P_PRE_A])
        out[0, i] = i_hinge + i_inertia
        y = st[_FI1, i] - i_inertia
        sxy = lam * st[_SXY, i] + y * i_hinge
        sxx = lam * st[_SXX, i] + i_hinge * i_hinge
        sw = lam * st[_SW, i] + 1.0
        sx = lam * st[_SX, i] + i_hinge
        sfr = math.tanh(st[_FD2, i] / FRICTION_RATE)
        ssx = lam * st[_SSX, i] + sfr * i_hinge
        # While probed, the line is fitted to samples smoothed over CAL_CORR_S, the time it
        # takes as one independent sample. The inertial current's estimate (the
        # differentiated potentiometer through the front end, whose second derivative passes
        # the potentiometer's white noise at w^2) is white: 10.7 mA rms on a rudder whose
        # hinge current the line explains to 0.25 mA without it (3.5 mA on an aileron, 6 on
        # an elevator). Per sample it sets the fit's residual, and so the line's and the
        # slope's uncertainty: a probed rudder's slope sd 2.6-3.2 % 1.4 s after its
        # calibration, smoothed ~0.6 %. Only while probed: the probe moves the load at 2 Hz,
        # above the model's slow errors; a surface that is not probed moves with the
        # flight, as slowly as they do, and smoothed, its residual is those errors, correlated
        # far longer than CAL_CORR_S (measured: 10 wrong grades of sweep_damage's ailerons,
        # all one grade high, and 3 motor namings on healthy ailerons). Per sample, the
        # inertial noise keeps that fit's weight as CAL_CORR_S was chosen on. (The post-change
        # slope keeps its raw samples too: smoothed, it resolved sooner and graded 2 of
        # sweep_uncertainty's probed ailerons wrong.)
        if sample_index == 0:
            st[_LX, i] = i_hinge
            st[_LY, i] = y
            st[_LS, i] = sfr
        else:
            st[_LX, i] = lam_l * st[_LX, i] + (1.0 - lam_l) * i_hinge
            st[_LY, i] = lam_l * st[_LY, i] + (1.0 - lam_l) * y
            st[_LS, i] = lam_l * st[_LS, i] + (1.0 - lam_l) * sfr
        if st[_PROBED, i] > 0.0:
            cx, cy, cs = st[_LX, i], st[_LY, i], st[_LS, i]
        else:
            cx, cy, cs = i_hinge, y, sfr
        # the instruments: this sample's regressors IV_LAG_S ago (a probed surface's own)
        if sample_index == 0:
            for r in range(lag):
                st[_RX0 + r, i] = cx
                st[_RS0 + r, i] = cs
        if st[_PROBED, i] > 0.0:
            z1, z3 = cx, cs
        else:
            z1, z3 = st[_RX0 + slot, i], st[_RS0 + slot, i]
        st[_RX0 + slot, i] = cx
        st[_RS0 + slot, i] = cs
        st[_SSX, i] = ssx
        st[_SXY, i] = sxy
        st[_SXX, i] = sxx
        st[_SW, i] = sw
        st[_SX, i] = sx
        loaded = sxx > 0.0 and math.sqrt(sxx / sw) >= min_cur
        # the calibrated offset b and friction c s come off the measured current before the
        # ratio is taken: sum((y - b - c s) x) = sxy - b sum(x) - c sum(s x)
        k_fast = ((sxy - st[_BOFF, i] * sx - st[_FRIC, i] * ssx) / sxx if sxx > 0.0
                  else np.nan)

        gear = meta[5, i]
        u_est = meta[M_RA, i] * st[_FI1, i] + meta[M_CE, i] * gear * st[_FD2, i]
        if (abs(pos[i]) > meta[M_TRAVEL, i] - par[P_MARGIN]
                or abs(u_est) > par[P_VFRAC] * meta[M_SUPPLY, i]):
            st[_HOLD, i] = par[P_HOLD] + 1.0
        if st[_HOLD, i] > 0.0:
            st[_HOLD, i] -= 1.0
        observable = loaded and st[_HOLD, i] == 0.0
        out[2, i] = st[_GRADE, i]
        mode = st[_MODE, i]

        if mode == _CALIBRATING:
            out[1, i] = 1.0 - k_fast
            out[3, i] = 0.0
            out[4, i] = np.nan
            if observable:
                _accumulate(st, i, _CAL_SUMS, 1.0, cx, cy, cs, z1, z3)
                if st[_CT, i] < 0.5 * par[P_CAL_S]:
                    _accumulate(st, i, _H1_SUMS, 1.0, cx, cy, cs, z1, z3)
                if st[_CT, i] < 0.25 * par[P_CAL_S]:
                    _accumulate(st, i, _Q1_SUMS, 1.0, cx, cy, cs, z1, z3)
                st[_CT, i] += sdt
                if st[_CT, i] >= par[P_CAL_S]:
                    _end_calibration(st, i, w_n, sdt, meta, par, sample_index)
            continue
        if mode == _WITHHELD:
            # a suspect calibration, its grade withheld: the design model's estimate is
            # shown, nothing is decided from it
            out[1, i] = 1.0 - k_fast
            out[3, i] = 0.0
            continue

        f = 1.0 - k_fast / st[_KCAL, i]
        out[1, i] = f
        out[3, i] = 1.0 if observable else 0.0
        if not observable:
            st[_GP, i] = 0.0
            st[_GN, i] = 0.0
            st[_ANCT, i] = 0.0
            st[_DPREV, i] = 0.0
            st[_RESOLVED, i] = 0.0
            _drop_pending(st, i)
            continue
        d = f - st[_FREF, i]
        # The estimate's noise is learnt in current (the deviation times the fast RMS of the
        # model hinge current): the model's residual error is mostly additive, so in the
        # ratio it scales as 1 / load, and a sigma of the ratio learnt at high load would
        # under-read it the moment the load falls (false grades after every manoeuvre).
        xr = math.sqrt(sxx / sw)
        sigma = math.sqrt(st[_VAR, i]) / xr
        out[4, i] = 3.0 * sigma
        # Resolution: no decision until NOISE_TAU_S of the estimate's noise is known; then a
        # surface resolves a step of resolve_step while 3 sigma of that noise stays below it.
        # Beyond that (a lightly loaded surface whose ratio is mostly noise and unmodelled
        # offset, or a noisy flight condition) it decides only a change of twice its usual
        # allowance, so a large hit is still graded while the noise no longer alarms.
        # The change test also allows for what the calibrated line does not know at this
        # load and motion (its covariance): a surface calibrated while held still knows its
        # line only at that load, and sweeping away from it is not a hit (the test waits,
        # the line learns on). Only the allowance: a hit is far beyond it, and the
        # acceptance is sized by the estimate's noise.
        var_load = st[_P00, i] * i_hinge * i_hinge + st[_P11, i] + 2.0 * st[_P01, i] * i_hinge
        var_line = var_load + (st[_P22, i] * sfr * sfr
                               + 2.0 * (st[_P02, i] * i_hinge * sfr + st[_P12, i] * sfr))
        # A shaft at rest holds any friction within +-F (Coulomb friction is set-valued at
        # rest: the current then follows the loop's integrator, not the load), F the line's
        # friction amplitude with 3 sigma of what the line does not know of it; where the
        # motion's sign is known (|s| -> 1) the line's c s is the friction. So the friction's
        # unknown part, (1 - |s|) F, is allowed either way.
        fr_rest = (1.0 - abs(sfr)) * (abs(st[_FRIC, i]) + 3.0 * math.sqrt(max(st[_P22, i], 0.0)))
        u_full = (3.0 * math.sqrt(st[_VAR, i] + max(var_line, 0.0)) + fr_rest) / xr
        u_load = (3.0 * math.sqrt(st[_VAR, i] + max(var_load, 0.0)) + fr_rest) / xr
        nu_full = max(par[P_NU], u_full)
        nu_load = max(par[P_NU], u_load)
        # the isolation's motor and floating tests decline an estimate this uncertain
        st[_UNC, i] = u_full
        # Coulomb friction opposes the motion: its current, c s with c >= 0 (a surface
        # calibrated held still knows c only from its prior), reads as more loss only while
        # the surface moves with its load (s x < 0) and as less while it moves against it,
        # as a surface re-trims after a loss (traced: an elevator's 0.1 loss, -1 deg/s for
        # 0.2 s, the friction's part of the allowance 0.03 -> 0.06, graded after 0.355 s).
        # Each side of the CUSUM allows for it only where it can push that way.
        sx_sign = sfr * i_hinge
        nu_p = nu_load if sx_sign > 0.0 else nu_full
        nu_n = nu_load if sx_sign < 0.0 else nu_full
        decidable = st[_VCNT, i] * sdt >= NOISE_TAU_S
        # (not on a probed surface: the probe swings its load through zero twice a period,
        # where 3 sigma of the ratio always exceeds resolve_step, and a doubled allowance
        # there made the CUSUM forget between the peaks: a probed rudder's 0.1 loss summed to
        # 0.97 of the threshold and decayed, 3 of 8 noise seeds; its noise is in the
        # allowance already, sample by sample)
        if decidable and 3.0 * sigma > par[P_RESOLVE] and st[_PROBED, i] == 0.0:
            nu_p = 2.0 * nu_p
            nu_n = 2.0 * nu_n
        # read by the probe logic of FailureDetector: this surface resolves a 10 % step now
        st[_RESOLVED, i] = 1.0 if decidable and 3.0 * sigma <= par[P_RESOLVE] else 0.0
        gp = max(0.0, st[_GP, i] + (d - nu_p) * sdt)
        gn = max(0.0, st[_GN, i] + (-d - nu_n) * sdt)
        if gp == 0.0 and gn == 0.0:
            st[_QUIET, i] = sample_index * sdt
        st[_GP, i] = gp
        st[_GN, i] = gn
        h = par[P_H]
        if not decidable:
            # no decision, but the CUSUM keeps running (capped below its alarm) so that a
            # hit now is not learnt as noise; it restarts when decisions begin
            out[3, i] = 0.0
            gp = min(gp, h)
            gn = min(gn, h)
            st[_GP, i] = gp
            st[_GN, i] = gn
            st[_ANCT, i] = 0.0
        elif st[_DPREV, i] == 0.0:
            gp = 0.0
            gn = 0.0
            st[_GP, i] = 0.0
            st[_GN, i] = 0.0
        st[_DPREV, i] = 1.0 if decidable else 0.0
        # Acceptance stretch: the run of samples that stayed within the band of their own
        # mean, kept from the first decidable sample on (not only after an alarm), so a
        # change the CUSUM alarms on late, a small one, is graded at the alarm when the
        # estimate has been level since.
        band = max(par[P_BAND], 3.0 * sigma)
        if decidable:
            if st[_ANCT, i] == 0.0 or abs(f - st[_ASUM, i] / st[_ACNT, i]) > band:
                _new_stretch(st, i, f, sdt)
            else:
                st[_ATSUM, i] += st[_ACNT, i] * f
                st[_ANCT, i] += sdt
                st[_ASUM, i] += f
                st[_ACNT, i] += 1.0
        if mode == _MONITOR:
            if decidable and (gp > h or gn > h):
                st[_MODE, i] = _CHANGED
                _drop_pending(st, i)
                for r in (_QN, _QX, _QZ, _QXX, _QXZ, _QZZ):
                    st[r, i] = 0.0
            elif (gp < 0.5 * h and gn < 0.5 * h) or not decidable:
                # noise about the deviation's own mean, learnt only while the test is quiet
                # (a rising hit, or a steady bias, must not widen the test that should see
                # it) or before any decision (a bias present then is in the mean, not the
                # spread, and is decided as soon as decisions begin)
                lv = par[P_LAM_VAR]
                # the mean is d's own (a bias is not noise, however the load swings), the
                # spread about it in current
                if st[_VW, i] == 0.0 and st[_SPLIT, i] > 0.0:
                    # a surface that changed before its calibration ended: the deviation
                    # is there from the first sample, a mean, not a spread
                    st[_DMEAN, i] = d
                da = (d - st[_DMEAN, i]) * xr
                e2 = da * da
                # Truncated at 3 sigma once known: the rising edge of a hit, which the CUSUM
                # has not yet summed to its alarm, must not widen the test that sees it.
                # (Capping instead of skipping lets sigma grow by a fixed fraction per
                # sample for as long as a step lasts: measured, 0.03 -> 0.23 within 0.2 s
                # of a rudder hit, which then took 2.1 s to grade.)
                if (st[_VCNT, i] * sdt < NOISE_WARM_S
                        or e2 * st[_VW, i] <= 9.0 * st[_VAR, i]):
                    st[_DMEAN, i] = lv * st[_DMEAN, i] + (1.0 - lv) * d
                    st[_VAR, i] = lv * st[_VAR, i] + (1.0 - lv) * e2
                    st[_VW, i] = lv * st[_VW, i] + (1.0 - lv)
                # decisions wait for NOISE_TAU_S of samples, learnt or declined
                st[_VCNT, i] += 1.0
                if decidable and st[_GRADE, i] == 0.0 and st[_SUSPECT, i] == 0.0:
                    # the calibration goes on learning, with memory calibration_tau_s, but
                    # its prediction at the calibration's mean load and motion may move at
                    # most calibration_drift of it (slope, offset and friction trade freely:
                    # that split is what the first second knew least): a slow degradation
                    # is followed that far, then read as damage
                    lc = par[P_LAM_CAL]
                    if st[_PT, i] == 0.0:
                        st[_PD, i] = 1.0
                    _accumulate(st, i, _PEND_SUMS, lc, cx, cy, cs, z1, z3)
                    st[_PD, i] *= lc
                    st[_PT, i] += sdt
                    if st[_PT, i] < QUARANTINE_S:
                        continue
                    aged = st[_AFULL, i] > 0.0
                    for r in range(N_SUMS):
                        if aged:
                            st[_MON_SUMS[r], i] = (st[_AD, i] * st[_MON_SUMS[r], i]
                                                   + st[_AGED_SUMS[r], i])
                        st[_AGED_SUMS[r], i] = st[_PEND_SUMS[r], i]
                        st[_PEND_SUMS[r], i] = 0.0
                    st[_AD, i] = st[_PD, i]
                    st[_AFULL, i] = 1.0
                    st[_PT, i] = 0.0
                    if not aged:
                        continue
                    a, b, c = _calibrate(st, i, _MON_SUMS, st[_KCAL, i], st[_BOFF, i],
                                         st[_FRIC, i], w_n, par[P_SCALE_SD],
                                         par[P_OFFSET_SD_NM] / (meta[5, i] * meta[4, i]),
                                         par[P_FRICTION_SD_NM] / meta[4, i])
                    k0 = st[_KCAL0, i]
                    bound = par[P_BOUND]
                    # the slope itself may move calibration_drift plus twice what the
                    # calibration did not know of it (a surface whose load swings about zero,
                    # a probed rudder, has a mean-load prediction that no slope changes)
                    da = par[P_DRIFT] * abs(k0) + 2.0 * st[_SDA0, i]
                    a = min(max(a, k0 - da, 1.0 - bound), k0 + da, 1.0 + bound)
                    n = st[_CN, i]  # the calibration's sums stay as they were at its end
                    lim = par[P_DRIFT] * abs(k0) * math.sqrt(st[_CXX, i] / n)
                    moved = ((a - k0) * st[_CX, i] / n + (b - st[_BOFF0, i])
                             + (c - st[_FRIC0, i]) * st[_CS, i] / n)
                    if moved > lim:
                        b -= moved - lim
                    elif moved < -lim:
                        b -= moved + lim
                    st[_KCAL, i] = a
                    st[_BOFF, i] = b
                    st[_FRIC, i] = c
            continue
        if not decidable:
            continue
        t_on = sample_index * sdt - st[_QUIET, i]
        if t_on >= SLOPE_SETTLE * par[P_SETTLE]:
            z = (y - st[_BOFF, i] - st[_FRIC, i] * sfr) / st[_KCAL, i]
            st[_QN, i] += 1.0
            st[_QX, i] += i_hinge
            st[_QZ, i] += z
            st[_QXX, i] += i_hinge * i_hinge
            st[_QXZ, i] += i_hinge * z
            st[_QZZ, i] += z * z

        # Acceptance time sized from the noise: the stretch mean of noise sigma with
        # correlation time accept_tau_s has 3 sigma_mean = 3 sigma sqrt(tau / T), which is
        # within accept_margin for T >= tau (3 sigma / margin)^2.
        t_acc = max(par[P_ACCEPT_S],
                    min(par[P_ACC_TAU] * (3.0 * sigma / par[P_ACC_MARGIN]) ** 2, ACCEPT_MAX_S))
        if st[_ANCT, i] >= t_acc:
            # the stretch must be level, not the slow end of a transient (a mean over a ramp
            # lags it): its least-squares drift (slope x length) within tolerance, else it
            # starts again here
            n = st[_ACNT, i]
            sjj = n * (n * n - 1.0) / 12.0
            drift = ((st[_ATSUM, i] - 0.5 * (n - 1.0) * st[_ASUM, i]) / sjj * (n - 1.0)
                     if sjj > 0.0 else 0.0)
            early = sample_index * sdt - st[_ANCT, i] < st[_QUIET, i] + par[P_SETTLE] - 0.5 * sdt
            if early or abs(drift) > max(par[P_ACC_DRIFT], DRIFT_SIGMAS * sigma):
                _new_stretch(st, i, f, sdt)
        # The post-change line z = k x + (k - 1) e: its slope k is the remaining share
        # whatever error e the hit scaled (the ratio reads e / load more or less loss). It
        # resolves a grade when its 3 sigma interval (samples correlated over CAL_CORR_S)
        # lies within accept_margin or within one grade. A probed surface's load swings by
        # design: it waits for the slope, up to SLOPE_WAIT_S after the settling, then takes
        # it if it resolves a step, else the ratio's stretch; elsewhere the slope replaces
        # the stretch mean when the stretch is accepted and the slope resolves.
        fq = math.nan
        sd_k = math.inf
        resolved = False
        qn = st[_QN, i]
        if qn >= 3.0:
            mx = st[_QX, i] / qn
            mz = st[_QZ, i] / qn
            vxx = st[_QXX, i] / qn - mx * mx
            cxz = st[_QXZ, i] / qn - mx * mz
            if vxx > 0.0:
                kq = cxz / vxx
                res = max(st[_QZZ, i] / qn - mz * mz - kq * cxz, 0.0)
                sd_k = math.sqrt(res * CAL_CORR_S / (sdt * qn * vxx))
                fq = 1.0 - kq
                lo = math.floor((fq - 3.0 * sd_k) / step + 0.5)
                hi = math.floor((fq + 3.0 * sd_k) / step + 0.5)
                resolved = qn * sdt >= SLOPE_MIN_S and (3.0 * sd_k <= par[P_ACC_MARGIN]
                                                        or lo == hi)
        accept = False
        v = 0.0
        if st[_PROBED, i] > 0.0:
            # while it waits, a probed surface's running estimate is the slope's once it has
            # SLOPE_MIN_S of samples (none before): the ratio swings with the error the hit
            # scaled, and the isolation's floating test read a 0.9 loss's swing as floating
            out[1, i] = fq if qn * sdt >= SLOPE_MIN_S else np.nan
            if resolved and t_on >= par[P_SETTLE] + par[P_ACCEPT_S]:
                accept = True
                v = fq
            elif t_on < par[P_SETTLE] + SLOPE_WAIT_S:
                continue
            elif st[_GRADE, i] > 0.0:
                # a held grade moves only on a slope that resolves: the ratio swings with
                # the error the hit scaled, and its alarms are not a further change
                st[_MODE, i] = _MONITOR
                st[_GP, i] = 0.0
                st[_GN, i] = 0.0
                continue
            elif 3.0 * sd_k <= step:
                accept = True
                v = fq
            elif st[_ANCT, i] >= t_acc:
                accept = True
                v = st[_ASUM, i] / st[_ACNT, i]
        elif st[_ANCT, i] >= t_acc:
            accept = True
            v = fq if resolved else st[_ASUM, i] / st[_ACNT, i]
        if accept:
            g = st[_GRADE, i]
            if abs(v - g) > 0.5 * step + hyst:
                ng = min(max(math.floor(v / step + 0.5) * step, 0.0), 1.0)
                if ng != g:  # room guaranteed by FailureDetector.update
                    st[_GRADE, i] = ng
                    out[2, i] = ng
                    events[n_events, 0] = sample_index * sdt
                    events[n_events, 1] = i
                    events[n_events, 2] = v
                    events[n_events, 3] = ng
                    n_events += 1
            # a healthy surface's reference stays 0: its calibration, which goes on learning
            # while it has no grade, is what follows a slowly changing model error (an
            # accepted -0.07 kept as reference set the healthy estimate 0.07 off it, and the
            # next manoeuvre's transient was graded)
            st[_FREF, i] = v if st[_GRADE, i] != 0.0 else 0.0
            st[_MODE, i] = _MONITOR
            st[_GP, i] = 0.0
            st[_GN, i] = 0.0
    return n_events
