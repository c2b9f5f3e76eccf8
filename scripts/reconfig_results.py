#!/usr/bin/env python3
"""What the flight computer's reconfiguration buys, measured: ``sweep_reconfig.yaml`` (the
ucav) and ``sweep_reconfig_flying_wing.yaml`` flown in every command-path mode, and the
ucav's detector modes flown again with the paper's method, so the paper's and the robust
method's detection times meet on one latency curve.

    python scripts/reconfig_results.py --workers 2           # docs/reconfig_table.md
    python scripts/reconfig_results.py --quick --out /tmp/r  # a few damage cases
    python scripts/reconfig_results.py --resume              # reuse finished cases in --work

The page it writes, per airframe:

- by mode (the mixer; wls without reconfiguration; after the detector's graded output; after
  its raw estimate; after the truth at 0 to 2 s): survival of the recoverable events and of
  all, with Wilson 95 % intervals, and the recoverable events' RMS attitude error (median,
  p95), peak error (p95) and altitude lost (p95), from ``ucav_jsb.results.sweep_summary.
  recovery_by_mode``;
- the paired comparison: the modes of one damage case fly the same draws and noise
  (``monte_carlo.paired``), so each recoverable event's figures compare mode against mode on
  the same flight: the events the unreconfigured allocator loses and what the others make of
  them, and the per-event ratio of the detector's RMS error to the truth's at 0 s;
- the latency figure (``docs/figures/reconfig_latency_<airframe>.png``): survival and
  attitude error against the truth's latency, the detector modes as levels and each method's
  median time to a loss's right grade marked;
- on the ucav, the detector modes again after the paper's method (the same damage cases and
  draws): what its slower grade costs against the robust method's, flown.

Options: ``--out FILE`` (default docs/reconfig_table.md, which docs/reconfiguration.md
includes; the figures go to a ``figures`` folder beside it), ``--work DIR`` (default
out/reconfig_results), ``--workers N`` (default 2), ``--quick`` (every QUICK_EVERY-th damage
case, in every mode), ``--resume``. The wall time is printed at the end and written under
the tables.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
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
from reproduce import (DASH, Progress, commit_stamp, parse_run_args, share,  # noqa: E402
                       table)
from ucav_jsb.results.files import atomic_write_text  # noqa: E402
from ucav_jsb.results.sweep_summary import (control_mode, detection_times_by_method,  # noqa: E402
                                            mode_label, recovery_by_mode, summary_rows)
from ucav_jsb.viz.sweep_report import fig_recovery_vs_latency  # noqa: E402

SCENARIOS = REPO / "scenarios"
AIRFRAMES = (("ucav", "sweep_reconfig.yaml"), ("flying_wing", "sweep_reconfig_flying_wing.yaml"))
DETECTOR_MODES = ("detector", "detector_raw")
QUICK_EVERY = 8  # --quick flies every this many-th damage case (all its modes)
# The figures the flight computer is held to (the reconfiguration's targets): the detector's
# survival of the recoverable events at least this, within this many points of the truth's
# at 0 s, its RMS attitude error within this factor of the truth's.
TARGET_SURVIVAL_PCT = 95.0
TARGET_POINTS_OF_TRUTH = 2.0
TARGET_RMS_FACTOR = 1.2


def point_key(record: dict[str, Any]) -> str:
    """The damage case a record flies, whatever its mode: its values but the control."""
    values = {k: v for k, v in (record.get("values") or {}).items() if k != "control"}
    return json.dumps(values, sort_keys=True)


def sweep_of(file: str, method: str | None) -> Any:
    """The sweep file, or with ``method``: its detector modes only, flying ``method``."""
    data = yaml.safe_load((SCENARIOS / file).read_text())
    if method is not None:
        data = copy.deepcopy(data)
        data["base"].setdefault("detector", {})["method"] = method
        data["grid"]["control"] = [c for c in data["grid"]["control"]
                                   if c.get("reconfigure") in DETECTOR_MODES]
        data["name"] = f"{data['name']}-{method}"
    return ucav_jsb.load_sweep(data, base_dir=SCENARIOS)


def fly(file: str, method: str | None, args: argparse.Namespace) -> list[dict[str, Any]]:
    sweep = sweep_of(file, method)
    if args.quick:
        points = sorted({point_key({"values": c.values}) for c in sweep.cases()})
        keep = set(points[::QUICK_EVERY])
        sweep = dataclasses.replace(sweep, case_list=[
            c for c in sweep.cases() if point_key({"values": c.values}) in keep])
    label = Path(file).stem + (f" {method}" if method else "")
    bar = Progress(f"  {label}")
    try:
        res = ucav_jsb.run_sweep(sweep, args.work / label.replace(" ", "_"),
                                 workers=args.workers, resume=args.resume, progress=bar)
    finally:
        bar.close()
    return res.records


def events_by_mode(records: list[dict[str, Any]]) -> dict[str, dict[tuple, dict[str, Any]]]:
    """mode label -> (damage case, surface, fault time) -> the event's summary row."""
    out: dict[str, dict[tuple, dict[str, Any]]] = {}
    for r in records:
        control = (r.get("summary") or {}).get("control") or (r.get("values") or {}).get(
            "control")
        mode = mode_label(control_mode(control if isinstance(control, dict) else None))
        for e in summary_rows([r], []):
            if e.get("surface"):
                out.setdefault(mode, {})[(point_key(r), e["surface"], e["at_s"])] = e
    return out


