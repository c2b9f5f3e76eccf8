"""Actuator design tools: the PID gains that give every surface one loop shape, the linear
closed loop and its bandwidth, and step-response metrics through the sampled bank itself.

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
_SHAPE_OMEGA_RAD_S = 2.0 * math.pi * 10.0
_SHAPE_ZETA = 0.9
_SHAPE_INTEGRAL_POLE_RATIO = 0.05
_SHAPE_TAU_S = 0.002


def suggest_gains(
    gear_ratio: float,
    motor: MotorConstants = MotorConstants(),
    inductance_h: float = 0.02,
    surface_inertia_kgm2: float = 0.3,
) -> tuple[float, float, float, float]:
    """PID gains (kp V/rad, ki V/(rad s), kd V s/rad, tau s) giving every surface one loop shape.

    Rule: pole placement on the reduced plant. Neglecting L (the electrical pole R_a/L, 650
    rad/s for the example surface, sits well above the loop) the surface answers voltage as

        delta/U = g / (s (T_m s + 1)),   g = 1/(N C_e),   T_m = R_a J_eq/(C_e C_m),

    with J_eq = J_m + J_surface/N^2. With U = Kp e + Ki/s e - Kd s delta the closed loop is

        T_m s^3 + (1 + g Kd) s^2 + g Kp s + g Ki = 0,

    matched to (s + p)(s^2 + 2 zeta w s + w^2) with w = 2 pi 10 Hz, zeta = 0.9, p = 0.05 w:

        Kp = T_m (w^2 + 2 zeta w p)/g,  Ki = T_m p w^2/g,  Kd = (T_m (p + 2 zeta w) - 1)/g.

    So gains scale as N C_e T_m(N) and every surface, whatever its gear, gets the same
    closed-loop poles, hence the same bandwidth and overshoot. tau = 2 ms for all: two samples
    at 1 ms and five times above the ~100 rad/s crossover.

    Why the integral pole is slow: P acts on the error, so delta/delta_cmd carries the PI zero
    Ki/Kp, and for this loop 1/zero = sum of 1/pole: the zero always lies below the slowest
    pole. Placing the integral pole at 0.05 w makes it a near-cancelling dipole that costs
    ~6 % overshoot; a faster integrator buys faster load-error recovery with more overshoot
    (p = 0.2 w already gives ~17 %). Load errors therefore decay with time constant 1/p
    (~0.3 s); the holding current itself settles with the fast poles.
    """
    require_positive("gear_ratio", gear_ratio)
    require_positive("inductance_h", inductance_h)
    if not surface_inertia_kgm2 >= 0.0:
        raise ValueError(f"surface_inertia_kgm2 must be >= 0, got {surface_inertia_kgm2!r}")
    j_eq = motor.jm_kgm2 + surface_inertia_kgm2 / gear_ratio**2
    t_m = motor.ra_ohm * j_eq / (motor.ce_v_s_per_rad * motor.cm_nm_per_a)
    g = 1.0 / (gear_ratio * motor.ce_v_s_per_rad)
    w, zeta = _SHAPE_OMEGA_RAD_S, _SHAPE_ZETA
    p = _SHAPE_INTEGRAL_POLE_RATIO * w
    kp = t_m * (w * w + 2.0 * zeta * w * p) / g
    ki = t_m * p * w * w / g
    kd = (t_m * (p + 2.0 * zeta * w) - 1.0) / g
    # Negative only if the motor alone is already better damped than the target shape.
    kd = max(kd, 0.0)
    return kp, ki, kd, _SHAPE_TAU_S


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


