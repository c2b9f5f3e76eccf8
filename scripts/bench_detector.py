#!/usr/bin/env python3
"""Detector cost per sample (five surfaces), and the lockstep re-measured with it on.

1. Per sample, over 20 000 samples of a real flight (captured from a short lockstep run with
   the flight computer's surface commands, so the table lookups, filters and loop tests see
   realistic values; read-only arrays, as the lockstep's Sample hands them out), timed alone:
   - estimator: FailureDetector.update;
   - isolator: FaultIsolator.update, fed the estimator's outputs of each sample (computed
     beforehand);
   - flown detector (detector_us_per_sample): what simulate() flies, built by the same factory
     (ucav_jsb.api._detector_factory): the estimator, the isolator and the diagnosis stream
     around them, called as the lockstep calls it.
2. The lockstep cost per step with and without the detector (same flight, same dt,
   interleaved, setup removed by differencing two durations, best of N), and bare JSBSim,
   in this process.

Each figure is the best of --repeats on the wall clock; the per-sample figures and the lockstep
are also given in CPU time of this thread (best of --repeats; the lockstep's from fly(), the
stepping loop simulate runs, timed around it at two durations and differenced), which on a
shared machine leaves out the time other processes held the core.

Last line: detector_us_per_sample=<x> estimator_us_per_sample=<e> detector_overhead=<fraction>
lockstep_ratio=<y> detector_overhead_cpu=<fraction>, where detector_overhead = (lockstep with
detector / lockstep without) - 1 on the wall clock, detector_overhead_cpu the same in CPU time,
and lockstep_ratio is the lockstep with the detector against bare JSBSim.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench_lockstep import bare_loop_s, lockstep_loop_s, scenario  # noqa: E402

from ucav_jsb.aircraft import aircraft_root  # noqa: E402
from ucav_jsb.api import _detector_factory, simulate  # noqa: E402
from ucav_jsb.detector import DetectorConfig, FailureDetector, OnboardModel  # noqa: E402
from ucav_jsb.detector.isolation import FaultIsolator  # noqa: E402
from ucav_jsb.sim.lockstep import fly  # noqa: E402


def _read_only(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


def captured_samples(n: int):
    """Samples of a real flight and the flight computer's command at each, captured by
    simulate's per-sample callback and its step hook (called after it, same step)."""
    got, cmds = [], []

    def capture(s, _outputs):
        if len(got) < n:
            c = s.copy()
            for name in ("current_a", "position_rad", "flight_state", "pitot_pa"):
                _read_only(getattr(c, name))
            got.append(c)

    def hook(ctl):
        if len(cmds) < len(got):
            cmds.append(_read_only(np.array(ctl.command_rad)))
        return False

    simulate(scenario(n * 0.001 + 0.01, 0.001, False), detector=False, on_sample=capture,
             step_hook=hook)
    return got, cmds


class _Clocks:
    """Best (smallest) wall-clock and CPU time of this thread over the timed stretches: on a
    shared machine the wall clock also counts the time other processes had the core, the CPU
    clock only this thread's own work."""

    def __init__(self) -> None:
        self.wall = self.cpu = np.inf

    def __enter__(self):
        self._w, self._c = time.perf_counter(), time.thread_time()
        return self

    def __exit__(self, *exc) -> None:
        self.wall = min(self.wall, time.perf_counter() - self._w)
        self.cpu = min(self.cpu, time.thread_time() - self._c)

    def us_per(self, n: int) -> tuple[float, float]:
        return self.wall / n * 1e6, self.cpu / n * 1e6


def detector_us(samples, repeats: int, method: str = "paper") -> tuple[float, float]:
    model = OnboardModel.from_aircraft(aircraft_root() / "ucav")
    clocks = _Clocks()
    for _ in range(repeats):
        det = FailureDetector(DetectorConfig(method=method), model, 0.001)
        det.update(samples[0].current_a, samples[0].position_rad, samples[0].flight_state)
        with clocks:
            for s in samples:
                det.update(s.current_a, s.position_rad, s.flight_state)
    return clocks.us_per(len(samples))


