#!/usr/bin/env python3
"""What the generic flight-control law costs: its update per sensor sample, and a whole
flight with it against the same flight with the aircraft's own law, in one run.

    python scripts/bench_generic_law.py [--aircraft ucav] [--seconds 5] [--repeats 3]

CPU time of this process (``time.process_time``, so a shared machine's other load is left
out), best of ``--repeats``: the law's ``update`` on a recorded-like state near the trim, and
the ucav (or ``--aircraft``) flying ``--seconds`` level with no detector under
``control.law: aircraft`` and ``generic`` (the design, done once per process, outside the
timing). The ratio is the figure to quote.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import ucav_jsb  # noqa: E402
from ucav_jsb.aircraft import aircraft_root  # noqa: E402
from ucav_jsb.control import ControlEffectiveness  # noqa: E402
from ucav_jsb.control.law import GenericLaw  # noqa: E402
from ucav_jsb.design.flight_law import schedule_for  # noqa: E402
from ucav_jsb.sim.lockstep import load_actuators_for  # noqa: E402

ALTITUDE_M, AIRSPEED_MPS = 3000.0, 180.0
UPDATES = 20000


def update_us(aircraft: str, repeats: int) -> float:
    d = aircraft_root() / aircraft
    schedule = schedule_for(d, ALTITUDE_M, AIRSPEED_MPS)
    servos = load_actuators_for(d)
    travel = np.array([p.travel_rad for p in servos])
    law = GenericLaw(schedule, ControlEffectiveness.from_aircraft(d), -travel, travel,
                     [p.no_load_rate_rad_s for p in servos], 0.001)
    p = schedule.points[len(schedule.points) // 2]
    state = np.array([ALTITUDE_M, AIRSPEED_MPS + 0.5, p.alpha_rad, 0.001, 0.002,
                      p.theta_rad, 0.001, 0.002, 0.001, 0.001])
    setpoint = np.array([p.theta_rad, 0.0, 0.0, AIRSPEED_MPS, 1.0])
    best = np.inf
    for _ in range(repeats):
        t = time.process_time()
        for i in range(UPDATES):
            law.update(i * 0.001, state, setpoint)
        best = min(best, (time.process_time() - t) / UPDATES)
    return best * 1e6


def flight_s(aircraft: str, seconds: float, law: str, repeats: int) -> float:
    sc = ucav_jsb.load_scenario({
        "aircraft": aircraft, "duration_s": seconds,
        "initial": {"altitude_m": ALTITUDE_M, "airspeed_mps": AIRSPEED_MPS},
        "control": {"law": law}, "detector": {"method": "none"}, "turbulence": "none"})
    ucav_jsb.simulate(sc)  # warm: kernels, the design
    best = np.inf
    for _ in range(repeats):
        t = time.process_time()
        ucav_jsb.simulate(sc)
        best = min(best, time.process_time() - t)
    return best


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--aircraft", default="ucav")
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args(argv)
    print(f"GenericLaw.update: {update_us(args.aircraft, args.repeats):.1f} us CPU per sample")
    own = flight_s(args.aircraft, args.seconds, "aircraft", args.repeats)
    generic = flight_s(args.aircraft, args.seconds, "generic", args.repeats)
    print(f"{args.aircraft}, {args.seconds:g} s level, no detector: law aircraft {own:.2f} s "
          f"CPU, generic {generic:.2f} s CPU, ratio {generic / own:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
