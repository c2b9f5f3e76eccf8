"""Energy conservation of the servo actuator bank, from the samples it produces.

The references are the power balance of the motor equations, integrated by the trapezoid rule
over the bank's own per-step samples (U held over each step; I, omega_m, H_f at the step
ends), not the bank's arithmetic:

    int U I dt = int R_a I^2 dt + D(L I^2/2) + D(J_eq omega^2/2)
                 + int (H_f/N) omega dt + int (b omega^2 + F_c |omega|) dt

It holds only with C_e = C_m: the electrical power converted, C_e omega I, must be the
mechanical power produced, C_m I omega. The paper's C_e read as 0.4878 V s/rad (it is
V/(r/min)) breaks it, and the last test shows this check notices.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ucav_jsb.design.actuator_design import suggest_gains
from ucav_jsb.sim.actuator import ActuatorBank, ActuatorParams, MotorConstants

DEG = math.pi / 180.0
# Fine enough that the trapezoid rule on samples resolves the 1.5 ms electrical time constant
# to ~1e-6; the bank's map is exact at any dt, and its controller simply samples faster.
DT = 1e-5
DURATION_S = 0.6


def _params(motor: MotorConstants, **plant: float) -> ActuatorParams:
    kp, ki, kd, tau = suggest_gains(23.0, MotorConstants(), 0.02, 0.3)
    return ActuatorParams(motor=motor, gear_ratio=23.0, inductance_h=0.02,
                          surface_inertia_kgm2=0.3, supply_v=270.0, travel_rad=25 * DEG,
                          kp_v_per_rad=kp, ki_v_per_rad_s=ki, kd_v_s_per_rad=kd,
                          derivative_tau_s=tau, **plant)


def _profiles(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A command that slews, reverses and holds still (so a frictional shaft sticks and breaks
    away), against a hinge moment that varies and changes sign (so the load both absorbs and
    returns work)."""
    cmd = 4 * DEG * np.sin(2 * math.pi * 2.5 * t) + np.where(t > 0.15, 6 * DEG, 0.0)
    cmd = np.where((t > 0.35) & (t < 0.45), cmd[np.searchsorted(t, 0.35)], cmd)
    hinge = 250.0 * np.sin(2 * math.pi * 3.0 * t) + 100.0
    return cmd, hinge


def _balance(p: ActuatorParams) -> dict[str, float]:
    bank = ActuatorBank([p], DT)
    n = round(DURATION_S / DT)
    t = DT * np.arange(n)
    cmd, hinge = _profiles(t)
    n_gear = p.gear_ratio
    cur = np.empty(n + 1)
    omega = np.empty(n + 1)
    felt = np.empty(n + 1)
    volt = np.empty(n)
    cur[0], omega[0], felt[0] = bank.current_a[0], bank.rate_rad_s[0] * n_gear, 0.0
    c, h = np.empty(1), np.empty(1)
    for k in range(n):
        c[0], h[0] = cmd[k], hinge[k]
        bank.step(c, h)
        volt[k] = bank.voltage_v[0]
        cur[k + 1] = bank.current_a[0]
        omega[k + 1] = bank.rate_rad_s[0] * n_gear
        felt[k + 1] = bank.felt_hinge_nm[0]
    assert np.max(np.abs(bank.position_rad)) < p.travel_rad  # no stop absorbed energy

    def trapezoid(y: np.ndarray) -> float:
        return float(np.sum(0.5 * (y[:-1] + y[1:])) * DT)

    m = p.motor
    j = p.equivalent_inertia_kgm2
    b, fc = p.viscous_friction_nm_s, p.coulomb_friction_nm
    e_in = float(np.sum(volt * 0.5 * (cur[:-1] + cur[1:])) * DT)  # U is held over each step
    if p.load_motor_lag_s > 0.0:
        load_work = trapezoid(felt * omega) / n_gear  # the load motor's torque is continuous
    else:
        # an ideal load is JSBSim's H itself, held over each step like U
        load_work = float(np.sum(felt[1:] * 0.5 * (omega[:-1] + omega[1:])) * DT) / n_gear
    e_out = (
        m.ra_ohm * trapezoid(cur**2)
        + 0.5 * p.inductance_h * (cur[-1] ** 2 - cur[0] ** 2)
        + 0.5 * j * (omega[-1] ** 2 - omega[0] ** 2)
        + load_work
        + trapezoid(b * omega**2 + fc * np.abs(omega))
    )
    stuck = omega[1:] == 0.0
    return {"residual": abs(e_in - e_out) / abs(e_in), "e_in_j": e_in,
            "stuck_steps": int(np.count_nonzero(stuck)),
            "reversals": int(np.count_nonzero(np.diff(np.sign(omega[omega != 0.0])))),
            "breakaways": int(np.count_nonzero(stuck[:-1] & ~stuck[1:]))}


PLANTS = {
    "ideal": {},
    "viscous": {"viscous_friction_nm_s": 0.2},
    "friction-and-load-lag": {"viscous_friction_nm_s": 0.2, "coulomb_friction_nm": 1.5,
                              "load_motor_lag_s": 0.005},
}


@pytest.mark.parametrize("plant", sorted(PLANTS))
def test_bank_conserves_energy(plant: str) -> None:
    r = _balance(_params(MotorConstants(), **PLANTS[plant]))
    assert r["e_in_j"] > 10.0, r  # a real amount of work went through the servo
    assert r["residual"] < 1e-4, r
    if "coulomb_friction_nm" in PLANTS[plant]:
        # the run exercised the set-valued friction: the shaft stuck, broke away, reversed
        assert r["stuck_steps"] > 100 and r["breakaways"] >= 2 and r["reversals"] >= 2, r


def test_energy_check_fails_when_back_emf_differs_from_torque_constant() -> None:
    # The same run with the paper's C_e taken as 0.4878 V s/rad: the converter then makes
    # (C_m - C_e) I omega out of nothing, and the balance misses by far more than 1e-4.
    r = _balance(_params(MotorConstants(ce_v_s_per_rad=0.4878)))
    assert r["residual"] > 1e-2, r
