#!/usr/bin/env python3
"""Re-run the shipped reference scenarios and sweeps and write the results page with its
figures: every number on it is computed in that run, and it is stamped with the package
version, the commit and the date it ran.

    python scripts/reproduce.py                       # all: docs/results.md, docs/figures/
    python scripts/reproduce.py --quick --out /tmp/r  # a small subset (the tests run this)
    python scripts/reproduce.py --only paper damage   # some sections (see --help)
    python scripts/reproduce.py --resume              # reuse the finished cases in --work

The paper's experiments (scenarios/paper_fig7_constant.yaml, paper_fig8_sine.yaml) fly with
the method their files pin and again with the robust method; each reference sweep runs with
the method its file pins, so a section's columns are its paper / robust / probe twins.
Options: ``--out DIR`` (results.md and figures/, default docs/), ``--work DIR`` (the sweeps'
case folders and the flown scenarios, default out/reproduce), ``--workers N`` (default 2).
Without ``--resume`` every case flies again; with it, the cases finished in the work folder
are reused and the page says so (the paper's flights always fly again). Progress goes to
stderr; the wall times are printed at the end and written on the page.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import re
import subprocess
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

import ucav_jsb  # noqa: E402
from ucav_jsb.faults import FAULT_KINDS  # noqa: E402
from ucav_jsb.progress import StderrBar  # noqa: E402
from ucav_jsb.results import scoring  # noqa: E402
from ucav_jsb.results.files import atomic_write_text, write_json  # noqa: E402
from ucav_jsb.results.intervals import poisson_rate_interval, wilson_interval  # noqa: E402
from ucav_jsb.results.sweep_summary import NO_OUTPUT, event_rows, headline  # noqa: E402

SCENARIOS = REPO / "scenarios"
PAPER = ("*Quick Diagnosis of UCAV Control Surface Failure and Its Hardware-in-the-loop "
         "Simulation*")
FIG_DPI = 110
# --quick flies Fig. 7 up to this long after its first hit (the later hits are left out)
QUICK_AFTER_HIT_S = 3.0


# -- what runs -------------------------------------------------------------------------------

@dataclass(frozen=True)
class PaperRun:
    file: str
    figure: str  # the paper's figure, as it numbers it
    section: str  # the paper's section that reports it
    quote: str  # the paper's own words on its detection time
    in_quick: bool


PAPER_RUNS = (
    PaperRun("paper_fig7_constant.yaml", "Fig. 7", "4.1",
             "The detection system gives an accurate and stable failure rate detection "
             "output in 0.8 seconds.", True),
    PaperRun("paper_fig8_sine.yaml", "Fig. 8", "4.2",
             "The detection system gives the failure rate output exactly within 1 second.",
             False),
)

CaseTest = Callable[[dict[str, Any]], bool]  # a case's grid values -> picked by --quick


def _surface(name: str) -> CaseTest:
    return lambda v: v.get("damage[0].surface") == name


def _kind(name: str) -> CaseTest:
    return lambda v: (v.get("damage[0]") or {}).get("kind") == name


@dataclass(frozen=True)
class SweepSection:
    name: str  # for --only
    title: str
    about: str  # what the sweep is (its grid, never its results)
    files: tuple[str, ...]
    quick: dict[str, tuple[CaseTest, ...]] = field(default_factory=dict)  # file: one per case
    groups: bool = False  # split the events by surface group (elevators, ailerons, ...)
    kinds: bool = False  # fault-kind isolation tables
    split_key: str | None = None  # a grid key whose values make separate columns
    short: str = ""  # the comparison figure's label


SECTIONS = (
    SweepSection(
        "damage", "Damage sweep, ideal plant",
        "Every surface of the UCAV loses part of its effectiveness once, at each failure "
        "rate of the grid, at each flight condition of the grid, holding attitude and in a "
        "bank sine; the truth side is the onboard model (ideal plant), no turbulence.",
        ("sweep_damage.yaml", "sweep_damage_robust.yaml", "sweep_damage_probe.yaml"),
        quick={f: (_surface("elevator_left"), _surface("rudder"))
               for f in ("sweep_damage.yaml", "sweep_damage_robust.yaml",
                         "sweep_damage_probe.yaml")},
        groups=True, short="damage"),
    SweepSection(
        "uncertainty", "Damage sweep, uncertain plant",
        "The damage sweep on a plant that is not the onboard model: every case draws its "
        "failure rate and the truth side's departures (hinge moments' scale and offset, "
        "motor winding and friction, current sensor, potentiometer, a non-standard day, "
        "a steady wind), in light turbulence.",
        ("sweep_uncertainty.yaml", "sweep_uncertainty_robust.yaml",
         "sweep_uncertainty_probe.yaml"),
        groups=True, short="uncertainty"),
    SweepSection(
        "healthy", "Healthy flights, uncertain plant",
        "Long flights with no damage on the uncertain plant in moderate turbulence, "
        "manoeuvring on all three axes at flight conditions across the envelope: every "
        "graded output is a false alarm.",
        ("sweep_healthy.yaml", "sweep_healthy_robust.yaml", "sweep_healthy_probe.yaml"),
        short="healthy"),
    SweepSection(
        "faults", "Fault kinds",
        "Every actuator fault kind (loss, stuck, hard-over either way, floating, "
        "oscillatory, a weak motor winding) on every surface, at each flight condition of "
        "the grid, holding attitude and in a bank sine, repeated with independent noise; "
        "the probe files add a small continuous probe to the elevators' and ailerons' "
        "commands.",
        ("sweep_faults.yaml", "sweep_faults_robust.yaml", "sweep_faults_probe.yaml",
         "sweep_faults_probe_robust.yaml"),
        quick={"sweep_faults_robust.yaml": (_kind("hardover"), _kind("motor"))},
        kinds=True, short="faults"),
    SweepSection(
        "flying_wing", "Damage sweep, tailless flying wing",
        "The damage sweep's grid on the tailless flying wing (aircraft/flying_wing): each of "
        "its elevons and split drag rudders, ideal plant, no turbulence.",
        ("sweep_flying_wing.yaml", "sweep_flying_wing_robust.yaml"),
        short="flying wing"),
    SweepSection(
        "windows", "The paper's stability windows",
        "The damage sweep's cases flown with the paper's method twice: with its two "
        "stability windows as printed and with shorter ones, everything else the paper's.",
        ("sweep_windows.yaml",),
        quick={"sweep_windows.yaml": (lambda v: _surface("elevator_left")(v)
                                      and v.get("detector.window_s") == 0.4,
                                      lambda v: _surface("elevator_left")(v)
                                      and v.get("detector.window_s") == 0.2)},
        split_key="detector.window_s", short="windows"),
)
SECTION_NAMES = ("paper", *(s.name for s in SECTIONS))


# -- the stamp -------------------------------------------------------------------------------

def commit_stamp(repo: Path) -> str:
    """`git rev-parse --short HEAD` of the checkout, "+dirty" when tracked files have
    uncommitted changes, "unknown" outside a checkout (or without git)."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=repo, check=True,
                              capture_output=True, text=True).stdout.strip()
        changes = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"],
                                 cwd=repo, check=True, capture_output=True,
                                 text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if changes else "")


