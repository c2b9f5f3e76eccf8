#!/usr/bin/env python3
"""Where one lockstep step goes: JSBSim, the property tree, actuators, sensors, record,
detector, flight computer, hook and the loop itself, per step, without and with a detector.

The flight is ``scripts/bench_lockstep.py``'s (the trimmed ucav at 3000 m, 180 m/s, dt 1 ms,
the record at its default rate, a loss at half time). Each setting is flown under cProfile at
two durations and the profiles are differenced function by function, which removes every
fixed cost (model check, trim, building the kernels' arrays, scoring) and leaves the steps.
Each function's own time goes to the part of the step its source file or name belongs to; a
C function (a numpy call, a property node's get/set) goes to the parts of its callers, split
as its calls from each caller were timed. The numba kernels the lockstep calls are wrapped in
a Python function of their own name first, so the profile sees them.

cProfile adds a fixed cost to every Python and C call it sees, so a part made of many small
calls looks dearer under it than it is: the "share" column is of the profiled step, and
"us/step" applies that share to the step measured without the profiler (same flight,
differenced, best of --repeats, in this process's CPU time so that a shared machine's waits
for a core are left out), beside bare JSBSim measured the same way. JSBSim's binding is not
seen by cProfile either: ``fdm.run()`` is in ``Airframe.run``'s time, the property nodes'
get and set in the airframe's read and write methods'.

    python scripts/profile_step.py [--out docs/performance_profile.md]

Writes a Markdown table (the docs' performance page includes it) and prints it; last line
``lockstep_ratio=<x> robust_ratio=<y>`` (unprofiled, against bare JSBSim, this run).
"""

from __future__ import annotations

import argparse
import cProfile
import os
import pstats
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench_lockstep import bare_loop_s, lockstep_loop_s, scenario  # noqa: E402

from ucav_jsb.api import simulate  # noqa: E402

STEP_KERNEL = "actuators + sensors + record, one kernel"
PARTS = ("JSBSim step", "property tree", "actuators", "sensors", "record", STEP_KERNEL,
         "detector", "flight computer", "hook", "lockstep loop")


def _part(key: tuple[str, int, str]) -> str | None:
    """The part of the step a profiled function belongs to by itself (None: by its callers)."""
    path, _, name = key
    p = path.replace(os.sep, "/")
    if p.endswith("sim/airframe.py"):
        # the binding's methods are not seen by cProfile: they are in their callers' time
        return "JSBSim step" if name == "run" else "property tree"
    if p.endswith("sim/actuator.py") or p.endswith("sim/rig.py") or name == "kernel:actuators":
        return "actuators"
    if p.endswith("sim/sensors.py") or name == "kernel:sensors":
        return "sensors"
    if name in ("kernel:record", "_record"):
        return "record"
    if name == "kernel:step":
        return STEP_KERNEL
    if "/detector/" in p or name.startswith("kernel:detector") or (
            p.endswith("ucav_jsb/api.py") and name == "update"):
        return "detector"
    if p.endswith("sim/flight_computer.py") or "/control/" in p:
        return "flight computer"
    if p.endswith("sim/stepcontrol.py") or "/live/" in p:
        return "hook"
    if p.endswith("sim/lockstep.py"):
        return "lockstep loop"
    return None  # a C function or a helper elsewhere: its callers' part


def _wrap_kernels() -> None:
    """Put each numba kernel the lockstep calls behind a Python function named after the part
    it does, so cProfile (which does not see a call into a numba dispatcher) sees it."""
    import ucav_jsb.detector.bundles as bundles
    import ucav_jsb.detector.motion as motion
    import ucav_jsb.sim.actuator as actuator
    import ucav_jsb.sim.lockstep as lockstep
    import ucav_jsb.sim.sensors as sensors

    targets = [(actuator, "_bank_step", "actuators"), (sensors, "_measure", "sensors"),
               (lockstep, "_record", "record"), (lockstep, "_step_kernel", "step"),
               (bundles, "flown_paper", "detector"), (bundles, "flown_robust", "detector"),
               (motion, "motion_sample", "detector")]
    for module, attr, part in targets:
        kernel = getattr(module, attr, None)
        if kernel is None or not hasattr(kernel, "py_func"):
            continue
        code = "def _w(*a):\n    return _k(*a)\n"
        scope = {"_k": kernel}
        exec(compile(code, f"kernel:{part}", "exec"), scope)  # noqa: S102
        wrapper = scope["_w"]
        wrapper.__code__ = wrapper.__code__.replace(co_name=f"kernel:{part}")
        setattr(module, attr, wrapper)


