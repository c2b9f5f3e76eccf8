#!/usr/bin/env python3
"""Pacing of the live mode: lag (simulated minus wall time x speed) over a live flight at
speed 1 with the panel's traffic (a client thread polling GET /api/state?since=... at the
panel's 25 Hz), and the highest speed the machine sustains.

- Pacing: every step's lag as the pacer measured it, after its sleep (0 or negative: the
  pacer never lets the flight run ahead); p99 of how far behind, in ms of simulated time.
- Top speed: the same live flight (hook, server, polling client) asked for x1000, which the
  pacer never has to sleep for; simulated over wall seconds from the first step to the end.
  Then a paced check at 0.8 of it, reporting its own p99 (a speed is "sustained" when its
  lag stays bounded without slips).

The machine is shared: other processes' load shows up here as lag. Last line:
pacing_p99_ms=<x> max_speed=<y>
"""

from __future__ import annotations

import argparse
import json
import sys
import threading
import time
import urllib.request
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import ucav_jsb  # noqa: E402
from ucav_jsb.live import LiveSession, serve  # noqa: E402

POLL_S = 0.04  # the panel's poll period


def scenario(duration_s: float):
    return ucav_jsb.load_scenario({
        "name": "bench-live", "aircraft": "ucav", "duration_s": duration_s,
        "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0, "heading_deg": 0.0},
        "commands": {"pitch_deg": 2.0},
        "damage": [{"at_s": duration_s / 2, "surface": "elevator_left", "failure_rate": 0.3}],
        "sensors": {"seed": 1}})


def fly(duration_s: float, speed: float) -> tuple[dict, float, int]:
    """(pacing stats, simulated s per wall s, polls answered) of one live flight."""
    session = LiveSession(scenario(duration_s), speed=speed)
    server = serve(session, "127.0.0.1", 0)
    polls = 0
    stop = threading.Event()

    def client() -> None:  # the panel: incremental state at 25 Hz
        nonlocal polls
        since = -1.0
        while not stop.is_set():
            with urllib.request.urlopen(f"{server.url}api/state?since={since}") as r:
                st = json.load(r)
            t = st["history"]["data"][0]
            since = t[-1] if t else since
            polls += 1
            time.sleep(POLL_S)

    th = threading.Thread(target=client, daemon=True)
    th.start()
    session.start()
    res = session.wait()
    stop.set()
    th.join()
    server.close()
    live = res.summary["live"]
    return live["pacing"], res.sim_time_s / live["flown_wall_time_s"], polls


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=60.0, help="paced flight [s]")
    ap.add_argument("--top-duration", type=float, default=15.0, help="unpaced flight [s]")
    args = ap.parse_args()

    stats, rate, polls = fly(args.duration, 1.0)
    print(f"speed 1, {args.duration:g} s, {polls} polls: lag p50 {stats['lag_p50_ms']:.3f} ms, "
          f"p99 {stats['lag_p99_ms']:.3f} ms, max {stats['lag_max_ms']:.2f} ms, ahead max "
          f"{stats['ahead_max_ms']:.3f} ms, {stats['slips']} slips (x{rate:.3f} achieved)")
    _, top, polls_top = fly(args.top_duration, 1000.0)
    print(f"unpaced, {args.top_duration:g} s, {polls_top} polls: x{top:.2f} real time")
    check, _, _ = fly(min(args.top_duration, 10.0), 0.8 * top)
    print(f"check at x{0.8 * top:.2f}: lag p99 {check['lag_p99_ms']:.2f} ms, "
          f"{check['slips']} slips")
    print(f"pacing_p99_ms={stats['lag_p99_ms']:.3f} max_speed={top:.2f}")


if __name__ == "__main__":
    main()
