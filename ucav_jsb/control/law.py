"""A generic flight-control law for an aircraft that carries none (``control.law: generic``):
attitude hold (pitch, bank, heading through bank, sideslip and yaw-rate damping) and speed
hold, gain-scheduled on q-bar, its moment demands allocated over the surfaces.

The gains come from ``ucav_jsb.design.flight_law`` (the aircraft's own trim and linearisation,
an LQR per axis); this module only flies them, from the sensors' samples, on the flight
computer's side of the wall (no jsbsim, no simulation or configuration import).

Per sample, with the flight state measured (altitude h, airspeed V, alpha, beta, bank phi,
pitch theta, heading psi, rates p, q, r) and the onboard q-bar (ISA at h and V):

- each scheduled quantity (trim alpha, throttle and surfaces; the gains) is interpolated
  linearly in q-bar between the design points, held at the ends;
- longitudinal state ``x_lon = [V - V_cmd, alpha - alpha_trim, q, theta - theta_cmd,
  int(theta - theta_cmd), int(V - V_cmd)]``, demands ``[dM, dthrottle] = -K_lon x_lon``;
- bank command ``phi_cmd = roll_cmd + hold * clip(K_psi wrap(psi_cmd - psi), +-MAX_HEADING_BANK)``
  (clipped at +-MAX_BANK), lateral state ``x_lat = [beta, p, r - r_turn, phi - phi_cmd,
  int(phi - phi_cmd)]`` with ``r_turn = g sin(phi) cos(theta) / V`` the yaw rate of a
  coordinated turn, demands ``[dL, dN] = -K_lat x_lat``;
- the moment demand ``v = B u_trim + [dL, dM, dN]`` is allocated by ``WlsAllocator``
  (B the onboard control effectiveness at the measured condition, rebuilt at
  B_SCHEDULE_HZ), preferring the trim surfaces, within each surface's travel and what its
  servo reaches in one sample; unsaturated, the command is ``u_trim + P dv`` with P the
  allocator's weighted pseudo-inverse, which is the input the design used;
- the throttle is ``throttle_trim + dthrottle``, within 0..1.

Each integrator is held within the range over which its own gain alone spans its input's
design range (anti-windup). Between samples the command is held.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ucav_jsb.detector.isa import G0, GAMMA, R_AIR, isa_density, isa_temperature_pressure

from .allocation import WlsAllocator, step_box

# the longitudinal and lateral state vectors' entries
LON_V, LON_ALPHA, LON_Q, LON_THETA, LON_INT_THETA, LON_INT_V = range(6)
N_LON = 6
LAT_BETA, LAT_P, LAT_R, LAT_PHI, LAT_INT_PHI = range(5)
N_LAT = 5
# the axes of B and of the moment demand
ROLL, PITCH, YAW = range(3)
# How often B follows the flight condition (as the flight computer's allocator).
B_SCHEDULE_HZ = 20.0
# The allocator's secondary weight: the demand first, the trim surfaces the tie-break.
EPSILON = 1e-6
# Bank limits of the heading hold and of the bank command as a whole [rad].
MAX_HEADING_BANK_RAD = math.radians(30.0)
MAX_BANK_RAD = math.radians(60.0)


@dataclass(frozen=True)
class LawPoint:
    """One design point of the schedule: the trim and the gains at it (SI, rad)."""

    qbar_pa: float
    airspeed_mps: float
    alpha_rad: float
    theta_rad: float
    throttle: float
    surfaces_rad: np.ndarray  # (n,) the trim deflections, manifest order
    k_lon: np.ndarray  # (2, N_LON): rows pitch moment [N m], throttle [-]
    k_lat: np.ndarray  # (2, N_LAT): rows roll, yaw moment [N m]
    heading_gain: float  # bank per heading error [rad/rad]
    poles_lon: np.ndarray  # the closed loop's poles the design gives [1/s]
    poles_lat: np.ndarray
    # each input's design range (the LQR's input scale): the anti-windup's and the notes'
    input_range: np.ndarray  # (4,): pitch moment, throttle, roll moment, yaw moment


@dataclass(frozen=True)
class LawSchedule:
    """The design points in increasing q-bar, and the allocator's axis weights (1/(N m))."""

    points: tuple[LawPoint, ...]
    axis_weights: np.ndarray
    surfaces: tuple[str, ...]

    def table(self) -> np.ndarray:
        """Every scheduled quantity of each point in one row (TABLE_FIELDS, flattened), for
        one interpolation per sample."""
        return np.array([np.concatenate([np.ravel(getattr(p, f)) for f in TABLE_FIELDS])
                         for p in self.points])


