"""Dynamic pressure as the flight computer gets it: from its ISA or from the pitot-static probe.

The hinge tables are coefficients per free-stream q-bar = rho V^2 / 2, so that is what either
source must give.

- ``isa``: rho of the standard day at the measured altitude, times the measured true airspeed
  squared. On a day Delta T off standard, rho (and q-bar) is off by about -Delta T / T.
- ``pitot``: the measured static and total pressure. Their difference p_t - p_s is the impact
  pressure q_c, not q-bar: compressibility makes q_c = q-bar (1 + M^2/4 + M^4/40 + ...),
  +7.5 % at Mach 0.55. So the Mach number comes from the pressure ratio (isentropic below
  Mach 1, the Rayleigh pitot formula above) and q-bar = gamma/2 p_s M^2, which is exactly
  rho V^2 / 2 for an ideal gas (a^2 = gamma p / rho) and needs no temperature at all.
"""

from __future__ import annotations

import math

from numba import njit

from .isa import GAMMA, isa_density

QBAR_SOURCES = ("isa", "pitot")
# p_t / p_s at Mach 1 (isentropic): above it the probe sits behind a normal shock
_CRITICAL_RATIO = (1.0 + 0.5 * (GAMMA - 1.0)) ** (GAMMA / (GAMMA - 1.0))
# fixed-point iterations of the Rayleigh inversion; it contracts fast (1e-12 by ~10 near M 1.5)
_RAYLEIGH_ITERATIONS = 30
# gamma = 1.4: p_t / p_s = (7.2^3.5 / 6) M^7 / (7 M^2 - 1)^2.5 behind the shock, so
# M = C sqrt(r (1 - 1/(7 M^2))^2.5) with C^2 = 6 x 7^2.5 / 7.2^3.5 (the standards print 0.88128)
_RAYLEIGH_C = math.sqrt(6.0 * 7.0**2.5 / 7.2**3.5)


@njit(cache=True, nogil=True, error_model="numpy")
def pitot_mach(static_pa: float, total_pa: float) -> float:
    """Mach number from a pitot-static probe's static and total pressure (Pa)."""
    r = total_pa / static_pa
    if r <= 1.0:
        return 0.0
    m2 = 2.0 / (GAMMA - 1.0) * (r ** ((GAMMA - 1.0) / GAMMA) - 1.0)
    if r <= _CRITICAL_RATIO:
        return math.sqrt(m2)
    m = math.sqrt(m2)
    for _ in range(_RAYLEIGH_ITERATIONS):
        m = _RAYLEIGH_C * math.sqrt(r * (1.0 - 1.0 / (7.0 * m * m)) ** 2.5)
    return m


@njit(cache=True, nogil=True, error_model="numpy")
def pitot_qbar(static_pa: float, total_pa: float) -> float:
    """Free-stream dynamic pressure rho V^2 / 2 (Pa) from static and total pressure (Pa)."""
    m = pitot_mach(static_pa, total_pa)
    return 0.5 * GAMMA * static_pa * m * m


@njit(cache=True, nogil=True, inline="always", error_model="numpy")
def onboard_qbar(fs, air) -> float:
    """The onboard model's q-bar (Pa): air = (source, p_static, p_total), source 0 for the ISA
    at the measured altitude and true airspeed (fs[0], fs[1]), 1 for the pitot-static probe."""
    if air[0] == 1.0:
        return pitot_qbar(air[1], air[2])
    rho = isa_density(fs[0])
    return 0.5 * rho * fs[1] * fs[1]
