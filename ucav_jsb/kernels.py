"""The flight's compiled kernels: compiled once per machine, visibly, before a flight is timed.

The lockstep's actuator, sensor and record kernels and the detector's are numba functions
with ``cache=True``. The first process that flies after an install (or after numba, Python or
the package's sources change) compiles them, which takes tens of seconds
(``COMPILE_ESTIMATE_S``); every later process loads them from numba's on-disk cache in a
fraction of a second.

``warm_up(scenarios)`` flies each scenario cut to a few steps (no damage, no bench), once per
process and detector method, so the kernels are compiled for exactly the argument types a
flight passes them. ``ucav_jsb.simulate`` calls it before its flight: the flight's
``wall_time_s`` leaves the compile out and ``compile_time_s`` says what it cost (0.0 when
every kernel came from the cache). The compile is told to an ``on_compile`` callback
(``ucav_jsb.progress.CompileNotice``), numba's own compile events saying whether it happens.
``ensure_compiled(scenarios)`` is the same for a sweep's parent: it first asks numba's cache
index whether the kernels are there (``cache_ready``) and flies nothing if they are.

Where the cache lives (numba decides; ``cache_dirs()`` lists the folders):

- ``$NUMBA_CACHE_DIR`` when set, one folder per source folder under it;
- else ``__pycache__`` beside the sources (``ucav_jsb/sim/__pycache__``,
  ``ucav_jsb/detector/__pycache__``) when that is writable;
- else numba's per-user folder (``~/.cache/numba`` on Linux).

Several processes at once: numba writes each index (``.nbi``) and data (``.nbc``) file under
a temporary name and renames it into place (``os.replace``), so no process reads half a file
and loading is safe from any number of processes. Two processes compiling one kernel at once
both rewrite its index (read, add, replace), so one entry can be lost and compiled again
later: a sweep therefore compiles in its parent before the workers start, and they only read.
"""

from __future__ import annotations

import importlib
import os
import threading
import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from numba.core import event

from ucav_jsb.progress import CompileHook, CompileNotice

if TYPE_CHECKING:
    from ucav_jsb.config.scenario import Scenario

# The kernels the lockstep calls from Python, by what needs them ("none": every flight; a
# detector method: its flights). Each compiles, and is cached, with everything it calls.
ENTRY_KERNELS: dict[str, tuple[str, ...]] = {
    "none": ("ucav_jsb.sim.lockstep:_step_kernel",),
    # with a detector the record's detector blocks too
    "paper": ("ucav_jsb.detector.bundles:flown_paper", "ucav_jsb.sim.lockstep:_record_detector"),
    "robust": ("ucav_jsb.detector.bundles:flown_robust",
               "ucav_jsb.sim.lockstep:_record_detector"),
    "motion": ("ucav_jsb.detector.motion:motion_sample", "ucav_jsb.sim.lockstep:_record_detector"),
    "fused": ("ucav_jsb.detector.bundles:flown_robust", "ucav_jsb.detector.motion:motion_sample",
              "ucav_jsb.detector.fused:_arbitrate", "ucav_jsb.sim.lockstep:_record_detector"),
    # control.allocation wls: the flight computer's own kernels (the allocator's and the
    # onboard B's, in ucav_jsb.control, are compiled by the same warm-up)
    "wls": ("ucav_jsb.sim.lockstep:_step_kernel_wls",
            "ucav_jsb.sim.flight_computer:_changed", "ucav_jsb.sim.flight_computer:_raw_scales",
            "ucav_jsb.control.effectiveness:evaluate"),
    # control.law generic: the law's arithmetic and the allocator's box, called from Python
    "generic": ("ucav_jsb.control.law:law_step", "ucav_jsb.control.allocation:step_box",
                "ucav_jsb.control.effectiveness:evaluate"),
}

# Typical compile times on a 2-core x86-64 machine [s] (a loaded machine takes up to twice as
# long): the lockstep's kernels, then each method's detector with the isolator it flies with.
COMPILE_ESTIMATE_S: dict[str, float] = {"none": 12.0, "paper": 20.0, "robust": 36.0,
                                        "motion": 20.0, "fused": 58.0,
                                        "wls": 10.0, "generic": 6.0}

# Steps of the cut flight, at least: it samples, detects and records from its first step.
_SHORT_STEPS = 4


