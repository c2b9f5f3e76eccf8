"""The Dask executor: cases run on Dask distributed workers, several to a task, each inside
that worker's own contained subprocess (a case that kills its process does not take the Dask
worker, or the other cases of its task, with it).

Why several to a task: a Dask task costs a scheduler round trip and a few ms of CPU in the
scheduler, the worker and the client, while a short case is ~0.15 s; one case per task spent
that on every case, on the cores the cases need. Chunks shrink towards the end of the sweep
(guided self-scheduling), so no worker sits idle while another finishes a long chunk."""

from __future__ import annotations

import threading
import time
import uuid
from collections.abc import Callable
from typing import Any

from .pool import DEFAULT_RUNNER, _failed_record, _Worker

# A chunk is at most this many cases: a chunk's records are written when it returns, so this
# bounds what a killed sweep loses and how long the progress bar stands still.
MAX_CHUNK = 8


def chunk_sizes(n_cases: int, slots: int, max_chunk: int = MAX_CHUNK) -> list[int]:
    """Guided self-scheduling: each chunk is the remaining cases over twice the slots
    (at most `max_chunk`, at least one case), so chunks shrink to single cases at the end."""
    sizes = []
    left = n_cases
    while left > 0:
        size = min(max_chunk, max(1, left // (2 * max(1, slots))))
        sizes.append(size)
        left -= size
    return sizes


def _run_dask(cases: list[dict[str, Any]], scheduler: str, runner: str,
              on_result: Callable[[dict[str, Any]], None]) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError as exc:  # pragma: no cover - depends on the optional extra
        raise RuntimeError("Dask distributed is not installed: pip install 'ucav-jsb[cluster]'"
                           ) from exc
    if not cases:
        return
    token = uuid.uuid4().hex[:8]
    with Client(scheduler, timeout="30s") as client:
        slots = sum(client.nthreads().values())
        try:
            client.run(start_contained, runner)
        except Exception:  # only a head start: a worker without it starts its own on a task
            pass

        def submit(chunk: list[dict[str, Any]]) -> Any:
            first = chunk[0]
            return client.submit(run_cases_contained, chunk, runner,
                                 key=f"ucav-cases-{first['index']}-{len(chunk)}-{token}",
                                 pure=False, retries=0)

        futs, start = {}, 0
        for size in chunk_sizes(len(cases), slots):
            chunk = cases[start:start + size]
            start += size
            futs[submit(chunk)] = chunk
        pending = as_completed(futs)
        for fut in pending:
            chunk = futs.pop(fut)
            try:
                recs = fut.result()
            except Exception as exc:  # the dask worker itself was lost, with the whole chunk
                if len(chunk) > 1:
                    # one of them may be what killed it: give each case a task of its own, so
                    # the others are not recorded failed with it
                    for c in chunk:
                        f = submit([c])
                        futs[f] = [c]
                        pending.add(f)
                    continue
                recs = [_failed_record(chunk[0], f"{type(exc).__name__}: {exc}", None)]
            for rec in recs:
                on_result(rec)


# Idle contained subprocesses of this Dask worker process, per runner: a worker with several
# threads runs that many cases at once, each in a subprocess of its own.
_IDLE: dict[str, list[_Worker]] = {}
_IDLE_LOCK = threading.Lock()


def _checkout(runner: str) -> _Worker:
    with _IDLE_LOCK:
        idle = _IDLE.setdefault(runner, [])
        while idle:
            w = idle.pop()
            if w.proc.poll() is None:
                return w
    return _Worker(runner)


def _checkin(w: _Worker) -> None:
    with _IDLE_LOCK:
        _IDLE.setdefault(w.runner, []).append(w)


def start_contained(runner: str = DEFAULT_RUNNER, dask_worker: Any = None) -> int:
    """Start this Dask worker's contained subprocesses, one per thread, before its first
    task (run on every worker by `client.run`): they start and import while the tasks are
    being sent instead of inside the first case of each. Returns how many are idle."""
    want = dask_worker.state.nthreads if dask_worker is not None else 1
    with _IDLE_LOCK:
        idle = _IDLE.setdefault(runner, [])
        idle[:] = [w for w in idle if w.proc.poll() is None]
        idle.extend(_Worker(runner) for _ in range(want - len(idle)))
        return len(idle)


def run_cases_contained(cases: list[dict[str, Any]], runner: str = DEFAULT_RUNNER
                        ) -> list[dict[str, Any]]:
    """The Dask task: run each case in turn in a contained subprocess of this process."""
    return [run_case_contained(c, runner) for c in cases]


def run_case_contained(case: dict[str, Any], runner: str = DEFAULT_RUNNER) -> dict[str, Any]:
    """Run a case in a worker subprocess of this process (started once, reused): a case
    that kills its process takes only that subprocess with it, and is recorded failed with
    the same words as in the local pool; the next case gets a new subprocess."""
    w = _checkout(runner)
    t0 = time.perf_counter()
    rec = w.run(case)
    if rec is None:
        return _failed_record(case, w.died(), time.perf_counter() - t0)
    _checkin(w)
    return rec