def fmt(x: float, unit: str = "") -> str:
    return DASH if x is None or x != x else f"{x:.2f}{unit}"


def mode_table(rows: list[dict[str, Any]]) -> str:
    body = []
    for r in rows:
        able = r["recoverable"]
        body.append([r["mode"], str(r["cases"]),
                     share(r["survived_recoverable"], r["recoverable_events"]),
                     share(r["survived"], r["assessed_events"]),
                     f"{fmt(able['rms_attitude_error_deg']['median'])} / "
                     f"{fmt(able['rms_attitude_error_deg']['p95'])}",
                     fmt(able["peak_attitude_error_deg"]["p95"]),
                     fmt(able["altitude_lost_m"]["p95"])])
    return table(["mode", "cases", "survived, of recoverable", "survived, of all",
                  "RMS error median / p95 [deg]", "peak error p95 [deg]",
                  "altitude lost p95 [m]"], body)


def paired(by_mode: dict[str, dict[tuple, dict[str, Any]]]) -> dict[str, Any]:
    """The paired figures over the recoverable events every compared mode flew."""
    truth0, none = "wls + truth at 0 s", "wls"
    compared = [m for m in ("mixer", none, "wls + detector", "wls + detector_raw", truth0)
                if m in by_mode]
    keys = set.intersection(*(set(by_mode[m]) for m in compared)) if compared else set()
    able = sorted(k for k in keys if by_mode[truth0][k].get("recoverable") is True
                  and all(by_mode[m][k].get("survived") is not None for m in compared))
    lost_by_none = [k for k in able if not by_mode[none][k]["survived"]]
    saved = {m: sum(bool(by_mode[m][k]["survived"]) for k in lost_by_none) for m in compared}
    ratios = {}
    for m in ("wls + detector", "wls + detector_raw", none):
        r = [by_mode[m][k]["rms_attitude_error_deg"] / by_mode[truth0][k]["rms_attitude_error_deg"]
             for k in able if by_mode[truth0][k]["rms_attitude_error_deg"]]
        ratios[m] = (float(np.median(r)), float(np.percentile(r, 95))) if r else (np.nan, np.nan)
    raw_worse = sum(by_mode["wls + detector_raw"][k]["rms_attitude_error_deg"]
                    > by_mode["wls + detector"][k]["rms_attitude_error_deg"] for k in able)
    return {"events": len(able), "lost_by_none": len(lost_by_none), "saved": saved,
            "ratios": ratios, "raw_worse": raw_worse, "modes": compared}


def paired_text(p: dict[str, Any]) -> str:
    if not p["events"]:
        return "No recoverable event was flown in every mode."
    saved = ", ".join(f"{m} {p['saved'][m]}" for m in p["modes"])
    ratio = table(["mode", "RMS error / truth's at 0 s, median", "p95"],
                  [[m, fmt(a), fmt(b)] for m, (a, b) in p["ratios"].items()])
    return (f"{p['events']} recoverable events flown in every mode. Of the "
            f"{p['lost_by_none']} that wls without reconfiguration loses, survived: {saved}.\n\n"
            f"{ratio}\n\nThe raw estimate's RMS error is above the graded output's on "
            f"{p['raw_worse']} of the {p['events']} events.")