def isolator_us(samples, cmds, repeats: int, method: str = "paper") -> tuple[float, float]:
    model = OnboardModel.from_aircraft(aircraft_root() / "ucav")
    cfg = DetectorConfig(method=method)
    det = FailureDetector(cfg, model, 0.001)
    estimates = [{k: v.copy() for k, v in
                  det.update(s.current_a, s.position_rad, s.flight_state).items()}
                 for s in samples]
    clocks = _Clocks()
    for _ in range(repeats):
        iso = FaultIsolator(cfg, model, 0.001)
        iso.update(samples[0].current_a, samples[0].position_rad, cmds[0], estimates[0])
        with clocks:
            for s, c, e in zip(samples, cmds, estimates):
                iso.update(s.current_a, s.position_rad, c, e)
    return clocks.us_per(len(samples))


def flown_detector_us(samples, cmds, repeats: int, method: str = "paper"
                      ) -> tuple[float, float]:
    sc = scenario(1.0, 0.001, True, method)
    factory = _detector_factory(sc)
    clocks = _Clocks()
    for _ in range(repeats):
        det = factory(sc, sc.sensors, 0.001)
        det.update(samples[0], cmds[0])
        with clocks:
            for s, c in zip(samples, cmds):
                det.update(s, c)
    return clocks.us_per(len(samples))


def lockstep_cpu_s(duration_s: float, dt_s: float, detector: bool,
                   method: str = "paper") -> float:
    """CPU time of this thread for the lockstep's stepping loop: fly() (what simulate runs
    before scoring) at two durations, differenced as lockstep_loop_s does."""
    def one(d: float) -> float:
        sc = scenario(d, dt_s, detector, method)
        factory = _detector_factory(sc) if detector else None
        t0 = time.thread_time()
        flight = fly(sc, factory)
        t = time.thread_time() - t0
        if not flight.completed:
            raise SystemExit(f"benchmark run failed: {flight.error}")
        return t
    return one(1.0 + duration_s) - one(1.0)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--method", choices=("paper", "robust"), default="paper")
    args = ap.parse_args(argv)
    dt = 0.001
    n = round(args.duration / dt)
    samples, cmds = captured_samples(20000)
    est, est_cpu = detector_us(samples, args.repeats, args.method)
    iso, iso_cpu = isolator_us(samples, cmds, args.repeats, args.method)
    us, us_cpu = flown_detector_us(samples, cmds, args.repeats, args.method)
    lockstep_loop_s(0.5, dt, True, args.method)  # warm up the compiled kernels
    bare, off, on, off_cpu, on_cpu = [], [], [], [], []
    for _ in range(args.repeats):
        bare.append(bare_loop_s(n, dt))
        off.append(lockstep_loop_s(args.duration, dt, False))
        on.append(lockstep_loop_s(args.duration, dt, True, args.method))
        off_cpu.append(lockstep_cpu_s(args.duration, dt, False))
        on_cpu.append(lockstep_cpu_s(args.duration, dt, True, args.method))
    b, lo, ld = min(bare), min(off), min(on)
    lo_cpu, ld_cpu = min(off_cpu), min(on_cpu)
    print(f"method {args.method}                  wall clock   (CPU time of this thread)")
    print(f"estimator alone:           {est:7.2f} us/sample ({est_cpu:.2f})")
    print(f"isolator alone:            {iso:7.2f} us/sample ({iso_cpu:.2f})")
    print(f"flown detector alone:      {us:7.2f} us/sample ({us_cpu:.2f})")
    print(f"bare JSBSim:               {b / n * 1e6:7.2f} us/step")
    print(f"lockstep without detector: {lo / n * 1e6:7.2f} us/step   ({lo_cpu / n * 1e6:.2f})")
    print(f"lockstep with detector:    {ld / n * 1e6:7.2f} us/step   ({ld_cpu / n * 1e6:.2f})")
    print(f"detector_us_per_sample={us:.2f} estimator_us_per_sample={est:.2f} "
          f"detector_overhead={ld / lo - 1:.3f} lockstep_ratio={ld / b:.2f} "
          f"detector_overhead_cpu={ld_cpu / lo_cpu - 1:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
