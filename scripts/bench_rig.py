#!/usr/bin/env python3
"""Cost of the rig bridge: loopback round-trip time per step, and the realtime factor of a run
through the bridge against the same run in process.

The bench is the reference emulator in its own process (`ucav-jsb rig-emulator --port 0`), as
a real bench would be. The round trip is timed on the protocol alone (a STEP datagram out, its
reply back, the emulator's servo step included), over the same number of steps as the run; the
realtime factors are `simulate`'s own (simulated time / wall time, trim included) for the same
scenario with and without its rig block, flown in turn, fastest of N each.

Last line: rig_rtt_p99_us=<x> rig_realtime_factor=<y>
"""

from __future__ import annotations

import argparse
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ucav_jsb.api import simulate  # noqa: E402
from ucav_jsb.config.scenario import scenario_from_dict  # noqa: E402
from ucav_jsb.sim import rig_protocol as wire  # noqa: E402


def scenario(duration_s: float, dt_s: float, port: int | None):
    d = {"name": "bench-rig", "aircraft": "ucav", "duration_s": duration_s, "dt_s": dt_s,
         "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0},
         "damage": [{"at_s": duration_s / 2, "surface": "elevator_left", "failure_rate": 0.3}],
         "sensors": {"seed": 1}}
    if port is not None:
        d["rig"] = {"port": port, "timeout_s": 1.0}
    return scenario_from_dict(d, base_dir=ROOT)


def round_trips_us(port: int, n: int, dt_s: float) -> np.ndarray:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.connect(("127.0.0.1", port))
    sock.settimeout(1.0)
    session = 0xBE7C
    out = np.empty(n)
    try:
        sock.send(wire.encode_request(wire.START, 0, session, 0, 0.0, 0.0, 0.0, dt_s))
        sock.recv(256)
        for k in range(n):
            pkt = wire.encode_request(wire.STEP, 0, session, k + 1, k * dt_s, 0.01, 200.0, dt_s)
            t0 = time.perf_counter_ns()
            sock.send(pkt)
            sock.recv(256)
            out[k] = (time.perf_counter_ns() - t0) / 1e3
        sock.send(wire.encode_request(wire.STOP, 0, session, n + 1, n * dt_s, 0.0, 0.0, dt_s))
    finally:
        sock.close()
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run")
    ap.add_argument("--dt", type=float, default=0.001)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args(argv)
    proc = subprocess.Popen([sys.executable, "-m", "ucav_jsb.cli", "rig-emulator", "--port",
                             "0"], stdout=subprocess.PIPE, text=True, cwd=ROOT,
                            env={**os.environ, "PYTHONPATH": str(ROOT)})
    try:
        port = int(proc.stdout.readline().rsplit(":", 1)[1])
        simulate(scenario(0.1, a.dt, None))  # imports and compiled kernels out of the timing
        rtt = round_trips_us(port, round(a.duration / a.dt), a.dt)
        local, bridged = [], []
        for _ in range(a.repeats):
            for port_or_none, into in ((None, local), (port, bridged)):
                r = simulate(scenario(a.duration, a.dt, port_or_none))
                if not r.completed:
                    raise SystemExit(f"benchmark run failed: {r.error}")
                into.append(r.summary["realtime_factor"])
    finally:
        proc.terminate()
        proc.wait(10)
    p50, p99 = np.percentile(rtt, [50, 99])
    print(f"round trip per step over loopback ({len(rtt)} steps): median {p50:.1f} us, "
          f"p99 {p99:.1f} us, max {rtt.max():.1f} us")
    print(f"realtime factor at dt = {a.dt * 1e3:g} ms, {a.duration:g} s flights, best of "
          f"{a.repeats}: in process x{max(local):.1f}, through the bridge x{max(bridged):.1f}")
    print(f"rig_rtt_p99_us={p99:.1f} rig_realtime_factor={max(bridged):.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
