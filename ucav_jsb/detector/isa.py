"""The detector's own atmosphere: the International Standard Atmosphere up to 20 km.

Constants (ICAO Doc 7488 / US Standard Atmosphere 1976): T0 = 288.15 K, p0 = 101325 Pa
(the paper prints 10132: a typo), R = 287.05287 J/(kg K), g0 = 9.80665 m/s^2,
lapse -0.0065 K/m to the tropopause at 11 km (geopotential), isothermal 216.65 K above;
gamma = 1.4 (the paper prints 1.41). Altitude in is geometric; it is converted to
geopotential with the US 1976 effective earth radius r0 = 6356766 m.
"""

from __future__ import annotations

import math

from numba import njit

T0_K = 288.15
P0_PA = 101325.0
R_AIR = 287.05287
G0 = 9.80665
LAPSE_K_PER_M = -0.0065
H_TROPOPAUSE_M = 11000.0
GAMMA = 1.4
R_EARTH_M = 6356766.0
T11_K = T0_K + LAPSE_K_PER_M * H_TROPOPAUSE_M
P11_PA = P0_PA * (T11_K / T0_K) ** (-G0 / (R_AIR * LAPSE_K_PER_M))


@njit(cache=True, nogil=True, error_model="numpy")
def isa_temperature_pressure(altitude_m: float) -> tuple[float, float]:
    """Temperature (K) and pressure (Pa) at geometric altitude (m)."""
    h = R_EARTH_M * altitude_m / (R_EARTH_M + altitude_m)
    if h <= H_TROPOPAUSE_M:
        t = T0_K + LAPSE_K_PER_M * h
        return t, P0_PA * (t / T0_K) ** (-G0 / (R_AIR * LAPSE_K_PER_M))
    return T11_K, P11_PA * math.exp(-G0 * (h - H_TROPOPAUSE_M) / (R_AIR * T11_K))


@njit(cache=True, nogil=True, error_model="numpy")
def isa_density(altitude_m: float) -> float:
    """Density (kg/m^3) at geometric altitude (m)."""
    t, p = isa_temperature_pressure(altitude_m)
    return p / (R_AIR * t)


def isa(altitude_m: float) -> dict[str, float]:
    """Temperature (K), pressure (Pa), density (kg/m^3), speed of sound (m/s)."""
    t, p = isa_temperature_pressure(float(altitude_m))
    return {"temperature_k": t, "pressure_pa": p, "density_kgm3": p / (R_AIR * t),
            "speed_of_sound_mps": math.sqrt(GAMMA * R_AIR * t)}
