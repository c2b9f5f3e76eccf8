#!/usr/bin/env python3
"""Cost of the full lockstep (JSBSim + five actuators + sensors) against bare JSBSim.

Both fly the same trimmed ucav at the same dt in this process: "bare" runs fdm.run() with the
surfaces held at their trimmed positions (Python writes nothing); "lockstep" is
`ucav_jsb.simulate` on the same flight with the recorder at its default rate.
Setup (model check, trim, compilation) is excluded from both: each is timed over its stepping
loop only, by running the same scenario at two durations and differencing (the long run minus
the short run removes every fixed cost). Ratios come from one run, interleaved, best of N.

``--allocation wls`` flies the lockstep a second time with the flight computer's allocator
(``control.allocation: wls``, reconfigured as ``--reconfigure`` says; default truth, so the
allocation after the loss at half time solves its problem every step), interleaved with the
mixer's flights, and adds their ratio.

``--clock cpu`` times with this process's CPU time instead of the wall clock: on a machine
shared with other work, the wall clock adds the waits for a core, which differ from one
trial to the next far more than the loops do; it times the lockstep's ``fly`` inside each
``simulate``, as the wall clock figure (the flight's own ``wall_time_s``) does.

Without ``--detector`` the lockstep is also flown with the robust detector (the default
method), interleaved with the others, and its ratio to bare JSBSim is added
(``--no-robust`` leaves it out).

Last line: lockstep_ratio=<x> realtime_factor=<y>[ robust_ratio=<r>][ wls_over_mixer=<z>
realtime_factor_wls=<w>]
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from contextlib import contextmanager
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ucav_jsb.aircraft import aircraft_root  # noqa: E402
from ucav_jsb.sim.airframe import Airframe  # noqa: E402
from ucav_jsb.api import simulate  # noqa: E402
from ucav_jsb.config.scenario import scenario_from_dict  # noqa: E402
from ucav_jsb.sim import lockstep  # noqa: E402


def scenario(duration_s: float, dt_s: float, detector: bool, method: str = "paper",
             control: dict | None = None):
    d = {"name": "bench", "aircraft": "ucav", "duration_s": duration_s, "dt_s": dt_s,
         "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0, "heading_deg": 0.0},
         "damage": [{"at_s": duration_s / 2, "surface": "elevator_left", "failure_rate": 0.3}],
         "sensors": {"seed": 1}}
    if detector:
        d["detector"] = {"method": method}
    if control:
        d["control"] = control
    return scenario_from_dict(d, base_dir=Path.cwd())


def bare_loop_s(n_steps: int, dt_s: float, clock=time.perf_counter) -> float:
    af = Airframe(aircraft_root() / "ucav", dt_s)
    af.trim(3000.0, 180.0)
    run = af.run
    t0 = clock()
    for _ in range(n_steps):
        run()
    return clock() - t0


@contextmanager
def _fly_timed(clock):
    """Times the lockstep's ``fly`` inside ``simulate`` with ``clock`` (the flight without
    the scoring after it, whose cost grows with the record)."""
    spent = [0.0]
    if clock is None:
        yield spent
        return
    orig = lockstep.fly

    def timed(*a, **kw):
        t0 = clock()
        try:
            return orig(*a, **kw)
        finally:
            spent[0] = clock() - t0

    lockstep.fly = timed
    try:
        yield spent
    finally:
        lockstep.fly = orig


def lockstep_loop_s(duration_s: float, dt_s: float, detector: bool,
                    method: str = "paper", control: dict | None = None,
                    clock=None) -> float:
    # Difference of two durations cancels the fixed setup cost (trim, model check, compile).
    spent = []
    runs = []
    for d in (1.0, 1.0 + duration_s):
        with _fly_timed(clock) as fly_s:
            runs.append(simulate(scenario(d, dt_s, detector, method, control),
                                 detector=detector))
        spent.append(fly_s[0] if clock else runs[-1].wall_time_s)
    for r in runs:
        if not r.completed:
            raise SystemExit(f"benchmark run failed: {r.error}")
    return spent[1] - spent[0]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=20.0, help="simulated seconds per trial")
    ap.add_argument("--dt", type=float, default=0.001)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--allocation", choices=("mixer", "wls"), default="mixer",
                    help="wls: also fly the allocating flight computer and compare")
    ap.add_argument("--reconfigure", choices=("none", "truth"), default="truth",
                    help="with --allocation wls: what reshapes the allocation (default truth)")
    ap.add_argument("--detector", choices=("none", "paper", "robust"), default="none",
                    help="the detector the lockstep flies (default none)")
    ap.add_argument("--no-robust", action="store_true",
                    help="without --detector: do not also fly the robust detector")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="cpu: this process's CPU time (see the module docstring)")
    args = ap.parse_args(argv)
    n = round(args.duration / args.dt)
    cpu = time.process_time if args.clock == "cpu" else None
    det, method = args.detector != "none", args.detector
    wls = ({"allocation": "wls", "reconfigure": args.reconfigure}
           if args.allocation == "wls" else None)
    # warm caches (numba, model check)
    simulate(scenario(0.5, args.dt, det, method), detector=det)
    if wls:
        simulate(scenario(0.5, args.dt, det, method, control=wls), detector=det)
    robust = not det and not args.no_robust
    if robust:
        simulate(scenario(0.5, args.dt, True, "robust"), detector=True)
    bare, lock, lock_wls, lock_rob = [], [], [], []
    for _ in range(args.repeats):
        bare.append(bare_loop_s(n, args.dt, cpu or time.perf_counter))
        lock.append(lockstep_loop_s(args.duration, args.dt, det, method, clock=cpu))
        if robust:
            lock_rob.append(lockstep_loop_s(args.duration, args.dt, True, "robust", clock=cpu))
        if wls:
            lock_wls.append(lockstep_loop_s(args.duration, args.dt, det, method, control=wls,
                                            clock=cpu))
    b, lk = min(bare), min(lock)
    print(f"load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores, clock "
          f"{args.clock}")
    print(f"bare JSBSim:  {b / n * 1e6:7.2f} us/step")
    print(f"lockstep:     {lk / n * 1e6:7.2f} us/step")
    ratio = lk / b
    rtf = args.duration / lk
    line = f"lockstep_ratio={ratio:.2f} realtime_factor={rtf:.1f}"
    if robust:
        lr = min(lock_rob)
        print(f"lockstep, robust detector: {lr / n * 1e6:7.2f} us/step")
        line += f" robust_ratio={lr / b:.2f}"
    if wls:
        lw = min(lock_wls)
        print(f"lockstep wls: {lw / n * 1e6:7.2f} us/step (reconfigure {args.reconfigure})")
        line += f" wls_over_mixer={lw / lk:.3f} realtime_factor_wls={args.duration / lw:.1f}"
    print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
