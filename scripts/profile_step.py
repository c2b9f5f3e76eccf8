#!/usr/bin/env python3
"""Where one lockstep step goes: JSBSim, the property tree, the step kernel's parts (units,
sensors, record, actuators, and the call itself), the detector, and the loop around them.

The flight is ``scripts/bench_lockstep.py``'s (the trimmed ucav at 3000 m, 180 m/s, dt 1 ms,
the record at its default rate, a loss at half time), flown by ``ucav_jsb.simulate``. Every
figure is CPU time of this process, best of --repeats, so that a shared machine's waits for a
core are left out:

- the step, without and with the robust detector: the flight's stepping loop, two durations
  differenced (every fixed cost, model check, trim, scoring, cancels);
- JSBSim: bare ``fdm.run()`` on the same trimmed aircraft, Python writing nothing;
- the property tree: the step's reads (flight state, commands, hinge moments, pressures) and
  writes (surface positions) through the same bound getters and setters the lockstep holds,
  timed alone on that aircraft;
- the step kernel: its calls as flown are captured at one step of a flight and replayed,
  each phase alone and the call with nothing to do (the cost of crossing into compiled code
  with its arguments); the actuators' phase on a copy of the buffer, so the flight's state is
  not advanced twice;
- the detector: the step with the robust detector less the step without (its kernel, its
  Python, the second kernel call a step then needs, and the record's detector columns), and
  its ``update`` alone, timed around each call in a flight;
- the loop: what is left of the step.

    python scripts/profile_step.py [--out docs/performance_profile.md]

Writes a Markdown table (the docs' performance page includes it) and prints it; last line
``lockstep_ratio=<x> robust_ratio=<y>`` (against bare JSBSim, this run).
"""

from __future__ import annotations

import argparse
import operator
import os
import struct
import sys
import time
from collections import deque
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench_lockstep import bare_loop_s, lockstep_loop_s, scenario  # noqa: E402

import ucav_jsb.sim.lockstep as lockstep  # noqa: E402
from ucav_jsb.aircraft import aircraft_root  # noqa: E402
from ucav_jsb.api import simulate  # noqa: E402
from ucav_jsb.sim.airframe import Airframe  # noqa: E402

CPU = time.process_time
N_REPLAY = 20000


def property_io_s(n_steps: int) -> float:
    """CPU seconds of ``n_steps`` steps' property reads and writes, as the lockstep does
    them."""
    af = Airframe(aircraft_root() / "ucav", 0.001)
    af.trim(3000.0, 180.0)
    getters, _ = af.step_inputs()
    setters = af.position_setters()
    inputs = np.zeros(len(getters))
    read = struct.Struct(f"{len(getters)}d").pack_into
    write = deque(maxlen=0).extend
    call = operator.call
    positions = np.array(af.surface_positions_rad())
    t0 = CPU()
    for _ in range(n_steps):
        read(inputs, 0, *map(call, getters))
        write(map(call, setters, positions.tolist()))
    return CPU() - t0


def kernel_parts_s() -> dict[str, float]:
    """CPU seconds per call of the step kernel's phases, replayed on a captured step."""
    kernel = lockstep._step_kernel
    captured = []

    def capture(arena, k, phases):
        if k == 1000 and not captured:
            captured.append(arena.copy())
        return kernel(arena, k, phases)

    lockstep._step_kernel = capture
    try:
        simulate(scenario(2.0, 0.001, False), detector=False)
    finally:
        lockstep._step_kernel = kernel
    arena = captured[0]

    def per_call(k: int, phases: int, buf: np.ndarray) -> float:
        kernel(buf, k, phases)
        t0 = CPU()
        for _ in range(N_REPLAY):
            kernel(buf, k, phases)
        return (CPU() - t0) / N_REPLAY

    # a step not on the record's stride records nothing: the call with nothing to do
    idle = per_call(1001, lockstep._RECORD, arena)
    units = per_call(1001, lockstep._CONVERT, arena) - idle
    sample = per_call(1000, lockstep._SAMPLE, arena) - idle - units
    record = per_call(1000, lockstep._RECORD, arena) - idle
    actuate = per_call(1001, lockstep._ACTUATE, arena.copy()) - idle
    return {"call": idle, "units": units, "sensors": sample, "record": record,
            "actuators": actuate}


