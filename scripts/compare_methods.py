#!/usr/bin/env python3
"""The detector's methods side by side on the same flights: the paper's and the robust method
(servo current), the motion method (the aircraft's motion) and the fused method (both, per
surface), scored the same strict way.

    python scripts/compare_methods.py --workers 2            # all: docs/detector/compare_table.md
    python scripts/compare_methods.py --quick --out /tmp/c   # a few cases per sweep
    python scripts/compare_methods.py --resume               # reuse finished cases in --work
    python scripts/compare_methods.py --tuning --methods robust motion fused --out /tmp/t.md

Each sweep file (``sweep_damage``, ``sweep_uncertainty``, ``sweep_faults``,
``sweep_flying_wing``) and each file of the validation set (``scenarios/validation/``, the
ucav's and the flying wing's losses, other faults and healthy flights on the perfect and the
uncertain plant; the ``_paper`` twins differ only in the method) flies once per method with
``detector.method`` replaced in its base: every case, draw and other setting is the file's,
so the cases pair across methods. The validation set flies every ``--validation-every``-th
case of each file (default VALIDATION_EVERY; 1 flies all of it), which the table's caption
states. The paper's Fig. 7 scenario flies with each method too. The table it writes, one row
per sweep and method:

- detected, of observable: events graded right and held, of the flown events the truth calls
  observable (``ucav_jsb.results.scoring``: the true hinge current, or for the jam kinds the
  true tracking error), with the Wilson 95 % interval;
- wrong: events whose first output was wrong (a wrong grade or a wrong kind), of the flown
  events, with the Wilson 95 % interval;
- median / p95 detection time of the detected events;
- false alarms per hour of flight, with the exact Poisson 95 % interval;
- cost per sample: the flown detector's CPU time per sensor sample (this thread's, best of
  three runs over 5000 samples of a healthy flight of the sweep's aircraft, one detector in
  the process: a shared machine's other load is left out).

Then detected of observable by surface group, and on the fault sweep the share of each fault
kind named right. Options: ``--out FILE`` (default docs/detector/compare_table.md, which the
comparison page includes; with ``--tuning``, tuning.md in the work folder), ``--work DIR``
(default out/compare), ``--workers N`` (default 2), ``--methods`` (default all four),
``--validation-every N``, ``--quick`` (every 30th case of each sweep, every 60th of each
validation file, and Fig. 7 to 3 s after its first hit), ``--tuning`` (only the tuning
subsets the motion and the fused method were tuned on: every 5th case of sweep_damage, every
8th of sweep_uncertainty; no Fig. 7, validation set or cost), ``--resume``. The wall time is
printed at the end and written under the table.
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "scripts"))

import ucav_jsb  # noqa: E402
from reproduce import (DASH, Progress, commit_stamp, group_of, per_hour, share,  # noqa: E402
                       table, times)
from ucav_jsb.api import _detector_factory  # noqa: E402
from ucav_jsb.faults import FAULT_KINDS  # noqa: E402
from ucav_jsb.results.files import atomic_write_text  # noqa: E402
from ucav_jsb.results.sweep_summary import event_rows, headline  # noqa: E402

SCENARIOS = REPO / "scenarios"
METHODS = ("paper", "robust", "motion", "fused")
SWEEPS = ("sweep_damage.yaml", "sweep_uncertainty.yaml", "sweep_faults.yaml",
          "sweep_flying_wing.yaml")
VALIDATION = tuple(f"validation/{a}_{p}.yaml" for a in ("ucav", "flying_wing")
                   for p in ("losses", "faults", "healthy_perfect", "healthy_uncertain"))
VALIDATION_EVERY = 5  # the validation set's share flown by default: every this many-th case
# The tuning subsets (--tuning): what the motion and the fused method were tuned on
TUNING = {"sweep_damage.yaml": 5, "sweep_uncertainty.yaml": 8}
FIG7 = "paper_fig7_constant.yaml"
QUICK_EVERY = 30  # --quick flies every this many-th case of a sweep
QUICK_VALIDATION_EVERY = 60  # ... and of a validation file
QUICK_FIG7_AFTER_HIT_S = 3.0
COST_SAMPLES = 5000
COST_REPEATS = 3


def with_method(data: dict[str, Any], method: str, in_base: bool) -> dict[str, Any]:
    """A copy of a scenario or sweep mapping flying ``method``."""
    d = copy.deepcopy(data)
    where = d["base"] if in_base else d
    where.setdefault("detector", {})["method"] = method
    if in_base:
        d["name"] = f"{d.get('name', 'sweep')}-{method}"
    return d


def run_sweep(file: str, method: str, args: argparse.Namespace, every: int = 1
              ) -> dict[str, Any]:
    """``file`` flown with ``method``, every ``every``-th case."""
    data = yaml.safe_load((SCENARIOS / file).read_text())
    sweep = ucav_jsb.load_sweep(with_method(data, method, True),
                                base_dir=(SCENARIOS / file).parent)
    if every > 1:
        import dataclasses

        sweep = dataclasses.replace(sweep, case_list=sweep.cases()[::every])
    bar = Progress(f"  {file} {method}")
    t0 = time.perf_counter()
    try:
        res = ucav_jsb.run_sweep(sweep, args.work / Path(file).stem / method,
                                 workers=args.workers, resume=args.resume, progress=bar)
    finally:
        bar.close()
    return {"file": file, "method": method, "records": res.records,
            "aircraft": sweep.cases()[0].scenario["aircraft"],
            "wall_s": time.perf_counter() - t0}


def fly_fig7(method: str, args: argparse.Namespace) -> dict[str, Any]:
    data = with_method(yaml.safe_load((SCENARIOS / FIG7).read_text()), method, False)
    if args.quick:
        first = min(e["at_s"] for e in data["damage"])
        data["duration_s"] = first + QUICK_FIG7_AFTER_HIT_S
        data["damage"] = [e for e in data["damage"] if e["at_s"] < data["duration_s"]]
    sc = ucav_jsb.load_scenario(data, base_dir=SCENARIOS)
    res = ucav_jsb.simulate(sc)
    t = res.timeseries.index.to_numpy()
    settle = []
    for n, e in enumerate(res.summary["events"]):
        later = [x["at_s"] for x in res.summary["events"][n + 1:]
                 if x["surface"] == e["surface"]]
        f_est = res.timeseries[f"{e['surface']}_failure_est"].to_numpy()
        settle.append(settling_s(t, f_est, e["at_s"], min(later, default=t[-1]),
                                 e["failure_rate"], sc.detector.grade_step / 2))
    return {"method": method, "events": res.summary["events"], "settle_s": settle,
            "false_alarms": len(res.summary["false_alarms"])}


def settling_s(t: np.ndarray, f_est: np.ndarray, t0: float, t_end: float, f_true: float,
               band: float) -> float | None:
    """Time from t0 until the running estimate enters +-band of f_true and stays there up to
    t_end (None when it is not there at t_end)."""
    m = (t > t0) & (t <= t_end)
    tt, inside = t[m], np.abs(f_est[m] - f_true) < band
    if not len(tt) or not inside[-1]:
        return None
    out = np.flatnonzero(~inside)
    return float((tt[out[-1] + 1] if len(out) else tt[0]) - t0)


# -- cost per sample -------------------------------------------------------------------------

def captured_flight(aircraft: str, n: int) -> tuple[list[Any], list[np.ndarray], Any]:
    """n sensor samples of a healthy flight of ``aircraft`` (no detector) and the flight
    computer's command at each, as the lockstep hands them to a detector."""
    sc = ucav_jsb.load_scenario({
        "name": "cost", "aircraft": aircraft, "duration_s": n * 0.001 + 0.01, "dt_s": 0.001,
        "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0, "heading_deg": 0.0},
        "commands": {"roll_deg": {"kind": "sine", "amplitude": 10.0, "period_s": 4.0}},
        "sensors": {"seed": 1}}, base_dir=REPO)
    samples, cmds = [], []

    def capture(s, _outputs):
        if len(samples) < n:
            samples.append(s.copy())

    def hook(ctl):
        if len(cmds) < len(samples):
            cmds.append(np.array(ctl.command_rad))
        return False

    ucav_jsb.simulate(sc, detector=False, on_sample=capture, step_hook=hook)
    return samples, cmds, sc


