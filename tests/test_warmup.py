"""The kernels' warm-up (`ucav_jsb.kernels`): it compiles what a flight calls, once per process
and method, tells of a compile through its callback only when numba compiles, leaves the
flight's numbers alone, and a sweep's parent compiles before its workers start."""

from __future__ import annotations

import importlib
import json
import os
import pkgutil
import subprocess
import sys
import textwrap
from pathlib import Path
from types import SimpleNamespace

import pytest
from numba import njit
from numba.core.dispatcher import Dispatcher

import ucav_jsb
from ucav_jsb import api, kernels
from ucav_jsb.batch.runner import run_sweep
from ucav_jsb.config.sweep import sweep_from_dict
from ucav_jsb.progress import CompileNotice

ROOT = Path(__file__).resolve().parents[1]
FIG7 = ROOT / "scenarios" / "paper_fig7_constant.yaml"

SHORT = {
    "name": "warm-test", "aircraft": "ucav", "duration_s": 1.2,
    "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0, "heading_deg": 0.0},
    "commands": {"roll_deg": {"kind": "sine", "amplitude": 10.0, "period_s": 2.0}},
    "damage": [{"at_s": 0.3, "surface": "elevator_left", "failure_rate": 0.5},
               {"at_s": 0.4, "surface": "rudder", "kind": "floating"},
               {"at_s": 0.5, "surface": "aileron_left", "kind": "stuck", "end_s": 0.9}],
    "sensors": {"seed": 3},
}


def _package_kernels() -> dict[str, Dispatcher]:
    """Every numba kernel defined in the simulation, the detector and the flight computer's
    control side, by "module:name"."""
    found = {}
    for pkg in ("ucav_jsb.sim", "ucav_jsb.detector", "ucav_jsb.control"):
        for info in pkgutil.iter_modules(importlib.import_module(pkg).__path__):
            mod = importlib.import_module(f"{pkg}.{info.name}")
            for name, obj in vars(mod).items():
                if isinstance(obj, Dispatcher) and obj.py_func.__module__ == mod.__name__:
                    found[f"{mod.__name__}:{name}"] = obj
    return found


def test_the_entry_kernels_are_those_nothing_compiled_calls() -> None:
    # The cache check looks at ENTRY_KERNELS only: a kernel that Python calls and that is not
    # listed there (nor called by one that is) would be compiled by the workers of a sweep.
    found = _package_kernels()
    called = set()
    for d in found.values():
        g = d.py_func.__globals__
        called |= {id(g[n]) for n in d.py_func.__code__.co_names
                   if isinstance(g.get(n), Dispatcher)}
    roots = {name for name, d in found.items() if id(d) not in called}
    listed = {e for entries in kernels.ENTRY_KERNELS.values() for e in entries}
    assert roots == listed


def test_a_warm_up_flies_what_a_flight_calls_and_nothing_else_is_loaded_after() -> None:
    # In a fresh process: after the warm-up of each method, a flight with damage of three
    # kinds, a floating surface, a roll sine and a pitot probe gives no kernel a new signature
    # (none compiled, none loaded): the warm-up's short flight called them with the same types.
    script = textwrap.dedent(f"""
        import json
        from pathlib import Path
        from ucav_jsb import api, kernels
        from ucav_jsb.config.scenario import scenario_from_dict
        import tests.test_warmup as t

        out = {{}}
        found = t._package_kernels()
        for method in ("none", "paper", "robust"):
            d = dict(t.SHORT, detector={{"method": "paper" if method == "none" else method,
                                        "qbar_source": "pitot"}})
            sc = scenario_from_dict(d, base_dir=Path("{ROOT}"))
            first = kernels.warm_up(sc, detector=method != "none")
            again = kernels.warm_up(sc, detector=method != "none")
            before = {{n: len(k.signatures) for n, k in found.items()}}
            res = api._simulate(sc, detector=method != "none")
            after = {{n: len(k.signatures) for n, k in found.items()}}
            out[method] = {{"first": list(first.methods), "again": list(again.methods),
                           "completed": res.completed,
                           "new": [n for n in found if after[n] != before[n]],
                           "entries_flown": all(after[e] > 0
                                                for e in kernels.ENTRY_KERNELS[method])}}
        out["ready"] = kernels.cache_ready(["paper", "robust"])
        print(json.dumps(out))
    """)
    proc = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    for method in ("none", "paper", "robust"):
        o = out[method]
        assert o["first"] == [method] and o["again"] == [], o
        assert o["completed"] and o["new"] == [] and o["entries_flown"], (method, o)
    assert out["ready"]  # what the warm-up wrote (or found), the cache check reads


