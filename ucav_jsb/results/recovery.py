"""What a fault did to the flight, per damage event: the ``recovery`` block of each event in
summary.json, computed from the record and the truth after the flight.

Over the assessment window, from the fault to ``control.assess_s`` later (or the end of the
record):

- the **attitude error** is the Euclidean norm, in degrees, of the pitch, bank and heading
  errors against their setpoints, sqrt(e_theta^2 + e_phi^2 + e_psi^2), the heading error
  wrapped to +-180 deg and counted only when the control law holds a heading (with a bank
  command and no heading command it does not, and the heading drifts by design);
  ``rms_attitude_error_deg`` and ``peak_attitude_error_deg`` are its RMS and maximum;
- ``altitude_lost_m`` is the altitude at the fault less the lowest altitude in the window
  (0 when it never went lower);
- ``recovery_time_s`` is the time from the fault after which the attitude error stays within
  ATTITUDE_BAND_DEG to the end of the window (0 when it never left the band, None when it is
  outside the band at the window's end);
- ``survived`` (None for a fault the record never reached): the flight did not fail before
  the window's end (a NaN, or leaving the lockstep's envelope,
  ``ucav_jsb.sim.lockstep.ENVELOPE``), stayed inside SURVIVAL_LIMITS throughout the window,
  and its attitude was back within the band at the window's end;
- ``recoverable``: whether the remaining surfaces could physically give what the healthy
  aircraft's control law asked for: every moment demand of the window before the fault (the
  same length, ``assess_s``, but never the flight's first STARTUP_S: the trim and the
  manoeuvre, not the start-up; only the demand at the fault for a fault inside it), ``B u_law``
  through the onboard model's B at the fault's flight condition, lies in the attainable
  moment set of the surfaces as the faults in force leave them (``ucav_jsb.control.
  attainable``'s test, ``demands_inside``; a physical limit, computed from the truth,
  whatever the allocator does).
  In that set a loss f scales its column by 1 - f, a stuck surface is held where it jammed,
  a hard-over one at its stop, a floating one gives no moment (its column is zero), an
  oscillatory one is held at its command at the fault (the mean of its oscillation), and a
  weak motor changes nothing (the set is of positions, not rates).

``assessed_s`` says how long the window actually was.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

# An attitude error (the norm above) within this band counts as recovered: a few degrees,
# twice the 2-3 deg peak tracking error of the healthy ucav in a 20 deg bank sine.
ATTITUDE_BAND_DEG = 5.0
# Beyond these the aircraft is taken as lost whatever follows: past knife-edge bank the lift
# no longer holds the weight, and twice the control law's +-30 deg pitch-command range is no
# manoeuvre it flies.
SURVIVAL_LIMITS = {"bank_deg": 90.0, "pitch_deg": 60.0}
# The flight's first second is its start-up, not a demand of the flight condition: the law
# takes up the trim's residual and the wind's onset (the level-flight command settles within
# about half a second), so the recoverable test leaves it out.
STARTUP_S = 1.0
RECOVERY_KEYS = ("survived", "recoverable", "rms_attitude_error_deg", "peak_attitude_error_deg",
                 "altitude_lost_m", "recovery_time_s", "assessed_s")


def heading_held(roll_command: Any, heading_command: Any) -> bool:
    """Whether the control law holds a heading, from the scenario's roll and heading
    commands (``commands.roll_deg``, ``commands.heading_deg``): the lockstep's rule, a bank
    command with no heading command switches the hold off."""
    roll_given = roll_command not in (None, 0, 0.0)
    return not (roll_given and heading_command is None)


def attitude_error_deg(theta_deg: np.ndarray, theta_cmd_deg: np.ndarray, phi_deg: np.ndarray,
                       phi_cmd_deg: np.ndarray, psi_deg: np.ndarray, psi_cmd_deg: np.ndarray,
                       heading_held: bool) -> np.ndarray:
    """sqrt(e_theta^2 + e_phi^2 + e_psi^2) [deg], e_psi wrapped to +-180 and only when the
    law holds the heading."""
    e = (np.asarray(theta_deg) - theta_cmd_deg) ** 2 + (np.asarray(phi_deg) - phi_cmd_deg) ** 2
    if heading_held:
        e_psi = (np.asarray(psi_deg) - psi_cmd_deg + 180.0) % 360.0 - 180.0
        e = e + e_psi**2
    return np.sqrt(e)


def assess(time_s: np.ndarray, error_deg: np.ndarray, altitude_m: np.ndarray,
           phi_deg: np.ndarray, theta_deg: np.ndarray, at_s: float, assess_s: float,
           failed_at_s: float | None) -> dict[str, Any]:
    """The window's figures (all of RECOVERY_KEYS but ``recoverable``) for a fault at
    ``at_s``; ``failed_at_s`` is when the flight failed (None: it completed)."""
    t = np.asarray(time_s, dtype=float)
    end = at_s + assess_s
    m = (t >= at_s - 1e-9) & (t <= end + 1e-9)
    flown_through = failed_at_s is None or failed_at_s > end + 1e-9
    if not np.any(m):  # the record ended before the fault
        return {"survived": None, "rms_attitude_error_deg": None,
                "peak_attitude_error_deg": None, "altitude_lost_m": None,
                "recovery_time_s": None, "assessed_s": 0.0}
    tw, ew = t[m], np.asarray(error_deg, dtype=float)[m]
    outside = np.flatnonzero(~(ew <= ATTITUDE_BAND_DEG))  # NaN counts as outside
    if outside.size == 0:
        recovery = 0.0
    elif outside[-1] == ew.size - 1:
        recovery = None
    else:
        recovery = float(tw[outside[-1] + 1] - at_s)
    within = bool(np.all(np.abs(np.asarray(phi_deg)[m]) <= SURVIVAL_LIMITS["bank_deg"])
                  and np.all(np.abs(np.asarray(theta_deg)[m]) <= SURVIVAL_LIMITS["pitch_deg"]))
    alt = np.asarray(altitude_m, dtype=float)[m]
    finite = ew[np.isfinite(ew)]
    return {"survived": bool(flown_through and within and recovery is not None),
            "rms_attitude_error_deg": float(np.sqrt(np.mean(finite**2))) if finite.size else None,
            "peak_attitude_error_deg": float(finite.max()) if finite.size else None,
            "altitude_lost_m": float(max(0.0, alt[0] - np.nanmin(alt))),
            "recovery_time_s": recovery, "assessed_s": float(tw[-1] - at_s)}


def _channel(kind: str) -> str:
    return "loss" if kind == "loss" else "actuator"


def faults_in_force(events: Sequence[Mapping[str, Any]], t_s: float
                    ) -> dict[tuple[str, str], Mapping[str, Any]]:
    """The events in force just after ``t_s``: (surface, channel) -> the latest event on it
    that has started and not cleared (a surface carries one loss and one actuator fault)."""
    out: dict[tuple[str, str], Mapping[str, Any]] = {}
    for e in sorted(events, key=lambda e: e["at_s"]):
        kind = e.get("kind") or "loss"
        if e["at_s"] > t_s + 1e-9:
            continue
        key = (e["surface"], _channel(kind))
        end = e.get("end_s")
        if end is not None and end <= t_s + 1e-9:
            out.pop(key, None)
            continue
        if kind == "loss" and not e.get("failure_rate"):
            out.pop(key, None)  # a live clear
            continue
        out[key] = e
    return out


def remaining_surfaces(b_matrix: np.ndarray, surfaces: Sequence[str],
                       faults: Mapping[tuple[str, str], Mapping[str, Any]],
                       travel_lo: np.ndarray, travel_hi: np.ndarray, stop_rad: np.ndarray,
                       position_rad: np.ndarray, command_rad: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(B, lo, hi) of the surfaces as the ``faults`` leave them (the module docstring's
    rules): ``travel_lo``/``travel_hi`` the usable travel, ``stop_rad`` each servo's stop,
    ``position_rad`` and ``command_rad`` the true positions and the law's commands at the
    fault."""
    b = np.array(b_matrix, dtype=float)
    lo, hi = np.array(travel_lo, dtype=float), np.array(travel_hi, dtype=float)
    for (surface, _), e in faults.items():
        j = surfaces.index(surface)
        kind = e.get("kind") or "loss"
        if kind == "loss":
            b[:, j] *= 1.0 - float(e["failure_rate"])
            continue
        if kind == "stuck":
            p = e.get("position_deg")
            pin = math.radians(p) if p is not None else float(position_rad[j])
        elif kind == "hardover":
            pin = float(e["direction"]) * float(stop_rad[j])
        elif kind == "oscillatory":
            pin = float(command_rad[j])
        elif kind == "floating":
            b[:, j] = 0.0
            pin = 0.0
        else:  # motor: a slower surface, with the same positions
            continue
        lo[j] = hi[j] = pin
    return b, lo, hi