def cost_us(method: str, flight: tuple[list[Any], list[np.ndarray], Any]) -> float:
    """CPU time of this thread per sample of the flown detector (best of COST_REPEATS)."""
    samples, cmds, sc = flight
    flown = ucav_jsb.load_scenario(with_method(sc.to_dict(), method, False),
                                   base_dir=sc.base_dir)
    factory = _detector_factory(flown)
    best = np.inf
    for _ in range(COST_REPEATS):
        det = factory(flown, flown.sensors, flown.dt_s)
        det.update(samples[0], cmds[0])  # loads the kernels before the clock starts
        t0 = time.thread_time()
        for s, c in zip(samples, cmds):
            det.update(s, c)
        best = min(best, time.thread_time() - t0)
    return best / len(samples) * 1e6


# -- the tables ------------------------------------------------------------------------------

def wrong(h: dict[str, Any]) -> tuple[int, int]:
    o = h["outcomes"]
    return o["wrong_grade"] + o["wrong_kind"], h["flown_events"]


def observable(h: dict[str, Any]) -> int:
    return h["flown_events"] - h["outcomes"]["unobservable"]


def cost_cell(us: float) -> str:
    return DASH if us != us else f"{us:.2f}"


def main_table(runs: list[dict[str, Any]], costs: dict[tuple[str, str], float]) -> str:
    rows = []
    for r in runs:
        h = headline(r["records"])
        rows.append([f"`{r['file']}`", r["method"], str(h["cases"]),
                     share(h["outcomes"]["detected"], observable(h)),
                     share(*wrong(h)),
                     times(h["median_detection_s"], h["p95_detection_s"]),
                     per_hour(h["false_alarms"], h["flight_hours"]),
                     cost_cell(costs[(r["aircraft"], r["method"])])])
    return table(["sweep", "method", "cases", "detected, of observable", "wrong, of flown",
                  "median / p95", "false alarms per hour", "µs per sample"], rows)


