"""Sweeps: one row per trial, resuming after kill -9 of the driver or a worker, failures
recorded as data, and a real Dask cluster giving the same rows as the local pool."""

import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from encircle.errors import InputError
from encircle.experiments.spec import experiment_from_dict, load_experiment
from encircle.experiments.store import PROVENANCE_COLUMNS, TIMING_COLUMNS, ResultStore
from encircle.experiments.sweep import run_sweep
from encircle.experiments.trials import run_trial

SMALL = {
    "name": "small",
    "scenarios": {"fig5": {"obstacles": [0, 8]}},
    "pursuers": ["oa-ecbvc", "greedy"],
    "seeds": 5,
    "max_time": 30,
}


def rows_by_key(db):
    conn = sqlite3.connect(db)
    conn.row_factory = sqlite3.Row
    try:
        return {r["key"]: dict(r) for r in conn.execute("SELECT * FROM trials")}
    finally:
        conn.close()


def comparable(row):
    """A row without what measures the machine or the moment (timings, provenance)."""
    return {k: v for k, v in row.items() if k not in TIMING_COLUMNS and k not in PROVENANCE_COLUMNS}


def children(pid):
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def descendants(pid):
    out, todo = [], [pid]
    while todo:
        kids = children(todo.pop())
        out += kids
        todo += kids
    return out


