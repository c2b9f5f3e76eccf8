#!/usr/bin/env python3
"""JSBSim's A-4 with the generic flight-control law beside the ucav, on the same damage: the
table of docs/aircraft-import.md ("Flying it with the generic law"), written between its
``a4-results`` markers.

    python scripts/a4_results.py --workers 2
    python scripts/a4_results.py --out /tmp/page.md   # write a copy of the page elsewhere

It flies ``scenarios/a4_generic_damage.yaml`` and ``scenarios/sweep_a4_generic.yaml`` (the
A-4, ``control.law: generic``), then the same sweep on the ucav: every case the same, the
damaged surface replaced by the ucav's first surface of the same axis (by the manifests'
``axis``), once with the generic law and once with the ucav's own. Per row: cases, detected of
observable and wrong of flown (Wilson 95 % intervals), median / p95 detection time, false
alarms per hour (exact Poisson 95 %), and the median and largest of the events' peak
attitude error after the fault (the law holding attitude while the detector works).
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from pathlib import Path
from typing import Any

import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
sys.path.insert(0, str(REPO / "scripts"))

import ucav_jsb  # noqa: E402
from reproduce import commit_stamp, per_hour, share, table, times  # noqa: E402
from ucav_jsb.aircraft import aircraft_root, read_manifest  # noqa: E402
from ucav_jsb.results.files import atomic_write_text  # noqa: E402
from ucav_jsb.results.sweep_summary import headline  # noqa: E402

SCENARIOS = REPO / "scenarios"
SCENARIO = "a4_generic_damage.yaml"
SWEEP = "sweep_a4_generic.yaml"
PAGE = REPO / "docs" / "aircraft-import.md"
START, END = "<!-- a4-results: start (scripts/a4_results.py) -->", "<!-- a4-results: end -->"


def surface_map(src: str, dst: str) -> dict[str, str]:
    """Each surface of aircraft ``src`` to the first surface of ``dst`` on the same axis."""
    a, b = read_manifest(aircraft_root() / src), read_manifest(aircraft_root() / dst)
    first: dict[str, str] = {}
    for s in b.surfaces:
        first.setdefault(b.decls[s].axis, s)
    return {s: first[a.decls[s].axis] for s in a.surfaces}


def on_aircraft(data: dict[str, Any], aircraft: str, law: str) -> dict[str, Any]:
    """The sweep mapping flown on ``aircraft`` with ``law``, its surfaces mapped by axis."""
    d = copy.deepcopy(data)
    src = d["base"]["aircraft"]
    m = surface_map(src, aircraft)
    d["name"] = f"{d['name']}-{aircraft}-{law}"
    d["base"]["aircraft"] = aircraft
    d["base"]["control"] = {**d["base"].get("control", {}), "law": law}
    for e in d["base"]["damage"]:
        e["surface"] = m[e["surface"]]
    d["grid"]["damage[0].surface"] = [m[s] for s in d["grid"]["damage[0].surface"]]
    return d


def peak_attitude_deg(records: list[dict[str, Any]]) -> str:
    """The median and largest of the events' peak attitude error over control.assess_s
    (summary events[].recovery: the norm of the pitch, bank and held-heading errors) [deg]."""
    import numpy as np

    peaks = [e["recovery"]["peak_attitude_error_deg"] for r in records
             for e in (r.get("summary") or {}).get("events") or []
             if (e.get("recovery") or {}).get("peak_attitude_error_deg") is not None]
    if not peaks:
        return "–"
    return f"{np.median(peaks):.2f} / {max(peaks):.2f}"


def fly_sweep(data: dict[str, Any], work: Path, workers: int) -> dict[str, Any]:
    sweep = ucav_jsb.load_sweep(data, base_dir=SCENARIOS)
    t0 = time.perf_counter()
    res = ucav_jsb.run_sweep(sweep, work / data["name"], workers=workers)
    return {"name": data["name"], "aircraft": data["base"]["aircraft"],
            "law": data["base"]["control"]["law"], "records": res.records,
            "wall_s": time.perf_counter() - t0}


def sweep_table(runs: list[dict[str, Any]]) -> str:
    rows = []
    for r in runs:
        h = headline(r["records"])
        o = h["outcomes"]
        observable = h["flown_events"] - o["unobservable"]
        rows.append([r["aircraft"], r["law"], str(h["cases"]), share(o["detected"], observable),
                     share(o["wrong_grade"] + o["wrong_kind"], h["flown_events"]),
                     times(h["median_detection_s"], h["p95_detection_s"]),
                     per_hour(h["false_alarms"], h["flight_hours"]),
                     peak_attitude_deg(r["records"])])
    return table(["aircraft", "control.law", "cases", "detected, of observable",
                  "wrong, of flown", "median / p95", "false alarms per hour",
                  "peak attitude error, median / max [deg]"], rows)


def axis_table(runs: list[dict[str, Any]]) -> str:
    """Per row and per axis of the damaged surface: detected of the events the truth calls
    observable (the rest: how many were unobservable)."""
    axes = ("pitch", "roll", "yaw")
    rows = []
    for r in runs:
        m = read_manifest(aircraft_root() / r["aircraft"])
        cells = []
        for axis in axes:
            ev = [e for c in r["records"] for e in (c.get("summary") or {}).get("events") or []
                  if m.decls[e["surface"]].axis == axis]
            unobs = sum(e["outcome"] == "unobservable" for e in ev)
            det = sum(e["outcome"] == "detected" for e in ev)
            cells.append(f"{det} / {len(ev) - unobs} ({unobs} unobservable)")
        rows.append([r["aircraft"], r["law"], *cells])
    return table(["aircraft", "control.law", *(f"{a}: detected / observable" for a in axes)],
                 rows)


def scenario_lines() -> list[str]:
    sc = ucav_jsb.load_scenario(SCENARIOS / SCENARIO)
    res = ucav_jsb.simulate(sc)
    ts = res.timeseries
    lines = [f"`scenarios/{SCENARIO}`: completed {res.summary['completed']}, "
             f"{len(res.summary['false_alarms'])} false alarms; largest |θ − θ_cmd| "
             f"{(ts['theta_deg'] - ts['pitch_cmd_deg']).abs().max():.2f}°, airspeed "
             f"{ts['airspeed_mps'].min():.1f}–{ts['airspeed_mps'].max():.1f} m/s."]
    for e in res.summary["events"]:
        t = e.get("detection_time_s")
        lines.append(f"- {e['at_s']:.1f} s {e['surface']} failure {e['failure_rate']:.2f}: "
                     f"{e['outcome']}" + (f", grade {e.get('detected_grade')} in {t:.2f} s"
                                          if t is not None else ""))
    return lines


def render(runs: list[dict[str, Any]], lines: list[str], wall_s: float) -> str:
    return "\n".join([
        START, "",
        f"`scenarios/{SWEEP}`, the ucav on the same cases (its surface of the same axis), "
        "the robust method:", "", sweep_table(runs), "", "By the damaged surface's axis:", "",
        axis_table(runs), "", *lines, "",
        f"Written by `python scripts/a4_results.py` at {commit_stamp(REPO)} in "
        f"{wall_s / 60.0:.1f} min.", "", END])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--workers", type=int, default=1)
    ap.add_argument("--work", type=Path, default=REPO / "out" / "a4")
    ap.add_argument("--out", type=Path, default=PAGE,
                    help="the page to write the table into (default docs/aircraft-import.md)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    data = yaml.safe_load((SCENARIOS / SWEEP).read_text())
    runs = [fly_sweep(on_aircraft(data, a, law), args.work, args.workers)
            for a, law in (("A4", "generic"), ("ucav", "generic"), ("ucav", "aircraft"))]
    lines = scenario_lines()
    block = render(runs, lines, time.perf_counter() - t0)
    page = PAGE.read_text()
    if START in page and END in page:
        page = page[:page.index(START)] + block + page[page.index(END) + len(END):]
    else:
        page = page.rstrip("\n") + "\n\n" + block + "\n"
    atomic_write_text(args.out, page)
    print(block)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
