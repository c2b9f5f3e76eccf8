"""Servo actuator loop per control surface: DC torque motor, gear, position PID, stops, and
(truth side, off by default) shaft friction and the rig's load torque motor.

This is the truth side of the paper's rig (section 3.2): a DC torque motor drives the surface
through a gear of ratio N, closed by a position-feedback PID without speed feedback, fed from a
limited supply voltage, with mechanical travel stops. The paper neglects friction; here it is
optional (``coulomb_friction_nm``, ``viscous_friction_nm_s``, both 0 by default).

Motor-side equations (omega_m motor speed, theta_m motor angle, delta = theta_m / N):

    L dI/dt          = U - R_a I - C_e omega_m
    J_eq domega_m/dt = C_m I - b omega_m - T_c - H_f / N      J_eq = J_m + J_surface / N^2
    dtheta_m/dt      = omega_m
    tau_L dH_f/dt    = H - H_f                                (H_f = H when tau_L = 0)

C_e = C_m = 4.6582 in SI (the paper's C_e is 0.4878 V/(r/min), see ``ucav_jsb.config.actuators``):
then the electrical power converted, C_e omega_m I, is the mechanical power C_m I omega_m, and
U I = R_a I^2 + d(L I^2/2)/dt + d(J_eq omega_m^2/2)/dt + (H_f/N) omega_m + b omega_m^2
+ T_c omega_m holds at every instant (tests/test_actuator_energy.py checks it on the bank).

H is the hinge moment on the surface in the load convention: positive H opposes positive
deflection, so holding a steady deflection draws I = H / (N C_m) (friction off). That is the
signal the detector reads. H_f is the torque the servo feels: the paper's rig loaded its servo
with a load torque motor that follows the simulated hinge moment "with a certain dynamic
process", modelled as a first-order lag of time constant tau_L = ``load_motor_lag_s``.

Friction, motor side: viscous b omega_m, and Coulomb T_c, set-valued at rest. While the shaft
turns, T_c = F_c sign(omega_m) opposes it; at rest it sticks, T_c balancing the driving torque
C_m I - H_f/N, as long as that stays within +-F_c (static = kinetic friction, no separate
breakaway level). So a resting shaft never chatters and friction never does positive work.

Discretisation: between controller updates the model is linear in each friction mode, so it is
stepped with the exact zero-order-hold map of [I, omega, delta, H_f] for inputs [U, H, T_c]
held over dt (matrix exponential of the augmented system, computed once per surface). JSBSim's
H is held over the step; the load motor's H_f moves continuously inside it. The controller is
sampled: U is computed from the state at the start of each step and held for the step, as a
digital servo amplifier does. With Coulomb friction the mode can change inside a step (the
shaft comes to rest, or breaks away); the step is then split at that instant, found to
dt/2^24 by bisection over exact maps of dt/2, dt/4, ... (a linear time-invariant system with
held inputs composes those exactly), and each piece is stepped in its own mode: turning
(T_c = F_c sign of the motion), or stuck (omega = 0, the locked-rotor current
L dI/dt = U - R_a I). Only the voltage clip, the stops and the friction modes are nonlinear.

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

Actuator faults (``set_fault`` / ``clear_fault``; the kinds of ``ucav_jsb.faults``). The
potentiometer and the position loop sit on the gear output (the actuator side of the
linkage), as on an electromechanical actuator; ``actuator_position_rad`` is that reading's
truth, ``position_rad`` the surface's deflection JSBSim flies with. They differ only while a
surface floats.

- stuck: a jam at the gear output, downstream of the motor: output and rotor are held (the
  locked-rotor current map), the loop keeps integrating its error until the voltage clips,
  so the current climbs to the loop's limit, supply / R_a. The hinge moment goes into the
  jam, not the motor.
- hardover: a runaway amplifier: full supply voltage one way whatever the loop says (its
  integrator frozen), so the surface runs at the rate the motor allows under its load,
  (U - R_a I)/(C_e N), to the stop and holds there at the stall current.
- floating: the linkage is broken between gear and surface. The motor and gear go on under
  the loop with the motor's own inertia and no load; the surface moves alone,
  J_s d(omega_s)/dt = -H - D omega_s, with JSBSim's hinge moment H (held over the step, as
  the motor's load is) and the aerodynamic hinge damping D (given per step by the caller),
  stepped exactly for held H and D, and stopped by its travel. Holding H over the step
  costs about K dt / 2 of damping, K = dH/d(delta) (an explicit spring): 0.46 N m s/rad for
  an elevator at q-bar 14.7 kPa and 180 m/s, against the aircraft's D = 3.25 N m s/rad
  there (aero/hinge/<s>-damping-ftlbf-s; scripts/derive_aircraft.py states its model).
- oscillatory: Airbus OFC, 'liquid' form: A sin(2 pi f tau) added to the position demand
  inside the servo loop (after the command the record shows), tau from the fault's onset.
- motor: a winding fault scales C_m and C_e (one constant in SI) by the fault's scale: the
  maps are recomputed for it, so the holding current is H / (N C_m scale).

Clearing (an intermittent fault's end) restores the healthy maps and loop; a jam releases
with the integrator as it wound up, a runaway hands back to the loop with the integrator it
froze, and a floating surface re-engages where it is (the gear output takes the surface's
position, and the common rate conserves the angular momentum of motor and surface: a
plastic impact).

No jsbsim here: the co-simulation moves commands and hinge moments in and positions out.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np
import scipy.linalg
from numba import njit
from pydantic import ValidationError

from ucav_jsb.config.actuators import ActuatorParams, ActuatorsFile, MotorConstants
from ucav_jsb.config.problems import problems_from_validation_error
from ucav_jsb.faults import FAULT_CODE
from ucav_jsb.fields import require_positive
from ucav_jsb.units import DEG

from .packed import pack, unpack, view1, view2, view3, view4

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
    """Continuous A, B of x = [I, omega_m, theta_m], u = [U, H] (motor side): the turning
    motor with viscous friction and an ideal load (the linear-analysis model)."""
    m = p.motor
    L, J, N = p.inductance_h, p.equivalent_inertia_kgm2, p.gear_ratio
    a = np.array(
        [
            [-m.ra_ohm / L, -m.ce_v_s_per_rad / L, 0.0],
            [m.cm_nm_per_a / J, -p.viscous_friction_nm_s / J, 0.0],
            [0.0, 1.0, 0.0],
        ]
    )
    b = np.array([[1.0 / L, 0.0], [0.0, -1.0 / (N * J)], [0.0, 0.0]])
    return a, b


def _plant_matrices(p: ActuatorParams) -> tuple[np.ndarray, np.ndarray]:
    """Continuous A (4x4), B (4x3) of x = [I, omega_m, theta_m, H_f], u = [U, H, T_c], motor
    side, T_c the Coulomb torque opposing the motion. With no load lag H_f is H itself: the
    motor then feels the input H, and H_f's row only copies it (see _zoh)."""
    a_m, b_m = _motor_matrices(p)
    J, N, tau_l = p.equivalent_inertia_kgm2, p.gear_ratio, p.load_motor_lag_s
    a = np.zeros((4, 4))
    b = np.zeros((4, 3))
    a[:3, :3] = a_m
    b[:3, 0] = b_m[:, 0]
    b[1, 2] = -1.0 / J
    if tau_l > 0.0:
        a[1, 3] = -1.0 / (N * J)
        a[3, 3] = -1.0 / tau_l
        b[3, 1] = 1.0 / tau_l
    else:
        b[:3, 1] = b_m[:, 1]
    return a, b


