"""The library in five steps: load a scenario, change a key, fly it, look at what the detector
said, plot it, save it as Parquet and read it back.

    python scripts/quickstart.py [OUT_DIR]

(The test suite runs this script; it writes into OUT_DIR, default ./out/quickstart.)
"""

from __future__ import annotations

import sys
from pathlib import Path

import ucav_jsb

REPO = Path(__file__).resolve().parents[1]


def main(out_dir: Path) -> int:
    # 1. Load the paper's Fig. 7 experiment and make it shorter: one hit of 40 % at 3 s.
    base = ucav_jsb.load_scenario(REPO / "scenarios" / "paper_fig7_constant.yaml")
    data = base.to_dict()
    data["duration_s"] = 6.0
    data["damage"] = [{"at_s": 3.0, "surface": "elevator_left", "failure_rate": 0.4}]
    scenario = ucav_jsb.load_scenario(data, base_dir=base.base_dir)

    # A bad key is reported with its path, every problem at once.
    try:
        ucav_jsb.load_scenario({**data, "duration_s": -1.0, "turbulence": "calm"})
    except ucav_jsb.ScenarioError as exc:
        for path, message in exc.problems:
            print(f"  rejected as expected: {path}: {message}")

    # 2. Fly it with the paper's detector.
    result = ucav_jsb.simulate(scenario)
    print(f"{result.scenario_name}: completed={result.completed}, "
          f"{result.sim_time_s:.1f} s simulated, x{result.realtime_factor:.0f} real time")

    # 3. What did the detector say, and when?
    print(result.events[["surface", "at_s", "failure_rate", "detected_grade",
                         "detection_time_s", "outcome"]].to_string(index=False))
    print(f"false alarms: {len(result.false_alarms)}")
    ts = result.timeseries
    after = ts.loc[4.0:, "elevator_left_failure_est"]
    print(f"running estimate 1 s after the hit: {after.iloc[0]:.3f}")

    # 4. Figures (matplotlib Figure objects; save or show them as you like).
    figures = result.plot()
    out_dir.mkdir(parents=True, exist_ok=True)
    figures[-1].savefig(out_dir / "elevator_left.png", dpi=80)

    # 5. Save as Parquet, read back: the same numbers to the last bit.
    result.save(out_dir / "run", overwrite=True, format="parquet", plots=False)
    again = ucav_jsb.load_run(out_dir / "run")
    same = again.timeseries.equals(result.timeseries)
    print(f"saved to {out_dir / 'run'}; read back identical: {same}")
    return 0 if (result.completed and same) else 1


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("out/quickstart")))