# -- progress --------------------------------------------------------------------------------

class Progress:
    """A library progress callback (done, total): a bar on a terminal, otherwise a line on
    stderr at every tenth of the work."""

    def __init__(self, label: str) -> None:
        self.label = label
        self.bar = StderrBar(label) if sys.stderr.isatty() else None
        self._tenth = -1

    def __call__(self, done: int, total: int) -> None:
        if self.bar is not None:
            self.bar(done, total)
            return
        tenth = 10 * done // total if total else 10
        if tenth != self._tenth:
            self._tenth = tenth
            print(f"{self.label}: {done}/{total}", file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


# -- formatting ------------------------------------------------------------------------------

DASH = "–"


def share(k: int, n: int) -> str:
    """``k / n: p % [lo, hi]`` with the Wilson 95 % interval; a dash without events."""
    if n == 0:
        return DASH
    lo, hi = wilson_interval(k, n)
    return f"{k} / {n}: {100 * k / n:.1f} % [{100 * lo:.1f}, {100 * hi:.1f}]"


def number(x: float) -> str:
    if x != x:  # NaN
        return DASH
    if x == 0:
        return "0"
    return f"{x:.0f}" if abs(x) >= 100 else f"{x:.2f}" if abs(x) >= 1 else f"{x:.3f}"


def per_hour(k: int, hours: float) -> str:
    """False alarms per hour with the exact Poisson 95 % interval."""
    if not hours > 0:
        return DASH
    lo, hi = poisson_rate_interval(k, hours)
    return f"{number(k / hours)} [{number(lo)}, {number(hi)}]"


def seconds(x: float | None) -> str:
    return DASH if x is None or x != x else f"{x:.3f}"


def times(median: float, p95: float) -> str:
    return DASH if median != median else f"{median:.3f} / {p95:.3f} s"


def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def brief(v: Any) -> str:
    """A grid value in a few words: numbers plain, a fault or a command by its kind and
    parameters, a mapping as its entries."""
    if isinstance(v, dict):
        if not v:
            return "none"
        if "kind" in v:
            rest = [f"{k} {brief(x)}" for k, x in v.items()
                    if k not in ("kind", "at_s", "surface") and x is not None]
            return " ".join([str(v["kind"]), ", ".join(rest)]).strip()
        return ", ".join(f"{k} {brief(x)}" for k, x in v.items() if x is not None)
    if isinstance(v, float):
        return f"{v:g}"
    return str(v)


# -- one sweep, its columns ------------------------------------------------------------------

@dataclass
class Column:
    label: str
    file: str
    records: list[dict[str, Any]]

    @property
    def header(self) -> str:
        return f"{self.label}<br>`{self.file}`"

    @cached_property
    def head(self) -> dict[str, Any]:
        return headline(self.records)


@dataclass
class SweepRun:
    file: str
    sweep: Any  # the whole sweep (ucav_jsb.Sweep), as the file has it
    result: Any  # ucav_jsb.SweepResult of the cases run
    wall_s: float


def method_label(sweep: Any) -> str:
    det = sweep.cases()[0].scenario["detector"]
    return det["method"] + (" + probe" if det.get("probe") else "")


def pick_cases(sweep: Any, tests: tuple[CaseTest, ...]) -> list[Any]:
    """The first case passing each test, in case order."""
    cases = sweep.cases()
    picked = []
    for test in tests:
        hit = next((c for c in cases if test(c.values) and c not in picked), None)
        if hit is None:
            raise SystemExit(f"--quick: no case of {sweep.name} matches a quick pick")
        picked.append(hit)
    return sorted(picked, key=lambda c: c.index)


def run_sweep_file(file: str, args: argparse.Namespace, tests: tuple[CaseTest, ...] | None
                   ) -> SweepRun:
    t0 = time.perf_counter()
    sweep = ucav_jsb.load_sweep(SCENARIOS / file)
    flown = sweep if tests is None else dataclasses.replace(sweep,
                                                            case_list=pick_cases(sweep, tests))
    bar = Progress(f"  {file}")
    try:
        result = ucav_jsb.run_sweep(flown, args.work / Path(file).stem, workers=args.workers,
                                    resume=args.resume, progress=bar)
    finally:
        bar.close()
    return SweepRun(file, sweep, result, time.perf_counter() - t0)


def columns_of(section: SweepSection, runs: list[SweepRun]) -> list[Column]:
    cols = []
    for run in runs:
        label = method_label(run.sweep)
        records = run.result.records
        if section.split_key is None:
            cols.append(Column(label, run.file, records))
            continue
        key = section.split_key
        values = list(dict.fromkeys(json.dumps(r["values"].get(key)) for r in records))
        for v in values:
            cols.append(Column(f"{label}, {key.rsplit('.', 1)[-1]} = {brief(json.loads(v))}",
                               run.file, [r for r in records
                                          if json.dumps(r["values"].get(key)) == v]))
    return cols


def describe(run: SweepRun) -> str:
    """The sweep's grid, draws and base in one line, read from the loaded sweep."""
    sweep = run.sweep
    cases = sweep.cases()
    axes = []
    for k in sweep.grid_keys:
        vals = list({json.dumps(c.values[k], sort_keys=True): c.values[k]
                     for c in cases}.values())
        shown = "; ".join(brief(v) for v in vals) if len(vals) <= 9 else ""
        axes.append(f"`{k}` ({len(vals)}{': ' + shown if shown else ''})")
    axes.append(f"{sweep.runs} run{'s' if sweep.runs != 1 else ''} each")
    base = cases[0].scenario
    hits = sorted({d["at_s"] for c in cases for d in c.scenario["damage"]})
    text = (f"`{run.file}`: {len(cases)} cases = " + " × ".join(axes)
            + f"; `{base['aircraft']}`, flights of {base['duration_s']:g} s"
            + (", no damage" if not hits else f", damage at {', '.join(f'{t:g}' for t in hits)} s"
               if len(hits) <= 9 else f", damage at {hits[0]:.3g} to {hits[-1]:.3g} s")
            + (f", turbulence {base['turbulence']}" if "turbulence" not in sweep.grid_keys
               else ""))
    if sweep.varied_keys:
        roots = list(dict.fromkeys(re.sub(r"\.[A-Za-z_]\w*$", ".*", k)
                                   if k.count(".") > 1 else k for k in sweep.varied_keys))
        text += (f"; drawn per case: {len(sweep.varied_keys)} keys ("
                 + ", ".join(f"`{r}`" for r in roots) + ")")
    return text + "."


def same_cases(runs: list[SweepRun]) -> bool:
    def key(run: SweepRun) -> list[tuple[int, str]]:
        return [(c.seed, json.dumps(c.values, sort_keys=True)) for c in run.sweep.cases()]
    return len(runs) > 1 and all(key(r) == key(runs[0]) for r in runs[1:])


# -- tables ----------------------------------------------------------------------------------

OUTCOME_ROWS = (("wrong grade", "wrong_grade"), ("wrong kind", "wrong_kind"),
                ("unstable", "unstable"), ("missed", "missed"))


def outcome_rows(heads: list[dict[str, Any]], prefix: str = "", compact: bool = False
                 ) -> list[list[str]]:
    """The event rows: detected and each failure of the observable events, unobservable of
    the flown ones, detection times. ``compact`` leaves out failure rows that are zero in
    every column."""
    def obs(h: dict[str, Any]) -> int:
        return h["flown_events"] - h["outcomes"]["unobservable"]

    rows = [[f"{prefix}detected, of observable",
             *(share(h["outcomes"]["detected"], obs(h)) for h in heads)]]
    for label, key in OUTCOME_ROWS:
        if compact and not any(h["outcomes"][key] for h in heads):
            continue
        rows.append([f"{prefix}{label}, of observable",
                     *(share(h["outcomes"][key], obs(h)) for h in heads)])
    if not compact or any(h["outcomes"]["unobservable"] for h in heads):
        rows.append([f"{prefix}unobservable, of flown",
                     *(share(h["outcomes"]["unobservable"], h["flown_events"])
                       for h in heads)])
    rows.append([f"{prefix}detection time, median / p95",
                 *(times(h["median_detection_s"], h["p95_detection_s"]) for h in heads)])
    return rows


def cases_cell(h: dict[str, Any]) -> str:
    text = str(h["cases"])
    left, failed = h["left_envelope_cases"], h["failed_cases"] - h["left_envelope_cases"]
    notes = [f"{left} left the envelope"] * bool(left) + [f"{failed} failed"] * bool(failed)
    return text + (f" ({', '.join(notes)})" if notes else "")


def main_table(cols: list[Column]) -> str:
    heads = [c.head for c in cols]
    rows = outcome_rows(heads) if any(h["flown_events"] for h in heads) else []
    rows += [["false alarms", *(str(h["false_alarms"]) for h in heads)],
             ["false alarms per hour", *(per_hour(h["false_alarms"], h["flight_hours"])
                                         for h in heads)],
             ["cases", *(cases_cell(h) for h in heads)],
             ["flight hours", *(f"{h['flight_hours']:.2f}" for h in heads)]]
    return table(["", *(c.header for c in cols)], rows)


def group_of(surface: str) -> str:
    """A surface's group: its name without the side (elevator_left -> elevator)."""
    return re.sub(r"_(left|right)(?=_|$)", "", surface)


def groups_table(cols: list[Column]) -> str:
    surfaces = list(dict.fromkeys(e["surface"] for c in cols for e in event_rows(c.records)))
    groups: dict[str, list[str]] = {}
    for s in surfaces:
        groups.setdefault(group_of(s), []).append(s)
    rows = []
    for g, members in groups.items():
        name = g.replace("_", " ") + ("s" if len(members) > 1 else "")
        heads = [headline([r for r in c.records if (r.get("summary") or {}).get("events")
                           and all(e["surface"] in members for e in r["summary"]["events"])])
                 for c in cols]
        rows += outcome_rows(heads, prefix=f"{name}: ", compact=True)
    return table(["", *(c.header for c in cols)], rows)


def kinds_tables(cols: list[Column]) -> str:
    heads = [c.head for c in cols]
    kinds = [k for k in FAULT_KINDS[1:] if any(h["kinds"][k]["observable_events"]
                                              for h in heads)]
    total = [sum(h["kinds"][k]["observable_events"] for k in kinds) for h in heads]
    right = [sum(h["kinds"][k]["right_kind"] for k in kinds) for h in heads]
    rows = [["all kinds: right kind, of observable",
             *(share(r, n) for r, n in zip(right, total))]]
    for k in kinds:
        rows.append([f"{k}: right kind, of observable",
                     *(share(h["kinds"][k]["right_kind"], h["kinds"][k]["observable_events"])
                       for h in heads)])
        rows.append([f"{k}: time to the right kind, median / p95",
                     *(times(h["kinds"][k]["time_to_kind_s"]["median"],
                             h["kinds"][k]["time_to_kind_s"]["p95"]) for h in heads)])
    out = [table(["", *(c.header for c in cols)], rows)]
    for c, h in zip(cols, heads):
        conf = h["kind_confusion"]
        named = [n for n in [*FAULT_KINDS, NO_OUTPUT]
                 if n in kinds or any(conf[k][n] for k in kinds)]
        out.append(f"Kind confusion, {c.label} (`{c.file}`): the true kind (rows) against "
                   "the kind of the first output (columns), observable flown events.\n\n"
                   + table(["true \\ named", *named],
                           [[k, *(str(conf[k][n]) for n in named)] for k in kinds]))
    return "\n\n".join(out)


# -- figures ---------------------------------------------------------------------------------

def _figure(w: float, h: float) -> tuple[Any, Any]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w, h), constrained_layout=True)
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot(1, 1, 1)


