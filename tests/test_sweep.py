"""Batch sweeps (`ucav_jsb.config.sweep`, `ucav_jsb.batch`, `ucav-jsb sweep`): the cases a sweep
file makes, their ids
and seeds; validation like `run` (every problem named, exit 2, nothing started); results that
do not depend on the worker count; failing and crashing cases recorded while the others finish;
kill-and-resume that loses and duplicates nothing; atomic case files.

Flights are 3-4 s and sweeps 2-6 cases: the machine running these has two cores.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from click.testing import CliRunner, Result
from sweep_helpers import (
    BASE,
    CRASH_RATE,
    NO_TRIM_INITIAL,
    RAISE_MESSAGE,
    RAISE_RATE,
    comparable,
    csv_without,
    helpers_on_path,
    sweep_dict,
    write_sweep,
)

from ucav_jsb.cli import main
from ucav_jsb.batch.runner import load_sweep_result, run_sweep
from ucav_jsb.batch.store import load_records
from ucav_jsb.jsonsafe import jsonable
from ucav_jsb.viz.sweep_report import build_report
from ucav_jsb.config.sweep import case_id, case_seed, load_sweep, sweep_from_dict

CASE_FILE = re.compile(r"^\d{5}-[0-9a-f]{16}\.json$")
CLI = [sys.executable, "-m", "ucav_jsb.cli"]


def invoke(*args: str) -> Result:
    result = CliRunner().invoke(main, list(args))
    assert "Traceback" not in result.stdout and "Traceback" not in result.stderr
    assert result.exception is None or isinstance(result.exception, SystemExit), result.exception
    return result


def assert_case_files_whole(out: Path, n: int | None = None) -> list[Path]:
    """Every file in cases/ is a finished record: the case-file name, parses, no temp files."""
    files = sorted((out / "cases").iterdir())
    names = [p.name for p in files]
    assert all(CASE_FILE.match(nm) for nm in names), names  # no '.NAME.xxxx' temp files
    for p in files:
        rec = json.loads(p.read_text())
        assert p.name == f"{rec['index']:05d}-{rec['case_id']}.json"
        assert rec["status"] in ("ok", "failed")
    if n is not None:
        assert len(files) == n, names
    leftovers = [p.name for p in out.rglob(".*") if p.is_file()]
    assert not leftovers, leftovers
    return files


# --------------------------------------------------------------------------------------------
# Cases: product, ids, seeds
# --------------------------------------------------------------------------------------------

GRID = {  # file order deliberately not alphabetical
    "damage[0].surface": ["rudder", "elevator_left"],
    "damage[0].failure_rate": [0.2, 0.5, 0.8],
}


def test_cases_are_the_grid_product_in_file_order_times_runs(tmp_path: Path) -> None:
    sw = load_sweep(write_sweep(tmp_path / "s.yaml", sweep_dict(GRID, runs=2, seed=5)))
    assert sw.grid_keys == ["damage[0].surface", "damage[0].failure_rate"]
    expected = [(s, f, run) for s in GRID["damage[0].surface"]
                for f in GRID["damage[0].failure_rate"] for run in range(2)]
    got = [(c.values["damage[0].surface"], c.values["damage[0].failure_rate"], c.run)
           for c in sw.cases()]
    assert got == expected
    assert [c.index for c in sw.cases()] == list(range(12))
    for c in sw.cases():  # the swept values are in the resolved scenario the case flies
        assert c.scenario["damage"][0]["surface"] == c.values["damage[0].surface"]
        assert c.scenario["damage"][0]["failure_rate"] == c.values["damage[0].failure_rate"]
        assert c.scenario["duration_s"] == BASE["duration_s"]
        assert c.scenario["sensors"]["seed"] == c.seed
    assert len({c.case_id for c in sw.cases()}) == 12


def test_seeds_come_from_seedsequence_of_root_and_index(tmp_path: Path) -> None:
    root = 2026
    sw = sweep_from_dict(sweep_dict(GRID, runs=2, seed=root), tmp_path)
    children = np.random.SeedSequence(root).spawn(len(sw.cases()))
    for c in sw.cases():
        mine = np.random.SeedSequence(root, spawn_key=(c.index,))
        want = int(mine.generate_state(1, dtype=np.uint32)[0])
        # spawn() gives child i the spawn_key (i,): the same stream, computed another way
        assert want == int(children[c.index].generate_state(1, dtype=np.uint32)[0])
        assert c.seed == want == case_seed(root, c.index)
    assert len({c.seed for c in sw.cases()}) == len(sw.cases())
    # another root seed: other seeds, other ids
    other = sweep_from_dict(sweep_dict(GRID, runs=2, seed=root + 1), tmp_path)
    assert all(a.seed != b.seed and a.case_id != b.case_id
               for a, b in zip(sw.cases(), other.cases()))


def test_case_ids_are_deterministic_and_follow_the_values(tmp_path: Path) -> None:
    path = write_sweep(tmp_path / "s.yaml", sweep_dict(GRID, seed=3))
    a, b = load_sweep(path), load_sweep(path)
    ids = [c.case_id for c in a.cases()]
    assert ids == [c.case_id for c in b.cases()]
    assert all(c.case_id == case_id(c.scenario) for c in a.cases())
    # ... and in another process (another PYTHONHASHSEED): the dry run lists the same ids
    env = {**os.environ, "PYTHONHASHSEED": "12345"}
    out = subprocess.run([*CLI, "sweep", str(path), "-o", str(tmp_path / "o"), "--dry-run"],
                         capture_output=True, text=True, env=env, timeout=120, check=False)
    assert out.returncode == 0, out.stderr
    assert re.findall(r"\b[0-9a-f]{16}\b", out.stdout) == ids
    # one changed grid value changes the ids of exactly the cases that carry it
    grid2 = {**GRID, "damage[0].failure_rate": [0.2, 0.6, 0.8]}
    changed = load_sweep(write_sweep(tmp_path / "s2.yaml", sweep_dict(grid2, seed=3)))
    for old, new in zip(a.cases(), changed.cases()):
        if old.values["damage[0].failure_rate"] == 0.5:
            assert new.case_id != old.case_id
        else:
            assert new.case_id == old.case_id
    # a changed base value changes every id
    longer = load_sweep(write_sweep(tmp_path / "s3.yaml",
                                    sweep_dict(GRID, seed=3, duration_s=3.5)))
    assert all(x.case_id != y.case_id for x, y in zip(a.cases(), longer.cases()))


# --------------------------------------------------------------------------------------------
# Validation: every problem with its key path, exit 2 before anything runs
# --------------------------------------------------------------------------------------------

def _bad(**kw) -> dict:
    d = sweep_dict({"damage[0].failure_rate": [0.3, 0.5]}, seed=1)
    for k, v in kw.items():
        if k == "grid":
            d["grid"] = v
        elif k == "runs":
            d["monte_carlo"]["runs"] = v
        else:
            d[k] = v
    return d


BAD_SWEEPS = {
    "misspelt-grid-key": (_bad(grid={"damage[0].surfce": ["rudder"]}),
                          ["damage[0].surfce", "unknown key", "surface"]),
    "bad-value": (_bad(grid={"damage[0].failure_rate": [0.3, 1.5]}),
                  ["damage[0].failure_rate", "1.5"]),
    "unknown-top-level-key": (_bad(grdi={"x": [1]}), ["grdi: unknown key", "grid"]),
    "missing-base-file": (_bad(base="no_such_base.yaml"), ["base:", "no_such_base.yaml"]),
    "zero-runs": (_bad(runs=0), ["monte_carlo.runs", "got 0"]),
    "grid-index-out-of-range": (_bad(grid={"damage[3].failure_rate": [0.5]}),
                                ["damage[3].failure_rate", "out of range"]),
}


@pytest.mark.parametrize("name", sorted(BAD_SWEEPS))
def test_bad_sweep_file_is_named_and_nothing_starts(tmp_path: Path, name: str) -> None:
    data, expected = BAD_SWEEPS[name]
    path = write_sweep(tmp_path / "bad.yaml", data)
    out = tmp_path / "out"
    result = invoke("sweep", str(path), "-o", str(out), "--workers", "2")
    assert result.exit_code == 2
    for text in expected:
        assert text in result.stderr, (text, result.stderr)
    assert f"{path}: " in result.stderr  # each problem line names the file
    assert not out.exists()  # no cases/ dir, no sweep.json: nothing was started
    assert result.stdout == ""


def test_every_problem_is_reported_at_once(tmp_path: Path) -> None:
    # Like `run`: all the problems of the file in one go, not the first group only. The case
    # problems (a misspelt grid key, an out-of-range value) must not hide behind the
    # top-level ones (an unknown key, zero runs), nor the other way round.
    data = _bad(grid={"damage[0].surfce": ["rudder"], "damage[0].failure_rate": [1.5]},
                runs=0, grdi=1)
    path = write_sweep(tmp_path / "bad.yaml", data)
    out = tmp_path / "out"
    result = invoke("sweep", str(path), "-o", str(out))
    assert result.exit_code == 2
    for text in ("grdi: unknown key", "monte_carlo.runs", "damage[0].surfce",
                 "damage[0].failure_rate"):
        assert text in result.stderr, (text, result.stderr)
    assert not out.exists()


def test_dry_run_lists_the_cases_and_writes_nothing(tmp_path: Path) -> None:
    path = write_sweep(tmp_path / "s.yaml", sweep_dict(GRID, runs=1, seed=9))
    sw = load_sweep(path)
    out = tmp_path / "out"
    result = invoke("sweep", str(path), "-o", str(out), "--dry-run")
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[-1] == f"{len(sw.cases())} cases"
    for c, line in zip(sw.cases(), lines):
        assert line.split()[:3] == [str(c.index), c.case_id, f"seed={c.seed}"]
        assert json.dumps(c.values["damage[0].surface"]) in line
    assert not out.exists()


# --------------------------------------------------------------------------------------------
# Determinism across worker counts
# --------------------------------------------------------------------------------------------

DET_GRID = {"damage[0].surface": ["elevator_left", "aileron_right"],
            "damage[0].failure_rate": [0.3, 0.6]}


@pytest.fixture(scope="module")
def pool_runs(tmp_path_factory) -> dict[int, tuple[Path, object]]:
    """The same 4-case sweep run with 1 and with 2 local workers."""
    root = tmp_path_factory.mktemp("det")
    sw = load_sweep(write_sweep(root / "det.yaml", sweep_dict(DET_GRID, seed=42)))
    runs = {}
    for n in (1, 2):
        out = root / f"w{n}"
        runs[n] = (out, run_sweep(sw, out, workers=n))
    return runs


def test_results_do_not_depend_on_the_worker_count(pool_runs) -> None:
    (out1, r1), (out2, r2) = pool_runs[1], pool_runs[2]
    assert (r1.total, r1.ran, r1.failed) == (r2.total, r2.ran, r2.failed) == (4, 4, 0)
    rec1, rec2 = load_records(out1), load_records(out2)
    assert [r["index"] for r in rec1] == [r["index"] for r in rec2] == [0, 1, 2, 3]
    assert all(r["status"] == "ok" for r in rec1 + rec2)
    for a, b in zip(rec1, rec2):
        assert a["summary"] == b["summary"]
        assert comparable(a) == comparable(b)
    sw = load_sweep(Path(out1).parent / "det.yaml")
    assert [r["seed"] for r in rec1] == [c.seed for c in sw.cases()]
    assert [r["case_id"] for r in rec1] == [c.case_id for c in sw.cases()]
    # summary.csv: identical but for the wall time
    t1 = (out1 / "summary.csv").read_text()
    t2 = (out2 / "summary.csv").read_text()
    assert csv_without(t1) == csv_without(t2)
    assert t1.splitlines()[0] == t2.splitlines()[0]
    # one row per case x damage event, the grid keys as columns
    rows = csv_without(t1)
    assert len(rows) == sum(len(r["summary"]["events"]) for r in rec1) == 4
    assert {"damage[0].surface", "damage[0].failure_rate"} <= set(rows[0])
    # the elevator cases are flown and graded (the test would be vacuous otherwise)
    assert any(r["outcome"] == "detected" for r in rows), rows


def test_the_result_summary_is_summary_csv_and_summary_parquet(pool_runs) -> None:
    for out, res in pool_runs.values():
        frame = res.summary
        assert list(frame.columns[:4]) == ["index", "case_id", "run", "seed"]
        assert len(frame) == 4
        pd.testing.assert_frame_equal(frame, pd.read_csv(out / "summary.csv"))
        pd.testing.assert_frame_equal(frame, pd.read_parquet(out / "summary.parquet"))


def test_the_result_headline_is_the_reports(pool_runs) -> None:
    out, res = pool_runs[2]
    build_report(out)
    saved = json.loads((out / "report" / "headline.json").read_text())
    assert saved == jsonable(res.headline)
    assert res.headline["cases"] == 4 and res.headline["events"] == 4


def test_a_saved_sweep_loads_as_the_result_it_returned(pool_runs) -> None:
    out, res = pool_runs[1]
    loaded = load_sweep_result(out)
    pd.testing.assert_frame_equal(loaded.summary, res.summary)
    assert loaded.records == res.records
    assert (loaded.total, loaded.ran, loaded.failed, loaded.out_dir) == (4, 4, 0, out)
    assert loaded.value_keys == res.value_keys == list(DET_GRID)
    with pytest.raises(FileNotFoundError):
        load_sweep_result(out / "nothing-here")


def test_case_files_are_written_whole(pool_runs) -> None:
    for out, _ in pool_runs.values():
        assert_case_files_whole(out, n=4)
        json.loads((out / "sweep.json").read_text())


# --------------------------------------------------------------------------------------------
# Failing and crashing cases
# --------------------------------------------------------------------------------------------

def test_crash_and_exception_are_recorded_and_the_rest_complete(tmp_path: Path,
                                                                monkeypatch) -> None:
    helpers_on_path(monkeypatch)  # the workers import the runner by its dotted path
    rates = [0.5, CRASH_RATE, RAISE_RATE, 0.6, 0.7]
    sw = sweep_from_dict(sweep_dict({"damage[0].failure_rate": rates}, seed=4), tmp_path)
    out = tmp_path / "out"
    res = run_sweep(sw, out, workers=2, runner="sweep_helpers:crashing_runner")
    assert (res.total, res.ran, res.skipped, res.failed) == (5, 5, 0, 2)
    recs = {r["values"]["damage[0].failure_rate"]: r for r in load_records(out)}
    assert sorted(recs) == sorted(rates)  # every case has a record, once
    crash = recs[CRASH_RATE]
    assert crash["status"] == "failed" and crash["summary"] is None
    assert "worker process died" in crash["error"] and "signal 9" in crash["error"], crash
    raised = recs[RAISE_RATE]
    assert raised["status"] == "failed" and raised["summary"] is None
    assert RAISE_MESSAGE in (raised["error"] or ""), raised
    assert "RuntimeError" in raised["error"]
    for rate in (0.5, 0.6, 0.7):  # the other cases, including those after the crash, fly
        assert recs[rate]["status"] == "ok", recs[rate]
        assert recs[rate]["summary"]["completed"] is True
    assert_case_files_whole(out, n=5)
    rows = csv_without((out / "summary.csv").read_text())
    assert sorted(r["status"] for r in rows) == ["failed", "failed", "ok", "ok", "ok"]


def test_cli_exits_3_when_a_case_fails(tmp_path: Path) -> None:
    # A genuinely failing case: an initial state that does not trim, next to a good one.
    data = sweep_dict({"initial": [BASE["initial"], NO_TRIM_INITIAL]}, seed=8)
    path = write_sweep(tmp_path / "s.yaml", data)
    out = tmp_path / "out"
    result = invoke("sweep", str(path), "-o", str(out), "--workers", "2", "--no-report")
    assert result.exit_code == 3, (result.stdout, result.stderr)
    assert "2 cases: 0 already done, 2 run, 1 failed" in result.stdout
    recs = load_records(out)
    assert [r["status"] for r in recs] == ["ok", "failed"]
    assert re.search(r"trim", recs[1]["error"], re.IGNORECASE), recs[1]["error"]
    assert f"case 1 ({recs[1]['case_id']}) failed:" in result.stderr
    assert not (out / "report").exists()  # --no-report


# --------------------------------------------------------------------------------------------
# Kill and resume
# --------------------------------------------------------------------------------------------

def test_kill_then_resume_loses_and_duplicates_nothing(tmp_path: Path) -> None:
    rates = [0.2, 0.3, 0.4, 0.5, 0.6, 0.7]
    # 15 s flights (~0.4 s of work each): a wide window to kill in after the second record
    data = sweep_dict({"damage[0].failure_rate": rates}, seed=6, duration_s=15.0)
    path = write_sweep(tmp_path / "s.yaml", data)
    out = tmp_path / "out"
    cases = out / "cases"
    args = [*CLI, "sweep", str(path), "-o", str(out), "--workers", "1", "--no-report"]
    proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if cases.is_dir() and len(list(cases.glob("*.json"))) >= 2:
                break
            time.sleep(0.02)
        assert proc.poll() is None, "the sweep ended before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)  # the CLI and its worker process
    finally:
        if proc.poll() is None:
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        proc.communicate(timeout=30)
    assert proc.returncode == -signal.SIGKILL
    before = {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in cases.glob("*.json")}
    n_before = len(before)
    assert 2 <= n_before < len(rates), sorted(before)
    for blob, _ in before.values():
        json.loads(blob)  # a kill leaves no partial record

    again = subprocess.run([*args, "--resume"], capture_output=True, text=True, timeout=300,
                           check=False)
    assert again.returncode == 0, again.stderr
    assert "Traceback" not in again.stderr
    m = re.search(r"(\d+) cases: (\d+) already done, (\d+) run, (\d+) failed", again.stdout)
    assert m, again.stdout
    total, done, ran, failed = map(int, m.groups())
    assert (total, done, ran, failed) == (len(rates), n_before, len(rates) - n_before, 0)

    files = assert_case_files_whole(out, n=len(rates))
    recs = [json.loads(p.read_text()) for p in files]
    assert sorted(r["index"] for r in recs) == list(range(len(rates)))  # each case once
    sw = load_sweep(path)
    assert {(r["index"], r["case_id"]) for r in recs} == {(c.index, c.case_id)
                                                          for c in sw.cases()}
    for name, (blob, mtime) in before.items():  # the cases finished before are untouched
        p = cases / name
        assert p.read_bytes() == blob and p.stat().st_mtime_ns == mtime, name
    rows = csv_without((out / "summary.csv").read_text())
    assert len(rows) == sum(len(r["summary"]["events"]) for r in recs) == len(rates)
    assert sorted(int(r["index"]) for r in rows) == list(range(len(rates)))


def test_resume_with_nothing_left_runs_nothing(pool_runs, tmp_path: Path) -> None:
    out, _ = pool_runs[2]
    sw = load_sweep(Path(out).parent / "det.yaml")
    before = {p.name: p.stat().st_mtime_ns for p in (out / "cases").glob("*.json")}
    calls: list[tuple[int, int]] = []
    res = run_sweep(sw, out, workers=2, resume=True,
                    progress=lambda done, total: calls.append((done, total)))
    assert (res.total, res.skipped, res.ran, res.failed) == (4, 4, 0, 0)
    assert calls == [(4, 4)]
    assert {p.name: p.stat().st_mtime_ns for p in (out / "cases").glob("*.json")} == before


def test_resume_after_the_sweep_changed_keeps_one_record_per_case(tmp_path: Path) -> None:
    # A value edited between the runs: the changed case gets a new id and runs again; the old
    # record of that index must not stay in the results next to the new one.
    out = tmp_path / "out"
    first = sweep_from_dict(sweep_dict({"damage[0].failure_rate": [0.3, 0.5]}, seed=2),
                            tmp_path)
    run_sweep(first, out, workers=2)
    second = sweep_from_dict(sweep_dict({"damage[0].failure_rate": [0.3, 0.6]}, seed=2),
                             tmp_path)
    res = run_sweep(second, out, workers=1, resume=True)
    assert (res.skipped, res.ran) == (1, 1)
    assert [(r["index"], r["case_id"]) for r in res.records] == [
        (c.index, c.case_id) for c in second.cases()]
    rows = csv_without((out / "summary.csv").read_text())
    assert sorted(r["failure_rate"] for r in rows) == ["0.3", "0.6"]
    assert len(load_records(out)) == 2  # what `report` reads: this sweep's records only
    stale = list((out / "cases_stale").glob("*.json"))  # the old record is set aside, kept
    assert [json.loads(p.read_text())["values"] for p in stale] == [
        {"damage[0].failure_rate": 0.5}]
