"""A sweep's results as numbers: the summary table (one row per case x damage event) and the
headline figures, computed from the case records alone. No files and no drawing here: the
case store writes the table, the report draws from it.
"""

from __future__ import annotations

import io
import json
from typing import TYPE_CHECKING, Any

import numpy as np

if TYPE_CHECKING:  # pandas is imported on use: the sweep's worker processes never build tables
    import pandas as pd

OUTCOMES = ("detected", "wrong_grade", "missed", "unobservable")

SUMMARY_COLUMNS = ["index", "case_id", "run", "seed", "status", "error", "surface", "at_s",
                   "failure_rate", "detected_grade", "detected_failure_rate",
                   "detection_time_s", "outcome", "false_alarms", "sim_time_s",
                   "wall_time_s"]
EVENT_KEYS = ("surface", "at_s", "failure_rate", "detected_grade", "detected_failure_rate",
              "detection_time_s", "outcome")
# the grid keys go between the case's identity and its outcome
_GRID_AT = SUMMARY_COLUMNS.index("status")


def summary_columns(grid_keys: list[str]) -> list[str]:
    return SUMMARY_COLUMNS[:_GRID_AT] + list(grid_keys) + SUMMARY_COLUMNS[_GRID_AT:]


def summary_rows(records: list[dict[str, Any]], grid_keys: list[str]) -> list[dict[str, Any]]:
    """One row per case and damage event; a case without events (or that failed) gets one."""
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
        for ev in s.get("events") or [{}]:
            row = dict(base)
            for k in EVENT_KEYS:
                row[k] = ev.get(k)
            rows.append(row)
    return rows


def event_rows(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    return [r for r in summary_rows(records, []) if r.get("surface")]


def summary_csv_text(records: list[dict[str, Any]], grid_keys: list[str]) -> str:
    """summary.csv's text: empty cells for None, the same bytes for equal records."""
    import pandas as pd

    cols = summary_columns(grid_keys)
    frame = pd.DataFrame(summary_rows(records, grid_keys), columns=cols)
    return frame.to_csv(index=False, lineterminator="\n")


def read_summary_csv(source: Any) -> "pd.DataFrame":
    """summary.csv as a frame: only empty cells are missing (an error message "NA" stays
    text), and case ids stay text even when one is all digits."""
    import pandas as pd

    return pd.read_csv(source, keep_default_na=False, na_values=[""],
                       dtype={"case_id": str})


def summary_frame(records: list[dict[str, Any]], grid_keys: list[str]) -> "pd.DataFrame":
    """The summary table as summary.csv holds it: built by reading the CSV text back, so the
    frame in memory, summary.csv and summary.parquet have the same rows, columns and dtypes
    (a column of None is the float NaN column a reader of the CSV gets, not objects)."""
    return read_summary_csv(io.StringIO(summary_csv_text(records, grid_keys)))


def headline(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The numbers a reader wants first: outcomes, detection times, false alarms per hour."""
    ev = event_rows(records)
    failed = [r for r in records if r.get("status") != "ok"]
    det = [e for e in ev if e["outcome"] == "detected"]
    times = np.array([e["detection_time_s"] for e in det if e["detection_time_s"] is not None])
    flight_h = sum((r.get("summary") or {}).get("sim_time_s") or 0.0 for r in records) / 3600
    n_fa = sum(len((r.get("summary") or {}).get("false_alarms") or []) for r in records)
    counts = {o: sum(e["outcome"] == o for e in ev) for o in OUTCOMES}
    observable = len(ev) - counts["unobservable"]
    return {
        "cases": len(records), "failed_cases": len(failed), "events": len(ev),
        "outcomes": counts,
        "detected_pct": 100.0 * len(det) / len(ev) if ev else float("nan"),
        "detected_observable_pct": (100.0 * len(det) / observable if observable > 0
                                    else float("nan")),
        "median_detection_s": float(np.median(times)) if len(times) else float("nan"),
        "p95_detection_s": float(np.percentile(times, 95)) if len(times) else float("nan"),
        "max_detection_s": float(times.max()) if len(times) else float("nan"),
        "false_alarms": n_fa, "flight_hours": flight_h,
        "false_alarms_per_hour": n_fa / flight_h if flight_h > 0 else float("nan"),
    }