def _profile(duration_s: float, dt_s: float, method: str) -> pstats.Stats:
    det = method != "none"
    prof = cProfile.Profile()
    prof.enable()
    res = simulate(scenario(duration_s, dt_s, det, method), detector=det)
    prof.disable()
    if not res.completed:
        raise SystemExit(f"profiled flight failed: {res.error}")
    return pstats.Stats(prof)


def _by_part(st: pstats.Stats) -> dict[str, float]:
    """Own time per part [s]; a C function's split over its callers' parts."""
    own: dict[str, float] = {p: 0.0 for p in PARTS}
    raw = st.stats  # type: ignore[attr-defined]
    for key, (_, _, tt, _, callers) in raw.items():
        part = _part(key)
        if part is None and key[2].startswith("kernel:"):
            part = "lockstep loop"
        if part is not None:
            own[part] += tt
            continue
        total_edge = sum(edge[2] for edge in callers.values()) or 1.0
        for caller, edge in callers.items():
            cpart = _part(caller)
            if cpart is None and caller[2].startswith("kernel:"):
                cpart = "lockstep loop"
            if cpart is not None:
                own[cpart] += tt * edge[2] / total_edge
    return own


def profile_parts(duration_s: float, dt_s: float, method: str) -> dict[str, float]:
    """Seconds per step of each part, from the difference of two profiled durations."""
    short = _by_part(_profile(1.0, dt_s, method))
    long = _by_part(_profile(1.0 + duration_s, dt_s, method))
    n = round(duration_s / dt_s)
    return {p: max(0.0, long[p] - short[p]) / n for p in PARTS}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    ap.add_argument("--dt", type=float, default=0.001)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("docs/performance_profile.md"))
    args = ap.parse_args(argv)
    n = round(args.duration / args.dt)
    methods = ("none", "robust")
    for m in methods:  # compile or load every kernel first
        simulate(scenario(0.5, args.dt, m != "none", m), detector=m != "none")
    cpu = time.process_time  # a shared machine's waits for a core left out
    bare = min(bare_loop_s(n, args.dt, cpu) for _ in range(args.repeats)) / n
    step = {m: min(lockstep_loop_s(args.duration, args.dt, m != "none", m, clock=cpu)
                   for _ in range(args.repeats)) / n for m in methods}
    _wrap_kernels()
    parts = {m: profile_parts(args.duration, args.dt, m) for m in methods}

    load = os.getloadavg()[0]
    lines = [
        "| part of the step | no detector: share | us/step | robust detector: share "
        "| us/step |",
        "|---|---:|---:|---:|---:|"]
    for p in PARTS:
        cells = []
        for m in methods:
            tot = sum(parts[m].values()) or 1.0
            share = parts[m][p] / tot
            cells += [f"{100 * share:.1f} %", f"{share * step[m] * 1e6:.2f}"]
        lines.append(f"| {p} | " + " | ".join(cells) + " |")
    lines.append(f"| **the step, unprofiled** | | **{step['none'] * 1e6:.2f}** | "
                 f"| **{step['robust'] * 1e6:.2f}** |")
    lines.append(f"| bare JSBSim, unprofiled | | {bare * 1e6:.2f} | | {bare * 1e6:.2f} |")
    lines.append("")
    lines.append(f"Lockstep / bare JSBSim: {step['none'] / bare:.2f} without a detector, "
                 f"{step['robust'] / bare:.2f} with the robust one "
                 f"({args.duration:g} s flights at dt {args.dt * 1e3:g} ms, best of "
                 f"{args.repeats}, CPU time; load average {load:.2f} on {os.cpu_count()} cores; "
                 f"`python scripts/profile_step.py`).")
    text = "\n".join(lines) + "\n"
    args.out.write_text(text)
    print(text)
    print(f"lockstep_ratio={step['none'] / bare:.2f} robust_ratio={step['robust'] / bare:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