def test_a_warm_up_of_a_generic_law_flight_leaves_its_flight_nothing_to_compile() -> None:
    # In a fresh process, as above: the law's and the allocator's kernels (called from Python
    # by the generic law) are flown by the warm-up, and the cache check then knows them.
    script = textwrap.dedent(f"""
        import json
        from pathlib import Path
        from ucav_jsb import api, kernels
        from ucav_jsb.config.scenario import scenario_from_dict
        import tests.test_warmup as t

        found = t._package_kernels()
        d = dict(t.SHORT, damage=[], control={{"law": "generic"}})
        sc = scenario_from_dict(d, base_dir=Path("{ROOT}"))
        first = kernels.warm_up(sc, detector=False)
        before = {{n: len(k.signatures) for n, k in found.items()}}
        res = api._simulate(sc, detector=False)
        after = {{n: len(k.signatures) for n, k in found.items()}}
        print(json.dumps({{"sets": sorted(kernels.kernel_sets(sc, False)),
                          "completed": res.completed,
                          "new": [n for n in found if after[n] != before[n]],
                          "flown": all(after[e] > 0 for e in kernels.ENTRY_KERNELS["generic"]),
                          "ready": kernels.cache_ready(["generic"])}}))
    """)
    proc = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["sets"] == ["generic", "none"]
    assert out["completed"] and out["new"] == [] and out["flown"] and out["ready"], out


def test_the_warm_up_does_not_change_fig7() -> None:
    sc = ucav_jsb.load_scenario(FIG7)
    without = api._simulate(sc)  # no warm-up: the kernels load inside the flight
    kernels._warm.discard("paper")
    with_it = api.simulate(sc)  # a short flight of its own first, then Fig. 7
    assert with_it.timeseries.equals(without.timeseries)
    drop = ("wall_time_s", "compile_time_s", "realtime_factor")
    assert ({k: v for k, v in with_it.summary.items() if k not in drop}
            == {k: v for k, v in without.summary.items() if k not in drop})


def test_the_notice_comes_only_when_numba_compiles(monkeypatch) -> None:
    flown = []
    fresh = njit(lambda x: x + 1)  # not cached: its first call compiles

    def fake_simulate(sc, detector=True):  # stands in for the short flight
        flown.append(sc.name)
        if sc.detector.method == "robust":
            fresh(1.0)
        return SimpleNamespace(completed=True)

    monkeypatch.setattr(api, "_simulate", fake_simulate)
    monkeypatch.setattr(kernels, "_warm", set())
    sc = ucav_jsb.load_scenario(FIG7)  # method paper
    robust = ucav_jsb.load_scenario(
        {**sc.to_dict(), "detector": {"method": "robust"}}, base_dir=FIG7.parent)
    notices: list[CompileNotice] = []

    quiet = kernels.warm_up(sc, notices.append)
    assert notices == [] and quiet.compile_time_s == 0.0 and quiet.methods == ("paper",)
    assert flown == ["warm-up"]
    assert kernels.warm_up([sc, sc], notices.append).methods == ()  # once per process

    loud = kernels.warm_up([robust, sc], notices.append)
    assert loud.methods == ("robust",) and loud.compiled
    assert [n.done for n in notices] == [False, True]
    assert notices[0].estimate_s == kernels.estimate_s(["robust"])
    assert notices[1].elapsed_s == loud.compile_time_s > 0.0


def test_the_short_flight_is_the_scenario_cut_short() -> None:
    sc = ucav_jsb.load_scenario(ROOT / "scenarios" / "rig_fig7.yaml")
    short = kernels._short_copy(sc, "robust")
    assert short.rig is None and short.damage == () and short.detector.method == "robust"
    assert short.n_steps <= 20
    keep = ("aircraft", "dt_s", "initial", "sensors", "plant", "atmosphere", "output")
    assert {k: short.to_dict()[k] for k in keep} == {k: sc.to_dict()[k] for k in keep}


