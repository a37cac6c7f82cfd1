"""The first run: the compile notice, and planner timing that never counts compilation."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import threading

import numpy as np
from numba import njit
from numba.core import event

from encircle import compiling
from encircle.sim import simulate, simulator
from encircle.strategies.greedy import Greedy


def test_notice_is_one_line_at_the_first_compilation(capsys, monkeypatch):
    if compiling._listener is not None:  # a CLI test of this process installed the real one: quiet it
        monkeypatch.setattr(compiling._listener, "shown", True)
    monkeypatch.setattr(compiling, "_shown", threading.Lock())  # this process may have printed it already
    listener = compiling._notice_listener()
    event.register("numba:compile", listener)
    try:
        njit(lambda x: x + 1)(1)
        njit(lambda x: x * 2.0)(1.0)
    finally:
        event.unregister("numba:compile", listener)
    assert capsys.readouterr().err == compiling.NOTICE + "\n"


def test_announce_compilation_installs_one_listener():
    compiling.announce_compilation()
    first = compiling._listener
    compiling.announce_compilation()
    assert compiling._listener is first


def test_cold_cache_prints_the_notice_once_and_a_warm_one_nothing(tmp_path):
    """A fresh NUMBA_CACHE_DIR: the first run says it compiles, the second is silent."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "numba-cache"))
    command = [sys.executable, "-m", "encircle", "run", "open", "--max-time", "0.3", "--json"]
    cold = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    assert cold.stderr.splitlines() == [compiling.NOTICE]
    warm = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    assert warm.stderr == ""
    untimed = [json.loads(run.stdout) for run in (cold, warm)]
    for metrics in untimed:
        metrics.pop("planner_ms_per_step")
    assert untimed[0] == untimed[1]


_WORKERS_COMPILE = """
import sys

from numba import njit

from encircle import compiling
from encircle.experiments.pool import worker_pool


def compile_one(x):
    return njit(lambda v: v + 1)(x)  # a new function: a compilation in the worker, every time


if __name__ == "__main__":
    compiling.announce_compilation()
    for start_method in sys.argv[1:]:
        with worker_pool(2, start_method) as pool:
            assert list(pool.map(compile_one, range(6))) == [1, 2, 3, 4, 5, 6]
"""


def test_workers_compiling_print_the_notice_once(tmp_path):
    """Workers' stderr is /dev/null: the driver prints the notice for them, once in all,
    through a pool of forked workers and a fork server's (which share its cache)."""
    script = tmp_path / "workers_compile.py"
    script.write_text(_WORKERS_COMPILE)
    done = subprocess.run(
        [sys.executable, str(script), "fork", "forkserver"], capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    assert done.stderr.splitlines() == [compiling.NOTICE]
    alone = subprocess.run([sys.executable, str(script)], capture_output=True, text=True, timeout=600)
    assert alone.returncode == 0 and alone.stderr == ""  # nothing compiled: nothing said


def test_no_compilation_inside_the_timed_planning(monkeypatch):
    """A strategy whose plan needs a kernel never compiled before: simulate compiles it
    while warming up, outside every interval of the planner clock."""
    log: list[str] = []

    @njit
    def nudge(p):  # compiled on the first plan (no cache: always a compilation)
        return p + 0.0

    class Compiling(Greedy):
        def plan(self, obs):
            nudge(np.zeros(2))
            return super().plan(obs)

    class Recorder(event.Listener):
        def on_start(self, ev):
            log.append("compile")

        def on_end(self, ev):
            pass

    def clock():
        log.append("tick")
        return 0.0

    monkeypatch.setattr(simulator, "_clock", clock)
    recorder = Recorder()
    event.register("numba:compile", recorder)
    try:
        simulate("open", Compiling(), max_time=0.5)
    finally:
        event.unregister("numba:compile", recorder)
    assert "compile" in log
    inside = False  # the clock ticks in pairs: the start and the end of each timed plan
    for entry in log:
        if entry == "tick":
            inside = not inside
        else:
            assert not inside, "a kernel compiled inside the planner's timed region"