def detected_figure(points: list[tuple[str, str, int, int]], path: Path) -> None:
    """Detected of observable with its Wilson interval, per sweep (x) and method (colour)."""
    from matplotlib import rcParams

    sweeps = list(dict.fromkeys(p[0] for p in points))
    methods = list(dict.fromkeys(p[1] for p in points))
    colours = rcParams["axes.prop_cycle"].by_key()["color"]
    fig, ax = _figure(10, 4.5)
    labelled = set()
    for i, s in enumerate(sweeps):
        here = [p for p in points if p[0] == s and p[3]]
        for j, (_, m, k, n) in enumerate(here):
            lo, hi = wilson_interval(k, n)
            x = i + (j - (len(here) - 1) / 2) * 0.8 / max(len(here), 1)
            ax.errorbar([x], [100 * k / n], yerr=[[100 * (k / n - lo)], [100 * (hi - k / n)]],
                        fmt="o", capsize=3, color=colours[methods.index(m) % len(colours)],
                        label=None if m in labelled else m)
            labelled.add(m)
    ax.set_xticks(range(len(sweeps)), sweeps)
    ax.set_xlim(-0.5, len(sweeps) - 0.5)
    ax.set_ylabel("detected, of observable [%]")
    ax.set_ylim(top=101)
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8, title="method (95 % Wilson interval)", title_fontsize=8,
              loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.savefig(path, dpi=FIG_DPI)