Rhs = Callable[[float, np.ndarray, float, float], np.ndarray]


def continuous_rhs(params: ActuatorParams) -> Rhs:
    """f(t, x, U, H) -> dx/dt for x = [I (A), omega_m (rad/s), theta_m (rad)], motor side, and
    a fourth state H_f (N m, the felt hinge moment) when ``load_motor_lag_s`` > 0.

    Written out from the equations rather than from the matrices the bank discretises, so a
    solve_ivp run on it checks the discretisation independently. Viscous friction included;
    no Coulomb friction (set-valued at rest: checked against closed forms instead), no stops,
    no voltage clip.
    """
    m = params.motor
    ra, ce, cm = m.ra_ohm, m.ce_v_s_per_rad, m.cm_nm_per_a
    L, J, N = params.inductance_h, params.equivalent_inertia_kgm2, params.gear_ratio
    b, tau_l = params.viscous_friction_nm_s, params.load_motor_lag_s

    def rhs(t: float, x: np.ndarray, u_v: float, h_nm: float) -> np.ndarray:
        i_a, omega = x[0], x[1]
        felt = x[3] if tau_l > 0.0 else h_nm
        dx = [(u_v - ra * i_a - ce * omega) / L, (cm * i_a - b * omega - felt / N) / J, omega]
        if tau_l > 0.0:
            dx.append((h_nm - felt) / tau_l)
        return np.array(dx)

    return rhs


