#!/usr/bin/env python3
"""What each rule and constant of the robust method moves: the tuning sweeps' figures with
one setting changed at a time (an ablation), on subsets of the tuning sweeps only (never the
validation set, scenarios/validation/).

    python scripts/ablate_rules.py --workers 2    # writes docs/detector/ablation_table.md
    python scripts/ablate_rules.py --variants baseline no_authority_off --out /tmp/a.md
    python scripts/ablate_rules.py --source /path/to/other/checkout --variants baseline

A variant is a change flown against the defaults: a ``detector.robust`` setting (merged into
every case's scenario) or a constant of the fault isolation (``ucav_jsb.detector.isolation``:
set in the worker before its detector is built; the isolator copies its constants into its
parameter vector then, so no recompile is needed). A constant the robust kernel reads at
compile time cannot be changed this way: its variant is flown from another source tree
(``--source``, e.g. a checkout with the rule removed), and the table says which tree.

The subsets (every n-th case of each file, VARIANT_SUBSETS) and, per variant and file:
detected / observable, wrong (first output a wrong grade or kind) / observable, median and
p95 detection time of the detected, false alarms and flight hours. Cases are cached per
variant under --work, so a re-run with --resume flies only what is missing.
"""

from __future__ import annotations

import argparse
import copy
import importlib
import json
import math
import multiprocessing
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent

# (sweep file, every n-th case): the tuning subsets
SUBSETS = [
    ("sweep_healthy_wide_robust.yaml", 2),
    ("sweep_damage_start_robust.yaml", 1),
    ("sweep_uncertainty_robust.yaml", 8),
    ("sweep_damage_robust.yaml", 6),
    ("sweep_faults_robust.yaml", 8),
]

# name: (what changes, robust settings, isolation constants)
VARIANTS: dict[str, tuple[str, dict, dict]] = {
    "baseline": ("the defaults", {}, {}),
    "withhold": ("a suspect calibration withholds its grade (suspect_grade withhold)",
                 {"suspect_grade": "withhold"}, {}),
    "no_authority_off": ("a missing hinge load named floating, not no_authority",
                         {"no_authority": False}, {}),
    "bound_0.9": ("calibration_bound 0.9 (the slope's clamp, and its suspect test, off)",
                  {"calibration_bound": 0.9}, {}),
    "friction_prior_0.01": ("friction_prior_nm 0.01 (a third of the friction a resting "
                            "shaft is allowed to hold)", {"friction_prior_nm": 0.01}, {}),
    "cusum_drift_0": ("no floor on the change test's allowance (cusum_drift 0)",
                      {"cusum_drift": 0.0}, {}),
    "resolve_step_1": ("no doubled allowance for a surface that does not resolve a step "
                       "(resolve_step 1)", {"resolve_step": 1.0}, {}),
    "float_gate_off": ("the floating test's resolution gate off (FLOAT_MAX_NOISE inf)", {},
                       {"FLOAT_MAX_NOISE": math.inf}),
    "float_offset_off": ("the floating test's loaded-surface exception off "
                         "(FLOAT_OFFSET_LOADS inf)", {}, {"FLOAT_OFFSET_LOADS": math.inf}),
    "motor_min_0": ("the motor test's floor off (MOTOR_MIN_FAILURE 0)", {},
                    {"MOTOR_MIN_FAILURE": 0.0}),
}


# what the source trees of --also rows are (their directory's name under --work, after "@")
TREES = {"without_new_rules": "flown from a tree without the resting-friction allowances, the "
         "suspect calibration and no_authority (the rules whose figures this table gives)"}


def _every(n: int) -> str:
    suffix = {2: "nd", 3: "rd"}.get(n, "th")
    return "every case" if n == 1 else f"every {n}{suffix} case"


def _merge(dst: dict, src: dict) -> None:
    for k, v in src.items():
        if isinstance(v, dict) and isinstance(dst.get(k), dict):
            _merge(dst[k], v)
        else:
            dst[k] = v


# the fault isolation's constants as the worker imported them (before any variant's change)
_ISOLATION_DEFAULTS: dict[str, object] = {}


def _fly(job: tuple) -> dict:
    """One case with one variant, in a worker process (whose ucav_jsb is --source's)."""
    source, sweep_path, index, robust, iso = job
    if source:
        sys.path.insert(0, source)
    from ucav_jsb import api
    from ucav_jsb.config.sweep import load_sweep

    isolation = importlib.import_module("ucav_jsb.detector.isolation")
    # a worker flies the jobs of every variant in turn: each starts from the module's own
    # constants, not from those the worker's previous job set
    for name in {n for _, _, constants in VARIANTS.values() for n in constants}:
        _ISOLATION_DEFAULTS.setdefault(name, getattr(isolation, name))
        setattr(isolation, name, _ISOLATION_DEFAULTS[name])
    for name, value in iso.items():
        setattr(isolation, name, value)
    case = load_sweep(Path(sweep_path)).cases()[index]
    sc = copy.deepcopy(case.scenario)
    _merge(sc.setdefault("detector", {}), {"robust": robust} if robust else {})
    s = api.simulate(api.load_scenario(sc)).summary
    return {"index": index, "events": s.get("events") or [],
            "false_alarms": s.get("false_alarms") or [], "sim_time_s": s.get("sim_time_s"),
            "completed": s.get("completed"), "source": source or str(ROOT)}


