"""Running a sweep: every case not already in the store, on the local pool or a Dask cluster,
each record written as it finishes; and the per-case runner the workers call."""

from __future__ import annotations

import json
import os
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ucav_jsb.config.scenario import scenario_from_dict
from ucav_jsb.config.sweep import Sweep
from ucav_jsb.results.files import atomic_write_text

from .cluster import _run_dask
from .pool import DEFAULT_RUNNER, _run_local
from .store import case_path, load_records, write_summary_csv

def run_case(case: dict[str, Any]) -> dict[str, Any]:
    """Fly one case; returns its result record. Never raises for a failure of the case."""
    t0 = time.perf_counter()
    rec: dict[str, Any] = {"case_id": case["case_id"], "index": case["index"],
                           "values": case["values"], "run": case["run"],
                           "seed": case["seed"]}
    try:
        from ucav_jsb.api import simulate

        sc = scenario_from_dict(case["scenario"], base_dir=Path(case["base_dir"]))
        res = simulate(sc)
        summary = dict(res.summary)
        summary.pop("wall_time_s", None)
        summary.pop("realtime_factor", None)
        rec.update(status="ok" if res.completed else "failed", error=res.error,
                   summary=_jsonable_summary(summary))
    except Exception as exc:  # the case failed; the sweep goes on
        rec.update(status="failed", error=f"{type(exc).__name__}: {exc}", summary=None)
    rec["wall_time_s"] = time.perf_counter() - t0
    return rec


def _jsonable_summary(summary: dict[str, Any]) -> dict[str, Any]:
    from ucav_jsb.results.files import _jsonable as jz

    return jz(summary)


@dataclass
class SweepRun:
    total: int
    skipped: int
    ran: int
    failed: int
    records: list[dict[str, Any]] = field(default_factory=list)


def run_sweep(sweep: Sweep, out_dir: Path, workers: int | None = None,
              scheduler: str | None = None, resume: bool = False,
              progress: Callable[[int, int], None] | None = None,
              runner: str = DEFAULT_RUNNER) -> SweepRun:
    """Run every case not already finished in out_dir; write each as it finishes."""
    out_dir = Path(out_dir)
    (out_dir / "cases").mkdir(parents=True, exist_ok=True)
    manifest = {"name": sweep.name, "source": str(sweep.source) if sweep.source else None,
                "grid_keys": sweep.grid_keys, "root_seed": sweep.root_seed,
                "runs": sweep.runs, "cases": [c.to_json() for c in sweep.cases()]}
    atomic_write_text(out_dir / "sweep.json", json.dumps(manifest, indent=1) + "\n")
    for tmp in (out_dir / "cases").glob(".*.json.*"):  # left by a kill mid-write
        tmp.unlink(missing_ok=True)
    done_ids = set()
    if resume:
        current = {(c.index, c.case_id) for c in sweep.cases()}
        for p in sorted((out_dir / "cases").glob("*.json")):
            try:
                r = json.loads(p.read_text())
                key = (r["index"], r["case_id"])
            except (OSError, ValueError, KeyError, TypeError):
                key = None
            if key in current:
                done_ids.add(key)
            else:
                # a record of another sweep (the file changed since) or a damaged file: set
                # it aside rather than mix it into these results
                stale = out_dir / "cases_stale"
                stale.mkdir(exist_ok=True)
                os.replace(p, stale / p.name)
    todo = [c.to_json() for c in sweep.cases() if (c.index, c.case_id) not in done_ids]
    state = SweepRun(total=len(sweep.cases()), skipped=len(sweep.cases()) - len(todo), ran=0,
                     failed=0)
    lock = threading.Lock()

    def on_result(rec: dict[str, Any]) -> None:
        with lock:
            atomic_write_text(case_path(out_dir, rec), json.dumps(rec, indent=1) + "\n")
            state.ran += 1
            state.failed += rec.get("status") != "ok"
            if progress is not None:
                progress(state.skipped + state.ran, state.total)

    if progress is not None:
        progress(state.skipped, state.total)
    stop = threading.Event()
    try:
        if scheduler:
            _run_dask(todo, scheduler, runner, on_result)
        else:
            _run_local(todo, workers or os.cpu_count() or 1, runner, on_result, stop)
    finally:
        stop.set()
    records = load_records(out_dir)
    state.records = records
    state.failed = sum(r.get("status") != "ok" for r in records)
    write_summary_csv(sweep, records, out_dir / "summary.csv")
    return state