def demands_inside(b_remaining: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                   demands: np.ndarray, rtol: float = 1e-9) -> bool:
    """Whether every row of ``demands`` (N m) lies in the attainable set {B u : lo <= u <=
    hi}: ``ucav_jsb.control.attainable``'s test (the set is a zonotope: inside the span of its
    generators and inside the slab of each facet normal, both to ``rtol`` of the set's size),
    with the facets found once for all the demands. A window holds hundreds of distinct
    demands (the hull of a noisy trim has as many vertices), and attainable(), which finds
    the facets again for each, costs about a millisecond a demand."""
    b = np.asarray(b_remaining, dtype=float)
    lo_, hi_ = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    pts = np.asarray(demands, dtype=float)
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    if len(pts) == 0:
        return True
    centre = b @ (0.5 * (lo_ + hi_))
    gens = b * (0.5 * (hi_ - lo_))
    offsets = pts - centre
    size = float(np.sum(np.linalg.norm(gens, axis=0)))
    atol = rtol * np.maximum(max(size, float(np.linalg.norm(centre)), np.finfo(float).tiny),
                             np.linalg.norm(pts, axis=1))
    if size == 0.0:
        return bool(np.all(np.linalg.norm(offsets, axis=1) <= atol))
    u_basis, sv, _ = np.linalg.svd(gens, full_matrices=False)
    rank = int(np.sum(sv > 1e-12 * sv[0]))
    basis = u_basis[:, :rank]
    inside = offsets @ basis
    if np.any(np.linalg.norm(offsets - inside @ basis.T, axis=1) > atol):
        return False
    g = basis.T @ gens
    g = g[:, np.linalg.norm(g, axis=0) > 1e-12 * sv[0]]
    if rank == 1:
        normals = np.ones((1, 1))
    else:
        found = []
        for pick in itertools.combinations(range(g.shape[1]), rank - 1):
            _, s_pick, vt = np.linalg.svd(g[:, pick].T)
            if not (s_pick.size and s_pick[-1] <= 1e-10 * s_pick[0]):
                found.append(vt[-1])
        normals = np.array(found).reshape(-1, rank)
    reach = np.sum(np.abs(normals @ g), axis=1)
    return bool(np.all(np.abs(inside @ normals.T) <= reach + atol[:, None]))


