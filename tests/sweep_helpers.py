"""Shared pieces for the sweep tests: small sweep files, record comparison, and test-only
per-case runners.

The runners are imported by dotted path ("sweep_helpers:crashing_runner") inside the sweep's
worker processes (local pool or Dask), so the tests directory must be on PYTHONPATH in the
environment those processes inherit: see ``helpers_on_path``.
"""

from __future__ import annotations

import copy
import csv
import io
import os
import signal
from pathlib import Path
from typing import Any

import yaml

TESTS_DIR = Path(__file__).resolve().parent

# A short flight: damage at 1.5 s, 3 s flown (the paper's detector needs >= 0.8 s after it;
# the robust method, the default, calibrates over the first second).
BASE: dict[str, Any] = {
    "aircraft": "ucav",
    "duration_s": 3.0,
    "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0, "heading_deg": 0.0},
    "commands": {"pitch_deg": 2.0},
    "damage": [{"at_s": 1.5, "surface": "elevator_left", "failure_rate": 0.5}],
    "sensors": {"seed": 0},
    "turbulence": "none",
}

# Inside the scenario's ranges but not trimmable in level flight (see test_cli_run.NO_TRIM):
# the case fails at setup with a trim failure, quickly.
NO_TRIM_INITIAL = {"altitude_m": 12000.0, "airspeed_mps": 60.0, "heading_deg": 0.0}

# The grid value of damage[0].failure_rate that makes the test runners misbehave.
CRASH_RATE = 0.3  # the worker process is SIGKILLed
RAISE_RATE = 0.4  # the runner raises RuntimeError(RAISE_MESSAGE)
RAISE_MESSAGE = "deliberate failure from the test runner"


def sweep_dict(grid: dict[str, list[Any]], runs: int = 1, seed: int = 11,
               name: str = "t", base: dict[str, Any] | str | None = None,
               **base_changes: Any) -> dict[str, Any]:
    b: Any = copy.deepcopy(BASE) if base is None else base
    if isinstance(b, dict):
        b.update(copy.deepcopy(base_changes))
    return {"name": name, "base": b, "grid": grid,
            "monte_carlo": {"runs": runs, "seed": seed}}


def write_sweep(path: Path, data: dict[str, Any] | str) -> Path:
    path = Path(path)
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


def comparable(rec: dict[str, Any]) -> dict[str, Any]:
    """A case record without what legitimately differs between runs (wall time)."""
    r = copy.deepcopy(rec)
    r.pop("wall_time_s", None)
    if isinstance(r.get("summary"), dict):
        r["summary"].pop("wall_time_s", None)
        r["summary"].pop("realtime_factor", None)
    return r


def csv_without(text: str, column: str = "wall_time_s") -> list[dict[str, str]]:
    rows = list(csv.DictReader(io.StringIO(text)))
    for row in rows:
        row.pop(column, None)
    return rows


def helpers_on_path(monkeypatch) -> None:
    """Make `sweep_helpers` importable by the worker processes the sweep starts."""
    old = os.environ.get("PYTHONPATH")
    monkeypatch.setenv("PYTHONPATH", str(TESTS_DIR) + (os.pathsep + old if old else ""))


def _rate(case: dict[str, Any]) -> float | None:
    return case["values"].get("damage[0].failure_rate")


def crashing_runner(case: dict[str, Any]) -> dict[str, Any]:
    """run_case, except that the case marked CRASH_RATE kills its own process (SIGKILL, as
    the kernel's OOM killer would) and the one marked RAISE_RATE raises."""
    from ucav_jsb.batch.runner import run_case

    rate = _rate(case)
    if rate == CRASH_RATE:
        os.kill(os.getpid(), signal.SIGKILL)
    if rate == RAISE_RATE:
        raise RuntimeError(RAISE_MESSAGE)
    return run_case(case)