# ---------------------------------------------------------------------------------------------
# The bank: all surfaces, stepped in lockstep
# ---------------------------------------------------------------------------------------------

# A step that changes friction mode is split at the change, located to dt / 2**_SPLIT_BITS by
# bisection over exact maps of dt * 2**(b - _SPLIT_BITS), b = 0.._SPLIT_BITS: 60 ps at 1 ms,
# far below anything the 1 ms loop resolves, for 25 small maps per surface.
_SPLIT_BITS = 24

# Control and scalar physics constants per surface, columns of the coefficient array.
_C_KP, _C_KI, _C_KD, _C_FA, _C_FB, _C_VMAX, _C_TRAV, _C_DT, _C_N, _C_CM, _C_FC = range(11)
_N_CTRL = 11

# Fault codes the kernel branches on (loss and motor step as healthy: loss acts in JSBSim,
# a motor fault through recomputed maps) and the fault table's columns.
_STUCK = float(FAULT_CODE["stuck"])
_HARDOVER = float(FAULT_CODE["hardover"])
_FLOATING = float(FAULT_CODE["floating"])
_OSCILLATORY = float(FAULT_CODE["oscillatory"])
_F_CODE, _F_A, _F_B = range(3)  # code; stuck: -; hardover: direction; floating: J_s;
# oscillatory: amplitude rad, angular frequency rad/s
_N_FAULT = 3
# State rows: I, omega/N, gear-output position, its previous value, filtered derivative,
# integrator, voltage, felt hinge moment, surface position, surface rate, fault steps.
_N_STATE = 11
# the state rows the lockstep reads after a step
ROW_CURRENT, ROW_ACTUATOR_POSITION, ROW_POSITION = 0, 2, 8
# The bank's buffer's slots (ucav_jsb.sim.packed), in the order __init__ packs them.
B_CTRL, B_PHI, B_GAM, B_LOCK, B_STATE, B_WORK, B_FAULT, B_DAMPING = range(8)
_N_SLOTS = 8


def _augmented(p: ActuatorParams) -> np.ndarray:
    """[[A, B], [0, 0]] of the plant, whose exponential over t is the ZOH map [[Phi, Gamma],
    [0, I]] over t for held [U, H, T_c]."""
    a_c, b_c = _plant_matrices(p)
    aug = np.zeros((7, 7))
    aug[:4, :4] = a_c
    aug[:4, 4:] = b_c
    return aug


def _zoh_maps(
    p: ActuatorParams, zoh: np.ndarray, t_s: float
) -> tuple[np.ndarray, np.ndarray, float, float]:
    """The ZOH map `zoh` (augmented, over t_s) in surface coordinates [I, omega_m/N,
    theta_m/N, H_f], and the locked-rotor current map (omega = 0: L dI/dt = U - R_a I)."""
    ad, bd = zoh[:4, :4].copy(), zoh[:4, 4:].copy()
    if p.load_motor_lag_s == 0.0:
        ad[3, :] = 0.0
        bd[3, :] = (0.0, 1.0, 0.0)
    # Surface coordinates: the hot loop then never divides by N.
    t = np.diag([1.0, 1.0 / p.gear_ratio, 1.0 / p.gear_ratio, 1.0])
    ad = t @ ad @ np.linalg.inv(t)
    bd = t @ bd
    # theta feeds nothing and passes through with gain 1; the stop and stuck logic rely on
    # that structure, so assert it rather than silently drop terms.
    assert np.all(np.abs(ad[[0, 1, 3], 2]) < 1e-12) and abs(ad[2, 2] - 1.0) < 1e-12
    r, L = p.motor.ra_ohm, p.inductance_h
    lock_a = math.exp(-r * t_s / L)
    return ad, bd, lock_a, (1.0 - lock_a) / r