@dataclass(frozen=True)
class WarmUp:
    """What a warm-up did: ``compile_time_s`` the time it took when numba compiled anything
    (0.0 when every kernel came from the cache or was already loaded), ``wall_time_s`` its
    whole time, ``methods`` the detector methods it flew."""

    compile_time_s: float = 0.0
    wall_time_s: float = 0.0
    methods: tuple[str, ...] = ()

    @property
    def compiled(self) -> bool:
        return self.compile_time_s > 0.0


_lock = threading.Lock()
_warm: set[str] = set()  # methods whose kernels this process has compiled or loaded


def method_of(scenario: Scenario, detector: bool = True) -> str:
    """The kernel set a flight needs: its detector method, "none" without a detector."""
    return scenario.detector.method if detector else "none"


def kernel_sets(scenario: Scenario, detector: bool = True) -> set[str]:
    """Every kernel set a flight needs: its method's, the allocator's under
    ``control.allocation: wls`` and the generic law's under ``control.law: generic``."""
    return ({method_of(scenario, detector)}
            | ({"wls"} if scenario.control.allocation == "wls" else set())
            | ({"generic"} if scenario.control.law == "generic" else set()))


def estimate_s(methods: Iterable[str]) -> float:
    """Typical time to compile the kernels of flights with these methods, from cold [s]."""
    return COMPILE_ESTIMATE_S["none"] + sum(COMPILE_ESTIMATE_S.get(m, 0.0)
                                            for m in set(methods) - {"none"})


def _short_copy(scenario: Scenario, method: str) -> Scenario:
    """The scenario cut to a few steps, flying ``method``; no damage, no bench and level
    commands (what they change runs in Python and JSBSim, not in the kernels)."""
    from ucav_jsb.config.scenario import scenario_from_dict

    dt = scenario.dt_s
    per_sample = max(1, round((scenario.sensors.sample_period_s or dt) / dt))
    steps = max(_SHORT_STEPS, 2 * per_sample, 2 * scenario.output_stride)
    d = scenario.to_dict()
    d.pop("rig", None)
    d.update(name="warm-up", duration_s=steps * dt, damage=[], commands={})
    if method != "none":
        d["detector"] = {**d["detector"], "method": method}
    return scenario_from_dict(d, base_dir=scenario.base_dir)


class _FirstCompile(event.Listener):
    """Tells ``on_compile`` when numba starts its first compile (a load from the cache sends
    no compile event)."""

    def __init__(self, estimate: float, on_compile: CompileHook | None) -> None:
        self.estimate = estimate
        self.on_compile = on_compile
        self.seen = False

    def on_start(self, ev: Any) -> None:
        if not self.seen:
            self.seen = True
            if self.on_compile is not None:
                self.on_compile(CompileNotice(self.estimate))

    def on_end(self, ev: Any) -> None:
        pass


def warm_up(scenarios: Scenario | Sequence[Scenario], on_compile: CompileHook | None = None,
            *, detector: bool = True) -> WarmUp:
    """Compile (or load from numba's cache) every kernel these scenarios' flights use, once per
    process and detector method; a method done before costs nothing. ``on_compile`` gets a
    ``CompileNotice`` as compiling starts and one when it is done, only if numba compiles.
    ``detector=False``: the flights fly without a detector. A scenario that cannot be cut
    short is left out (its flight compiles what it needs), and a failing flight (a trim that
    fails) raises nothing here: the flight itself will say so."""
    from ucav_jsb.api import _simulate
    from ucav_jsb.config.problems import ScenarioError

    scs = [scenarios] if not isinstance(scenarios, Sequence) else list(scenarios)
    t0 = time.perf_counter()
    with _lock:
        todo: dict[str, Scenario] = {}
        wls = None  # a scenario that flies the allocator, when its kernels are still to do
        generic = None  # likewise the generic law
        for sc in scs:
            m = method_of(sc, detector)
            sets = kernel_sets(sc, detector)
            if "wls" in sets and "wls" not in _warm and wls is None:
                wls = sc
            if "generic" in sets and "generic" not in _warm and generic is None:
                generic = sc
            if m in _warm or m in todo:
                continue
            try:
                todo[m] = _short_copy(sc, m)
            except ScenarioError:
                pass
        if not todo and wls is None and generic is None:
            return WarmUp()
        extra = [k for k, sc in (("wls", wls), ("generic", generic)) if sc is not None]
        first = _FirstCompile(estimate_s([*todo, *extra]), on_compile)
        with event.install_listener("numba:compile", first):
            for m, short in todo.items():
                if _simulate(short, detector=m != "none").completed:  # else it called none
                    _warm.update((m, "none"))
            if todo and "recovery" not in _warm:
                # what scoring an event's recovery calls (the short flights have no events)
                from ucav_jsb.api import _onboard_b

                _onboard_b(next(iter(todo.values())))
                _warm.add("recovery")
            if wls is not None and _warm_allocator(wls):
                _warm.add("wls")
            if generic is not None and _warm_generic_law(generic):
                _warm.add("generic")
        wall = time.perf_counter() - t0
    if not first.seen:
        return WarmUp(0.0, wall, tuple(todo))
    if on_compile is not None:
        on_compile(CompileNotice(first.estimate, wall))
    return WarmUp(wall, wall, tuple(todo))


