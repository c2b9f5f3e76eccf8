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

    def at(self, qbar_pa: float) -> tuple[int, float]:
        """The interval and the weight of its upper point for ``qbar_pa`` (held at the ends)."""
        q = [p.qbar_pa for p in self.points]
        if len(q) == 1 or qbar_pa <= q[0]:
            return 0, 0.0
        if qbar_pa >= q[-1]:
            return len(q) - 2, 1.0
        i = int(np.searchsorted(q, qbar_pa)) - 1
        return i, (qbar_pa - q[i]) / (q[i + 1] - q[i])

    def blend(self, name: str, qbar_pa: float):
        """One scheduled quantity of LawPoint interpolated at ``qbar_pa``."""
        i, w = self.at(qbar_pa)
        a = getattr(self.points[i], name)
        if len(self.points) == 1:
            return a
        return (1.0 - w) * a + w * getattr(self.points[i + 1], name)

    def table(self) -> np.ndarray:
        """Every scheduled quantity of each point in one row (TABLE_FIELDS, flattened), for
        one interpolation per sample."""
        return np.array([np.concatenate([np.ravel(getattr(p, f)) for f in TABLE_FIELDS])
                         for p in self.points])


# The scheduled quantities, in the order of LawSchedule.table's rows.
TABLE_FIELDS = ("alpha_rad", "throttle", "heading_gain", "input_range", "k_lon", "k_lat",
                "surfaces_rad")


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
        self._knots = [p.qbar_pa for p in schedule.points]
        self._row = self._table[0].copy()
        # the row's views, TABLE_FIELDS in order, each block after the previous one's end
        views, start = {}, 0
        for f in TABLE_FIELDS:
            shape = np.shape(getattr(p0, f))
            size = int(np.prod(shape))
            views[f] = self._row[start:start + size].reshape(shape)
            start += size
        self._alpha_trim, self._throttle_trim = views["alpha_rad"], views["throttle"]
        self._heading_gain, self._range = views["heading_gain"], views["input_range"]
        self._k_lon, self._k_lat = views["k_lon"], views["k_lat"]
        self._u_trim = views["surfaces_rad"]
        self._d_lon = np.zeros(2)
        self._d_lat = np.zeros(2)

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
        h, v, alpha, beta, phi, theta, psi, p, q, r = (float(x) for x in flight_state[:10])
        v = max(v, 1.0)
        t_k, _ = isa_temperature_pressure(h)
        qbar = 0.5 * isa_density(h) * v * v
        mach = v / math.sqrt(GAMMA * R_AIR * t_k)
        self._scheduled(qbar)
        k_lon, k_lat, u_trim = self._k_lon, self._k_lat, self._u_trim
        rng = self._range
        dt = self.dt_s
        # longitudinal
        x = self._x_lon
        e_theta = theta - setpoint[0]
        e_v = v - setpoint[3]
        x[LON_V] = e_v
        x[LON_ALPHA] = alpha - float(self._alpha_trim)
        x[LON_Q] = q
        x[LON_THETA] = e_theta
        x[LON_INT_THETA] = _held(x[LON_INT_THETA] + e_theta * dt, k_lon[0, LON_INT_THETA],
                                 rng[0])
        x[LON_INT_V] = _held(x[LON_INT_V] + e_v * dt, k_lon[1, LON_INT_V], rng[1])
        d_lon = np.dot(k_lon, x, out=self._d_lon)
        # lateral
        head = 0.0
        if setpoint[4] > 0.5:
            err = math.atan2(math.sin(setpoint[2] - psi), math.cos(setpoint[2] - psi))
            head = min(max(float(self._heading_gain) * err, -MAX_HEADING_BANK_RAD),
                       MAX_HEADING_BANK_RAD)
        phi_cmd = min(max(setpoint[1] + head, -MAX_BANK_RAD), MAX_BANK_RAD)
        e_phi = phi - phi_cmd
        y = self._x_lat
        y[LAT_BETA] = beta
        y[LAT_P] = p
        y[LAT_R] = r - G0 * math.sin(phi) * math.cos(theta) / v
        y[LAT_PHI] = e_phi
        y[LAT_INT_PHI] = _held(y[LAT_INT_PHI] + e_phi * dt, k_lat[0, LAT_INT_PHI], rng[2])
        d_lat = np.dot(k_lat, y, out=self._d_lat)
        dm = self.moment_demand_nm
        dm[ROLL], dm[PITCH], dm[YAW] = -d_lat[0], -d_lon[0], -d_lat[1]
        # allocation about the trim surfaces
        if time_s - self._last_b_t >= 1.0 / B_SCHEDULE_HZ - 1e-9:
            self.effectiveness.at(qbar, mach, alpha, beta, self.command_rad, out=self._b)
            self._last_b_t = time_s
        np.dot(self._b, u_trim, out=self._v)
        self._v += dm
        step_box(self.travel_lo, self.travel_hi, self.command_rad, self.max_step, self._lo,
                 self._hi)
        self.command_rad[:] = self._alloc.solve(self._b, self._v, self._lo, self._hi, u_trim)
        self.throttle = min(max(float(self._throttle_trim) - d_lon[1], 0.0), 1.0)
        return self.command_rad

    def _scheduled(self, qbar_pa: float) -> None:
        """The schedule's row at ``qbar_pa`` (linear between the points, held beyond) into
        the law's own row, whose views are the gains and trims."""
        q, t = self._knots, self._table
        if len(q) == 1 or qbar_pa <= q[0]:
            self._row[:] = t[0]
        elif qbar_pa >= q[-1]:
            self._row[:] = t[-1]
        else:
            i = next(k for k in range(len(q) - 1) if qbar_pa < q[k + 1])
            w = (qbar_pa - q[i]) / (q[i + 1] - q[i])
            np.multiply(t[i], 1.0 - w, out=self._row)
            self._row += w * t[i + 1]


def _held(value: float, gain: float, input_range: float) -> float:
    """An integrator held where its gain alone spans its input's design range."""
    if gain == 0.0:
        return value
    limit = abs(input_range / gain)
    return min(max(value, -limit), limit)


__all__ = ["GenericLaw", "LawPoint", "LawSchedule", "B_SCHEDULE_HZ", "EPSILON",
           "MAX_BANK_RAD", "MAX_HEADING_BANK_RAD"]
