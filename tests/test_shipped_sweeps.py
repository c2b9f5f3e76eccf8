"""Every sweep file shipped in scenarios/ loads and expands to cases: a typo in a seldom-run
sweep (a healthy 10 h one) shows here, not after ten minutes of flying."""

from __future__ import annotations

from pathlib import Path

import pytest

from ucav_jsb import load_sweep

SCENARIOS = Path(__file__).resolve().parents[1] / "scenarios"
SWEEPS = sorted(SCENARIOS.glob("sweep_*.yaml"))


@pytest.mark.parametrize("path", SWEEPS, ids=[p.stem for p in SWEEPS])
def test_shipped_sweep_loads(path: Path) -> None:
    cases = load_sweep(path).cases()
    assert cases


@pytest.mark.parametrize("probed, unprobed", [
    ("sweep_uncertainty_probe", "sweep_uncertainty_robust"),
    ("sweep_healthy_probe", "sweep_healthy_robust")])
def test_probe_sweeps_fly_the_unprobed_cases(probed: str, unprobed: str) -> None:
    # the same cases and draws, only the detector's probe added: each case pairs with its twin
    a = load_sweep(SCENARIOS / f"{probed}.yaml").cases()
    b = load_sweep(SCENARIOS / f"{unprobed}.yaml").cases()
    assert len(a) == len(b)
    for x, y in zip(a, b):
        dx, dy = dict(x.scenario), dict(y.scenario)
        assert dx.pop("detector")["probe"]["surfaces"] == ["aileron_left", "aileron_right"]
        dy.pop("detector")
        dx.pop("name", None)
        dy.pop("name", None)
        assert dx == dy
