"""Actuator design tools: the PID gains that give every surface one loop shape (10 Hz, PI on
the full motor model, the back-EMF as the speed feedback), the linear closed loop and its
bandwidth, and step-response metrics through the sampled bank itself.

Used by scripts/size_actuators.py (which writes aircraft/ucav/actuators.yaml), by the
actuators file for a surface given without gains, and by the tests; the lockstep itself only
flies the parameters it is given.
"""

from __future__ import annotations

import math

import numpy as np

from ucav_jsb.config.actuators import ActuatorParams, MotorConstants
from ucav_jsb.fields import require_positive
from ucav_jsb.sim.actuator import ActuatorBank, _motor_matrices

__all__ = ["closed_loop_bandwidth_hz", "closed_loop_state_space", "step_response_metrics",
           "suggest_gains"]


def closed_loop_state_space(params: ActuatorParams) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Continuous linear closed loop delta_cmd -> delta (no saturation, no stops).

    States [I, omega_m, theta_m, integral of e, derivative-filter state]. The controller is
    U = Kp e + Ki int(e) - Kd s/(tau s + 1) delta, the continuous counterpart of the bank's
    sampled PID (derivative on measurement). Returns (A, B, C) with output delta in rad.
    """
    a_m, b_m = _motor_matrices(params)
    n_inv = 1.0 / params.gear_ratio
    kp, ki = params.kp_v_per_rad, params.ki_v_per_rad_s
    kd, tau = params.kd_v_s_per_rad, params.derivative_tau_s
    # Filtered derivative: xf' = (delta - xf)/tau, d = (delta - xf)/tau = s/(tau s + 1) delta.
    # U = Kp (r - delta) + Ki z - Kd (delta - xf)/tau, written as U = k_x . x + Kp r.
    k_x = np.array([0.0, 0.0, -(kp + kd / tau) * n_inv, ki, kd / tau])
    a = np.zeros((5, 5))
    a[:3, :3] = a_m
    a[:3, :] += np.outer(b_m[:, 0], k_x)
    a[3, 2] = -n_inv
    a[4, 2] = n_inv / tau
    a[4, 4] = -1.0 / tau
    b = np.zeros((5, 1))
    b[:3, 0] = b_m[:, 0] * kp
    b[3, 0] = 1.0
    c = np.zeros((1, 5))
    c[0, 2] = n_inv
    return a, b, c


def _closed_loop_gain(
    a: np.ndarray, b: np.ndarray, c: np.ndarray, f_hz: np.ndarray
) -> np.ndarray:
    # C (sI - A)^-1 B by a linear solve per frequency: scipy.signal.freqresp would go through
    # a polynomial transfer function, which is badly conditioned for this stiff 5-state loop.
    eye = np.eye(a.shape[0])
    return np.array([abs((c @ np.linalg.solve(2j * math.pi * f * eye - a, b))[0, 0]) for f in f_hz])


def closed_loop_bandwidth_hz(params: ActuatorParams) -> float:
    """-3 dB frequency of delta/delta_cmd for the continuous linear loop (no saturation).

    The first frequency above which |T| stays below 1/sqrt(2) of its DC value on a log grid,
    refined by root finding. DC gain is 1 when Ki > 0 (integrator). Raises ValueError if the
    loop is unstable, where a bandwidth means nothing.
    """
    a, b, c = closed_loop_state_space(params)
    if params.ki_v_per_rad_s == 0.0:
        # The integrator state is then a decoupled, uncontrollable pole at zero; drop it.
        keep = [0, 1, 2, 4]
        a, b, c = a[np.ix_(keep, keep)], b[keep], c[:, keep]
    if np.max(np.linalg.eigvals(a).real) >= 0.0:
        raise ValueError("closed loop is unstable: no bandwidth")
    dc = abs((c @ np.linalg.solve(-a, b))[0, 0])
    target = dc / math.sqrt(2.0)
    grid = np.logspace(-2, 4, 1201)
    gain = _closed_loop_gain(a, b, c, grid)
    above = np.nonzero(gain >= target)[0]
    last = int(above[-1]) if len(above) else -1
    if last < 0 or last == len(grid) - 1:
        raise ValueError("bandwidth outside 0.01 Hz .. 10 kHz")

    def excess(f: float) -> float:
        return float(_closed_loop_gain(a, b, c, np.array([f]))[0]) - target

    import scipy.optimize  # here, not at module level: it costs every sweep worker 0.13 s

    return float(scipy.optimize.brentq(excess, grid[last], grid[last + 1], xtol=1e-9))


# ---------------------------------------------------------------------------------------------
# Tuning and metrics
# ---------------------------------------------------------------------------------------------

# Target loop shape, identical for every surface (see suggest_gains).
_SHAPE_BANDWIDTH_HZ = 10.0
_SHAPE_INTEGRAL_ZERO_RATIO = 0.05
_SHAPE_TAU_S = 0.002


def _reference_loop_gain(
    gear_ratio: float, motor: MotorConstants, inductance_h: float, j_eq_kgm2: float,
    kp: float, ki: float, f_hz: float,
) -> float:
    # |delta/delta_cmd| of the PI loop on the full motor (with L), from the transfer function
    # rather than the state space closed_loop_bandwidth_hz uses, so each checks the other.
    s = 2j * math.pi * f_hz
    cm, ce = motor.cm_nm_per_a, motor.ce_v_s_per_rad
    plant = cm / (gear_ratio * s * ((inductance_h * s + motor.ra_ohm) * j_eq_kgm2 * s + cm * ce))
    loop = plant * (kp + ki / s)
    return abs(loop / (1.0 + loop))


def suggest_gains(
    gear_ratio: float,
    motor: MotorConstants = MotorConstants(),
    inductance_h: float = 0.02,
    surface_inertia_kgm2: float = 0.3,
) -> tuple[float, float, float, float]:
    """PID gains (kp V/rad, ki V/(rad s), kd V s/rad, tau s) giving every surface one loop shape:
    a -3 dB bandwidth of exactly 10 Hz for delta/delta_cmd, PI zero at 0.05 of it, no D.

    The plant, on the full model with L (C_e = C_m):

        delta/U = C_m / (N s (L J_eq s^2 + R_a J_eq s + C_e C_m)),   J_eq = J_m + J_s/N^2,

    an integrator 1/(N C_e s) -- the motor turns at U/C_e -- followed by the electromechanical
    pair w_n = sqrt(C_e C_m/(L J_eq)) ~ 400 rad/s, zeta = (R_a/2) sqrt(J_eq/(L C_e C_m)) ~ 0.8:
    well damped and six times above a 10 Hz loop. The back-EMF is already the loop's speed
    feedback. Pole placement on the reduced plant (L neglected) for 10 Hz, zeta 0.9 asks for a
    negative Kd, i.e. positive speed feedback cancelling part of the back-EMF; the motor's own
    damping exceeds what the target needs. So Kd = 0: the derivative term is not clamped off,
    it is not wanted (any Kd > 0 only adds damping the loop does not need and slows it).

    Rule: Ki = Kp w_i with w_i = 0.05 x 2 pi x 10 Hz fixed, and Kp solved numerically (brentq)
    on the full model so that |T(j 2 pi 10 Hz)| = 1/sqrt(2). The solution is Kp ~ 0.75 N C_e
    x 2 pi 10 Hz: the loop gain Kp/(N C_e) ~ 47 rad/s is nearly the same for every gear, and
    J_eq varies little (J_m dominates), so every surface gets the same loop: bandwidth 10 Hz,
    ~5.4 % overshoot, 10-90 % rise ~31 ms, 2 % settling ~0.42 s (the integral dipole's tail).

    Why the integral zero is slow: P acts on the error, so delta/delta_cmd carries the PI zero
    w_i, which always lies below the slow closed-loop pole it pairs with; at 0.05 of the
    bandwidth the pair is a near-cancelling dipole that costs ~5 % overshoot. A faster
    integrator buys faster load-error recovery with more overshoot (0.2 gives ~18 %). Load
    errors therefore decay with time constant ~1/w_i (~0.3 s); the holding current itself
    settles with the fast poles.

    Linear range: U = Kp e saturates at e = U_max/Kp ~ (no-load rate)/(47 rad/s), so a step
    larger than that is slew-limited at the no-load rate U_max/(N C_e).

    tau = 2 ms for all, two samples at 1 ms; it filters only a Kd set by hand. Designed on the
    nominal motor: truth-side friction and load lag are not part of the design.
    """
    require_positive("gear_ratio", gear_ratio)
    require_positive("inductance_h", inductance_h)
    if not surface_inertia_kgm2 >= 0.0:
        raise ValueError(f"surface_inertia_kgm2 must be >= 0, got {surface_inertia_kgm2!r}")
    j_eq = motor.jm_kgm2 + surface_inertia_kgm2 / gear_ratio**2
    w_i = _SHAPE_INTEGRAL_ZERO_RATIO * 2.0 * math.pi * _SHAPE_BANDWIDTH_HZ
    # Kp in units of the integrator gain: k = 1 gives a loop gain of 2 pi 10 Hz in rad/s.
    kp_unit = gear_ratio * motor.ce_v_s_per_rad * 2.0 * math.pi * _SHAPE_BANDWIDTH_HZ

    def excess(k: float) -> float:
        kp = k * kp_unit
        return _reference_loop_gain(gear_ratio, motor, inductance_h, j_eq, kp, kp * w_i,
                                    _SHAPE_BANDWIDTH_HZ) ** 2 - 0.5

    import scipy.optimize  # here, not at module level: it costs every sweep worker 0.13 s

    # |T| at the target frequency rises monotonically with the loop gain over this bracket
    # (0.1x to 3x the ideal-integrator value); a motor whose electromechanical pair sits too
    # close to 10 Hz to reach it has no root here and raises.
    k = scipy.optimize.brentq(excess, 0.1, 3.0, xtol=1e-12)
    kp = k * kp_unit
    return kp, kp * w_i, 0.0, _SHAPE_TAU_S


def step_response_metrics(
    params: ActuatorParams, dt_s: float, step_rad: float, duration_s: float = 1.0
) -> dict[str, float]:
    """Step from rest at 0, no load, run through ActuatorBank itself (sampled, saturating).

    Keys: rise_time_s (10-90 %), overshoot (fraction of the step), settling_time_s (last exit
    from a 2 % band; nan if never inside), peak_rad, final_rad, peak_voltage_v, peak_rate_rad_s.
    """
    if step_rad == 0.0:
        raise ValueError("step_rad must be non-zero")
    bank = ActuatorBank([params], dt_s)
    n_steps = round(duration_s / dt_s)
    cmd = np.array([float(step_rad)])
    hinge = np.zeros(1)
    pos = np.empty(n_steps)
    volt = np.empty(n_steps)
    rate = np.empty(n_steps)
    for k in range(n_steps):
        bank.step(cmd, hinge)
        pos[k] = bank.position_rad[0]
        volt[k] = bank.voltage_v[0]
        rate[k] = bank.rate_rad_s[0]
    t = dt_s * np.arange(1, n_steps + 1)
    y = pos / step_rad  # normalised so negative steps read the same
    target = min(abs(step_rad), params.travel_rad) / abs(step_rad)

    def first_crossing(level: float) -> float:
        idx = np.nonzero(y >= level)[0]
        if not len(idx):
            return math.nan
        j = int(idx[0])
        if j == 0:
            return float(t[0])
        # Interpolate between samples so rise times are not quantised to dt.
        return float(t[j - 1] + (level - y[j - 1]) / (y[j] - y[j - 1]) * dt_s)

    rise = first_crossing(0.9 * target) - first_crossing(0.1 * target)
    outside = np.nonzero(np.abs(y - target) > 0.02 * target)[0]
    if not len(outside):
        settling = float(t[0])
    elif outside[-1] == n_steps - 1:
        settling = math.nan
    else:
        settling = float(t[outside[-1] + 1])
    return {
        "rise_time_s": rise,
        "overshoot": float(max(0.0, (y.max() - target) / target)),
        "settling_time_s": settling,
        "peak_rad": float(pos[np.argmax(y)]),
        "final_rad": float(pos[-1]),
        "peak_voltage_v": float(np.max(np.abs(volt))),
        "peak_rate_rad_s": float(np.max(np.abs(rate))),
    }