def times_figure(cols: list[Column], path: Path) -> None:
    """The distribution of the detected events' detection times, one curve per column."""
    import numpy as np

    fig, ax = _figure(8, 4.2)
    for c in cols:
        t = np.sort([e["detection_time_s"] for e in event_rows(c.records)
                     if e["outcome"] == "detected" and e["detection_time_s"] is not None])
        if len(t):
            ax.step(np.concatenate([[0.0], t]), np.arange(len(t) + 1) / len(t), where="post",
                    label=f"{c.label} ({len(t)} detected)")
    ax.set_xlabel("detection time [s]")
    ax.set_ylabel("share of the detected events")
    ax.set_xlim(left=0.0)
    ax.set_ylim(0.0, 1.02)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc="lower right")
    fig.savefig(path, dpi=FIG_DPI)


# -- the sections ----------------------------------------------------------------------------

LEGEND = f"""\
## How to read the tables

Each damage event of a flight is scored against the truth (`ucav_jsb/results/scoring.py`)
over its window: from the damage to {scoring.DETECTION_WINDOW_S:g} s later, or to the next
event on that surface.

- **detected**: the first output in the window is right (the fault's kind, and for a loss
  the grade nearest the true failure rate) and nothing changes on that surface afterwards;
- **wrong grade**: the first output grades a loss at another step; **wrong kind**: it names
  another fault kind; **unstable**: it is right, then changes;
- **missed**: no output in the window, although the fault was observable;
- **unobservable**: no output, and the truth says that no current- or tracking-based
  detector could see the fault: the true hinge current's running RMS over
  {scoring.TRUTH_RMS_WINDOW_S:g} s stayed below {1000 * scoring.TRUTH_MIN_CURRENT_A:g} mA for
  more than {100 * scoring.TRUTH_UNOBSERVABLE_FRACTION:g} % of the window (loss, weak
  winding), or the true tracking error stayed below {scoring.TRUTH_MIN_ERROR_DEG:g} deg
  (stuck, hard-over, floating);
- events below the grade step with nothing to report, and events the flight never reached,
  are left out of every figure;
- **detection time**: from the damage to the first right output, over the detected events;
- **false alarm**: a change of diagnosis on a surface no event owns (before its damage, on an
  undamaged surface, or after a window without output).

Shares are *k / n*: percent [95 % Wilson score interval]. The failures are shares of the
observable events (with *detected* they add up to them), *unobservable* is a share of the
flown ones. False alarms per hour carry the exact (Garwood) Poisson 95 % interval. A column
is one sweep file and its detector method.
"""


