"""The Dask executor: each case runs on a Dask distributed worker, inside that worker's own
contained subprocess (a case that kills its process does not take the Dask worker with it)."""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from .pool import DEFAULT_RUNNER, _failed_record, _Worker

def _run_dask(cases: list[dict[str, Any]], scheduler: str, runner: str,
              on_result: Callable[[dict[str, Any]], None]) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - depends on the optional extra
        raise RuntimeError("Dask distributed is not installed: pip install 'ucav-jsb[cluster]'"
                           ) from exc
    with Client(scheduler, timeout="30s") as client:
        futs = {client.submit(run_case_contained, c, runner,
                              key=f"ucav-case-{c['case_id']}-{c['index']}",
                              pure=False, retries=0): c for c in cases}
        for fut in as_completed(futs):
            c = futs[fut]
            try:
                rec = fut.result()
            except Exception as exc:  # the dask worker itself was lost
                rec = _failed_record(c, f"{type(exc).__name__}: {exc}", None)
            on_result(rec)


_CONTAINED: dict[str, _Worker] = {}
_CONTAINED_LOCK = threading.Lock()


def run_case_contained(case: dict[str, Any], runner: str = DEFAULT_RUNNER) -> dict[str, Any]:
    """Run a case in this process's own worker subprocess (started once, reused): a case
    that kills its process takes only that subprocess with it, and is recorded failed with
    the same words as in the local pool. Used as the Dask task."""
    with _CONTAINED_LOCK:
        w = _CONTAINED.get(runner)
        if w is None or w.proc.poll() is not None:
            w = _CONTAINED[runner] = _Worker(runner)
        t0 = time.perf_counter()
        rec = w.run(case)
        if rec is None:
            rec = _failed_record(case, w.died(), time.perf_counter() - t0)
            _CONTAINED.pop(runner, None)
        return rec


