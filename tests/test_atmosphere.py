"""JSBSim's atmosphere (read through Airframe.atmosphere_si) against the U.S. Standard
Atmosphere 1976 (published tables and the standard's relations: tests/ussa76.py).

JSBSim's `position/h-sl-ft` (and `ic/h-sl-ft`) is geometric: the geometric-basis rows are
flown at Z directly, the geopotential ones at Z = r0 H / (r0 - H).

Tolerance 0.1 % against the published tables; JSBSim is expected (DESIGN.md) to be better than
0.001 % against the exact formula, which is checked with a 0.005 % band and printed.
"""

from __future__ import annotations

import math

import pytest
from ussa76 import (
    R_AIR,
    USSA76_GEOMETRIC,
    USSA76_GEOPOTENTIAL,
    geometric_m,
    geopotential_m,
    last_digit_rel,
    ussa76,
)

from ucav_jsb.aircraft import aircraft_root
from ucav_jsb.sim.airframe import Airframe

FT = 0.3048
KTS = 1852.0 / 3600.0

TABLE_REL_TOL = 1e-3  # 0.1 %
FORMULA_REL_TOL = 5e-5  # 0.005 %


@pytest.fixture(scope="module")
def airframe() -> Airframe:
    return Airframe(aircraft_root() / "ucav", 0.001)


def jsbsim_atmosphere(af: Airframe, z_geometric_m: float) -> dict[str, float]:
    af.fdm["ic/h-sl-ft"] = z_geometric_m / FT
    af.fdm["ic/vt-kts"] = 150.0 / KTS
    af.fdm.run_ic()
    assert af.get("altitude_ft") * FT == pytest.approx(z_geometric_m, abs=1e-6)
    return af.atmosphere_si()


def test_tables_agree_with_barometric_formula() -> None:
    """The published values (as typed in here) are the standard's own relations, rounded."""
    for z, (h, t, p, rho) in USSA76_GEOMETRIC.items():
        assert geopotential_m(z) == pytest.approx(h, abs=0.5 if z < 10000 else 1.0)
        t_f, p_f, rho_f = ussa76(geopotential_m(z))
        assert t_f == pytest.approx(t, abs=0.001 + 1e-9), z
        assert p_f == pytest.approx(p, rel=last_digit_rel(p, 5) + 1e-12), z
        assert rho_f == pytest.approx(rho, rel=last_digit_rel(rho, 5) + 1e-12), z
    for h, (t, p, rho, a) in USSA76_GEOPOTENTIAL.items():
        t_f, p_f, rho_f = ussa76(h)
        assert math.sqrt(1.4 * R_AIR * t_f) == pytest.approx(a, abs=0.01), h
        assert t_f == pytest.approx(t, abs=0.005), h
        assert p_f == pytest.approx(p, rel=last_digit_rel(p, 5) + 1e-12), h
        assert rho_f == pytest.approx(rho, rel=last_digit_rel(rho, 5) + 1e-12), h


@pytest.mark.parametrize("z_m", sorted(USSA76_GEOMETRIC))
def test_jsbsim_matches_ussa76_geometric_table(airframe: Airframe, z_m: float) -> None:
    _, t, p, rho = USSA76_GEOMETRIC[z_m]
    a = jsbsim_atmosphere(airframe, z_m)
    assert a["temperature_k"] == pytest.approx(t, rel=TABLE_REL_TOL)
    assert a["pressure_pa"] == pytest.approx(p, rel=TABLE_REL_TOL)
    assert a["density_kgm3"] == pytest.approx(rho, rel=TABLE_REL_TOL)


@pytest.mark.parametrize("h_m", sorted(USSA76_GEOPOTENTIAL))
def test_jsbsim_matches_ussa76_geopotential_table(airframe: Airframe, h_m: float) -> None:
    t, p, rho, _ = USSA76_GEOPOTENTIAL[h_m]
    a = jsbsim_atmosphere(airframe, geometric_m(h_m))
    assert a["temperature_k"] == pytest.approx(t, rel=TABLE_REL_TOL)
    assert a["pressure_pa"] == pytest.approx(p, rel=TABLE_REL_TOL)
    assert a["density_kgm3"] == pytest.approx(rho, rel=TABLE_REL_TOL)


def test_jsbsim_matches_exact_standard_closely(airframe: Airframe, record_property) -> None:
    worst = {"temperature_k": 0.0, "pressure_pa": 0.0, "density_kgm3": 0.0}
    for z in (0.0, 500.0, 1000.0, 3000.0, 5000.0, 8000.0, 11000.0, 13000.0, 15000.0,
              20000.0, 25000.0):
        a = jsbsim_atmosphere(airframe, z)
        ref = dict(zip(("temperature_k", "pressure_pa", "density_kgm3"),
                       ussa76(geopotential_m(z))))
        for k, w in worst.items():
            worst[k] = max(w, abs(a[k] / ref[k] - 1.0))
    for k, v in worst.items():
        record_property(f"max_rel_error_{k}", v)
    print("JSBSim vs USSA 1976 formula, max relative error: "
          + ", ".join(f"{k} {v:.2e}" for k, v in worst.items()))
    assert max(worst.values()) < FORMULA_REL_TOL