def paper_section(args: argparse.Namespace, fig_dir: Path) -> str:
    rows, runs_rows, figs, quotes = [], [], [], []
    for pr in PAPER_RUNS:
        if args.quick and not pr.in_quick:
            continue
        base = ucav_jsb.load_scenario(SCENARIOS / pr.file)
        pinned = base.detector.method
        for method in dict.fromkeys([pinned, "robust"]):
            data = base.to_dict()
            data["detector"]["method"] = method
            if args.quick:
                first = min(d["at_s"] for d in data["damage"])
                data["duration_s"] = first + QUICK_AFTER_HIT_S
                data["damage"] = [d for d in data["damage"] if d["at_s"] < data["duration_s"]]
            sc = ucav_jsb.load_scenario(data, base_dir=base.base_dir)
            bar = Progress(f"  {pr.file} ({method})")
            try:
                res = ucav_jsb.simulate(sc, progress=bar)
            finally:
                bar.close()
            run_dir = args.work / "paper" / f"{Path(pr.file).stem}-{method}"
            res.save(run_dir, overwrite=True, plots=False)
            write_json(run_dir / "scenario.json", sc.to_dict())
            for ev in res.summary["events"]:
                rows.append([pr.figure, f"`{pr.file}`", method, ev["surface"],
                             f"{ev['at_s']:g} s", f"{ev['failure_rate']:g}",
                             DASH if ev["detected_grade"] is None else
                             f"{ev['detected_grade']:g}",
                             f"{seconds(ev['detection_time_s'])} s"
                             if ev["detection_time_s"] is not None else DASH,
                             ev["outcome"]])
            runs_rows.append([pr.figure, method, f"{res.sim_time_s:g} s",
                              "yes" if res.completed else f"no: {res.error}",
                              str(len(res.summary.get("false_alarms") or []))])
            surface = res.summary["events"][0]["surface"]
            name = f"{pr.figure.replace('. ', '').lower()}_{surface}" + (
                "" if method == pinned else f"_{method}") + ".png"
            res.plot(surface)[0].savefig(fig_dir / name, dpi=FIG_DPI)
            figs.append((pr.figure, method, surface, name))
        quotes.append(f"- {pr.figure} (the paper's section {pr.section}): "
                      f"\"{pr.quote}\"")
    shortened = (f" Shortened by `--quick`: each flight ends {QUICK_AFTER_HIT_S:g} s after "
                 "its first hit, and the later hits are left out.") if args.quick else ""
    parts = [
        "## The paper's experiments",
        "The paper's two rig experiments rebuilt as scenarios: the left elevator hit in "
        "level flight under a constant attitude input (Fig. 7) and under a pitch input "
        "that swings the elevator sinusoidally (Fig. 8), each flown with the method its "
        "file pins and again with the robust method (the same scenario with "
        f"`detector.method: robust`).{shortened}",
        table(["experiment", "file", "method", "surface", "hit at", "true failure rate",
               "graded output", "detection time", "outcome"], rows),
        table(["experiment", "method", "flown", "completed", "false alarms"], runs_rows),
        f"What {PAPER} reports for its rig:\n\n" + "\n".join(quotes),
        "The paper's figure is the time to an output judged stable (two consecutive "
        "windows within its change limit); the detection time here runs from the damage "
        "to the first right output, which then must hold to count as detected.",
    ]
    for fig, method, surface, name in figs:
        parts.append(f"![{fig}, {surface}, method {method}](figures/{name})\n\n"
                     f"*{fig} flown here, method {method}: `{surface}`'s command and "
                     "position, hinge moment, currents, and the detector's estimate with its "
                     "graded output.*")
    return "\n\n".join(parts)