def detector_update_s(duration_s: float, dt_s: float) -> float:
    """CPU seconds per call of the robust detector's ``update`` as the lockstep calls it
    (its Python and its kernel), timed around each call less the timer's own cost."""
    from ucav_jsb import api

    orig = api._FlownDetector.update
    spent = [0.0, 0]

    def timed(self, sample, command_rad):
        t0 = CPU()
        out = orig(self, sample, command_rad)
        spent[0] += CPU() - t0
        spent[1] += 1
        return out

    api._FlownDetector.update = timed
    try:
        simulate(scenario(duration_s, dt_s, True, "robust"), detector=True)
    finally:
        api._FlownDetector.update = orig
    t0 = CPU()
    for _ in range(N_REPLAY):
        CPU()
    return spent[0] / spent[1] - (CPU() - t0) / N_REPLAY


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds")
    ap.add_argument("--dt", type=float, default=0.001)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", type=Path, default=Path("docs/performance_profile.md"))
    args = ap.parse_args(argv)
    n = round(args.duration / args.dt)
    for m in ("none", "robust"):  # compile or load every kernel first
        simulate(scenario(0.5, args.dt, m != "none", m), detector=m != "none")
    bare, step, robust, props = [], [], [], []
    for _ in range(args.repeats):
        bare.append(bare_loop_s(n, args.dt, CPU) / n)
        step.append(lockstep_loop_s(args.duration, args.dt, False, clock=CPU) / n)
        robust.append(lockstep_loop_s(args.duration, args.dt, True, "robust", clock=CPU) / n)
        props.append(property_io_s(n) / n)
    bare_s, step_s, robust_s, prop_s = min(bare), min(step), min(robust), min(props)
    parts = kernel_parts_s()
    update_s = detector_update_s(args.duration, args.dt)
    stride = 5  # the record's default: 200 Hz at 1 ms
    kernel_s = (parts["call"] + parts["units"] + parts["sensors"] + parts["actuators"]
                + parts["record"] / stride)
    loop_s = step_s - bare_s - prop_s - kernel_s

    us = 1e6
    rows = [
        ("JSBSim's step (`fdm.run()`)", bare_s),
        ("property tree: 24 reads, 5 writes (bound node methods)", prop_s),
        ("step kernel: the call itself (crossing into compiled code)", parts["call"]),
        ("step kernel: readings to SI", parts["units"]),
        ("step kernel: sensors (ADC, potentiometer, air data, pitot, gyro)",
         parts["sensors"]),
        (f"step kernel: record (a row every {stride} steps)", parts["record"] / stride),
        ("step kernel: actuators (five servo loops)", parts["actuators"]),
        ("the loop (Python control flow, noise blocks, setpoints)", loop_s),
    ]
    lines = ["| part of the step | us/step | share |", "|---|---:|---:|"]
    for label, s in rows:
        s = max(s, 0.0)  # a part below the timing's resolution can come out a hair negative
        lines.append(f"| {label} | {s * us:.2f} | {100 * s / step_s:.0f} % |")
    lines.append(f"| **the step, no detector** | **{step_s * us:.2f}** | 100 % |")
    lines.append(f"| robust detector, its extra per step | {(robust_s - step_s) * us:.2f} | |")
    lines.append(f"| of which its `update` (Python and its kernel) | {update_s * us:.2f} | |")
    lines.append(f"| **the step, robust detector** | **{robust_s * us:.2f}** | |")
    lines.append("")
    lines.append("Each part is timed on its own, so the parts need not add up to the step "
                 "exactly; the loop's row is the step less the others.")
    lines.append("")
    lines.append(f"Lockstep / bare JSBSim: {step_s / bare_s:.2f} without a detector, "
                 f"{robust_s / bare_s:.2f} with the robust one ({args.duration:g} s flights "
                 f"at dt {args.dt * 1e3:g} ms, CPU time, best of {args.repeats}; load "
                 f"average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores; "
                 f"`python scripts/profile_step.py`).")
    text = "\n".join(lines) + "\n"
    args.out.write_text(text)
    print(text)
    print(f"lockstep_ratio={step_s / bare_s:.2f} robust_ratio={robust_s / bare_s:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