def alive(pid):
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def wait_gone(pids, timeout=15.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end and any(alive(p) for p in pids):
        time.sleep(0.1)
    return [p for p in pids if alive(p)]


def count_rows(db):
    """Rows stored so far (0 while the driver has not created the table yet)."""
    if not db.exists():
        return 0
    conn = sqlite3.connect(db)
    try:
        return conn.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
    except sqlite3.OperationalError:
        return 0
    finally:
        conn.close()


def sweep_cmd(exp_path, db, jobs, engine="simulate"):
    """The sweep command; ``simulate`` by default, so the pool's executor is what runs."""
    return [sys.executable, "-m", "encircle.cli", "sweep", str(exp_path), "--db", str(db), "--jobs", str(jobs), "-q",
            "--engine", engine]


def test_rows_match_run_trial_and_a_rerun_adds_nothing(tmp_path):
    exp = experiment_from_dict(SMALL)
    db = tmp_path / "r.sqlite"
    first = run_sweep(exp, db, jobs=2)
    assert (first.total, first.ran, first.skipped, first.failed) == (20, 20, 0, 0)
    rows = rows_by_key(db)
    assert set(rows) == {t.key for t in exp.trials()}
    # Each stored row holds exactly what run_trial computes for its spec in this process.
    for spec in exp.trials()[::3]:
        expected = run_trial(spec)
        row = rows[spec.key]
        assert row["status"] == "ok" and row["seed"] == spec.seed and row["pursuers"] == spec.pursuers
        for k, v in expected.items():
            if k not in TIMING_COLUMNS:
                assert row[k] == (int(v) if isinstance(v, bool) else v), k
    assert {r["experiment_hash"] for r in rows.values()} == {exp.hash}
    assert {r["package_version"] for r in rows.values()} == {__import__("encircle").__version__}
    again = run_sweep(exp, db, jobs=2)
    assert (again.ran, again.skipped) == (0, 20)
    assert rows_by_key(db) == rows


def test_a_raising_trial_is_stored_as_failed_and_the_sweep_goes_on(tmp_path):
    # Not validated (experiment_from_dict checks no names): loading the missing scenario
    # file raises in the worker.
    exp = experiment_from_dict(SMALL | {"scenarios": ["fig5", "missing/scene.yaml"], "pursuers": ["oa-ecbvc"]})
    db = tmp_path / "r.sqlite"
    summary = run_sweep(exp, db, jobs=2)
    assert (summary.ran, summary.failed) == (10, 5)
    rows = rows_by_key(db).values()
    failed = [r for r in rows if r["status"] == "failed"]
    assert len(failed) == 5 and all(r["scenario"] == "missing/scene.yaml" for r in failed)
    assert all(r["error"].startswith("InputError: missing/scene.yaml: no such file") for r in failed)
    assert all(r["captured"] is None and r["capture_time"] is None for r in failed)
    assert sum(r["status"] == "ok" for r in rows) == 5
    # A rerun skips the failed trials too; --retry-failed reruns (and here re-fails) them.
    assert run_sweep(exp, db, jobs=1).ran == 0
    retry = run_sweep(exp, db, jobs=1, retry_failed=True)
    assert (retry.ran, retry.failed) == (5, 5)
    assert len(rows_by_key(db)) == 10


def test_an_ok_row_is_never_replaced_and_a_failed_one_is(tmp_path):
    exp = experiment_from_dict(SMALL)
    spec = exp.trials()[0]
    with ResultStore(tmp_path / "r.sqlite") as store:
        store.record(spec, {"status": "failed", "error": "boom"}, "e", "h")
        store.record(spec, {"status": "ok", "error": None, "steps": 5}, "e", "h")
        store.record(spec, {"status": "ok", "error": None, "steps": 7}, "e", "h")
        store.record(spec, {"status": "failed", "error": "late"}, "e", "h")
        (row,) = store.rows(status=None)
    assert (row["status"], row["steps"], row["error"]) == ("ok", 5, None)


def test_resume_after_kill_9_of_the_driver(tmp_path):
    exp_path = tmp_path / "long.yaml"
    data = SMALL | {"name": "long", "scenarios": {"fig5": {"obstacles": [16]}}, "pursuers": ["oa-ecbvc"],
                    "seeds": 80, "max_time": 60}
    exp_path.write_text(yaml.safe_dump(data))
    total = len(load_experiment(exp_path).trials())
    db = tmp_path / "r.sqlite"
    driver = subprocess.Popen(sweep_cmd(exp_path, db, 2), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    workers = []
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and driver.poll() is None:
            if count_rows(db) >= 5:
                break
            time.sleep(0.02)
        assert driver.poll() is None, driver.stderr.read().decode()
        workers = descendants(driver.pid)
        os.kill(driver.pid, signal.SIGKILL)
        driver.wait(10)
    finally:
        if driver.poll() is None:
            driver.kill()
            driver.wait()
    # The driver's pool goes away on its own after kill -9.
    assert wait_gone(workers) == []
    before = rows_by_key(db)
    assert 5 <= len(before) < total, "the sweep must be killed mid-run"
    rerun = subprocess.run(sweep_cmd(exp_path, db, 2), capture_output=True, text=True, timeout=120, check=False)
    assert rerun.returncode == 0, rerun.stderr
    assert f"skipped {len(before)} already stored" in rerun.stderr
    after = rows_by_key(db)
    conn = sqlite3.connect(db)
    assert conn.execute("SELECT COUNT(*), COUNT(DISTINCT key) FROM trials").fetchone() == (total, total)
    assert set(after) == {t.key for t in load_experiment(exp_path).trials()}
    assert all(after[k] == row for k, row in before.items())  # not recomputed: same timings, same instant
    assert all(r["status"] == "ok" for r in after.values())


def test_a_killed_worker_is_replaced_and_no_trial_is_lost(tmp_path):
    exp_path = tmp_path / "w.yaml"
    data = SMALL | {"name": "w", "scenarios": {"fig5": {"obstacles": [16]}}, "pursuers": ["oa-ecbvc"],
                    "seeds": 80, "max_time": 60}
    exp_path.write_text(yaml.safe_dump(data))
    db = tmp_path / "r.sqlite"
    driver = subprocess.Popen(sweep_cmd(exp_path, db, 2), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        victim = None
        deadline = time.monotonic() + 60
        while victim is None and time.monotonic() < deadline and driver.poll() is None:
            # pool workers are the grandchildren (children of the fork server)
            grandchildren = [g for c in children(driver.pid) for g in children(c)]
            if grandchildren and count_rows(db) >= 3:
                victim = grandchildren[0]
            time.sleep(0.02)
        assert victim is not None and driver.poll() is None
        os.kill(victim, signal.SIGKILL)
        assert count_rows(db) < 80, "the worker must be killed mid-run"
        _, err = driver.communicate(timeout=120)
    finally:
        if driver.poll() is None:
            driver.kill()
            driver.wait()
    assert driver.returncode == 0, err.decode()
    rows = rows_by_key(db)
    assert len(rows) == 80 and all(r["status"] == "ok" for r in rows.values())


def _start(args, **kw):
    return subprocess.Popen([sys.executable, "-m", *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, **kw)


@pytest.fixture
def dask_cluster(tmp_path):
    """A scheduler and two single-threaded workers on 127.0.0.1, each its own process."""
    pytest.importorskip("distributed")
    info = tmp_path / "scheduler.json"
    procs = [
        _start(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                "--scheduler-file", str(info)])
    ]
    try:
        deadline = time.monotonic() + 60
        while not info.exists() and time.monotonic() < deadline:
            assert procs[0].poll() is None, procs[0].stderr.read().decode()
            time.sleep(0.1)
        import json

        time.sleep(0.2)
        address = json.loads(info.read_text())["address"]
        for i in range(2):
            procs.append(
                _start(["distributed.cli.dask_worker", address, "--nthreads", "1", "--no-nanny", "--no-dashboard",
                        "--host", "127.0.0.1", "--name", f"w{i}", "--death-timeout", "60",
                        "--local-directory", str(tmp_path / f"w{i}")])
            )
        from distributed import Client

        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def test_a_dask_cluster_gives_the_same_rows_as_the_local_pool(tmp_path, dask_cluster):
    exp = experiment_from_dict(SMALL)
    local, remote = tmp_path / "local.sqlite", tmp_path / "dask.sqlite"
    run_sweep(exp, local, jobs=2)
    summary = run_sweep(exp, remote, scheduler=dask_cluster)
    assert (summary.ran, summary.failed) == (20, 0)
    a, b = rows_by_key(local), rows_by_key(remote)
    assert set(a) == set(b) == {t.key for t in exp.trials()}
    assert all(comparable(a[k]) == comparable(b[k]) for k in a)
    # The rows say where they ran: the workers' provenance, not the driver's.
    assert {r["host"] for r in b.values()} and all(r["package_version"] for r in b.values())
    assert run_sweep(exp, remote, scheduler=dask_cluster).ran == 0


def test_an_unreachable_scheduler_is_a_one_line_error(tmp_path):
    exp_path = tmp_path / "s.yaml"
    exp_path.write_text(yaml.safe_dump(SMALL))
    out = subprocess.run(
        [*sweep_cmd(exp_path, tmp_path / "r.sqlite", 1), "--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "1"],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert out.returncode == 2
    assert out.stderr.strip().splitlines()[-1].startswith("error: scheduler tcp://127.0.0.1:9: cannot connect")


def test_opening_an_older_database_adds_the_missing_metric_columns(tmp_path):
    db = tmp_path / "old.sqlite"
    conn = sqlite3.connect(db)
    conn.execute("CREATE TABLE trials (key TEXT PRIMARY KEY, status TEXT NOT NULL, error TEXT, captured INTEGER)")
    conn.execute("INSERT INTO trials VALUES ('k', 'ok', NULL, 1)")
    conn.commit()
    conn.close()
    with ResultStore(db) as store:
        assert {"capture_time", "min_obstacle_distance", "git_commit", "seed"} <= set(store.columns)
        (row,) = store.rows()
    assert row["key"] == "k" and row["captured"] is True and row["capture_time"] is None
    assert sqlite3.connect(db).execute("PRAGMA journal_mode").fetchone() == ("wal",)


def test_a_file_that_is_not_a_database_is_a_clear_error(tmp_path):
    path = tmp_path / "notes.sqlite"
    path.write_text("not sqlite at all, " * 100)
    with pytest.raises(InputError, match=r"notes\.sqlite: not a results database"):
        ResultStore(path)


def test_the_command_reports_failures_and_stores_them(tmp_path, monkeypatch):
    from click.testing import CliRunner

    import encircle.experiments.sweep as sweep_module
    from encircle.cli import cli

    real = sweep_module.run_trial

    def flaky(spec):
        if spec.seed == 1:
            raise RuntimeError("boom")
        return real(spec)

    monkeypatch.setattr(sweep_module, "run_trial", flaky)
    exp_path = tmp_path / "e.yaml"
    exp_path.write_text(yaml.safe_dump(SMALL | {"pursuers": ["oa-ecbvc"], "scenarios": ["open"], "seeds": 3}))
    db = tmp_path / "r.sqlite"
    args = ["sweep", str(exp_path), "--db", str(db), "--jobs", "1", "-q", "--engine", "simulate"]
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 0, result.output
    assert "ran 3 trials" in result.output and "(1 failed)" in result.output
    assert "1 failed with: RuntimeError: boom (test_experiments_sweep.py:" in result.output
    stored = {r["seed"]: r for r in rows_by_key(db).values()}
    assert stored[1]["status"] == "failed" and stored[1]["error"].startswith("RuntimeError: boom")
    assert stored[0]["status"] == stored[2]["status"] == "ok"


MIXED = {
    "name": "mixed",
    "scenarios": {"fig5": {"obstacles": [0, 8]}},
    "pursuers": ["oa-ecbvc", "greedy", "sh"],  # sh: not covered by the batch
    "evaders": ["voronoi-centroid", "random-walk"],
    "seeds": 6,
    "max_time": 20,
}


def test_batched_and_simulated_sweeps_store_the_same_rows(tmp_path):
    exp = experiment_from_dict(MIXED)
    batched, simulated = tmp_path / "b.sqlite", tmp_path / "s.sqlite"
    a = run_sweep(exp, batched, jobs=2, engine="auto")
    b = run_sweep(exp, simulated, jobs=2, engine="simulate")
    assert (a.ran, a.failed) == (b.ran, b.failed) == (72, 0)
    rows_a, rows_b = rows_by_key(batched), rows_by_key(simulated)
    assert set(rows_a) == set(rows_b) == {t.key for t in exp.trials()}
    for key in rows_a:
        assert comparable(rows_a[key]) == comparable(rows_b[key]), rows_a[key]["pursuers"]
    assert run_sweep(exp, batched, jobs=2).ran == 0  # resumable as before
    with pytest.raises(InputError, match="engine batch: trial sh vs"):
        run_sweep(exp, tmp_path / "c.sqlite", jobs=1, engine="batch")
    with pytest.raises(InputError, match="engine: expected one of auto, batch, simulate"):
        run_sweep(exp, tmp_path / "c.sqlite", engine="fast")


def test_a_batched_sweep_killed_mid_run_loses_and_duplicates_nothing(tmp_path):
    from encircle.experiments.batched import CHUNK

    exp_path = tmp_path / "long.yaml"
    seeds = 3 * CHUNK - 20
    data = {"name": "long-batched", "scenarios": {"fig5": {"obstacles": 0}}, "seeds": seeds, "max_time": 8}
    exp_path.write_text(yaml.safe_dump(data))
    db = tmp_path / "r.sqlite"
    driver = subprocess.Popen(sweep_cmd(exp_path, db, 1, "auto"), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and driver.poll() is None and count_rows(db) < CHUNK:
            time.sleep(0.01)
        assert driver.poll() is None, driver.stderr.read().decode()
        os.kill(driver.pid, signal.SIGKILL)
        driver.wait(10)
    finally:
        if driver.poll() is None:
            driver.kill()
            driver.wait()
    before = rows_by_key(db)
    assert CHUNK <= len(before) < seeds, "the sweep must be killed mid-run"
    rerun = subprocess.run(sweep_cmd(exp_path, db, 1, "auto"), capture_output=True, text=True, timeout=300, check=False)
    assert rerun.returncode == 0, rerun.stderr
    assert f"skipped {len(before)} already stored" in rerun.stderr
    conn = sqlite3.connect(db)
    assert conn.execute("SELECT COUNT(*), COUNT(DISTINCT key) FROM trials").fetchone() == (seeds, seeds)
    after = rows_by_key(db)
    assert all(after[k] == row for k, row in before.items())
