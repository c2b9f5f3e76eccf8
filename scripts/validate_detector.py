#!/usr/bin/env python3
"""Fly the detector's validation set (scenarios/validation/) and write its page,
docs/detector/validation.md, with the tuning sweeps' figures beside the validation figures.

    python scripts/validate_detector.py                      # both methods, both airframes
    python scripts/validate_detector.py --methods robust     # the default method only
    python scripts/validate_detector.py --resume             # reuse the finished cases
    python scripts/validate_detector.py --quick --out /tmp/v # a few cases (to check the script)

The validation set is drawn over the envelope and the plant and is never tuned on: a rule or
constant of a detector is set on the tuning sweeps (the other files of scenarios/) and the
validation figures are measured once per change and reported, never studied case by case.
The gap between a method's tuning and validation figures is the measure of its over-tuning.

The tuning sweeps' figures come from their case records in the reproduce script's work folder
(``--tuning-work``, default out/reproduce: what ``scripts/reproduce.py`` flew); a tuning sweep
that has no records there is flown first. Options: ``--work DIR`` (the validation sweeps' case
folders, default out/validation), ``--workers N`` (default 2). Every rate carries its Wilson
95 % interval, false alarms per hour their exact Poisson interval.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "scripts"))

import reproduce as rp  # noqa: E402  (the results page's tables, intervals and sweep runner)

import ucav_jsb  # noqa: E402
from ucav_jsb.results.files import atomic_write_text  # noqa: E402
from ucav_jsb.results.sweep_summary import event_rows, headline  # noqa: E402

AIRFRAMES = ("ucav", "flying_wing")
METHODS = ("robust", "paper")
PARTS = ("losses", "faults", "healthy_perfect", "healthy_uncertain")
# the tuning sweeps each validation part is measured beside, per airframe and method
TUNING = {
    ("ucav", "losses"): {"robust": "sweep_uncertainty_robust.yaml",
                         "paper": "sweep_uncertainty.yaml"},
    ("ucav", "faults"): {"robust": "sweep_faults_robust.yaml", "paper": "sweep_faults.yaml"},
    ("ucav", "healthy"): {"robust": "sweep_healthy_robust.yaml",
                          "paper": "sweep_healthy.yaml"},
    ("flying_wing", "losses"): {"robust": "sweep_flying_wing_robust.yaml",
                                "paper": "sweep_flying_wing.yaml"},
}
TITLES = {"losses": "single losses", "faults": "the other fault kinds",
          "healthy_perfect": "healthy flight, perfect plant",
          "healthy_uncertain": "healthy flight, uncertain plant"}


def validation_file(airframe: str, part: str, method: str) -> str:
    return f"validation/{airframe}_{part}{'' if method == 'robust' else '_paper'}.yaml"


@dataclass
class Measured:
    file: str
    records: list[dict[str, Any]]
    wall_s: float
    total: int  # the file's cases (--quick flies fewer)

    @property
    def head(self) -> dict[str, Any]:
        return headline(self.records)


def fly(file: str, args: argparse.Namespace, work: Path, quick_n: int | None) -> Measured:
    t0 = time.perf_counter()
    sweep = ucav_jsb.load_sweep(rp.SCENARIOS / file)
    flown = sweep if quick_n is None else dataclasses.replace(
        sweep, case_list=sweep.cases()[:quick_n])
    bar = rp.Progress(f"  {file}")
    try:
        result = ucav_jsb.run_sweep(flown, work / Path(file).stem, workers=args.workers,
                                    resume=args.resume, progress=bar)
    finally:
        bar.close()
    return Measured(file, result.records, time.perf_counter() - t0, len(sweep.cases()))


def tuning_records(file: str, args: argparse.Namespace) -> Measured:
    """A tuning sweep's records from the reproduce work folder, flown when it has none."""
    folder = args.tuning_work / Path(file).stem
    if folder.is_dir():
        try:
            res = ucav_jsb.load_sweep_result(folder)
        except FileNotFoundError:
            res = None
        if res is not None and res.ran == res.total and res.total:
            return Measured(file, res.records, 0.0, res.total)
    quick = 4 if args.quick else None
    saved = args.resume
    args.resume = True  # finish what reproduce left unfinished
    try:
        return fly(file, args, args.tuning_work, quick)
    finally:
        args.resume = saved


# -- tables ----------------------------------------------------------------------------------

