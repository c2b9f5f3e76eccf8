"""A run's result: the labelled time history, the summary with its scored events, and the
views a user wants of them (DataFrames, figures, files).

Built by ``ucav_jsb.simulate`` or read back by ``ucav_jsb.load_run``; the same object either
way, so a saved run can be looked at exactly like a fresh one.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from .files import (OutputError, TIMESERIES_FORMATS, prepare_dir, read_timeseries,
                    write_json, write_timeseries)
from .recovery import RECOVERY_KEYS

if TYPE_CHECKING:
    from matplotlib.figure import Figure

# Columns of the events and false-alarm frames, also when there are none; an event's
# ``recovery`` block is spread into its own columns.
EVENT_COLUMNS = ("surface", "at_s", "failure_rate", "expected_grade", "detected_grade",
                 "detected_failure_rate", "detection_time_s", "outcome",
                 "reallocation_time_s", "calibration_suspect", *RECOVERY_KEYS)
FALSE_ALARM_COLUMNS = ("surface", "time_s", "grade", "failure_est")


def _frame(records: list[dict[str, Any]], columns: tuple[str, ...]) -> pd.DataFrame:
    frame = pd.DataFrame.from_records(records) if records else pd.DataFrame()
    for c in columns:
        if c not in frame.columns:
            frame[c] = pd.Series(dtype="object")
    rest = [c for c in frame.columns if c not in columns]
    return frame[list(columns) + rest]


@dataclass
class RunResult:
    """One flight: ``timeseries`` (DataFrame indexed by ``time_s``, the columns of
    ``ucav_jsb.results.columns``) and ``summary`` (the summary.json dict)."""

    timeseries: pd.DataFrame
    summary: dict[str, Any]

    # -- the summary's parts ------------------------------------------------------------------

    @property
    def completed(self) -> bool:
        return bool(self.summary["completed"])

    @property
    def error(self) -> str | None:
        return self.summary.get("error")

    @property
    def scenario_name(self) -> str:
        return self.summary.get("scenario") or "scenario"

    @property
    def sim_time_s(self) -> float:
        return float(self.summary.get("sim_time_s") or 0.0)

    @property
    def wall_time_s(self) -> float | None:
        """The flight's wall-clock time [s]: setup, trim and the lockstep, not the kernels'
        compile before it (``compile_time_s``)."""
        return self.summary.get("wall_time_s")

    @property
    def compile_time_s(self) -> float:
        """What compiling the flight's numba kernels cost before it [s]: 0.0 when numba's
        cache had them (or the process had flown them already)."""
        return float(self.summary.get("compile_time_s") or 0.0)

    @property
    def realtime_factor(self) -> float | None:
        return self.summary.get("realtime_factor")

    @property
    def events(self) -> pd.DataFrame:
        """One row per damage event with its outcome and its recovery (the summary's
        ``events``, each ``recovery`` block's keys as columns)."""
        flat = [{**{k: v for k, v in e.items() if k != "recovery"}, **(e.get("recovery") or {})}
                for e in self.summary.get("events") or []]
        return _frame(flat, EVENT_COLUMNS)

    @property
    def calibration_suspect(self) -> list[str]:
        """The surfaces whose calibration the detector found suspect (the robust method's
        ``calibration_suspect``: their grades come from the design model or are withheld)."""
        return [e["surface"] for e in self.summary.get("calibration_suspect") or []]

    @property
    def false_alarms(self) -> pd.DataFrame:
        """One row per false alarm (the summary's ``false_alarms``)."""
        return _frame(self.summary.get("false_alarms") or [], FALSE_ALARM_COLUMNS)

    # -- signals --------------------------------------------------------------------------------

    @property
    def columns(self) -> list[str]:
        """Every recorded column, time_s first."""
        return [self.timeseries.index.name or "time_s", *self.timeseries.columns]

    @property
    def surfaces(self) -> list[str]:
        """The aircraft's surfaces, in its manifest's order, as the record's columns name
        them (every surface has a ``<s>_failure_true`` column)."""
        tail = "_failure_true"
        return [c[:-len(tail)] for c in self.timeseries.columns if c.endswith(tail)]

    def __getitem__(self, name: str) -> np.ndarray:
        """One signal as a numpy array (``"time_s"`` is the index)."""
        if name == "time_s":
            return self.timeseries.index.to_numpy()
        return self.timeseries[name].to_numpy()

    def to_pandas(self) -> pd.DataFrame:
        """The time history with time_s as a column (python-control's name for this)."""
        return self.timeseries.reset_index()

    # -- views ----------------------------------------------------------------------------------

    def plot(self, surface: str | None = None) -> list[Figure]:
        """Figures of the run: with no ``surface``, attitude tracking and one figure per
        damaged surface; with one, that surface's figure (in a list of one)."""
        from ucav_jsb.viz.run_figures import attitude_figure, damaged_surfaces, surface_figure

        if surface is not None:
            return [surface_figure(self, surface)]
        return [attitude_figure(self)] + [surface_figure(self, s)
                                          for s in damaged_surfaces(self)]

    def save(self, out_dir: str | Path, overwrite: bool = False, format: str = "csv",
             plots: bool = True) -> dict[str, Path]:
        """Write ``timeseries.<format>`` (csv or parquet), ``summary.json`` and, with
        ``plots``, the PNG figures into ``out_dir``; returns what was written. Refuses a
        non-empty folder unless ``overwrite`` (which removes this tool's files there first)."""
        if format not in TIMESERIES_FORMATS:
            raise OutputError(f"format must be one of {', '.join(TIMESERIES_FORMATS)} "
                              f"(got {format!r})")
        out_dir = prepare_dir(Path(out_dir), overwrite)
        paths: dict[str, Path] = {}
        if len(self.timeseries):
            p = out_dir / f"timeseries.{format}"
            write_timeseries(self.timeseries, p, metadata=self.provenance())
            paths["timeseries"] = p
        p = out_dir / "summary.json"
        write_json(p, self.summary)
        paths["summary"] = p
        if plots and len(self.timeseries):
            from ucav_jsb.viz.run_figures import write_run_plots

            for fp in write_run_plots(self, out_dir):
                paths[fp.stem] = fp
        return paths

    def provenance(self) -> dict[str, Any]:
        """What identifies the run: scenario name and hash, seed, package version."""
        return {k: self.summary.get(k) for k in ("scenario", "scenario_hash", "seed",
                                                 "ucav_jsb_version")}


def load_run(out_dir: str | Path) -> RunResult:
    """A run saved by ``RunResult.save`` (or ``ucav-jsb run``), read back.

    Parameters
    ----------
    out_dir : str or Path
        The run's folder: ``summary.json`` and one ``timeseries`` file.

    Returns
    -------
    RunResult
        The summary and the time history as they were saved.

    Raises
    ------
    FileNotFoundError
        No ``summary.json`` in the folder.
    OutputError
        The folder holds more than one time-history file.
    """
    out_dir = Path(out_dir)
    summary_path = out_dir / "summary.json"
    if not summary_path.is_file():
        raise FileNotFoundError(f"no summary.json in {out_dir}")
    summary = json.loads(summary_path.read_text())
    found = [out_dir / f"timeseries.{f}" for f in TIMESERIES_FORMATS
             if (out_dir / f"timeseries.{f}").is_file()]
    if len(found) > 1:
        raise OutputError(f"{out_dir} holds both {found[0].name} and {found[1].name}")
    timeseries = read_timeseries(found[0]) if found else pd.DataFrame(
        index=pd.Index([], name="time_s", dtype="float64"))
    return RunResult(timeseries=timeseries, summary=summary)
