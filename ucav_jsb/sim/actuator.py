"""Servo actuator loop per control surface: DC torque motor, gear, position PID, stops.

This is the truth side of the paper's rig (section 3.2): a DC torque motor drives the surface
through a gear of ratio N, closed by a position-feedback PID without speed feedback, fed from a
limited supply voltage, with mechanical travel stops. Friction is neglected, as in the paper.

Motor-side equations (omega_m motor speed, theta_m motor angle, delta = theta_m / N):

    L dI/dt        = U - R_a I - C_e omega_m
    J_eq domega_m/dt = C_m I - H / N          J_eq = J_m + J_surface / N^2
    dtheta_m/dt    = omega_m

H is the hinge moment on the surface in the load convention: positive H opposes positive
deflection, so holding a steady deflection draws I = H / (N C_m). That is the signal the
detector reads.

Discretisation: the motor is linear between controller updates, so it is stepped with the
exact zero-order-hold map of [I, omega, delta] for inputs [U, H] held over dt (matrix
exponential of the augmented system, computed once per surface). The controller is sampled:
U is computed from the state at the start of each step and held for the step, as a digital
servo amplifier does. Only the voltage clip and the stops are nonlinear; they act between
steps.

Controller, per step k (e = delta_cmd - delta, delta_cmd clipped to the travel):

    U = Kp e + Ki z - Kd d,   z += e dt (conditionally),   d ~ s/(tau s + 1) delta

- Derivative on measurement, not on error: the flight control law moves the command every
  step, and an error derivative would turn each increment into a Kd/tau voltage kick; it also
  keeps a derivative zero out of delta/delta_cmd, which would add overshoot.
- The filter is the backward-Euler form d_k = (tau d_{k-1} + delta_k - delta_{k-1})/(tau + dt):
  a proper derivative estimate for any tau/dt (it tends to the backward difference as
  tau -> 0).
- Anti-windup by conditional integration: while U is clipped, the integrator only moves in
  the direction that brings U back inside +-supply.

The PID sees the actuator's own true deflection. The rig's potentiometer noise and ADC
quantisation are modelled in the sensor layer (``ucav_jsb.sim.sensors``), which is what the
detector reads; feeding noise into this loop as well would count it twice.

No jsbsim here: the co-simulation moves commands and hinge moments in and positions out.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

import numpy as np
import scipy.linalg
from numba import njit
from pydantic import ValidationError

from ucav_jsb.config.actuators import ActuatorParams, ActuatorsFile, MotorConstants
from ucav_jsb.config.problems import problems_from_validation_error
from ucav_jsb.fields import require_positive
from ucav_jsb.surfaces import SURFACES
from ucav_jsb.units import DEG

__all__ = [
    "ActuatorBank",
    "ActuatorParams",  # defined with the other settings models, in ucav_jsb.config.actuators
    "MotorConstants",
    "continuous_rhs",
    "load_actuator_params",
]


# ---------------------------------------------------------------------------------------------
# Continuous model (the independent reference and the linear-analysis model)
# ---------------------------------------------------------------------------------------------

def _motor_matrices(p: ActuatorParams) -> tuple[np.ndarray, np.ndarray]:
    """Continuous A, B of x = [I, omega_m, theta_m], u = [U, H] (motor side)."""
    m = p.motor
    L, J, N = p.inductance_h, p.equivalent_inertia_kgm2, p.gear_ratio
    a = np.array(
        [
            [-m.ra_ohm / L, -m.ce_v_s_per_rad / L, 0.0],
            [m.cm_nm_per_a / J, 0.0, 0.0],
            [0.0, 1.0, 0.0],
        ]
    )
    b = np.array([[1.0 / L, 0.0], [0.0, -1.0 / (N * J)], [0.0, 0.0]])
    return a, b


Rhs = Callable[[float, np.ndarray, float, float], np.ndarray]


def continuous_rhs(params: ActuatorParams) -> Rhs:
    """f(t, x, U, H) -> dx/dt for x = [I (A), omega_m (rad/s), theta_m (rad)], motor side.

    Written out from the equations rather than from the matrices the bank discretises, so a
    solve_ivp run on it checks the discretisation independently. No stops, no voltage clip.
    """
    m = params.motor
    ra, ce, cm = m.ra_ohm, m.ce_v_s_per_rad, m.cm_nm_per_a
    L, J, N = params.inductance_h, params.equivalent_inertia_kgm2, params.gear_ratio

    def rhs(t: float, x: np.ndarray, u_v: float, h_nm: float) -> np.ndarray:
        i_a, omega, _theta = x
        return np.array([(u_v - ra * i_a - ce * omega) / L, (cm * i_a - h_nm / N) / J, omega])

    return rhs


# ---------------------------------------------------------------------------------------------
# The bank: all surfaces, stepped in lockstep
# ---------------------------------------------------------------------------------------------

def _surface_coefficients(p: ActuatorParams, dt_s: float) -> tuple[float, ...]:
    """Exact ZOH map in surface coordinates, and the sampled PID constants, for one surface."""
    a_m, b_m = _motor_matrices(p)
    aug = np.zeros((5, 5))
    aug[:3, :3] = a_m
    aug[:3, 3:] = b_m
    phi = scipy.linalg.expm(aug * dt_s)
    ad, bd = phi[:3, :3], phi[:3, 3:]
    # Surface coordinates [I, omega_m/N, theta_m/N]: the hot loop then never divides by N.
    t = np.diag([1.0, 1.0 / p.gear_ratio, 1.0 / p.gear_ratio])
    ad = t @ ad @ np.linalg.inv(t)
    bd = t @ bd
    # theta feeds nothing and passes through with gain 1 (a[:, 2] = e3 exactly); the loop
    # relies on that structure, so assert it rather than silently drop terms.
    assert abs(ad[0, 2]) < 1e-12 and abs(ad[1, 2]) < 1e-12 and abs(ad[2, 2] - 1.0) < 1e-12
    m = p.motor
    # Locked rotor at a stop: omega = 0, L dI/dt = U - R_a I, exactly discretised.
    lock_a = math.exp(-m.ra_ohm * dt_s / p.inductance_h)
    lock_b = (1.0 - lock_a) / m.ra_ohm
    # Backward-Euler filtered derivative of s/(tau s + 1): stays a true derivative estimate
    # for any tau/dt (tends to the backward difference as tau -> 0), unlike the pole-matched
    # form whose gain collapses to dt/tau of it.
    tau = p.derivative_tau_s
    f_a = tau / (tau + dt_s)
    f_b = 1.0 / (tau + dt_s)
    return (
        p.kp_v_per_rad, p.ki_v_per_rad_s, p.kd_v_s_per_rad, f_a, f_b, p.supply_v, p.travel_rad,
        float(ad[0, 0]), float(ad[0, 1]), float(ad[1, 0]), float(ad[1, 1]),
        float(ad[2, 0]), float(ad[2, 1]),
        float(bd[0, 0]), float(bd[0, 1]), float(bd[1, 0]), float(bd[1, 1]),
        float(bd[2, 0]), float(bd[2, 1]),
        lock_a, lock_b, dt_s,
    )


def _as_vector(value: object, n: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


class ActuatorBank:
    """All surfaces' servo loops, stepped together once per dt.

    State lives in one (7, n) array stepped by a compiled kernel (numba): ~0.5 us a step for
    five surfaces, against ~5 us for a pure-Python scalar loop and ~20 us for numpy ufuncs.
    The readable arrays are views of that state:

    - ``position_rad``: surface deflection delta, clipped to the stops.
    - ``rate_rad_s``: surface rate omega_m / N.
    - ``current_a``: armature current I.
    - ``voltage_v``: armature voltage U held over the step just taken.

    Commands are clipped to the travel, as a servo amplifier's software limit does: it keeps
    the loop from stalling into a stop at full current with the integrator wound up.
    """

    def __init__(
        self,
        params: Sequence[ActuatorParams],
        dt_s: float,
        initial_position_rad: object = None,
        initial_hinge_nm: object = None,
    ) -> None:
        params = list(params)
        if not params:
            raise ValueError("params must hold at least one ActuatorParams")
        for k, p in enumerate(params):
            if not isinstance(p, ActuatorParams):
                raise TypeError(f"params[{k}] must be an ActuatorParams, got {type(p).__name__}")
        require_positive("dt_s", dt_s)
        n = len(params)
        self.params: tuple[ActuatorParams, ...] = tuple(params)
        self.dt_s = float(dt_s)
        self.n = n
        self._coef = [_surface_coefficients(p, self.dt_s) for p in params]

        pos0 = np.zeros(n) if initial_position_rad is None else _as_vector(
            initial_position_rad, n, "initial_position_rad")
        hinge0 = np.zeros(n) if initial_hinge_nm is None else _as_vector(
            initial_hinge_nm, n, "initial_hinge_nm")
        travel = np.array([p.travel_rad for p in params])
        if np.any(np.abs(pos0) > travel):
            raise ValueError("initial_position_rad lies beyond a surface's travel")

        # Equilibrium: omega = 0, I = H/(N C_m), and U = R_a I supplied by the integrator alone
        # (e = 0, derivative 0), so the first step changes nothing.
        i0 = [float(h) / (p.gear_ratio * p.motor.cm_nm_per_a) for h, p in zip(hinge0, params)]
        u0 = [p.motor.ra_ohm * i for i, p in zip(i0, params)]
        z0 = []
        for k, (u, p) in enumerate(zip(u0, params)):
            if abs(u) > p.supply_v:
                raise ValueError(f"initial_hinge_nm[{k}] needs {u:.1f} V, beyond the supply")
            if u != 0.0 and p.ki_v_per_rad_s == 0.0:
                raise ValueError(f"initial_hinge_nm[{k}] needs an integrator to hold: ki is 0")
            z0.append(u / p.ki_v_per_rad_s if u != 0.0 else 0.0)

        # State rows: current I, rate omega_m/N, position, previous position, filtered
        # derivative, integrator, voltage -- one column per surface, updated in place by the
        # compiled kernel (per-call numpy overhead on 5 elements cost more than the physics).
        self._coef_arr = np.array(self._coef, dtype=np.float64)
        self._state = np.zeros((7, n))
        st = self._state
        st[0] = i0
        st[2] = pos0
        st[3] = pos0
        st[5] = z0
        st[6] = u0
        self.current_a = st[0]
        self.rate_rad_s = st[1]
        self.position_rad = st[2]
        self.voltage_v = st[6]

    def step(self, cmd_rad: np.ndarray, hinge_nm: np.ndarray) -> None:
        """Advance every surface by dt with commands (rad) and hinge moments (N m, load +).

        `position_rad`, `rate_rad_s`, `current_a` and `voltage_v` are views of the state that
        this updates in place (read them after the step; copy to keep)."""
        _bank_step(self._coef_arr, self._state, np.asarray(cmd_rad, dtype=np.float64),
                   np.asarray(hinge_nm, dtype=np.float64))


@njit(cache=True, nogil=True)
def _bank_step(coef: np.ndarray, st: np.ndarray, cmd: np.ndarray, hinge: np.ndarray) -> None:
    if cmd.shape[0] != coef.shape[0] or hinge.shape[0] != coef.shape[0]:
        raise ValueError("cmd_rad and hinge_nm must hold one value per surface")
    for k in range(coef.shape[0]):
        c = coef[k]
        kp, ki, kd, f_a, f_b, vmax, trav = c[0], c[1], c[2], c[3], c[4], c[5], c[6]
        a00, a01, a10, a11, a20, a21 = c[7], c[8], c[9], c[10], c[11], c[12]
        b0u, b0h, b1u, b1h, b2u, b2h = c[13], c[14], c[15], c[16], c[17], c[18]
        lock_a, lock_b, dt = c[19], c[20], c[21]
        x = st[2, k]
        r = cmd[k]
        # Commands are clipped to the travel, as a servo amplifier's software limit does.
        if r > trav:
            r = trav
        elif r < -trav:
            r = -trav
        e = r - x
        d = f_a * st[4, k] + f_b * (x - st[3, k])
        u = kp * e + ki * st[5, k] - kd * d
        # Conditional integration: freeze the integrator while saturated unless the error
        # would pull U back inside the supply.
        if u > vmax:
            u = vmax
            if e < 0.0:
                st[5, k] += e * dt
        elif u < -vmax:
            u = -vmax
            if e > 0.0:
                st[5, k] += e * dt
        else:
            st[5, k] += e * dt
        h = hinge[k]
        i = st[0, k]
        w = st[1, k]
        i_new = a00 * i + a01 * w + b0u * u + b0h * h
        w_new = a10 * i + a11 * w + b1u * u + b1h * h
        x_new = x + a20 * i + a21 * w + b2u * u + b2h * h
        # Stops: clamp, kill the speed into the stop; if the surface was already resting on
        # the stop the rotor was locked all step, so the current had no back-EMF.
        if x_new > trav:
            if x == trav:
                i_new = lock_a * i + lock_b * u
            x_new = trav
            if w_new > 0.0:
                w_new = 0.0
        elif x_new < -trav:
            if x == -trav:
                i_new = lock_a * i + lock_b * u
            x_new = -trav
            if w_new < 0.0:
                w_new = 0.0
        st[0, k] = i_new
        st[1, k] = w_new
        st[3, k] = x
        st[2, k] = x_new
        st[4, k] = d
        st[6, k] = u


# ---------------------------------------------------------------------------------------------
# Loading from a mapping (the YAML edge: degrees allowed here only)
# ---------------------------------------------------------------------------------------------

def load_actuator_params(mapping: Mapping[str, object]) -> dict[str, ActuatorParams]:
    """ActuatorParams per surface from an actuators file's data (``ActuatorsFile``: travel in
    degrees, the four PID keys all or none). A surface without PID keys gets the gains
    ``suggest_gains`` sizes for it. Raises ValueError, one line per problem, each naming its
    key path (e.g. ``surfaces.rudder.gear_ratio: must be > 0 (got 0)``).
    """
    try:
        spec = ActuatorsFile.model_validate(mapping)
    except ValidationError as exc:
        problems = problems_from_validation_error(exc, ActuatorsFile)
        raise ValueError("\n".join(str(p) for p in problems)) from None
    out: dict[str, ActuatorParams] = {}
    for name in SURFACES:
        s = getattr(spec.surfaces, name)
        if s.has_gains:
            gains = (s.kp_v_per_rad, s.ki_v_per_rad_s, s.kd_v_s_per_rad, s.derivative_tau_s)
        else:
            from ucav_jsb.design.actuator_design import suggest_gains

            gains = suggest_gains(s.gear_ratio, spec.motor, s.inductance_h,
                                  s.surface_inertia_kgm2)
        kp, ki, kd, tau = gains
        out[name] = ActuatorParams(
            motor=spec.motor, gear_ratio=s.gear_ratio, inductance_h=s.inductance_h,
            surface_inertia_kgm2=s.surface_inertia_kgm2, supply_v=s.supply_v,
            travel_rad=s.travel_deg * DEG, kp_v_per_rad=kp, ki_v_per_rad_s=ki,
            kd_v_s_per_rad=kd, derivative_tau_s=tau,
        )
    return out