def test_a_sweep_compiles_in_its_parent_for_each_method(monkeypatch, tmp_path: Path) -> None:
    asked = []

    def fake_ensure(scenarios, on_compile=None):
        asked.append(sorted(s.detector.method for s in scenarios))
        if on_compile is not None:
            on_compile(CompileNotice(1.0))
            on_compile(CompileNotice(1.0, 2.5))
        return kernels.WarmUp(2.5, 2.5, ("paper", "robust"))

    monkeypatch.setattr(kernels, "ensure_compiled", fake_ensure)
    base = dict(SHORT, duration_s=0.2, damage=[])
    sw = sweep_from_dict({"name": "m", "base": base,
                          "grid": {"detector.method": ["paper", "robust", "paper"]}}, ROOT)
    notices: list[CompileNotice] = []
    res = run_sweep(sw, tmp_path / "out", workers=1, on_compile=notices.append)
    assert asked == [["paper", "robust"]]
    assert res.compile_time_s == 2.5 and [n.done for n in notices] == [False, True]
    assert res.failed == 0
    for rec in res.records:  # the parent's timings are not the cases'
        assert "compile_time_s" not in rec["summary"]


# --------------------------------------------------------------------------------------------
# From a cold cache (slow: numba compiles for real, tens of seconds)
# --------------------------------------------------------------------------------------------

COLD = textwrap.dedent("""
    import json, sys
    from pathlib import Path
    from ucav_jsb.batch.runner import run_sweep
    from ucav_jsb.config.sweep import sweep_from_dict
    import tests.test_warmup as t

    cache = Path(sys.argv[1])
    files = lambda: {str(p): p.stat().st_mtime_ns for p in cache.rglob("*.nb[ic]")}
    seen = {}
    def on_compile(n):
        if n.done:
            seen["after_compile"] = files()
        seen.setdefault("notices", []).append(n.elapsed_s)
    base = dict(t.SHORT, duration_s=0.6, detector={"method": "robust"})
    sw = sweep_from_dict({"name": "cold", "base": base,
                          "grid": {"sensors.current.noise_v_rms": [0.001, 0.002, 0.003]}},
                         Path(sys.argv[2]))
    res = run_sweep(sw, Path(sys.argv[3]), workers=2, on_compile=on_compile)
    print(json.dumps({"notices": seen["notices"], "compile": res.compile_time_s,
                      "failed": res.failed, "same": seen["after_compile"] == files(),
                      "n_files": len(files())}))
""")


@pytest.mark.slow
def test_a_cold_sweep_compiles_once_in_its_parent(tmp_path: Path) -> None:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    proc = subprocess.run([sys.executable, "-c", COLD, str(tmp_path / "cache"), str(ROOT),
                           str(tmp_path / "out")], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=1200)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    assert out["failed"] == 0 and out["n_files"] > 0
    assert out["notices"][0] is None and out["notices"][1] == out["compile"] > 0
    assert out["same"]  # the workers wrote nothing to the cache: they compiled nothing


@pytest.mark.slow
def test_a_cold_run_says_so_and_flies_the_same_numbers(tmp_path: Path) -> None:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    runs = []
    for name in ("cold", "warm"):
        proc = subprocess.run([sys.executable, "-m", "ucav_jsb.cli", "run", str(FIG7), "-o",
                               str(tmp_path / name), "--no-plots"], cwd=ROOT, env=env,
                              capture_output=True, text=True, timeout=1200)
        assert proc.returncode == 0, proc.stderr[-2000:]
        runs.append((proc, ucav_jsb.load_run(tmp_path / name)))
    (cold_proc, cold), (warm_proc, warm) = runs
    assert "compiling kernels once (about " in cold_proc.stderr
    assert "compiled kernels in " in cold_proc.stderr
    assert cold.compile_time_s > 0 and cold.wall_time_s > 0
    assert "compiling" not in warm_proc.stderr and warm.compile_time_s == 0.0
    assert f"after {cold.compile_time_s:.1f} s compiling kernels once" in cold_proc.stdout
    assert cold.timeseries.equals(warm.timeseries)
    # the cache is where NUMBA_CACHE_DIR says: a folder per source folder under it
    folders = {p.parent.name.split("_")[0] for p in (tmp_path / "cache").rglob("*.nbi")}
    assert folders == {"sim", "detector"}