def observable(h: dict[str, Any]) -> int:
    return h["flown_events"] - h["outcomes"]["unobservable"]


def right_or_wrong_rows(heads: list[dict[str, Any]]) -> list[list[str]]:
    """The issue's figures: right grade and kind, wrong grade or kind, p95, false alarms."""
    rows = [["right grade and kind, of observable",
             *(rp.share(h["outcomes"]["detected"], observable(h)) for h in heads)],
            ["wrong grade or kind, of observable",
             *(rp.share(h["outcomes"]["wrong_grade"] + h["outcomes"]["wrong_kind"],
                        observable(h)) for h in heads)],
            ["unstable or missed, of observable",
             *(rp.share(h["outcomes"]["unstable"] + h["outcomes"]["missed"], observable(h))
               for h in heads)],
            ["unobservable, of flown",
             *(rp.share(h["outcomes"]["unobservable"], h["flown_events"]) for h in heads)],
            ["detection time, median / p95",
             *(rp.times(h["median_detection_s"], h["p95_detection_s"]) for h in heads)]]
    return rows


def alarm_rows(heads: list[dict[str, Any]]) -> list[list[str]]:
    return [["false alarms", *(str(h["false_alarms"]) for h in heads)],
            ["false alarms per hour", *(rp.per_hour(h["false_alarms"], h["flight_hours"])
                                        for h in heads)],
            ["flight hours", *(f"{h['flight_hours']:.2f}" for h in heads)],
            ["cases", *(rp.cases_cell(h) for h in heads)]]


def early_rows(records: list[dict[str, Any]], calibration_s: float) -> list[list[str]]:
    """Damage before the end of the robust method's calibration: its outcomes."""
    events = [e for e in event_rows(records) if e["at_s"] is not None
              and e["at_s"] < calibration_s]
    late = [e for e in event_rows(records) if e["at_s"] is not None
            and e["at_s"] >= calibration_s]
    rows = []
    for label, evs in ((f"damage before {calibration_s:g} s", events),
                       (f"damage at or after {calibration_s:g} s", late)):
        flown = [e for e in evs if e["outcome"] not in ("below_resolution", "not_flown")]
        obs = [e for e in flown if e["outcome"] != "unobservable"]
        n = len(obs)
        right = sum(e["outcome"] == "detected" for e in obs)
        wrong = [e for e in obs if e["outcome"] in ("wrong_grade", "wrong_kind")]
        # a wrong grade the output warns of (its calibration suspect) against a silent one
        silent = sum(not e.get("calibration_suspect") for e in wrong)
        rows.append([label, str(len(flown)), rp.share(right, n), rp.share(len(wrong), n),
                     rp.share(silent, n)])
    return rows


def part_section(airframe: str, part: str, runs: dict[str, Measured],
                 tuning: dict[str, Measured], calibration_s: float, quick: bool) -> str:
    methods = list(runs)
    head = [f"{m}<br>`{runs[m].file}`" for m in methods]
    parts = [f"### {airframe}: {TITLES[part]}"]
    described = rp.describe(rp.SweepRun(runs[methods[0]].file,
                                        ucav_jsb.load_sweep(rp.SCENARIOS
                                                            / runs[methods[0]].file),
                                        None, 0.0))
    parts.append(described)
    if quick:
        parts.append("`--quick`: " + "; ".join(f"{len(r.records)} of the {r.total} cases of "
                                               f"`{r.file}`" for r in runs.values()) + ".")
    heads = [runs[m].head for m in methods]
    healthy = part.startswith("healthy")
    rows = [] if healthy else right_or_wrong_rows(heads)
    parts.append(rp.table(["validation", *head], rows + alarm_rows(heads)))
    if tuning:
        t_heads = [tuning[m].head for m in methods if m in tuning]
        t_cols = [f"{m}<br>`{tuning[m].file}`" for m in methods if m in tuning]
        t_rows = [] if healthy else right_or_wrong_rows(t_heads)
        parts.append("The tuning sweep beside it (flights the methods were tuned on):\n\n"
                     + rp.table(["tuning", *t_cols], t_rows + alarm_rows(t_heads)))
    if part == "losses":
        parts.append("Damage before and after the robust method's in-flight calibration "
                     f"({calibration_s:g} s) — observable flown events:\n\n"
                     + rp.table(["method, damage time", "flown", "right", "wrong grade or "
                                 "kind", "wrong, not flagged `calibration_suspect`"],
                                [[f"{m}: {r[0]}", *r[1:]] for m in methods
                                 for r in early_rows(runs[m].records, calibration_s)]))
    return "\n\n".join(parts)


