"""Writing a run's files: timeseries.csv and summary.json, atomically.

Each file is written to a temporary name in the same folder and renamed into place, so a run
killed mid-write never leaves a half file under the final name.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # the sweep's parent and Dask tasks import this module without the physics
    from ucav_jsb.sim.lockstep import RunResult

CSV_FLOAT_FORMAT = "%.7g"
# mkstemp creates its file 0600; the renamed file should get the permissions open() would give.
_UMASK = os.umask(0o022)
os.umask(_UMASK)


class OutputError(Exception):
    pass


RUN_OUTPUTS = ("timeseries.csv", "summary.json", "*.png")
SWEEP_OUTPUTS = ("cases", "cases_stale", "report", "summary.csv", "summary.parquet",
                 "sweep.json")


def prepare_dir(out_dir: Path, overwrite: bool, ours: tuple[str, ...] = RUN_OUTPUTS) -> Path:
    """Create `out_dir`; refuse a non-empty one unless `overwrite`, which removes the files
    this tool writes there (`ours`, glob patterns) so no stale output survives, and leaves
    anything else alone."""
    import shutil

    out_dir = Path(out_dir)
    if out_dir.exists() and not out_dir.is_dir():
        raise OutputError(f"{out_dir} exists and is not a folder")
    if out_dir.is_dir() and any(out_dir.iterdir()):
        if not overwrite:
            raise OutputError(f"{out_dir} is not empty (use --overwrite to replace its "
                              "contents)")
        for pattern in ours:
            for p in out_dir.glob(pattern):
                if p.is_dir():
                    shutil.rmtree(p)
                else:
                    p.unlink()
    out_dir.mkdir(parents=True, exist_ok=True)
    return out_dir


def atomic_write_text(path: Path, text: str) -> None:
    atomic_write_bytes(path, text.encode("utf-8"))


def atomic_write_bytes(path: Path, data: bytes) -> None:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def csv_text(columns: list[str], data: np.ndarray) -> str:
    """CSV with a header; NaN as empty; fixed float format so equal runs give equal bytes."""
    import io

    buf = io.StringIO()
    buf.write(",".join(columns) + "\n")
    if len(data):
        np.savetxt(buf, data, delimiter=",", fmt=CSV_FLOAT_FORMAT)
    return buf.getvalue().replace("nan", "")


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def write_run(result: "RunResult", out_dir: Path, wall_time_extra: dict | None = None
              ) -> dict[str, Path]:
    out_dir = Path(out_dir)
    paths = {"timeseries": out_dir / "timeseries.csv", "summary": out_dir / "summary.json"}
    atomic_write_text(paths["timeseries"], csv_text(result.columns, result.data))
    summary = result.summary()
    if wall_time_extra:
        summary.update(wall_time_extra)
    atomic_write_text(paths["summary"], json.dumps(_jsonable(summary), indent=2) + "\n")
    return paths
