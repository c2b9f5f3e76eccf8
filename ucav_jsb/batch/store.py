"""The case store: one JSON record per finished case in DIR/cases (written atomically, so
`resume` loses and duplicates nothing), the sweep manifest, and the summary table beside them
(summary.csv and summary.parquet, the same frame)."""

from __future__ import annotations

import io
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ucav_jsb.config.sweep import Case
from ucav_jsb.results.files import atomic_write, atomic_write_text
from ucav_jsb.results.sweep_summary import read_summary_csv, summary_csv_text

if TYPE_CHECKING:
    import pandas as pd

MANIFEST = "sweep.json"
SUMMARY_CSV = "summary.csv"
SUMMARY_PARQUET = "summary.parquet"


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


def load_manifest(out_dir: Path) -> dict[str, Any]:
    """DIR/sweep.json, or {} for a folder without one (its records alone still make a
    report)."""
    p = Path(out_dir) / MANIFEST
    return json.loads(p.read_text()) if p.exists() else {}


def write_summary(out_dir: Path, records: list[dict[str, Any]], grid_keys: list[str]
                  ) -> "pd.DataFrame":
    """Write DIR/summary.csv and DIR/summary.parquet from the records; returns the frame."""
    out_dir = Path(out_dir)
    text = summary_csv_text(records, grid_keys)
    atomic_write_text(out_dir / SUMMARY_CSV, text)
    frame = read_summary_csv(io.StringIO(text))
    atomic_write(out_dir / SUMMARY_PARQUET,
                 lambda tmp: frame.to_parquet(tmp, engine="pyarrow", index=False))
    return frame


def sweep_records(out_dir: Path, manifest: dict[str, Any] | None = None
                  ) -> list[dict[str, Any]]:
    """The records of the sweep in DIR's manifest (all of DIR/cases without one): a record
    left in cases/ by another sweep run into the same folder is not one of its results."""
    manifest = load_manifest(out_dir) if manifest is None else manifest
    records = load_records(out_dir)
    if "cases" not in manifest:
        return records
    planned = {(c["index"], c["case_id"]) for c in manifest["cases"]}
    return [r for r in records if (r["index"], r["case_id"]) in planned]


def manifest_value_keys(manifest: dict[str, Any]) -> list[str]:
    """The keys a sweep's cases set (summary.csv's value columns): swept, then drawn. A
    folder written before draws existed has only grid_keys."""
    return list(manifest.get("value_keys", manifest.get("grid_keys", [])))