def figures(cases: list[dict]) -> dict:
    ev = [e for c in cases for e in c["events"]]
    obs = [e for e in ev if e.get("outcome") not in ("below_resolution", "not_flown",
                                                       "unobservable")]
    det = [e for e in obs if e["outcome"] == "detected"]
    wrong = [e for e in obs if e["outcome"] in ("wrong_grade", "wrong_kind")]
    t = [e["detection_time_s"] for e in det if e.get("detection_time_s") is not None]
    return {"observable": len(obs), "detected": len(det), "wrong": len(wrong),
            "suspect": sum(bool(e.get("calibration_suspect")) for e in ev),
            "median_s": float(np.median(t)) if t else math.nan,
            "p95_s": float(np.percentile(t, 95)) if t else math.nan,
            "false_alarms": sum(len(c["false_alarms"]) for c in cases),
            "hours": sum(c["sim_time_s"] or 0.0 for c in cases) / 3600.0}


def _cell(f: dict) -> str:
    if f["observable"] == 0:
        return f"FA {f['false_alarms']} in {f['hours']:.2f} h"
    pct = 100.0 * f["detected"] / f["observable"]
    wr = 100.0 * f["wrong"] / f["observable"]
    return (f"{f['detected']}/{f['observable']} ({pct:.0f} %), wrong {f['wrong']} ({wr:.0f} %), "
            f"{f['median_s']:.2f}/{f['p95_s']:.2f} s, FA {f['false_alarms']}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--work", type=Path, default=ROOT / "out" / "ablation")
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--source", default="", help="fly another source tree's ucav_jsb (its "
                    "compiled rules); the table names it")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "detector" / "ablation_table.md")
    ap.add_argument("--also", nargs="*", default=[], metavar="VARIANT@TREE",
                    help="rows of variants flown earlier from another tree (--source), read "
                    "from --work, e.g. baseline@base: the method before a change")
    args = ap.parse_args(argv)
    tag = "" if not args.source else "@" + Path(args.source).name
    jobs, keys = [], []
    from ucav_jsb.config.sweep import load_sweep

    for v in args.variants:
        _, robust, iso = VARIANTS[v]
        for name, every in SUBSETS:
            path = ROOT / "scenarios" / name
            n = len(load_sweep(path).cases())
            for i in range(0, n, every):
                f = args.work / f"{v}{tag}" / name.removesuffix(".yaml") / f"{i:05d}.json"
                if args.resume and f.exists():
                    continue
                jobs.append((args.source, str(path), i, robust, iso))
                keys.append(f)
    t0 = time.perf_counter()
    # spawned workers import the package afresh (--source's, when given)
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(args.workers, mp_context=ctx) as pool:
        for f, res in zip(keys, pool.map(_fly, jobs)):
            f.parent.mkdir(parents=True, exist_ok=True)
            f.write_text(json.dumps(res))
    wall = time.perf_counter() - t0
    cols = [name.removesuffix(".yaml") for name, _ in SUBSETS]
    lines = ["<!-- Generated by scripts/ablate_rules.py: edit the script and re-run it. -->", "",
             "Each cell: detected / observable (%), wrong grade or kind (%), median / p95 "
             "detection time of the detected, false alarms. Subsets: "
             + ", ".join(f"{_every(e)} of `{n}`" for n, e in SUBSETS)
             + "." + (f" {len(jobs)} cases flown in this run on {args.workers} workers, "
                      f"{wall / 60:.1f} min; the others earlier into the same --work."
                      if jobs else ""), "",
             "| variant | change | " + " | ".join(f"`{c}`" for c in cols) + " |",
             "|---|---|" + "---|" * len(cols)]
    labels = [(f"{v}{tag}", v) for v in args.variants]
    labels += [(lab, lab.split("@")[0]) for lab in args.also]
    for label, v in labels:
        tree = label.split("@")[1] if "@" in label else ""
        row = [f"`{label}`", VARIANTS[v][0] + (f", {TREES.get(tree, 'tree ' + tree)}"
                                               if tree else "")]
        for c in cols:
            d = args.work / label / c
            cases = [json.loads(p.read_text()) for p in sorted(d.glob("*.json"))]
            row.append(_cell(figures(cases)) if cases else "–")
        lines.append("| " + " | ".join(row) + " |")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    os.environ.setdefault("PYTHONHASHSEED", "0")
    sys.exit(main())