def groups_table(runs: list[dict[str, Any]]) -> str:
    files = list(dict.fromkeys(r["file"] for r in runs))
    methods = list(dict.fromkeys(r["method"] for r in runs))
    rows = []
    for f in files:
        mine = [r for r in runs if r["file"] == f]
        surfaces = list(dict.fromkeys(e["surface"] for r in mine
                                      for e in event_rows(r["records"])))
        groups: dict[str, list[str]] = {}
        for s in surfaces:
            groups.setdefault(group_of(s), []).append(s)
        for g, members in groups.items():
            cells = []
            for r in mine:
                h = headline([rec for rec in r["records"]
                              if (rec.get("summary") or {}).get("events")
                              and all(e["surface"] in members
                                      for e in rec["summary"]["events"])])
                cells.append(share(h["outcomes"]["detected"], observable(h)))
            name = g.replace("_", " ") + ("s" if len(members) > 1 else "")
            rows.append([f"`{f}`", name, *cells])
    return table(["sweep", "surfaces", *(f"{m}: detected, of observable" for m in methods)],
                 rows)


def kinds_table(runs: list[dict[str, Any]]) -> str:
    mine = [r for r in runs if r["file"] == "sweep_faults.yaml"]
    if not mine:
        return ""
    heads = [headline(r["records"]) for r in mine]
    kinds = [k for k in FAULT_KINDS[1:] if any(h["kinds"][k]["flown_events"] for h in heads)]
    rows = [[k, *(share(h["kinds"][k]["right_kind"], h["kinds"][k]["observable_events"])
                  for h in heads)] for k in kinds]
    return table(["fault kind", *(f"{r['method']}: right kind, of observable" for r in mine)],
                 rows)


def fig7_table(flights: list[dict[str, Any]]) -> str:
    events = flights[0]["events"]
    head = [f"f = {e['failure_rate']:g} at {e['at_s']:g} s" for e in events]

    def cell(e: dict[str, Any]) -> str:
        t = e.get("detection_time_s")
        grade = DASH if e.get("detected_grade") is None else f"{e['detected_grade']:g}"
        return f"{e['outcome']}, grade {grade}" + ("" if t is None else f", {t:.2f} s")

    rows = [[f["method"], *(cell(e) for e in f["events"]),
             *(DASH if x is None else f"{x:.2f} s" for x in f["settle_s"]),
             str(f["false_alarms"])] for f in flights]
    return table(["method", *head, *(f"f̂ within half a step, {h}" for h in head),
                  "false alarms"], rows)


def command_line(args: argparse.Namespace) -> str:
    """The options that shape the table, as they would be typed."""
    words = ["python scripts/compare_methods.py"]
    if args.quick:
        words.append("--quick")
    if args.tuning:
        words.append("--tuning")
    if tuple(args.methods) != METHODS:
        words += ["--methods", *args.methods]
    if not args.tuning and args.validation_every != VALIDATION_EVERY:
        words.append(f"--validation-every {args.validation_every}")
    words.append(f"--workers {args.workers}")
    return " ".join(words)


