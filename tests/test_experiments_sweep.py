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
from encircle.experiments.schema import PROVENANCE_COLUMNS, TIMING_COLUMNS
from encircle.experiments.store import CLAIM_LEASE_S, ResultStore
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


def test_a_raising_trial_is_stored_as_failed_and_the_sweep_goes_on(tmp_path, monkeypatch):
    # A trial that raises while it runs (a reason no check before can know).
    import encircle.experiments.sweep as sweep_module

    real = sweep_module.run_trial

    def raising_on_open(spec):
        if spec.scenario == "open":
            raise RuntimeError("open: the layout moved")
        return real(spec)

    monkeypatch.setattr(sweep_module, "run_trial", raising_on_open)
    exp = experiment_from_dict(SMALL | {"scenarios": ["fig5", "open"], "pursuers": ["oa-ecbvc"]})
    db = tmp_path / "r.sqlite"
    summary = run_sweep(exp, db, jobs=1, engine="simulate")
    assert (summary.ran, summary.failed) == (10, 5)
    rows = rows_by_key(db).values()
    failed = [r for r in rows if r["status"] == "failed"]
    assert len(failed) == 5 and all(r["scenario"] == "open" for r in failed)
    assert all(r["error"].startswith("RuntimeError: open: the layout moved") for r in failed)
    assert all(r["captured"] is None and r["capture_time"] is None for r in failed)
    assert sum(r["status"] == "ok" for r in rows) == 5
    # A rerun skips the failed trials too; --retry-failed reruns (and here re-fails) them.
    assert run_sweep(exp, db, jobs=1, engine="simulate").ran == 0
    retry = run_sweep(exp, db, jobs=1, retry_failed=True, engine="simulate")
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


