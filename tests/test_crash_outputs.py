"""``kill -9`` at random moments during ``run --save``, ``run --html`` and ``export``
leaves at each output path either nothing or a complete file that reads back (the old
file, when there was one). Only the hidden temporary file of an interrupted write may
be left beside it."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from fuzz_driver import check_file

TRIES = 4


def _start(args: list[str], cwd: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "encircle", *args], cwd=cwd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        env=os.environ | {"MPLBACKEND": "Agg"},
    )  # fmt: skip


def _full_run(args: list[str], cwd: Path) -> float:
    t0 = time.monotonic()
    assert _start(args, cwd).wait(timeout=300) == 0
    return time.monotonic() - t0


@pytest.fixture(scope="module")
def db(tmp_path_factory) -> Path:
    from encircle.experiments.spec import experiment_from_dict
    from encircle.experiments.sweep import run_sweep

    path = tmp_path_factory.mktemp("db") / "results.sqlite"
    run_sweep(experiment_from_dict({"name": "crash", "scenarios": "open", "seeds": 6, "max_time": 0.5}), path)
    return path


@pytest.mark.parametrize(
    "args, outputs",
    [
        (["run", "forest", "--max-time", "30", "--save", "run.npz"], ["run.npz"]),
        (["run", "forest", "--max-time", "30", "--html", "run.html"], ["run.html"]),
        (["export", "DB", "--parquet", "out"], ["out/trials.parquet", "out/experiments.parquet"]),
    ],
    ids=["save", "html", "export"],
)
def test_kill_9_leaves_no_file_or_a_complete_one(tmp_path, db, args, outputs):
    args = [str(db) if a == "DB" else a for a in args]
    rng = random.Random(f"{args}")
    full = _full_run(args, tmp_path)  # also the "old" files the later kills must not damage
    for p in outputs:
        check_file(tmp_path / p)
    for attempt in range(TRIES):
        work = tmp_path / f"try{attempt}"
        work.mkdir()
        if attempt % 2:  # half the tries have an old file at each path
            for p in outputs:
                (work / p).parent.mkdir(exist_ok=True)
                os.link(tmp_path / p, work / p)
        proc = _start(args, work)
        time.sleep(rng.uniform(0.3, full))  # the writing happens in the last part
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=60)
        for p in outputs:
            target = work / p
            if target.exists():
                check_file(target)
            else:
                assert not attempt % 2, f"kill -9 removed the old {p}"
        names = [q.name for q in work.rglob("*") if q.is_file()]
        stray = [n for n in names if n not in {Path(p).name for p in outputs}]
        assert all(n.startswith(".") and ".tmp" in n for n in stray), stray
