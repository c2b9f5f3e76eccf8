"""A run's and a sweep's files: atomic writes, the one JSON-safe conversion, the time history
as CSV (pandas) or Parquet (pyarrow), and reading them back.

Each file is written to a temporary name in the same folder and renamed into place, so a run
killed mid-write never leaves a half file under the final name. CSV floats are written in
their shortest exact form (``repr``), so reading a CSV back gives the very same numbers.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any


from ucav_jsb.jsonsafe import jsonable

if TYPE_CHECKING:  # the sweep's parent and Dask tasks import this module without pandas work
    import pandas as pd

TIMESERIES_FORMATS = ("csv", "parquet")
PARQUET_METADATA_KEY = b"ucav_jsb"
# mkstemp creates its file 0600; the renamed file should get the permissions open() would give.
_UMASK = os.umask(0o022)
os.umask(_UMASK)


class OutputError(Exception):
    pass


RUN_OUTPUTS = ("timeseries.csv", "timeseries.parquet", "summary.json", "*.png")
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


def atomic_write(path: Path, write: Callable[[Path], None]) -> None:
    """Call ``write(tmp_path)`` for a temporary file beside ``path``, then rename it into place
    (removing the temporary file if anything fails)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    os.close(fd)
    try:
        write(Path(tmp))
        os.chmod(tmp, 0o666 & ~_UMASK)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="") as fh:
            fh.write(text)

    atomic_write(path, write)


def write_json(path: Path, data: Any) -> None:
    atomic_write_text(path, json.dumps(jsonable(data), indent=2) + "\n")


def write_timeseries(frame: pd.DataFrame, path: Path, metadata: Mapping[str, Any] | None = None
                     ) -> None:
    """The time history (indexed by ``time_s``) as CSV or Parquet, by the path's suffix. NaN is
    an empty CSV cell. Parquet carries ``metadata`` (JSON) in its schema under b"ucav_jsb"."""
    path = Path(path)
    if path.suffix == ".csv":
        atomic_write(path, lambda tmp: frame.to_csv(tmp, na_rep="", lineterminator="\n"))
    elif path.suffix == ".parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.Table.from_pandas(frame, preserve_index=True)
        meta = dict(table.schema.metadata or {})
        meta[PARQUET_METADATA_KEY] = json.dumps(jsonable(dict(metadata or {}))).encode()
        table = table.replace_schema_metadata(meta)
        atomic_write(path, lambda tmp: pq.write_table(table, tmp))
    else:
        raise ValueError(f"unknown time-history format {path.suffix!r} "
                         f"(one of: {', '.join(TIMESERIES_FORMATS)})")


def read_timeseries(path: Path) -> pd.DataFrame:
    """A time history written by ``write_timeseries``: float64 columns indexed by time_s."""
    import pandas as pd

    path = Path(path)
    if path.suffix == ".csv":
        # pandas 3 parses floats exactly by default (and deprecates the option); pandas 2's
        # default parser can be off by an ulp, so ask it for Python's exact conversion there
        exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {
            "float_precision": "round_trip"}
        frame = pd.read_csv(path, index_col="time_s", **exact)
        return frame.astype("float64")
    if path.suffix == ".parquet":
        return pd.read_parquet(path)
    raise ValueError(f"unknown time-history format {path.suffix!r}")


def parquet_metadata(path: Path) -> dict[str, Any]:
    """The ucav_jsb metadata of a Parquet time history (scenario hash, seed, version)."""
    import pyarrow.parquet as pq

    meta = pq.read_schema(path).metadata or {}
    return json.loads(meta.get(PARQUET_METADATA_KEY, b"{}"))
