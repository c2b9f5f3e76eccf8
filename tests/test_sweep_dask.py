"""The Dask executor against a REAL local cluster (two worker processes on loopback): the
same records as the local pool; a case that raises is recorded failed, not lost; and a case
that kills its process fails only itself, not the other cases of its chunk."""

from __future__ import annotations

from pathlib import Path

import pytest
from sweep_helpers import (
    CRASH_RATE,
    RAISE_MESSAGE,
    RAISE_RATE,
    TESTS_DIR,
    comparable,
    csv_without,
    sweep_dict,
)

from ucav_jsb.batch import cluster as dask_executor
from ucav_jsb.batch.runner import run_sweep
from ucav_jsb.batch.store import load_records
from ucav_jsb.config.sweep import sweep_from_dict

distributed = pytest.importorskip("distributed")

GRID = {"damage[0].surface": ["elevator_left", "aileron_left"],
        "damage[0].failure_rate": [0.3, 0.6]}


@pytest.fixture(scope="module")
def cluster():
    # The dask workers unpickle the test runner by reference (sweep_helpers.crashing_runner),
    # so the tests folder must be on their path: they inherit this environment at start-up.
    with pytest.MonkeyPatch.context() as mp:
        import os

        old = os.environ.get("PYTHONPATH")
        mp.setenv("PYTHONPATH", str(TESTS_DIR) + (os.pathsep + old if old else ""))
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                      host="127.0.0.1", dashboard_address=None,
                                      silence_logs=40) as c:
            yield c


def test_dask_gives_the_same_records_as_the_local_pool(cluster, tmp_path: Path) -> None:
    sw = sweep_from_dict(sweep_dict(GRID, seed=77), tmp_path)
    d_out, p_out = tmp_path / "dask", tmp_path / "pool"
    rd = run_sweep(sw, d_out, scheduler=cluster.scheduler_address)
    rp = run_sweep(sw, p_out, workers=2)
    assert (rd.total, rd.ran, rd.failed) == (rp.total, rp.ran, rp.failed) == (4, 4, 0)
    dask_recs, pool_recs = load_records(d_out), load_records(p_out)
    assert [r["index"] for r in dask_recs] == [0, 1, 2, 3]
    assert [comparable(r) for r in dask_recs] == [comparable(r) for r in pool_recs]
    assert all(r["status"] == "ok" for r in dask_recs)
    assert csv_without((d_out / "summary.csv").read_text()) == csv_without(
        (p_out / "summary.csv").read_text())
    info = cluster.scheduler_info
    assert len((info() if callable(info) else info)["workers"]) == 2


def test_chunks_cover_the_cases_and_end_in_single_cases() -> None:
    for n, slots in [(40, 2), (7, 2), (3, 4), (1, 1), (1000, 16)]:
        sizes = dask_executor.chunk_sizes(n, slots)
        assert sum(sizes) == n and min(sizes) >= 1
        assert max(sizes) <= dask_executor.MAX_CHUNK
        assert sizes == sorted(sizes, reverse=True) and sizes[-1] == 1
    assert len(dask_executor.chunk_sizes(40, 2)) < 20  # several cases to a task


@pytest.mark.parametrize("chunking", ["default", "one chunk"])
def test_a_case_that_raises_or_crashes_on_dask_fails_only_itself(cluster, tmp_path: Path,
                                                                 monkeypatch,
                                                                 chunking: str) -> None:
    rates = [0.5, CRASH_RATE, RAISE_RATE, 0.6]
    if chunking == "one chunk":  # all four cases in one task, the crash in the middle of it
        monkeypatch.setattr(dask_executor, "chunk_sizes", lambda n, slots: [n])
    sw = sweep_from_dict(sweep_dict({"damage[0].failure_rate": rates}, seed=5,
                                    duration_s=2.0), tmp_path)
    out = tmp_path / "out"
    res = run_sweep(sw, out, scheduler=cluster.scheduler_address,
                    runner="sweep_helpers:crashing_runner")
    assert (res.total, res.ran, res.failed) == (4, 4, 2)
    recs = {r["values"]["damage[0].failure_rate"]: r for r in load_records(out)}
    assert sorted(recs) == sorted(rates)
    crash = recs[CRASH_RATE]
    assert crash["status"] == "failed" and crash["summary"] is None
    assert "worker process died" in crash["error"] and "signal 9" in crash["error"], crash
    bad = recs[RAISE_RATE]
    assert bad["status"] == "failed" and bad["summary"] is None
    assert bad["error"] == f"RuntimeError: {RAISE_MESSAGE}"
    for rate in (0.5, 0.6):  # before and after the crash, in the same task or not
        assert recs[rate]["status"] == "ok", recs[rate]
    # the record files of the failed cases exist like any other
    assert len(list((out / "cases").glob("*.json"))) == 4