def verdict(rows: list[dict[str, Any]]) -> str:
    by = {r["mode"]: r for r in rows}
    det, truth = by.get("wls + detector"), by.get("wls + truth at 0 s")
    if det is None or truth is None or not det["recoverable_events"]:
        return ""
    s_det, s_truth = det["survived_recoverable_pct"], truth["survived_recoverable_pct"]
    rms_det = det["recoverable"]["rms_attitude_error_deg"]["median"]
    rms_truth = truth["recoverable"]["rms_attitude_error_deg"]["median"]
    checks = [
        (f"detector survival of the recoverable ≥ {TARGET_SURVIVAL_PCT:g} %",
         s_det >= TARGET_SURVIVAL_PCT, f"{s_det:.1f} %"),
        (f"within {TARGET_POINTS_OF_TRUTH:g} points of the truth's at 0 s",
         s_truth - s_det <= TARGET_POINTS_OF_TRUTH, f"{s_truth - s_det:+.1f} points"),
        (f"median RMS error within {TARGET_RMS_FACTOR:g}× the truth's",
         rms_det <= TARGET_RMS_FACTOR * rms_truth, f"{rms_det / rms_truth:.2f}×"),
    ]
    return table(["target", "met", "measured"],
                 [[name, "yes" if ok else "**no**", got] for name, ok, got in checks])


def render(stamp: str, sections: list[str], wall_s: float, args: argparse.Namespace) -> str:
    quick = f" --quick (every {QUICK_EVERY}th damage case)" if args.quick else ""
    head = (f"Generated by `python scripts/reconfig_results.py --workers {args.workers}`"
            f"{quick} (ucav-jsb {ucav_jsb.__version__}, commit {stamp}).\n")
    reused = ", reusing the cases already finished in its work folder" if args.resume else ""
    return head + "\n" + "\n\n".join(sections) + (
        f"\n\nThe run took {wall_s / 60:.1f} min on {args.workers} workers{reused}.\n")


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, default=REPO / "docs" / "reconfig_table.md")
    p.add_argument("--work", type=Path, default=REPO / "out" / "reconfig_results")
    p.add_argument("--quick", action="store_true",
                   help=f"every {QUICK_EVERY}th damage case, in every mode")
    return parse_run_args(p, argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    t0 = time.perf_counter()
    fig_dir = args.out.parent / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    stamp = commit_stamp(REPO)
    sections = []
    for airframe, file in AIRFRAMES:
        print(f"[{airframe}]", file=sys.stderr, flush=True)
        records = fly(file, None, args)
        detection = detection_times_by_method(records)
        twin = ""
        if airframe == "ucav":
            paper = fly(file, "paper", args)
            detection.update(detection_times_by_method(paper))
            twin = ("\n\nThe same damage cases and draws, the allocation after the paper's "
                    f"method:\n\n{mode_table(recovery_by_mode(paper))}")
        rows = recovery_by_mode(records)
        fig = fig_recovery_vs_latency(rows, detection)
        name = f"reconfig_latency_{airframe}.png"
        fig.savefig(fig_dir / name, dpi=110)
        times = "; ".join(
            f"{m}: median time to a loss's right grade {fmt(d['loss_median_s'], ' s')} "
            f"(n = {d['loss_events']})" for m, d in sorted(detection.items()))
        sections.append(
            f"## {airframe}: `{file}`\n\n{mode_table(rows)}\n\n{verdict(rows)}{twin}\n\n"
            f"### Paired, event by event\n\n{paired_text(paired(events_by_mode(records)))}"
            f"\n\n### Against latency\n\nDetection: {times}.\n\n"
            f"![survival and attitude error against latency, {airframe}](figures/{name})")
    text = render(stamp, sections, time.perf_counter() - t0, args)
    atomic_write_text(args.out, text)
    print(f"wrote {args.out} in {(time.perf_counter() - t0) / 60:.1f} min", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
