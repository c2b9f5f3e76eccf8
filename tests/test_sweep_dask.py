"""The Dask executor against a REAL local cluster (two worker processes on loopback): the
same records as the local pool, and a case that raises is recorded failed, not lost."""

from __future__ import annotations

from pathlib import Path

import pytest
from sweep_helpers import RAISE_MESSAGE, RAISE_RATE, TESTS_DIR, comparable, csv_without, sweep_dict

from ucav_jsb.batch.runner import run_sweep
from ucav_jsb.batch.store import load_records
from ucav_jsb.config.sweep import sweep_from_dict

distributed = pytest.importorskip("distributed")

GRID = {"damage[0].surface": ["elevator_left", "aileron_left"],
        "damage[0].failure_rate": [0.3, 0.6]}


@pytest.fixture(scope="module")
def cluster():
    # The dask workers unpickle the test runner by reference (sweep_helpers.raising_runner),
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


def test_a_case_that_raises_on_dask_is_recorded_failed(cluster, tmp_path: Path) -> None:
    rates = [0.5, RAISE_RATE, 0.6]
    sw = sweep_from_dict(sweep_dict({"damage[0].failure_rate": rates}, seed=5,
                                    duration_s=2.0), tmp_path)
    out = tmp_path / "out"
    res = run_sweep(sw, out, scheduler=cluster.scheduler_address,
                    runner="sweep_helpers:raising_runner")
    assert (res.total, res.ran, res.failed) == (3, 3, 1)
    recs = {r["values"]["damage[0].failure_rate"]: r for r in load_records(out)}
    assert sorted(recs) == sorted(rates)
    bad = recs[RAISE_RATE]
    assert bad["status"] == "failed" and bad["summary"] is None
    assert bad["error"] == f"RuntimeError: {RAISE_MESSAGE}"
    assert recs[0.5]["status"] == recs[0.6]["status"] == "ok"
    # the record file of the failed case exists like any other
    assert len(list((out / "cases").glob("*.json"))) == 3
