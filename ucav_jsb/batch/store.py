"""The case store: one JSON record per finished case in DIR/cases (written atomically, so
`resume` loses and duplicates nothing), the sweep manifest, and the summary table beside them
(summary.csv and summary.parquet, the same frame)."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ucav_jsb.config.sweep import Case
from ucav_jsb.results.files import atomic_write_bytes, atomic_write_text
from ucav_jsb.results.sweep_summary import (
    headline,
    read_summary_csv,
    summary_csv_text,
    summary_frame,
)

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
    buf = io.BytesIO()
    frame.to_parquet(buf, engine="pyarrow", index=False)
    atomic_write_bytes(out_dir / SUMMARY_PARQUET, buf.getvalue())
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


@dataclass
class SweepResult:
    """What a sweep gave: counts, every case's record (in case order) and the folder.

    `total` is the cases the sweep has, `skipped` those already finished when it started
    (resume), `ran` those run now, `failed` the records whose status is not ok."""

    total: int
    skipped: int
    ran: int
    failed: int
    records: list[dict[str, Any]] = field(default_factory=list)
    out_dir: Path | None = None
    grid_keys: list[str] = field(default_factory=list)

    @property
    def summary(self) -> "pd.DataFrame":
        """The summary table: the rows and columns of summary.csv, as pandas reads it."""
        return summary_frame(self.records, self.grid_keys)

    @property
    def headline(self) -> dict[str, Any]:
        """The report's headline numbers (report/headline.json, NaN where it has null)."""
        return headline(self.records)


def load_sweep_result(out_dir: Path) -> SweepResult:
    """A finished (or interrupted) sweep's result from its folder: the manifest and the
    records in cases/. Every record counts as run (`skipped` is 0); `total - ran` cases
    have no record yet."""
    out_dir = Path(out_dir)
    manifest = load_manifest(out_dir)
    records = sweep_records(out_dir, manifest)
    if not manifest and not records:
        raise FileNotFoundError(f"no sweep in {out_dir}: neither {MANIFEST} nor case results "
                                "in cases/")
    total = len(manifest["cases"]) if "cases" in manifest else len(records)
    return SweepResult(total=total, skipped=0, ran=len(records),
                       failed=sum(r.get("status") != "ok" for r in records), records=records,
                       out_dir=out_dir, grid_keys=list(manifest.get("grid_keys", [])))