def sweep_section(section: SweepSection, args: argparse.Namespace, fig_dir: Path,
                  points: list[tuple[str, str, int, int]]) -> tuple[str, bool]:
    files = [f for f in section.files if not args.quick or f in section.quick]
    runs = [run_sweep_file(f, args, section.quick.get(f) if args.quick else None)
            for f in files]
    cols = columns_of(section, runs)
    resumed = sum(r.result.skipped for r in runs)
    parts = [f"## {section.title}", section.about, describe(runs[0])]
    if same_cases(runs):
        parts.append("Every file of this section flies the same cases: the same grid "
                     "values, seeds and draws.")
    if args.quick:
        parts.append("`--quick`: " + "; ".join(
            f"{len(r.result.records)} of the {len(r.sweep.cases())} cases of `{r.file}`"
            for r in runs) + ".")
    if resumed:
        parts.append("Resumed: " + "; ".join(
            f"{r.result.skipped} of the {r.result.total} cases of `{r.file}` were finished "
            f"in `{args.work / Path(r.file).stem}` before this run" for r in runs
            if r.result.skipped) + ".")
    parts.append(main_table(cols))
    if section.groups:
        parts.append("By surface group:\n\n" + groups_table(cols))
    if section.kinds:
        parts.append("Fault-kind isolation: the share of the observable events whose first "
                     "output named the right kind, and the time to that output.\n\n"
                     + kinds_tables(cols))
    for c in cols:
        h = c.head
        points.append((section.short, c.label, h["outcomes"]["detected"],
                       h["flown_events"] - h["outcomes"]["unobservable"]))
    if section.name == "damage":
        times_figure(cols, fig_dir / "detection_time_damage.png")
        parts.append("![Detection times on the damage sweep, per method]"
                     "(figures/detection_time_damage.png)\n\n*The detected events' detection "
                     "times on the damage sweep: the share detected within a time, per "
                     "method.*")
    return "\n\n".join(parts), bool(resumed)