def _warm_allocator(scenario: Scenario) -> bool:
    """The allocator's kernels, for the argument types a flight passes them: its short flight
    (no fault, so the allocation runs its shortcut), one solve of a problem of the aircraft's
    size and the diagnosis' comparisons. False when the short flight cannot be built or
    fails."""
    import numpy as np

    from ucav_jsb.api import _simulate
    from ucav_jsb.config.problems import ScenarioError
    from ucav_jsb.control import wls_alloc
    from ucav_jsb.sim import flight_computer
    from ucav_jsb.sim.lockstep import _flight_computer, load_actuators_for

    try:
        short = _short_copy(scenario, "none")
    except ScenarioError:
        return False
    if not _simulate(short, detector=False).completed:
        return False
    n = len(scenario.surfaces)
    wls_alloc(np.eye(3, n), np.ones(3), -np.ones(n), np.ones(n), preferred=np.zeros(n))
    # what following a diagnosis calls, on the detector's output arrays' types, and the
    # reshaping of the allocation after it (the short flight has none)
    flight_computer._changed(np.zeros(n), np.zeros(n))
    flight_computer._raw_scales(np.zeros(n), np.zeros(n), np.ones(n))
    fc = _flight_computer(scenario, load_actuators_for(scenario.aircraft_dir), scenario.dt_s,
                          np.zeros(n))
    fc._refresh()
    fc._pin_correction()
    return True


def _warm_generic_law(scenario: Scenario) -> bool:
    """The generic law's kernels: its short flight (which designs and flies the law). False
    when the short flight cannot be built or fails."""
    from ucav_jsb.api import _simulate
    from ucav_jsb.config.problems import ScenarioError

    try:
        short = _short_copy(scenario, "none")
    except ScenarioError:
        return False
    return bool(_simulate(short, detector=False).completed)


# -- the cache, without compiling -------------------------------------------------------------

def _dispatcher(entry: str) -> Any:
    module, _, name = entry.partition(":")
    return getattr(importlib.import_module(module), name)


def _cached_here(dispatcher: Any) -> bool:
    """Whether numba's on-disk cache holds this kernel, fresh, for this machine's CPU (an
    index entry with its source stamp, its bytecode and this target, and the data file it
    names). Reads numba's cache index through numba's own (internal) reader."""
    cache = dispatcher._cache
    index = cache._cache_file._load_index()  # {} when absent, stale or of another numba
    codegen = dispatcher.targetctx.codegen()
    for key, data_name in index.items():
        if (key == cache._index_key(key[0], codegen)
                and os.path.isfile(os.path.join(cache.cache_path, data_name))):
            return True
    return False


def cache_ready(methods: Iterable[str]) -> bool:
    """Whether a flight with each of these detector methods would load every kernel from
    numba's cache, compiling nothing (False if numba's cache cannot be read this way)."""
    try:
        entries = {e for m in {"none", *methods} for e in ENTRY_KERNELS[m]}
        return all(_cached_here(_dispatcher(e)) for e in sorted(entries))
    except Exception:  # an unknown method, a numba whose cache reads differently
        return False


def ensure_compiled(scenarios: Sequence[Scenario], on_compile: CompileHook | None = None
                    ) -> WarmUp:
    """For a process that starts others which fly (a sweep's parent): compile whatever
    kernels these scenarios' flights would not find in numba's cache, so those processes only
    load; flies nothing when the cache has them all."""
    methods = set().union(*(kernel_sets(sc) for sc in scenarios)) if scenarios else set()
    if not scenarios or cache_ready(methods):
        return WarmUp()
    return warm_up(scenarios, on_compile)


def cache_dirs() -> list[Path]:
    """The folders numba keeps the flight's kernels in (see the module docstring)."""
    dirs = []
    for entries in ENTRY_KERNELS.values():
        for e in entries:
            p = Path(_dispatcher(e).stats.cache_path)
            if p not in dirs:
                dirs.append(p)
    return dirs
