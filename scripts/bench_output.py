#!/usr/bin/env python3
"""How much of a long run's wall time goes into writing its outputs.

Flies one scenario (default 300 s, the paper's Fig. 7 set-up with the detector on, as
`ucav-jsb run` flies it), then times, separately and in this process:

- the run itself (`ucav_jsb.simulate`, setup and trim included -- what the user waits for);
- writing timeseries.csv at the scenario's output rate (default 200 Hz) + summary.json
  (`RunResult.save`), and the same as Parquet for comparison;
- the plots (`viz.run_figures.write_run_plots`: attitude.png and one surface_<s>.png per
  damaged surface).

Shares are of the whole `run` command's wall time, run + outputs + plots:
    output_share = t_outputs / (t_run + t_outputs + t_plots),  plot_share likewise.
Writes are timed best of --repeat into a fresh temporary folder each time.

Last line: output_share=<x> plot_share=<y>
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from ucav_jsb.api import simulate  # noqa: E402
from ucav_jsb.config.scenario import scenario_from_dict  # noqa: E402
from ucav_jsb.viz.run_figures import write_run_plots  # noqa: E402


def scenario(duration_s: float, rate_hz: float | None):
    d = {"name": "bench-output", "aircraft": "ucav", "duration_s": duration_s,
         "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0, "heading_deg": 0.0},
         "commands": {"pitch_deg": 2.0, "heading_deg": 0.0},
         "damage": [{"at_s": duration_s / 3, "surface": "elevator_left", "failure_rate": 0.2},
                    {"at_s": 2 * duration_s / 3, "surface": "elevator_left",
                     "failure_rate": 0.7}],
         "sensors": {"seed": 1}}
    if rate_hz is not None:
        d["output"] = {"rate_hz": rate_hz}
    return scenario_from_dict(d, base_dir=Path.cwd())


def best_of(n: int, fn) -> float:
    best = float("inf")
    for _ in range(n):
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            fn(Path(tmp))
            best = min(best, time.perf_counter() - t0)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--duration", type=float, default=300.0, help="simulated seconds")
    ap.add_argument("--rate", type=float, default=None, help="output.rate_hz (default 200)")
    ap.add_argument("--repeat", type=int, default=3, help="best of N for the writes")
    args = ap.parse_args()

    sc = scenario(args.duration, args.rate)
    t0 = time.perf_counter()
    result = simulate(sc)
    t_run = time.perf_counter() - t0
    if not result.completed:
        raise SystemExit(f"benchmark run failed: {result.error}")
    rows, cols = len(result.timeseries), len(result.columns)

    def save(d: Path, fmt: str) -> None:
        result.save(d / "run", format=fmt, plots=False)

    t_out = best_of(args.repeat, lambda d: save(d, "csv"))
    t_parquet = best_of(args.repeat, lambda d: save(d, "parquet"))
    t_plots = best_of(args.repeat, lambda d: write_run_plots(result, d))
    with tempfile.TemporaryDirectory() as tmp:
        save(Path(tmp), "csv")
        csv_mb = (Path(tmp) / "run" / "timeseries.csv").stat().st_size / 1e6

    total = t_run + t_out + t_plots
    print(f"run: {args.duration:.0f} s simulated, {rows} rows x {cols} columns at "
          f"{sc.output_rate_hz:.0f} Hz, CSV {csv_mb:.1f} MB")
    print(f"  simulate           {t_run:8.2f} s   (x{args.duration / t_run:.0f} real time)")
    print(f"  csv + summary.json {t_out:8.2f} s   (parquet + summary.json {t_parquet:.2f} s)")
    print(f"  plots              {t_plots:8.2f} s")
    print(f"  total              {total:8.2f} s")
    print(f"outputs / run alone: {t_out / t_run:.3f}   plots / run alone: {t_plots / t_run:.3f}")
    print(f"output_share={t_out / total:.3f} plot_share={t_plots / total:.3f}")


if __name__ == "__main__":
    main()