def render(args: argparse.Namespace, stamp: dict[str, str], body: list[str],
           walls: dict[str, float], total_s: float, resumed: bool, has_figure: bool,
           skipped: list[str]) -> str:
    head = ["# Results", "<!-- Generated by scripts/reproduce.py: edit the script and re-run "
            "it, never this page. -->",
            "Every number on this page was computed by one run of `scripts/reproduce.py`, "
            "which re-flies the paper's experiments and the reference sweeps of "
            "`scenarios/`.",
            table(["", ""], [["ucav-jsb version", stamp["version"]],
                             ["commit", f"`{stamp['commit']}`"],
                             ["run on", stamp["date"]],
                             ["command", f"`{stamp['command']}`"],
                             ["workers", str(args.workers)],
                             ["wall time", f"{total_s:.0f} s"]])]
    if args.quick:
        head.append("**A quick run** (`--quick`): a few cases of some sweeps and a shortened "
                    "Fig. 7, to check the script; not the reference figures."
                    + (" Sections it has no cases of: " + ", ".join(f"`{n}`" for n in skipped)
                       + "." if skipped else ""))
    if args.only:
        head.append("Sections run: " + ", ".join(f"`{n}`" for n in args.only) + ".")
    if resumed:
        head.append("**Resumed run** (`--resume`): some figures come from cases finished "
                    "by an earlier run in the work folder (each section says how many).")
    tail = []
    if has_figure:
        tail.append("## Detected, by sweep and method\n\n![Detected of observable, per "
                    "sweep and method, with 95 % intervals](figures/detected_of_observable.png)"
                    "\n\n*The share of the observable events detected, per sweep and method, "
                    "with its 95 % Wilson interval.*")
    tail.append("## Wall time\n\n" + table(
        ["section", "wall time"], [[n, f"{s:.1f} s"] for n, s in walls.items()]
        + [["total", f"{total_s:.1f} s"]]))
    return "\n\n".join([*head, LEGEND.rstrip(), *body, *tail]) + "\n"


