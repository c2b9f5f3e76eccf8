"""The local executor: a pool of long-lived worker subprocesses (`ucav_jsb.batch.worker`),
one JSON line per case each way. A worker that dies takes only its current case with it and
is replaced; a runner's exception fails only its case."""

from __future__ import annotations

import json
import os
import queue
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from typing import Any

DEFAULT_RUNNER = "ucav_jsb.batch.runner:run_case"

def _import_runner(path: str) -> Callable[[dict[str, Any]], dict[str, Any]]:
    import importlib

    mod, _, fn = path.partition(":")
    return getattr(importlib.import_module(mod), fn)


class _Worker:
    """A long-lived worker subprocess speaking one JSON line per case each way."""

    def __init__(self, runner: str):
        self.runner = runner
        env = dict(os.environ)
        # fixed, not inherited: a Dask worker runs with a random one, and a case must not
        # depend on which executor ran it
        env["PYTHONHASHSEED"] = "0"
        # One BLAS/OpenMP thread per worker: an idle OpenBLAS helper thread busy-waits after
        # each case's setup and steals the other worker's core (Dask sets the same).
        for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
            env.setdefault(k, "1")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "ucav_jsb.batch.worker", runner], stdin=subprocess.PIPE,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, bufsize=1, env=env)
        self._stderr: list[str] = []
        threading.Thread(target=self._drain, daemon=True).start()

    def _drain(self) -> None:
        for line in self.proc.stderr:
            self._stderr.append(line)
            del self._stderr[:-20]

    def run(self, case: dict[str, Any]) -> dict[str, Any] | None:
        try:
            self.proc.stdin.write(json.dumps(case) + "\n")
            self.proc.stdin.flush()
            line = self.proc.stdout.readline()
        except (BrokenPipeError, OSError):
            line = ""
        if not line:
            return None
        return json.loads(line)

    def died(self) -> str:
        try:
            code = self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            code = self.proc.wait()
        tail = "".join(self._stderr[-5:]).strip()
        how = f"signal {-code}" if code < 0 else f"exit code {code}"
        return f"worker process died ({how})" + (f": {tail[-300:]}" if tail else "")

    def close(self) -> None:
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=10)
        except Exception:
            self.proc.kill()


def _run_local(cases: list[dict[str, Any]], workers: int, runner: str,
               on_result: Callable[[dict[str, Any]], None],
               stop: threading.Event) -> None:
    if not cases:
        return
    workers = min(workers, len(cases))
    todo: queue.Queue = queue.Queue()
    for c in cases:
        todo.put(c)
    results: queue.Queue = queue.Queue()

    def slot() -> None:
        w = _Worker(runner)
        try:
            while not stop.is_set():
                try:
                    c = todo.get_nowait()
                except queue.Empty:
                    return
                t0 = time.perf_counter()
                rec = w.run(c)
                if rec is None:
                    rec = _failed_record(c, w.died(), time.perf_counter() - t0)
                    w = _Worker(runner)
                results.put(rec)
        finally:
            w.close()

    threads = [threading.Thread(target=slot, daemon=True) for _ in range(max(1, workers))]
    for t in threads:
        t.start()
    done = 0
    while done < len(cases):
        try:
            rec = results.get(timeout=0.2)
        except queue.Empty:
            if not any(t.is_alive() for t in threads) and results.empty():
                break
            continue
        on_result(rec)
        done += 1
    for t in threads:
        t.join(timeout=30)


def _failed_record(c: dict[str, Any], error: str, wall: float | None) -> dict[str, Any]:
    return {"case_id": c["case_id"], "index": c["index"], "values": c["values"],
            "run": c["run"], "seed": c["seed"], "status": "failed", "error": error,
            "summary": None, "wall_time_s": wall}