def test_a_killed_driver_under_a_capturing_supervisor_leaves_no_worker_and_resumes(tmp_path):
    """``subprocess.run(capture_output=True)`` of ``sweep --jobs 2``: after kill -9 of the
    driver its pipes reach end of file within seconds (no worker or fork server holds
    them) and no process of the pool remains; the rerun stores the rows an uninterrupted
    sweep stores."""
    exp_path = tmp_path / "c.yaml"
    data = SMALL | {"name": "c", "scenarios": {"fig5": {"obstacles": [16]}}, "pursuers": ["oa-ecbvc"],
                    "seeds": 30, "max_time": 60}
    exp_path.write_text(yaml.safe_dump(data))
    db = tmp_path / "r.sqlite"
    driver = subprocess.Popen(sweep_cmd(exp_path, db, 2), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    pool = []
    try:
        deadline = time.monotonic() + 90
        while time.monotonic() < deadline and driver.poll() is None and count_rows(db) < 3:
            time.sleep(0.02)
        assert driver.poll() is None, driver.stderr.read().decode()
        pool = descendants(driver.pid)
        assert len(pool) >= 3  # the fork server and two workers (and the resource tracker)
        os.kill(driver.pid, signal.SIGKILL)
        driver.communicate(timeout=10)  # end of file on both pipes: nobody else holds them
    finally:
        if driver.poll() is None:
            driver.kill()
            driver.wait()
    assert wait_gone(pool, timeout=10) == []
    stored = len(rows_by_key(db))
    assert stored < 30, "the sweep must be killed mid-run"
    rerun = subprocess.run(sweep_cmd(exp_path, db, 2), capture_output=True, text=True, timeout=300, check=False)
    assert rerun.returncode == 0, rerun.stderr
    whole = tmp_path / "whole.sqlite"
    run_sweep(load_experiment(exp_path), whole, jobs=1, engine="auto")  # uninterrupted (the same rows, batched)
    after, expected = rows_by_key(db), rows_by_key(whole)
    assert set(after) == set(expected) and len(after) == 30
    assert all(comparable(after[k]) == comparable(expected[k]) for k in expected)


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
    "pursuers": ["oa-ecbvc", "sh", "blockade"],  # blockade: not covered by the batch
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
    with pytest.raises(InputError, match="engine batch: trial blockade vs"):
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


# --- claims: sweeps sharing one database ---------------------------------------------------


def _sweep_summary(stderr: str) -> tuple[int, int]:
    """(ran, left to another sweep) from a sweep's closing line."""
    import re

    m = re.search(r"ran (\d+) trials .*skipped \d+ already stored(?:, left (\d+) to another sweep)?", stderr)
    assert m, stderr
    return int(m.group(1)), int(m.group(2) or 0)


def _claims(db):
    conn = sqlite3.connect(db)
    try:
        return {r[0]: r[1:] for r in conn.execute("SELECT key, owner, pid, attempts FROM claims")}
    finally:
        conn.close()


def test_a_live_sweeps_claim_is_respected_and_a_dead_ones_is_taken_over(tmp_path):
    db = tmp_path / "c.sqlite"
    with ResultStore(db) as a, ResultStore(db) as b:
        assert a.claim("k1") and not b.claim("k1")  # a's process is alive: b keeps off
        assert b.claim("k2") and not a.claim("k2")
        a.started(["k1"])
        b.started(["k2", "k1"])  # only a sweep's own claims count
        a.release()
        assert b.claim("k1")  # released: free
        b.started(["k1"])
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    conn = sqlite3.connect(db)
    with conn:
        conn.execute("UPDATE claims SET owner = 'gone', pid = ?, process_start = NULL WHERE key = 'k2'", (dead.pid,))
        # another host: judged by its heartbeat, fresh for k3, stale for k4
        conn.execute("INSERT INTO claims VALUES ('k3', 'far', 'elsewhere.invalid', 1, NULL, ?, 1)", (time.time(),))
        conn.execute("INSERT INTO claims VALUES ('k4', 'far', 'elsewhere.invalid', 1, NULL, ?, 1)",
                     (time.time() - 2 * CLAIM_LEASE_S,))
    conn.close()
    with ResultStore(db) as c:
        assert c.claim("k2") and not c.claim("k3") and c.claim("k4")
        assert c.attempts() == {"k1": 2, "k2": 1, "k3": 1, "k4": 1}  # a claim is not an attempt
        c.started(["k2", "k4"])
        assert c.attempts() == {"k1": 2, "k2": 2, "k3": 1, "k4": 2}


def test_attempts_count_the_trials_an_executor_started_not_those_claimed(tmp_path):
    """The batched engine claims a chunk (and the trials it does not cover) before running
    any: a sweep that dies after its first stored trial attempted the chunk it started,
    not the uncovered trials it had only claimed; the rerun adds one attempt per start."""
    exp = experiment_from_dict({"name": "a", "scenarios": {"fig5": {"obstacles": 0}},
                                "pursuers": ["oa-ecbvc", "blockade"], "seeds": 3, "max_time": 2})
    batched = {t.key for t in exp.trials() if t.pursuers == "oa-ecbvc"}  # covered; blockade is not
    db = tmp_path / "a.sqlite"

    def die(spec, outcome):
        raise KeyboardInterrupt  # as a kill: after the first stored trial

    with pytest.raises(KeyboardInterrupt):
        run_sweep(exp, db, jobs=1, on_result=die)
    with ResultStore(db) as store:
        first = store.attempts()
        (stored,) = store.keys()
    assert stored in batched and set(first) == {t.key for t in exp.trials()}  # all claimed
    assert {k for k, n in first.items() if n} == batched  # the chunk started, blockade never did
    run_sweep(exp, db, jobs=1)
    with ResultStore(db) as store:
        again = store.attempts()
    assert again == {k: 1 if k == stored or k not in batched else 2 for k in first}


def test_two_sweeps_on_one_database_run_every_trial_once(tmp_path):
    exp_path = tmp_path / "shared.yaml"
    data = SMALL | {"name": "shared", "scenarios": {"fig5": {"obstacles": [16]}}, "pursuers": ["oa-ecbvc"],
                    "seeds": 400, "max_time": 60}
    exp_path.write_text(yaml.safe_dump(data))
    total = len(load_experiment(exp_path).trials())
    db = tmp_path / "r.sqlite"
    ResultStore(db).close()  # the database exists before either starts
    sweeps = [subprocess.Popen(sweep_cmd(exp_path, db, 1), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               text=True) for _ in range(2)]
    try:
        errs = [p.communicate(timeout=300)[1] for p in sweeps]
    finally:
        for p in sweeps:
            if p.poll() is None:
                p.kill()
                p.wait()
    assert all(p.returncode == 0 for p in sweeps), errs
    (ran_1, _), (ran_2, _) = (_sweep_summary(e) for e in errs)
    assert ran_1 + ran_2 == total  # every trial ran once: none twice, none missed
    assert count_rows(db) == total and set(rows_by_key(db)) == {t.key for t in load_experiment(exp_path).trials()}
    claims = _claims(db)
    assert set(claims) == set(rows_by_key(db))
    assert all(attempts == 1 and owner is None for owner, _, attempts in claims.values())
    assert {pid for _, pid, _ in claims.values()} == {p.pid for p in sweeps}  # both took a share


def test_a_killed_sweeps_claims_are_taken_over_on_rerun(tmp_path):
    exp_path = tmp_path / "k.yaml"
    data = SMALL | {"name": "k", "scenarios": {"fig5": {"obstacles": [16]}}, "pursuers": ["oa-ecbvc"],
                    "seeds": 40, "max_time": 60}
    exp_path.write_text(yaml.safe_dump(data))
    total = len(load_experiment(exp_path).trials())
    db = tmp_path / "r.sqlite"
    driver = subprocess.Popen(sweep_cmd(exp_path, db, 2), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    workers = []
    try:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and driver.poll() is None and count_rows(db) < 3:
            time.sleep(0.02)
        assert driver.poll() is None, driver.stderr.read().decode()
        workers = descendants(driver.pid)
        os.kill(driver.pid, signal.SIGKILL)
        driver.wait(10)
    finally:
        if driver.poll() is None:
            driver.kill()
            driver.wait()
    assert wait_gone(workers) == []
    stored = set(rows_by_key(db))
    first = _claims(db)
    held = {k for k, (owner, _, _) in first.items() if owner is not None}
    assert held and not held & stored and len(stored) < total  # the dead sweep's trials in flight
    # Started (handed to the pool) or only claimed (the next one drawn while the pool was full).
    assert all(first[k][2] in (0, 1) for k in held) and sum(first[k][2] for k in held) >= 2
    rerun = subprocess.run(sweep_cmd(exp_path, db, 2), capture_output=True, text=True, timeout=300, check=False)
    assert rerun.returncode == 0, rerun.stderr
    assert _sweep_summary(rerun.stderr) == (total - len(stored), 0)
    assert count_rows(db) == total
    claims = _claims(db)
    assert all(claims[k][2] == first[k][2] + 1 for k in held)  # taken over: started once more
    assert all(claims[k][2] == 1 for k in set(claims) - held)
    assert all(owner is None for owner, _, _ in claims.values())


# --- the cluster's address: local by default, TLS or an explicit --insecure otherwise ----


@pytest.mark.parametrize(
    "address, message",
    [
        ("not a url", "error: scheduler 'not a url': not a scheduler address; expected tls://HOST:PORT"),
        ("tcp://192.0.2.1:99999", "error: scheduler 'tcp://192.0.2.1:99999': not a scheduler address"),
        ("tcp://192.0.2.1:8786", "error: scheduler tcp://192.0.2.1:8786: tcp:// to another machine has no "
                                 "authentication or encryption"),
        ("cluster.example:8786", "error: scheduler cluster.example:8786: tcp:// to another machine"),
        ("tls://192.0.2.1:8786", "error: scheduler tls://192.0.2.1:8786: tls:// needs --tls-ca-file"),
    ],
)
def test_a_bad_or_unsafe_scheduler_address_is_refused_before_anything(tmp_path, address, message):
    exp_path = tmp_path / "s.yaml"
    exp_path.write_text(yaml.safe_dump(SMALL))
    db = tmp_path / "r.sqlite"
    out = subprocess.run([*sweep_cmd(exp_path, db, 1), "--scheduler", address],
                         capture_output=True, text=True, timeout=120, check=False)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(message), out.stderr
    assert not db.exists()


def test_insecure_allows_tcp_to_another_machine(tmp_path):
    exp_path = tmp_path / "s.yaml"
    exp_path.write_text(yaml.safe_dump(SMALL))
    out = subprocess.run(  # 192.0.2.1 (TEST-NET-1) is never routed: the connection times out
        [*sweep_cmd(exp_path, tmp_path / "r.sqlite", 1), "--scheduler", "tcp://192.0.2.1:8786", "--insecure",
         "--connect-timeout", "1"],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert out.returncode == 2
    assert out.stderr.strip().splitlines()[-1].startswith("error: scheduler tcp://192.0.2.1:8786: cannot connect")


def test_check_scheduler_knows_this_machine():
    from encircle.experiments.sweep import check_scheduler

    for local in ("tcp://127.0.0.1:8786", "127.0.0.1:8786", "tcp://localhost:1", "tcp://[::1]:8786",
                  "tcp://127.3.4.5:8786"):
        assert check_scheduler(local) == local
    with pytest.raises(InputError, match="tcp:// to another machine"):
        check_scheduler("tcp://10.0.0.7:8786")
    assert check_scheduler("tcp://10.0.0.7:8786", insecure=True) == "tcp://10.0.0.7:8786"


@pytest.fixture
def tls_cluster(tmp_path):
    """A TLS-only scheduler and one worker on 127.0.0.1, and the certificate files (one
    self-signed certificate is the CA and every endpoint's)."""
    pytest.importorskip("distributed")
    import shutil

    if shutil.which("openssl") is None:
        pytest.skip("needs openssl to make a certificate")
    cert, key = tmp_path / "cert.pem", tmp_path / "key.pem"
    subprocess.run(["openssl", "req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", str(key), "-out", str(cert),
                    "-days", "2", "-subj", "/CN=encircle-test", "-addext", "subjectAltName=IP:127.0.0.1"],
                   check=True, capture_output=True, timeout=60)
    tls = ["--tls-ca-file", str(cert), "--tls-cert", str(cert), "--tls-key", str(key)]
    info = tmp_path / "scheduler.json"
    procs = [_start(["distributed.cli.dask_scheduler", "--host", "127.0.0.1", "--protocol", "tls", "--port", "0",
                     "--no-dashboard", "--scheduler-file", str(info), *tls])]
    try:
        deadline = time.monotonic() + 60
        while not info.exists() and time.monotonic() < deadline:
            assert procs[0].poll() is None, procs[0].stderr.read().decode()
            time.sleep(0.1)
        import json

        time.sleep(0.2)
        address = json.loads(info.read_text())["address"]
        assert address.startswith("tls://127.0.0.1:")
        procs.append(_start(["distributed.cli.dask_worker", address, "--nthreads", "1", "--no-nanny",
                             "--no-dashboard", "--host", "127.0.0.1", "--death-timeout", "60",
                             "--local-directory", str(tmp_path / "w"), *tls]))
        yield address, cert, key
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in procs:
            try:
                p.wait(15)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def test_a_tls_cluster_runs_the_sweep(tmp_path, tls_cluster):
    address, cert, key = tls_cluster
    exp_path = tmp_path / "s.yaml"
    exp_path.write_text(yaml.safe_dump(SMALL | {"seeds": 2}))
    db = tmp_path / "r.sqlite"
    out = subprocess.run(
        [*sweep_cmd(exp_path, db, 1), "--scheduler", address, "--tls-ca-file", str(cert), "--tls-cert", str(cert),
         "--tls-key", str(key), "--connect-timeout", "30"],
        capture_output=True, text=True, timeout=300, check=False,
    )
    assert out.returncode == 0, out.stderr
    assert _sweep_summary(out.stderr) == (8, 0)
    assert count_rows(db) == 8 and all(r["status"] == "ok" for r in rows_by_key(db).values())
    # without the client's certificate the same scheduler is refused before a connection
    plain = subprocess.run([*sweep_cmd(exp_path, tmp_path / "p.sqlite", 1), "--scheduler", address],
                           capture_output=True, text=True, timeout=120, check=False)
    assert plain.returncode == 2 and "tls:// needs --tls-ca-file" in plain.stderr


def test_two_batched_sweeps_on_one_database_run_every_trial_once(tmp_path):
    """The batched engine claims each trial as it packs it, like the executors."""
    exp_path = tmp_path / "shared-batched.yaml"
    data = {"name": "shared-batched", "scenarios": {"fig5": {"obstacles": 0}}, "seeds": 600, "max_time": 8}
    exp_path.write_text(yaml.safe_dump(data))
    total = len(load_experiment(exp_path).trials())
    db = tmp_path / "r.sqlite"
    ResultStore(db).close()
    sweeps = [subprocess.Popen(sweep_cmd(exp_path, db, 1, "auto"), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               text=True) for _ in range(2)]
    try:
        errs = [p.communicate(timeout=300)[1] for p in sweeps]
    finally:
        for p in sweeps:
            if p.poll() is None:
                p.kill()
                p.wait()
    assert all(p.returncode == 0 for p in sweeps), errs
    (ran_1, _), (ran_2, _) = (_sweep_summary(e) for e in errs)
    assert ran_1 + ran_2 == total
    assert count_rows(db) == total and set(rows_by_key(db)) == {t.key for t in load_experiment(exp_path).trials()}
    assert all(attempts == 1 for _, _, attempts in _claims(db).values())