def parse_run_args(p: argparse.ArgumentParser, argv: list[str] | None) -> argparse.Namespace:
    """``p``'s arguments with the options every flying script shares: ``--workers`` (local
    worker processes, at least 1) and ``--resume`` (reuse the finished cases in ``--work``)."""
    p.add_argument("--workers", type=int, default=2, help="local worker processes")
    p.add_argument("--resume", action="store_true",
                   help="reuse the cases already finished in --work")
    args = p.parse_args(argv)
    if args.workers < 1:
        p.error("--workers must be at least 1")
    return args


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true",
                   help="a small subset: a shortened Fig. 7 and a few sweep cases")
    p.add_argument("--out", type=Path, default=REPO / "docs",
                   help="where results.md and figures/ go (default docs/)")
    p.add_argument("--work", type=Path, default=REPO / "out" / "reproduce",
                   help="where the sweeps' case folders go (default out/reproduce)")
    p.add_argument("--only", nargs="+", choices=SECTION_NAMES, metavar="NAME",
                   help=f"run only these sections: {', '.join(SECTION_NAMES)}")
    return parse_run_args(p, argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    t0 = time.perf_counter()
    stamp = {"version": ucav_jsb.__version__, "commit": commit_stamp(REPO),
             "date": datetime.datetime.now(datetime.timezone.utc).strftime(
                 "%Y-%m-%d %H:%M UTC"),
             "command": " ".join(["python scripts/reproduce.py",
                                  *(sys.argv[1:] if argv is None else argv)])}
    fig_dir = args.out / "figures"
    fig_dir.mkdir(parents=True, exist_ok=True)
    args.work.mkdir(parents=True, exist_ok=True)
    wanted = args.only or list(SECTION_NAMES)
    body, walls, points, resumed, skipped = [], {}, [], False, []
    try:
        for name in SECTION_NAMES:
            if name not in wanted:
                continue
            section = next((s for s in SECTIONS if s.name == name), None)
            if args.quick and section is not None and not section.quick:
                skipped.append(name)
                continue
            print(f"[{name}]", file=sys.stderr, flush=True)
            ts = time.perf_counter()
            if section is None:
                body.append(paper_section(args, fig_dir))
            else:
                text, was_resumed = sweep_section(section, args, fig_dir, points)
                body.append(text)
                resumed |= was_resumed
            walls[name] = time.perf_counter() - ts
    except BaseException:
        print(f"stopped: the finished sweep cases are kept in {args.work}; run again with "
              "--resume to reuse them", file=sys.stderr)
        raise
    if skipped:
        print(f"--quick has no cases of: {', '.join(skipped)}", file=sys.stderr)
    has_figure = any(n for *_, n in points)
    if has_figure:
        detected_figure(points, fig_dir / "detected_of_observable.png")
    total_s = time.perf_counter() - t0
    text = render(args, stamp, body, walls, total_s, resumed, has_figure, skipped)
    atomic_write_text(args.out / "results.md", text)
    for n, s in walls.items():
        print(f"{n:12s} {s:8.1f} s")
    print(f"{'total':12s} {total_s:8.1f} s -> {args.out / 'results.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