def _surface_coefficients(
    p: ActuatorParams, dt_s: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For one surface: control constants, and per split level b the ZOH maps (phi, gamma)
    and the locked-rotor current map over dt * 2**(b - _SPLIT_BITS); level _SPLIT_BITS is the
    whole step. Levels below it are only used with Coulomb friction, so only then computed."""
    m = p.motor
    # Backward-Euler filtered derivative of s/(tau s + 1): stays a true derivative estimate
    # for any tau/dt (tends to the backward difference as tau -> 0), unlike the pole-matched
    # form whose gain collapses to dt/tau of it.
    tau = p.derivative_tau_s
    ctrl = np.array([
        p.kp_v_per_rad, p.ki_v_per_rad_s, p.kd_v_s_per_rad, tau / (tau + dt_s),
        1.0 / (tau + dt_s), p.supply_v, p.travel_rad, dt_s, p.gear_ratio, m.cm_nm_per_a,
        p.coulomb_friction_nm,
    ])
    levels = _SPLIT_BITS + 1
    phi = np.zeros((levels, 4, 4))
    gam = np.zeros((levels, 4, 3))
    lock = np.zeros((levels, 2))
    aug = _augmented(p)
    top = _SPLIT_BITS
    phi[top], gam[top], lock[top, 0], lock[top, 1] = _zoh_maps(
        p, scipy.linalg.expm(aug * dt_s), dt_s)
    if p.coulomb_friction_nm > 0.0:
        for b in range(_SPLIT_BITS):
            t_b = dt_s * 2.0 ** (b - _SPLIT_BITS)
            phi[b], gam[b], lock[b, 0], lock[b, 1] = _zoh_maps(p, _short_expm(aug * t_b), t_b)
    return ctrl, phi, gam, lock


def _short_expm(m: np.ndarray) -> np.ndarray:
    """exp(m) by its Taylor series, for the split levels' short intervals: 24 scipy expm
    calls cost ~0.2 s per surface, and squaring up from the shortest map would compound its
    rounding 2^24-fold. Past ||m|| = 1 the series is not the right tool; the caller only
    gives shorter ones (a 1 ms step is ~1 in this norm, the split levels at most half)."""
    norm = float(np.max(np.sum(np.abs(m), axis=0)))
    if norm > 1.0:
        return scipy.linalg.expm(m)
    out = np.eye(m.shape[0])
    term = np.eye(m.shape[0])
    for k in range(1, 30):
        term = term @ m / k
        out += term
        if norm**k / math.factorial(k) < 1e-18:
            break
    return out


def _as_vector(value: object, n: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    return arr


def _read_only(view: np.ndarray) -> np.ndarray:
    view.flags.writeable = False
    return view


class ActuatorBank:
    """All surfaces' servo loops, stepped together once per dt.

    State lives in one (8, n) array stepped by a compiled kernel (numba): ~0.5 us a step for
    five surfaces, against ~5 us for a pure-Python scalar loop and ~20 us for numpy ufuncs.
    The readable arrays are read-only views of that state, at the end of the step just taken:

    - ``position_rad``: surface deflection delta, clipped to the stops.
    - ``rate_rad_s``: surface rate omega_m / N.
    - ``current_a``: armature current I.
    - ``voltage_v``: armature voltage U held over the step just taken.
    - ``felt_hinge_nm``: the hinge moment the servo feels through the load motor, H_f (= the
      last H given when ``load_motor_lag_s`` is 0).
    - ``actuator_position_rad``: the gear output's position, what the potentiometer reads and
      the loop closes on; equal to ``position_rad`` unless the surface floats.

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
        coefs = [_surface_coefficients(p, self.dt_s) for p in params]
        self._ctrl = np.array([c[0] for c in coefs])
        self._phi = np.array([c[1] for c in coefs])
        self._gam = np.array([c[2] for c in coefs])
        self._lock = np.array([c[3] for c in coefs])
        self._work = np.zeros((4, 4))

        pos0 = np.zeros(n) if initial_position_rad is None else _as_vector(
            initial_position_rad, n, "initial_position_rad")
        hinge0 = np.zeros(n) if initial_hinge_nm is None else _as_vector(
            initial_hinge_nm, n, "initial_hinge_nm")
        travel = np.array([p.travel_rad for p in params])
        if np.any(np.abs(pos0) > travel):
            raise ValueError("initial_position_rad lies beyond a surface's travel")

        # Equilibrium: omega = 0, I = H/(N C_m), and U = R_a I supplied by the integrator alone
        # (e = 0, derivative 0), so the first step changes nothing (a resting shaft with no net
        # torque sticks, whatever its Coulomb friction).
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
        # derivative, integrator, voltage, felt hinge moment -- one column per surface, updated
        # in place by the compiled kernel (per-call numpy overhead on 5 elements cost more than
        # the physics).
        self._state = np.zeros((_N_STATE, n))
        st = self._state
        st[0] = i0
        st[2] = pos0
        st[3] = pos0
        st[5] = z0
        st[6] = u0
        st[7] = hinge0
        st[8] = pos0
        # every array the kernel reads or writes in one buffer (ucav_jsb.sim.packed): the
        # lockstep's step kernel takes it as one argument; the attributes are views of it
        buf, _ = pack([self._ctrl, self._phi, self._gam, self._lock, self._state, self._work,
                       np.zeros((n, _N_FAULT)), np.zeros(n)])
        self.move_to(buf)
        self._healthy = (self._ctrl.copy(), self._phi.copy(), self._gam.copy(),
                         self._lock.copy())
        self._no_damping = np.zeros(n)

    def move_to(self, buf: np.ndarray) -> None:
        """Keep the bank's arrays in ``buf`` from now on: a copy of its packed buffer (the
        lockstep moves it into the one buffer its step kernel takes)."""
        self._buf = buf
        (self._ctrl, self._phi, self._gam, self._lock, self._state, self._work, self._fault,
         self._damping) = unpack(buf, _N_SLOTS)
        st = self._state
        self.current_a = _read_only(st[ROW_CURRENT])
        self.rate_rad_s = _read_only(st[1])
        self.position_rad = _read_only(st[ROW_POSITION])
        self.actuator_position_rad = _read_only(st[ROW_ACTUATOR_POSITION])
        self.voltage_v = _read_only(st[6])
        self.felt_hinge_nm = _read_only(st[7])

    # -- faults ------------------------------------------------------------------------------

    def fault_code(self, k: int) -> int:
        """The actuator fault in force on surface k (``FAULT_CODE``; 0 healthy)."""
        return int(self._fault[k, _F_CODE])

    def set_fault(self, k: int, kind: str, *, position_rad: float | None = None,
                  direction: float = 1.0, amplitude_rad: float = 0.0,
                  frequency_hz: float = 0.0, torque_constant_scale: float = 1.0) -> None:
        """Put an actuator fault on surface k from the next step on (see the module
        docstring), replacing any it had. ``loss`` is not one (it acts in JSBSim)."""
        if kind not in FAULT_CODE or kind in ("none", "loss"):
            raise ValueError(f"{kind!r} is not an actuator fault")
        self.clear_fault(k)
        p = self.params[k]
        st = self._state
        if kind == "stuck":
            jam = float(st[2, k] if position_rad is None else position_rad)
            if abs(jam) > p.travel_rad:
                raise ValueError(f"jam position {jam} rad lies beyond the travel")
            st[2, k] = st[8, k] = jam
            st[1, k] = st[9, k] = 0.0
        elif kind == "hardover":
            if direction not in (1.0, -1.0):
                raise ValueError(f"direction must be +1 or -1, got {direction}")
            self._fault[k, _F_A] = direction
        elif kind == "floating":
            if p.surface_inertia_kgm2 <= 0.0:
                raise ValueError("a floating surface needs its inertia (surface_inertia_kgm2 "
                                 "> 0)")
            self._fault[k, _F_A] = p.surface_inertia_kgm2
            self._use_params(k, p.replaced(surface_inertia_kgm2=0.0))
            st[8, k], st[9, k] = st[2, k], st[1, k]
        elif kind == "oscillatory":
            self._fault[k, _F_A] = amplitude_rad
            self._fault[k, _F_B] = 2.0 * math.pi * frequency_hz
            st[10, k] = 0.0
        elif kind == "motor":
            m = p.motor
            self._use_params(k, p.replaced(motor=m.model_copy(update={
                "cm_nm_per_a": m.cm_nm_per_a * torque_constant_scale,
                "ce_v_s_per_rad": m.ce_v_s_per_rad * torque_constant_scale})))
        self._fault[k, _F_CODE] = FAULT_CODE[kind]

    def clear_fault(self, k: int) -> None:
        """The actuator fault on surface k ends (an intermittent fault); see the module
        docstring for what clearing means per kind."""
        code = self._fault[k, _F_CODE]
        if code == 0.0:
            return
        st = self._state
        if code == _FLOATING:
            # re-engagement: one rate for gear and surface, angular momentum conserved
            p = self.params[k]
            jm = p.motor.jm_kgm2 * p.gear_ratio**2  # motor inertia seen at the surface
            js = p.surface_inertia_kgm2
            st[1, k] = (jm * st[1, k] + js * st[9, k]) / (jm + js)
            st[2, k] = st[3, k] = st[8, k]
            st[9, k] = st[1, k]
        ctrl, phi, gam, lock = self._healthy
        self._ctrl[k], self._phi[k], self._gam[k], self._lock[k] = \
            ctrl[k], phi[k], gam[k], lock[k]
        self._fault[k] = 0.0

    def _use_params(self, k: int, p: ActuatorParams) -> None:
        c = _surface_coefficients(p, self.dt_s)
        self._ctrl[k], self._phi[k], self._gam[k], self._lock[k] = c

    def step(self, cmd_rad: np.ndarray, hinge_nm: np.ndarray,
             hinge_damping_nm_s: np.ndarray | None = None) -> None:
        """Advance every surface by dt with commands (rad) and hinge moments (N m, load +);
        ``hinge_damping_nm_s`` (N m s/rad) acts on floating surfaces only.

        The views (`position_rad`, `rate_rad_s`, `current_a`, `voltage_v`, `felt_hinge_nm`)
        are updated in place (read them after the step; copy to keep)."""
        damping = self._no_damping if hinge_damping_nm_s is None else np.asarray(
            hinge_damping_nm_s, dtype=np.float64)
        _bank_step(self._ctrl, self._phi, self._gam, self._lock, self._state, self._work,
                   np.asarray(cmd_rad, dtype=np.float64), np.asarray(hinge_nm, dtype=np.float64),
                   self._fault, damping)


# The bank's buffer's slots, in the order __init__ packs them.


@njit(cache=True, nogil=True, inline="always")
def bank_step_packed(bank_buf: np.ndarray, cmd: np.ndarray, hinge: np.ndarray) -> None:
    """``ActuatorBank.step`` on the bank's packed buffer (its damping slot holds the hinge
    damping of floating surfaces), for a kernel that steps the bank itself."""
    _bank_step(view2(bank_buf, B_CTRL), view4(bank_buf, B_PHI), view4(bank_buf, B_GAM),
               view3(bank_buf, B_LOCK), view2(bank_buf, B_STATE), view2(bank_buf, B_WORK),
               cmd, hinge, view2(bank_buf, B_FAULT), view1(bank_buf, B_DAMPING))


# --- the compiled kernel ------------------------------------------------------------------------
# x is a 4-vector [I, omega_m/N, delta, H_f]; one surface's maps phi (levels, 4, 4),
# gam (levels, 4, 3), lock (levels, 2); level b spans 2**b ticks of dt / 2**_SPLIT_BITS.

@njit(cache=True, nogil=True)
def _turning(phi: np.ndarray, gam: np.ndarray, b: int, x: np.ndarray, u: float, h: float,
             tc: float, out: np.ndarray) -> None:
    for r in range(4):
        acc = gam[b, r, 0] * u + gam[b, r, 1] * h + gam[b, r, 2] * tc
        for c in range(4):
            acc += phi[b, r, c] * x[c]
        out[r] = acc


@njit(cache=True, nogil=True)
def _stuck(phi: np.ndarray, gam: np.ndarray, lock: np.ndarray, b: int, x: np.ndarray,
           u: float, h: float, out: np.ndarray) -> None:
    # The rotor is held (by friction or a stop): no back-EMF, the load motor still moves.
    out[0] = lock[b, 0] * x[0] + lock[b, 1] * u
    out[1] = 0.0
    out[2] = x[2]
    out[3] = phi[b, 3, 3] * x[3] + gam[b, 3, 1] * h


@njit(cache=True, nogil=True)
def _advance(phi: np.ndarray, gam: np.ndarray, lock: np.ndarray, mode: float, ticks: int,
             x: np.ndarray, u: float, h: float, fc: float, tmp: np.ndarray) -> None:
    """x advanced in place by `ticks` in one friction mode (0 stuck, +-1 turning that way)."""
    for b in range(_SPLIT_BITS + 1):
        if ticks & (1 << b):
            if mode == 0.0:
                _stuck(phi, gam, lock, b, x, u, h, tmp)
            else:
                _turning(phi, gam, b, x, u, h, fc * mode, tmp)
            x[:] = tmp


@njit(cache=True, nogil=True)
def _holds(mode: float, x: np.ndarray, cm: float, n_gear: float, fc: float) -> bool:
    """Whether the mode is still the right one at state x."""
    if mode == 0.0:
        return abs(cm * x[0] - x[3] / n_gear) <= fc
    return mode * x[1] > 0.0


@njit(cache=True, nogil=True)
def _mode_at_rest(x: np.ndarray, cm: float, n_gear: float, fc: float) -> float:
    net = cm * x[0] - x[3] / n_gear  # motor-side driving torque; viscous is 0 at rest
    if abs(net) <= fc:
        return 0.0
    return 1.0 if net > 0.0 else -1.0


@njit(cache=True, nogil=True)
def _coulomb_step(phi: np.ndarray, gam: np.ndarray, lock: np.ndarray, x: np.ndarray,
                  u: float, h: float, cm: float, n_gear: float, fc: float,
                  trial: np.ndarray, tmp: np.ndarray) -> None:
    """x advanced in place by one step dt with Coulomb friction, split where the mode changes.

    Within a mode the system is linear with held inputs. If the mode no longer holds at the
    end of what is left of the step, bisection finds the last tick where it still does; the
    state there starts the next mode (speed set to exactly 0 when the shaft came to rest: it
    is then within one tick's acceleration of 0, ~1e-6 rad/s, a kinetic energy ~1e-15 J)."""
    if x[1] == 0.0:
        mode = _mode_at_rest(x, cm, n_gear, fc)
    else:
        mode = 1.0 if x[1] > 0.0 else -1.0
    left = 1 << _SPLIT_BITS
    # Each change is a rest or a breakaway, so two a step are already rare; the bound only
    # guards the loop. Past it the shaft is held for the rest of the step, which cannot
    # create energy.
    for _ in range(8):
        trial[:] = x
        _advance(phi, gam, lock, mode, left, trial, u, h, fc, tmp)
        if _holds(mode, trial, cm, n_gear, fc):
            x[:] = trial
            return
        done = 0
        for b in range(_SPLIT_BITS, -1, -1):
            if done + (1 << b) < left:
                trial[:] = x
                _advance(phi, gam, lock, mode, 1 << b, trial, u, h, fc, tmp)
                if _holds(mode, trial, cm, n_gear, fc):
                    x[:] = trial
                    done += 1 << b
        left -= done
        if mode != 0.0:
            x[1] = 0.0
            mode = _mode_at_rest(x, cm, n_gear, fc)
        else:
            # Breaking away: the driving torque has just exceeded F_c, in its own direction.
            trial[:] = x
            _advance(phi, gam, lock, 0.0, 1, trial, u, h, fc, tmp)
            mode = 1.0 if cm * trial[0] - trial[3] / n_gear > 0.0 else -1.0
    _advance(phi, gam, lock, 0.0, left, x, u, h, fc, tmp)
    x[1] = 0.0


@njit(cache=True, nogil=True)
def _bank_step(ctrl: np.ndarray, phi: np.ndarray, gam: np.ndarray, lock: np.ndarray,
               st: np.ndarray, work: np.ndarray, cmd: np.ndarray, hinge: np.ndarray,
               fault: np.ndarray, damping: np.ndarray) -> None:
    if cmd.shape[0] != ctrl.shape[0] or hinge.shape[0] != ctrl.shape[0] \
            or damping.shape[0] != ctrl.shape[0]:
        raise ValueError("cmd_rad, hinge_nm and the damping must hold one value per surface")
    full = _SPLIT_BITS
    x_new, trial, tmp, x0 = work[0], work[1], work[2], work[3]
    for k in range(ctrl.shape[0]):
        c = ctrl[k]
        kp, ki, kd, f_a, f_b = c[_C_KP], c[_C_KI], c[_C_KD], c[_C_FA], c[_C_FB]
        vmax, trav, dt, fc = c[_C_VMAX], c[_C_TRAV], c[_C_DT], c[_C_FC]
        code = fault[k, _F_CODE]
        x = st[2, k]
        r = cmd[k]
        if code == _OSCILLATORY:
            # tau counted in whole steps: no drift of the phase over a long run
            r += fault[k, _F_A] * math.sin(fault[k, _F_B] * st[10, k] * dt)
            st[10, k] += 1.0
        # Commands are clipped to the travel, as a servo amplifier's software limit does.
        if r > trav:
            r = trav
        elif r < -trav:
            r = -trav
        e = r - x
        d = f_a * st[4, k] + f_b * (x - st[3, k])
        u = kp * e + ki * st[5, k] - kd * d
        if code == _HARDOVER:
            u = fault[k, _F_A] * vmax  # the runaway: the loop's output is ignored
        # Conditional integration: freeze the integrator while saturated unless the error
        # would pull U back inside the supply.
        elif u > vmax:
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
        h_surface = h
        if code == _FLOATING:
            h = 0.0  # the gear train carries no load
        x0[0], x0[1], x0[2], x0[3] = st[0, k], st[1, k], x, st[7, k]
        if code == _STUCK:
            _stuck(phi[k], gam[k], lock[k], full, x0, u, h, x_new)
        elif fc > 0.0:
            x_new[:] = x0
            _coulomb_step(phi[k], gam[k], lock[k], x_new, u, h, c[_C_CM], c[_C_N], fc,
                          trial, tmp)
        else:
            _turning(phi[k], gam[k], full, x0, u, h, 0.0, x_new)
        # Stops: clamp, kill the speed into the stop; if the surface was already resting on
        # the stop the rotor was locked all step, so the current had no back-EMF.
        if x_new[2] > trav:
            if x == trav:
                _stuck(phi[k], gam[k], lock[k], full, x0, u, h, tmp)
                x_new[0] = tmp[0]
            x_new[2] = trav
            if x_new[1] > 0.0:
                x_new[1] = 0.0
        elif x_new[2] < -trav:
            if x == -trav:
                _stuck(phi[k], gam[k], lock[k], full, x0, u, h, tmp)
                x_new[0] = tmp[0]
            x_new[2] = -trav
            if x_new[1] < 0.0:
                x_new[1] = 0.0
        st[0, k] = x_new[0]
        st[1, k] = x_new[1]
        st[3, k] = x
        st[2, k] = x_new[2]
        st[4, k] = d
        st[6, k] = u
        st[7, k] = x_new[3]
        if code == _FLOATING:
            _float_surface(st, k, fault[k, _F_A], damping[k], h_surface, dt, trav)
        else:
            st[8, k] = x_new[2]
            st[9, k] = x_new[1]


@njit(cache=True, nogil=True)
def _float_surface(st: np.ndarray, k: int, j_s: float, d_s: float, h: float, dt: float,
                   trav: float) -> None:
    """The disconnected surface over one step: J_s dw/dt = -H - D w with H and D held, solved
    exactly; the travel stops it."""
    w0, x0 = st[9, k], st[8, k]
    a = d_s / j_s
    if a * dt > 1e-12:
        ea = math.exp(-a * dt)
        w_inf = -h / d_s  # the rate at which damping would balance the held hinge moment
        w1 = w_inf + (w0 - w_inf) * ea
        x1 = x0 + w_inf * dt + (w0 - w_inf) * (1.0 - ea) / a
    else:
        w1 = w0 - h * dt / j_s
        x1 = x0 + w0 * dt - 0.5 * h * dt * dt / j_s
    if x1 > trav:
        x1 = trav
        if w1 > 0.0:
            w1 = 0.0
    elif x1 < -trav:
        x1 = -trav
        if w1 < 0.0:
            w1 = 0.0
    st[8, k] = x1
    st[9, k] = w1


# ---------------------------------------------------------------------------------------------
# Loading from a mapping (the YAML edge: degrees allowed here only)
# ---------------------------------------------------------------------------------------------

def load_actuator_params(mapping: Mapping[str, object], manifest: Any = None
                         ) -> dict[str, ActuatorParams]:
    """ActuatorParams per surface from an actuators file's data (``ActuatorsFile``: travel in
    degrees, the four PID keys all or none). A surface without PID keys gets the gains
    ``suggest_gains`` sizes for it. Raises ValueError, one line per problem, each naming its
    key path (e.g. ``surfaces.rudder.gear_ratio: must be > 0 (got 0)``).

    With the aircraft's ``manifest`` (``ucav_jsb.aircraft.Manifest``) every surface it declares
    must have an entry and no other, and the result is in its order; without, the file's own
    surfaces in the file's order.
    """
    try:
        spec = ActuatorsFile.model_validate(mapping, context={"manifest": manifest})
    except ValidationError as exc:
        problems = problems_from_validation_error(exc, ActuatorsFile)
        raise ValueError("\n".join(str(p) for p in problems)) from None
    out: dict[str, ActuatorParams] = {}
    for name in (manifest.surfaces if manifest is not None else spec.surfaces):
        s = spec.surfaces[name]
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
