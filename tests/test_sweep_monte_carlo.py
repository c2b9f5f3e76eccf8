"""Monte Carlo over distributions in sweep files (`monte_carlo.vary`): forms, determinism,
statistics, and the drawn values reaching the cases and their records."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from sweep_helpers import BASE

from ucav_jsb.batch.runner import run_sweep
from ucav_jsb.batch.store import load_records
from ucav_jsb.config.sweep import MonteCarlo, SweepError, case_draws, sweep_from_dict

VARY = {
    "plant.hinge_scale.elevator_left": {"normal": [1.0, 0.1]},
    "plant.motor.resistance_scale": {"uniform": [0.95, 1.10]},
    "atmosphere.delta_t_k": {"uniform": [-15.0, 15.0]},
    "damage[0].failure_rate": {"choice": [0.1, 0.3, 0.5, 0.7, 0.9]},
}


def _sweep(runs: int = 3, seed: int = 1, vary=VARY, grid=None):
    d = {"name": "mc", "base": BASE, "grid": grid or {},
         "monte_carlo": {"runs": runs, "seed": seed, "vary": vary}}
    return sweep_from_dict(d, Path.cwd())


def test_every_case_draws_every_key_into_its_scenario() -> None:
    sw = _sweep(runs=4, grid={"damage[0].surface": ["elevator_left", "aileron_left"]})
    assert sw.value_keys == ["damage[0].surface", *VARY]
    for c in sw.cases():
        v = c.values
        assert set(v) == {"damage[0].surface", *VARY}
        s = c.scenario
        assert s["plant"]["hinge_scale"]["elevator_left"] == v["plant.hinge_scale.elevator_left"]
        assert s["plant"]["motor"]["resistance_scale"] == v["plant.motor.resistance_scale"]
        assert s["atmosphere"]["delta_t_k"] == v["atmosphere.delta_t_k"]
        assert s["damage"][0]["failure_rate"] == v["damage[0].failure_rate"]
        assert 0.95 <= v["plant.motor.resistance_scale"] <= 1.10
        assert v["damage[0].failure_rate"] in (0.1, 0.3, 0.5, 0.7, 0.9)
    # the draws differ between cases (and so do the case ids)
    assert len({c.values["atmosphere.delta_t_k"] for c in sw.cases()}) == 8
    assert len({c.case_id for c in sw.cases()}) == 8


def test_draws_are_a_function_of_root_seed_and_case_index_only() -> None:
    a, b = _sweep(seed=7), _sweep(seed=7)
    assert [c.values for c in a.cases()] == [c.values for c in b.cases()]
    other = _sweep(seed=8)
    assert [c.values for c in a.cases()] != [c.values for c in other.cases()]
    # adding repeats does not change the draws of the cases that were already there
    longer = _sweep(runs=5, seed=7)
    assert [c.values for c in longer.cases()[:3]] == [c.values for c in a.cases()]


def test_draw_statistics_match_the_distributions() -> None:
    mc = MonteCarlo.model_validate({"vary": {"n": {"normal": [1.0, 0.1]},
                                             "u": {"uniform": [-15.0, 15.0]},
                                             "c": {"choice": ["a", "b", "c", "d"]}}})
    draws = [case_draws(3, i, mc.vary) for i in range(4000)]
    n = np.array([d["n"] for d in draws])
    u = np.array([d["u"] for d in draws])
    se = 0.1 / np.sqrt(len(n))
    assert abs(n.mean() - 1.0) < 4 * se
    assert n.std(ddof=1) == pytest.approx(0.1, rel=0.05)
    assert u.min() >= -15.0 and u.max() <= 15.0
    assert u.mean() == pytest.approx(0.0, abs=4 * 30 / np.sqrt(12 * len(u)))
    assert u.std(ddof=1) == pytest.approx(30 / np.sqrt(12), rel=0.05)
    counts = np.array([sum(d["c"] == k for d in draws) for k in "abcd"])
    assert np.all(np.abs(counts - 1000) < 4 * np.sqrt(1000 * 0.75))


def test_bad_forms_and_keys_are_named() -> None:
    vary = {"plant.hinge_scale": {"gauss": [1, 2]},
            "atmosphere.delta_t_k": {"uniform": [5, -5]},
            "plant.motor.resistance_scale": {"normal": [1.0, -0.1]},
            "damage[0].failure_rate": {"choice": []}}
    with pytest.raises(SweepError) as exc:
        _sweep(vary=vary)
    got = dict(exc.value.problems)
    assert got["monte_carlo.vary.plant.hinge_scale"].startswith("must be one of {normal:")
    assert "low must not exceed high" in got["monte_carlo.vary.atmosphere.delta_t_k"]
    assert "must be >= 0" in got["monte_carlo.vary.plant.motor.resistance_scale.normal[1]"]
    assert "monte_carlo.vary.damage[0].failure_rate.choice" in got


def test_a_drawn_value_out_of_range_names_the_scenario_key_and_case() -> None:
    with pytest.raises(SweepError) as exc:
        _sweep(vary={"plant.hinge_scale.rudder": {"uniform": [2.5, 3.5]}})
    (path, message), *_ = exc.value.problems
    assert path == "plant.hinge_scale.rudder"
    assert "must be between 0 and 3" in message and "(case " in message


def test_a_key_both_swept_and_drawn_is_a_problem() -> None:
    with pytest.raises(SweepError) as exc:
        _sweep(grid={"damage[0].failure_rate": [0.5]}, vary=VARY)
    assert any(p == "monte_carlo.vary.damage[0].failure_rate" for p, _ in exc.value.problems)


def test_drawn_values_identical_across_worker_counts(tmp_path: Path) -> None:
    sw = _sweep(runs=3, vary={"plant.hinge_scale.elevator_left": {"normal": [1.0, 0.1]},
                              "atmosphere.delta_t_k": {"uniform": [-15.0, 15.0]}})
    res = run_sweep(sw, tmp_path / "one", workers=1)
    run_sweep(sw, tmp_path / "two", workers=2)
    # the drawn values are columns of summary.csv (and of the result's frame)
    import pandas as pd

    table = pd.read_csv(tmp_path / "one" / "summary.csv")
    for key in sw.varied_keys:
        assert list(table[key]) == [c.values[key] for c in sw.cases()]
    assert list(res.summary.columns) == list(table.columns)
    one, two = load_records(tmp_path / "one"), load_records(tmp_path / "two")
    assert [r["values"] for r in one] == [r["values"] for r in two] == \
        [c.values for c in sw.cases()]
    assert all(r["status"] == "ok" for r in one + two)
    for a, b in zip(one, two):
        assert a["summary"]["events"] == b["summary"]["events"]


def _paired(paired, runs=2):
    grid = {"damage[0].surface": ["elevator_left", "aileron_left", "rudder"],
            "control": [{"allocation": "mixer"}, {"allocation": "wls"}]}
    d = {"name": "mc", "base": BASE, "grid": grid,
         "monte_carlo": {"runs": runs, "seed": 5, "vary": VARY, "paired": paired}}
    return sweep_from_dict(d, Path.cwd())


def _drawn(c):
    return ({k: c.values[k] for k in VARY}, c.seed, c.scenario["sensors"]["seed"])


def test_paired_grid_key_shares_draws_and_seed_across_its_values() -> None:
    sw = _paired(["control"])
    by_point: dict = {}
    for c in sw.cases():
        by_point.setdefault((c.values["damage[0].surface"], c.run), []).append(c)
    assert len(by_point) == 6
    for group in by_point.values():
        assert [g.values["control"]["allocation"] for g in group] == ["mixer", "wls"]
        assert _drawn(group[0]) == _drawn(group[1])
        assert group[0].case_id != group[1].case_id  # different flights, same draws
    # the unpaired points and the repeats still fly their own draws
    assert len({_drawn(g[0])[1] for g in by_point.values()}) == 6
    # the draws of the unpaired points are those of the sweep without the paired key
    plain = sweep_from_dict({"name": "mc", "base": BASE,
                             "grid": {"damage[0].surface": ["elevator_left", "aileron_left",
                                                            "rudder"]},
                             "monte_carlo": {"runs": 2, "seed": 5, "vary": VARY}}, Path.cwd())
    assert [_drawn(c) for c in plain.cases()] == [
        _drawn(g[0]) for g in by_point.values()]


def test_no_paired_key_leaves_every_case_its_own_draws() -> None:
    sw = _paired([])
    assert len({c.seed for c in sw.cases()}) == len(sw.cases()) == 12


def test_a_paired_key_that_is_not_swept_is_named() -> None:
    with pytest.raises(SweepError) as err:
        _paired(["control", "initial"])
    assert any(p.path == "monte_carlo.paired[1]" and "not a grid key" in p.message
               for p in err.value.problems)
