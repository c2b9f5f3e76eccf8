"""The case store: one JSON record per finished case in DIR/cases (written atomically, so
`resume` loses and duplicates nothing), the sweep manifest, and the summary table."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from ucav_jsb.config.sweep import Case, Sweep
from ucav_jsb.results.files import atomic_write_text

def case_path(out_dir: Path, c: Case | dict[str, Any]) -> Path:
    idx = c.index if isinstance(c, Case) else c["index"]
    cid = c.case_id if isinstance(c, Case) else c["case_id"]
    return Path(out_dir) / "cases" / f"{idx:05d}-{cid}.json"


def load_records(out_dir: Path) -> list[dict[str, Any]]:
    """Every finished case record in DIR/cases, in case order (unreadable files skipped)."""
    recs = []
    for p in sorted((Path(out_dir) / "cases").glob("*.json")):
        try:
            recs.append(json.loads(p.read_text()))
        except (OSError, json.JSONDecodeError):
            continue
    return sorted(recs, key=lambda r: r["index"])


SUMMARY_COLUMNS = ["index", "case_id", "run", "seed", "status", "error", "surface", "at_s",
                   "failure_rate", "detected_grade", "detected_failure_rate",
                   "detection_time_s", "outcome", "false_alarms", "sim_time_s",
                   "wall_time_s"]


def summary_rows(records: list[dict[str, Any]], grid_keys: list[str]) -> list[dict[str, Any]]:
    rows = []
    for r in records:
        s = r.get("summary") or {}
        base = {"index": r["index"], "case_id": r["case_id"], "run": r.get("run"),
                "seed": r.get("seed"), "status": r.get("status"), "error": r.get("error"),
                "false_alarms": len(s.get("false_alarms", []) or []),
                "sim_time_s": s.get("sim_time_s"), "wall_time_s": r.get("wall_time_s")}
        for k in grid_keys:
            v = r.get("values", {}).get(k)
            base[k] = v if not isinstance(v, (dict, list)) else json.dumps(v, sort_keys=True)
        events = s.get("events") or [{}]
        for ev in events:
            row = dict(base)
            for k in ("surface", "at_s", "failure_rate", "detected_grade",
                      "detected_failure_rate", "detection_time_s", "outcome"):
                row[k] = ev.get(k)
            rows.append(row)
    return rows


def write_summary_csv(sweep_or_keys, records: list[dict[str, Any]], path: Path) -> None:
    import csv
    import io

    keys = sweep_or_keys.grid_keys if isinstance(sweep_or_keys, Sweep) else list(sweep_or_keys)
    rows = summary_rows(records, keys)
    cols = SUMMARY_COLUMNS[:4] + keys + SUMMARY_COLUMNS[4:]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in cols})
    atomic_write_text(path, buf.getvalue())