def render(args: argparse.Namespace, runs, flights, costs, wall_s: float) -> str:
    stamp = (f"Generated by `{command_line(args)}` "
             f"(ucav-jsb {ucav_jsb.__version__}, commit {commit_stamp(REPO)}; "
             f"wall time {wall_s / 60:.1f} min on {args.workers} worker"
             f"{'s' if args.workers != 1 else ''}).")
    if args.tuning:
        subsets = ", ".join(f"every {n}th case of `{f}`" for f, n in TUNING.items())
        return "\n\n".join([stamp, f"**The tuning subsets** ({subsets}), every rate with its "
                             "95 % interval:", main_table(runs, costs),
                             "**By surface group:**", groups_table(runs)]) + "\n"
    every = validation_every(args)
    flown = "all of its cases" if every == 1 else f"every {every}th case of each file"
    parts = [stamp,
             f"**The paper's Fig. 7** (`scenarios/{FIG7}`, each method):",
             fig7_table(flights),
             "**The sweeps** and the validation set (`scenarios/validation/`, "
             f"{flown}), every rate with its 95 % interval:",
             main_table(runs, costs),
             "**By surface group:**",
             groups_table(runs)]
    kt = kinds_table(runs)
    if kt:
        parts += ["**Fault kinds** (`sweep_faults.yaml`):", kt]
    return "\n\n".join(parts) + "\n"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true",
                   help=f"every {QUICK_EVERY}th case of each sweep, a shortened Fig. 7")
    p.add_argument("--out", type=Path, default=None,
                   help="the table's file (default docs/detector/compare_table.md; with "
                   "--tuning, tuning.md in --work)")
    p.add_argument("--work", type=Path, default=REPO / "out" / "compare",
                   help="where the sweeps' case folders go (default out/compare)")
    p.add_argument("--workers", type=_at_least_one, default=2,
                   help="local worker processes (default 2)")
    p.add_argument("--resume", action="store_true",
                   help="reuse the cases already finished in --work")
    p.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS),
                   help="the methods to fly (default all)")
    p.add_argument("--validation-every", type=_at_least_one, default=VALIDATION_EVERY,
                   help=f"fly every Nth case of each validation file (default "
                   f"{VALIDATION_EVERY}; 1: all)")
    p.add_argument("--tuning", action="store_true",
                   help="only the tuning subsets: every 5th case of sweep_damage, every 8th "
                   "of sweep_uncertainty")
    args = p.parse_args(argv)
    if args.out is None:
        args.out = (args.work / "tuning.md" if args.tuning
                    else REPO / "docs" / "detector" / "compare_table.md")
    return args


def validation_every(args: argparse.Namespace) -> int:
    return max(args.validation_every, QUICK_VALIDATION_EVERY) if args.quick else \
        args.validation_every


def plan(args: argparse.Namespace) -> list[tuple[str, int]]:
    """The files to fly and every how many-th case of each."""
    if args.tuning:
        return list(TUNING.items())
    return ([(f, QUICK_EVERY if args.quick else 1) for f in SWEEPS]
            + [(f, validation_every(args)) for f in VALIDATION])


def _at_least_one(text: str) -> int:
    n = int(text)
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1 (got {n})")
    return n


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    t0 = time.perf_counter()
    methods = tuple(args.methods)
    flights = []
    for m in methods if not args.tuning else ():
        print(f"[Fig. 7, {m}]", file=sys.stderr, flush=True)
        flights.append(fly_fig7(m, args))
    runs = []
    for f, every in plan(args):
        for m in methods:
            print(f"[{f}, {m}]", file=sys.stderr, flush=True)
            runs.append(run_sweep(f, m, args, every))
    costs: dict[tuple[str, str], float] = {}
    for aircraft in dict.fromkeys(r["aircraft"] for r in runs):
        flight = None if args.tuning else captured_flight(aircraft, COST_SAMPLES)
        for m in methods:
            costs[(aircraft, m)] = float("nan") if flight is None else cost_us(m, flight)
    wall = time.perf_counter() - t0
    args.out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out, render(args, runs, flights, costs, wall))
    for r in runs:
        print(f"{r['file']:28s} {r['method']:7s} {r['wall_s']:8.1f} s", file=sys.stderr)
    print(f"wall time {wall:.1f} s -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