# The scheduled quantities, in the order of LawSchedule.table's rows, and where each block
# of a row starts (each after the previous one's end; the trim surfaces last, n of them).
TABLE_FIELDS = ("alpha_rad", "throttle", "heading_gain", "input_range", "k_lon", "k_lat",
                "surfaces_rad")
N_RANGES = 4  # LawPoint.input_range: pitch moment, throttle, roll moment, yaw moment
O_ALPHA = 0
O_THROTTLE = O_ALPHA + 1
O_HEADING = O_THROTTLE + 1
O_RANGE = O_HEADING + 1
O_K_LON = O_RANGE + N_RANGES
O_K_LAT = O_K_LON + 2 * N_LON
O_SURFACES = O_K_LAT + 2 * N_LAT
# input_range's entries
R_PITCH, R_THROTTLE, R_ROLL, R_YAW = range(N_RANGES)


class GenericLaw:
    """The generic law in flight (see the module docstring).

    Parameters
    ----------
    schedule:
        The gains and trims (``ucav_jsb.design.flight_law.design_schedule``).
    effectiveness:
        The onboard control effectiveness (``ControlEffectiveness``), same surfaces.
    travel_lo_rad, travel_hi_rad, rate_rad_s:
        Each surface's travel and its servo's no-load rate (design values).
    sample_period_s:
        The period of the samples the law is run on: its integration step.
    """

    def __init__(self, schedule: LawSchedule, effectiveness, travel_lo_rad, travel_hi_rad,
                 rate_rad_s, sample_period_s: float):
        self.schedule = schedule
        self.effectiveness = effectiveness
        n = len(schedule.surfaces)
        self.travel_lo = np.asarray(travel_lo_rad, dtype=float).copy()
        self.travel_hi = np.asarray(travel_hi_rad, dtype=float).copy()
        self.max_step = np.asarray(rate_rad_s, dtype=float) * float(sample_period_s)
        self.dt_s = float(sample_period_s)
        self._alloc = WlsAllocator(n, 3, schedule.axis_weights, 1.0, EPSILON)
        p0 = self._point_at_start()
        self.command_rad = p0.surfaces_rad.copy()
        self._alloc.reset(self.command_rad)
        self.throttle = float(p0.throttle)
        self._lo, self._hi = np.empty(n), np.empty(n)
        self._b = np.zeros((3, n))
        self._v = np.zeros(3)
        self._x_lon = np.zeros(N_LON)
        self._x_lat = np.zeros(N_LAT)
        self._last_b_t = -math.inf
        self.moment_demand_nm = np.zeros(3)  # the last [dL, dM, dN]
        self._table = schedule.table()
        self._knots = np.array([p.qbar_pa for p in schedule.points])
        self._row = self._table[0].copy()
        self._u_trim = self._row[O_SURFACES:]  # a view: the row's trim surfaces
        self._setpoint = np.zeros(5)

    def _point_at_start(self) -> LawPoint:
        pts = self.schedule.points
        return pts[len(pts) // 2]

    def reset_to_trim(self, surfaces_rad: np.ndarray, throttle: float) -> None:
        """Start from the flight's own trim (the command the servos already hold)."""
        self.command_rad[:] = surfaces_rad
        self._alloc.reset(self.command_rad)
        self.throttle = float(throttle)
        self._x_lon[:] = 0.0
        self._x_lat[:] = 0.0

    def update(self, time_s: float, flight_state: np.ndarray, setpoint: np.ndarray
               ) -> np.ndarray:
        """One sample: the measured flight state (FLIGHT_STATE order) and the setpoints
        ``[pitch_rad, roll_rad, heading_rad, airspeed_mps, heading_hold]``. Returns the
        surface command (the law's own array; ``self.throttle`` the throttle)."""
        h = float(flight_state[0])
        v = max(float(flight_state[1]), 1.0)
        qbar = 0.5 * isa_density(h) * v * v
        if time_s - self._last_b_t >= 1.0 / B_SCHEDULE_HZ - 1e-9:
            t_k, _ = isa_temperature_pressure(h)
            self.effectiveness.at(qbar, v / math.sqrt(GAMMA * R_AIR * t_k),
                                  float(flight_state[2]), float(flight_state[3]),
                                  self.command_rad, out=self._b)
            self._last_b_t = time_s
        self._setpoint[:] = setpoint
        self.throttle = law_step(flight_state, self._setpoint, qbar, self.dt_s, self._knots,
                                 self._table, self._row, self._x_lon, self._x_lat, self._b,
                                 self.moment_demand_nm, self._v)
        step_box(self.travel_lo, self.travel_hi, self.command_rad, self.max_step, self._lo,
                 self._hi)
        self.command_rad[:] = self._alloc.solve(self._b, self._v, self._lo, self._hi,
                                                self._u_trim)
        return self.command_rad


@njit(cache=True, nogil=True, inline="always")
def _held(value, gain, input_range):
    """An integrator held where its gain alone spans its input's design range."""
    if gain == 0.0:
        return value
    limit = abs(input_range / gain)
    return min(max(value, -limit), limit)


@njit(cache=True, nogil=True)
def law_step(flight_state, setpoint, qbar, dt, knots, table, row, x_lon, x_lat, b,
             moment_demand, demand):
    """The law's arithmetic for one sample (the module docstring's steps, up to the
    allocation): the schedule's row at ``qbar`` into ``row`` (linear between the ``knots``,
    held beyond), the state vectors and integrators updated in ``x_lon``, ``x_lat``, the
    moment demand [dL, dM, dN] into ``moment_demand`` and ``B u_trim + it`` into
    ``demand``. Returns the throttle."""
    m = knots.shape[0]
    if m == 1 or qbar <= knots[0]:
        row[:] = table[0]
    elif qbar >= knots[m - 1]:
        row[:] = table[m - 1]
    else:
        i = 0
        while qbar >= knots[i + 1]:
            i += 1
        w = (qbar - knots[i]) / (knots[i + 1] - knots[i])
        for j in range(row.shape[0]):
            row[j] = (1.0 - w) * table[i, j] + w * table[i + 1, j]
    v = max(flight_state[1], 1.0)
    alpha, beta = flight_state[2], flight_state[3]
    phi, theta, psi = flight_state[4], flight_state[5], flight_state[6]
    p, q, r = flight_state[7], flight_state[8], flight_state[9]
    # longitudinal
    e_theta = theta - setpoint[0]
    e_v = v - setpoint[3]
    x_lon[LON_V] = e_v
    x_lon[LON_ALPHA] = alpha - row[O_ALPHA]
    x_lon[LON_Q] = q
    x_lon[LON_THETA] = e_theta
    x_lon[LON_INT_THETA] = _held(x_lon[LON_INT_THETA] + e_theta * dt,
                                 row[O_K_LON + LON_INT_THETA], row[O_RANGE + R_PITCH])
    x_lon[LON_INT_V] = _held(x_lon[LON_INT_V] + e_v * dt, row[O_K_LON + N_LON + LON_INT_V],
                             row[O_RANGE + R_THROTTLE])
    d_pitch = 0.0
    d_throttle = 0.0
    for k in range(N_LON):
        d_pitch -= row[O_K_LON + k] * x_lon[k]
        d_throttle -= row[O_K_LON + N_LON + k] * x_lon[k]
    # lateral
    head = 0.0
    if setpoint[4] > 0.5:
        err = math.atan2(math.sin(setpoint[2] - psi), math.cos(setpoint[2] - psi))
        head = min(max(row[O_HEADING] * err, -MAX_HEADING_BANK_RAD), MAX_HEADING_BANK_RAD)
    phi_cmd = min(max(setpoint[1] + head, -MAX_BANK_RAD), MAX_BANK_RAD)
    e_phi = phi - phi_cmd
    x_lat[LAT_BETA] = beta
    x_lat[LAT_P] = p
    x_lat[LAT_R] = r - G0 * math.sin(phi) * math.cos(theta) / v
    x_lat[LAT_PHI] = e_phi
    x_lat[LAT_INT_PHI] = _held(x_lat[LAT_INT_PHI] + e_phi * dt,
                               row[O_K_LAT + LAT_INT_PHI], row[O_RANGE + R_ROLL])
    d_roll = 0.0
    d_yaw = 0.0
    for k in range(N_LAT):
        d_roll -= row[O_K_LAT + k] * x_lat[k]
        d_yaw -= row[O_K_LAT + N_LAT + k] * x_lat[k]
    moment_demand[ROLL] = d_roll
    moment_demand[PITCH] = d_pitch
    moment_demand[YAW] = d_yaw
    # about the trim surfaces
    for i in range(3):
        s = moment_demand[i]
        for j in range(b.shape[1]):
            s += b[i, j] * row[O_SURFACES + j]
        demand[i] = s
    return min(max(row[O_THROTTLE] + d_throttle, 0.0), 1.0)


__all__ = ["GenericLaw", "LawPoint", "LawSchedule", "B_SCHEDULE_HZ", "EPSILON",
           "MAX_BANK_RAD", "MAX_HEADING_BANK_RAD"]