def render(args: argparse.Namespace, stamp: dict[str, str], body: list[str],
           total_s: float) -> str:
    head = ["# Validation", "<!-- Generated by scripts/validate_detector.py: edit the script "
            "and re-run it, never this page. -->",
            "The detector's figures on the validation set, `scenarios/validation/`: flights "
            "drawn over the envelope and the plant (altitude, airspeed, heading, a pitch and a "
            "bank manoeuvre of drawn kind, amplitude, period and phase, turbulence none to "
            "moderate, every plant and atmosphere departure of the uncertain-plant sweep with "
            "wider spreads) and the damage's kind, surface, rate and time — including before "
            "and during the robust method's calibration.",
            "How it is kept apart from tuning: every rule and constant of a method is set on "
            "the tuning sweeps (the other files of `scenarios/`, on the Results page); the "
            "validation set is flown once per change of a method, by this script, and its "
            "cases are never studied to fix a rule. The tuning sweep's figures are printed "
            "beside each validation table: the gap between them is the measure of "
            "over-tuning.",
            rp.table(["", ""], [["ucav-jsb version", stamp["version"]],
                                ["commit", f"`{stamp['commit']}`"],
                                ["run on", stamp["date"]],
                                ["command", f"`{stamp['command']}`"],
                                ["workers", str(args.workers)],
                                ["wall time", f"{total_s:.0f} s"]])]
    if args.quick:
        head.append("**A quick run** (`--quick`): a few cases of each file, to check the "
                    "script; not the validation figures.")
    head.append("Each cell: count / of: share [Wilson 95 % interval]; false alarms per hour "
                "[exact Poisson 95 % interval]. Outcomes as on the Results page: *right grade "
                "and kind* is `detected`, the strict scoring's only success.")
    return "\n\n".join([*head, *body]) + "\n"


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true", help="a few cases of each file")
    p.add_argument("--out", type=Path, default=REPO / "docs" / "detector",
                   help="where validation.md goes (default docs/detector/)")
    p.add_argument("--work", type=Path, default=REPO / "out" / "validation",
                   help="the validation sweeps' case folders (default out/validation)")
    p.add_argument("--tuning-work", type=Path, default=REPO / "out" / "reproduce",
                   help="the tuning sweeps' case folders (default out/reproduce, where "
                   "scripts/reproduce.py flies them)")
    p.add_argument("--methods", nargs="+", choices=METHODS, default=list(METHODS))
    p.add_argument("--airframes", nargs="+", choices=AIRFRAMES, default=list(AIRFRAMES))
    return rp.parse_run_args(p, argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    t0 = time.perf_counter()
    stamp = {"version": ucav_jsb.__version__, "commit": rp.commit_stamp(REPO),
             "date": datetime.datetime.now(datetime.timezone.utc).strftime(
                 "%Y-%m-%d %H:%M UTC"),
             "command": " ".join(["python scripts/validate_detector.py",
                                  *(sys.argv[1:] if argv is None else argv)])}
    from ucav_jsb.detector.config import RobustConfig

    calibration_s = float(RobustConfig().calibration_s)
    quick_n = 3 if args.quick else None
    body = []
    try:
        for airframe in args.airframes:
            body.append(f"## {airframe}")
            for part in PARTS:
                print(f"[{airframe} {part}]", file=sys.stderr, flush=True)
                runs = {m: fly(validation_file(airframe, part, m), args, args.work, quick_n)
                        for m in args.methods}
                key = (airframe, "healthy" if part.startswith("healthy") else part)
                tuning = {m: tuning_records(TUNING[key][m], args) for m in args.methods
                          if key in TUNING} if part != "healthy_perfect" else {}
                body.append(part_section(airframe, part, runs, tuning, calibration_s,
                                         args.quick))
    except BaseException:
        print(f"stopped: the finished cases are kept in {args.work}; run again with "
              "--resume to reuse them", file=sys.stderr)
        raise
    total_s = time.perf_counter() - t0
    args.out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(args.out / "validation.md", render(args, stamp, body, total_s))
    print(f"total {total_s:.1f} s -> {args.out / 'validation.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