def event_recovery(event: Mapping[str, Any], events: Sequence[Mapping[str, Any]],
                   record: Mapping[str, np.ndarray], surfaces: Sequence[str],
                   heading_held: bool, assess_s: float, failed_at_s: float | None,
                   b_at: Callable[..., np.ndarray] | None, travel_lo: np.ndarray,
                   travel_hi: np.ndarray, stop_rad: np.ndarray) -> dict[str, Any]:
    """The ``recovery`` block of one event. ``record`` holds the time history's columns
    (``time_s`` and the named columns of ``ucav_jsb.results.columns``; the law's command is
    ``<s>_cmd_law_deg`` when present, else ``<s>_cmd_deg``); ``b_at(altitude_m, airspeed_mps,
    alpha_rad, beta_rad, positions_rad)`` the onboard B (None: ``recoverable`` is None)."""
    t = np.asarray(record["time_s"], dtype=float)
    at = float(event["at_s"])
    err = attitude_error_deg(record["theta_deg"], record["pitch_cmd_deg"], record["phi_deg"],
                             record["roll_cmd_deg"], record["psi_deg"],
                             record["heading_cmd_deg"], heading_held)
    out = assess(t, err, record["altitude_m"], record["phi_deg"], record["theta_deg"], at,
                 assess_s, failed_at_s)
    out["recoverable"] = None
    before = np.flatnonzero(t <= at + 1e-9)
    if b_at is not None and before.size:
        i0 = int(before[-1])
        law = [f"{s}_cmd_law_deg" if f"{s}_cmd_law_deg" in record else f"{s}_cmd_deg"
               for s in surfaces]
        u_law = np.radians(np.column_stack([record[c] for c in law]))
        pos = np.radians(np.array([record[f"{s}_pos_deg"][i0] for s in surfaces]))
        b = b_at(float(record["altitude_m"][i0]), float(record["airspeed_mps"][i0]),
                 math.radians(float(record["alpha_deg"][i0])),
                 math.radians(float(record["beta_deg"][i0])), pos)
        start = max(at - assess_s, min(STARTUP_S, at))
        window = (t >= start - 1e-9) & (t <= at + 1e-9)
        demands = u_law[window] @ b.T
        b_left, lo, hi = remaining_surfaces(b, surfaces, faults_in_force(events, at),
                                            travel_lo, travel_hi, stop_rad, pos, u_law[i0])
        out["recoverable"] = demands_inside(b_left, lo, hi, demands)
    return {k: out[k] for k in RECOVERY_KEYS}


def reallocation_time_s(event: Mapping[str, Any], reallocations: Sequence[Mapping[str, Any]],
                        assess_s: float) -> float | None:
    """Time from the fault to the allocation's first change on the event's surface within
    the assessment window (None: none)."""
    at = float(event["at_s"])
    for r in reallocations:
        if r["surface"] == event["surface"] and at - 1e-9 <= r["time_s"] <= at + assess_s:
            return round(float(r["time_s"] - at), 9)
    return None


__all__ = ["ATTITUDE_BAND_DEG", "STARTUP_S", "SURVIVAL_LIMITS", "RECOVERY_KEYS", "assess",
           "attitude_error_deg", "demands_inside", "event_recovery", "faults_in_force",
           "heading_held",
           "reallocation_time_s", "remaining_surfaces"]
