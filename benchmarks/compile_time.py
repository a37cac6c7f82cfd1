"""First-use time of every compiled path, from a cold numba cache (issue 23, item 5).

Each path runs in a fresh Python process with ``NUMBA_CACHE_DIR`` pointing at a fresh
empty directory, so its first call compiles every kernel it needs; the same call is
then repeated in that process (warm: the kernels are in memory), and once more in a
second fresh process that reads the cache the first one wrote (cached: the kernels
are loaded from disk, as on every run after the first).

    python benchmarks/compile_time.py                 # every path
    python benchmarks/compile_time.py --paths sensing run_batch
    python benchmarks/compile_time.py --list

Columns: ``cold`` the first call with an empty cache [s] (compiling + running),
``warm`` the same call again in that process [s] (running only), ``compile`` their
difference (the wait the first use adds), ``cpu`` that difference in this process's
CPU time (what it is on an idle machine, as numba compiles on one thread), ``cached`` the first call in a new process
with the cache filled [s] (loading + running), and ``kernels`` how many numba
compilations the cold call started (``numba:compile`` events, one per kernel and
signature). Imports are not timed. ``--top N`` lists each path's N compilations that
took longest on their own (a caller's time less its callees' compilations), with their
argument types: where a kernel appears twice, it was compiled for two signatures. The
target (issue 23) is no ``compile`` over 15 s.
Run it ``nice``d: every path compiles on one core.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap

#: Each path: the imports (not timed) and the call whose first use is timed. Every call
#: is short (a few simulated seconds): the compiled code, not the simulation, is timed.
PATHS: dict[str, tuple[str, str]] = {
    "single": (
        "import encircle",
        "encircle.simulate('fig5', seed=0, max_time=1.0)",
    ),
    "unicycle": (
        "import encircle",
        "encircle.simulate('fig5', seed=0, max_time=1.0, dynamics='unicycle')",
    ),
    "triple": (
        "import encircle",
        "encircle.simulate('fig5', seed=0, max_time=0.5, dynamics='triple')",
    ),
    "evaders": (
        "import encircle",
        "encircle.simulate('multi-fig5', seed=0, max_time=1.0)",
    ),
    "sensing": (
        "import encircle\nsc = encircle.load_scenario('fig5', seed=0, sensing_range=6.0, communication='multi-hop')",
        "encircle.simulate(sc, seed=0, max_time=1.0)",
    ),
    "run_batch": (
        "import encircle\n"
        "from encircle.batch import BatchTrial, run_batch\n"
        "trials = [BatchTrial(encircle.load_scenario('fig5', seed=s), s, max_time=1.0) for s in range(2)]",
        "run_batch(trials, threads=1)",
    ),
    "vector_env": (
        "import gymnasium\nfrom encircle.envs import EnvConfig",
        "envs = gymnasium.make_vec('encircle.envs:encircle/Evader-v0', num_envs=2, scenario='fig5',\n"
        "                          config=EnvConfig(safe_actions=True), backend='batch')\n"
        "envs.reset(seed=0)\n"
        "for _ in range(5):\n"
        "    envs.step(envs.action_space.sample())",
    ),
}

_RUNNER = """
import json, sys, time
from numba.core import event

class Count(event.Listener):
    # each compilation's own time (its callees' compilations, nested inside, subtracted)
    def __init__(self):
        self.started, self.stack, self.own = 0, [], {{}}
    def on_start(self, ev):
        self.started += 1
        self.stack.append([time.perf_counter(), 0.0])
    def on_end(self, ev):
        t0, inner = self.stack.pop()
        took = time.perf_counter() - t0
        if self.stack:
            self.stack[-1][1] += took
        d = ev.data["dispatcher"]
        key = f"{{d.py_func.__module__}}.{{d.py_func.__qualname__}}{{tuple(ev.data['args'])}}"
        self.own[key] = self.own.get(key, 0.0) + took - inner

{setup}
count = Count()
event.register("numba:compile", count)

def call():
{call}

c0, t0 = time.process_time(), time.perf_counter(); call(); first = time.perf_counter() - t0
first_cpu = time.process_time() - c0
kernels = count.started
c0, t0 = time.process_time(), time.perf_counter(); call(); again = time.perf_counter() - t0
again_cpu = time.process_time() - c0
top = sorted(count.own.items(), key=lambda kv: -kv[1])
print(json.dumps({{"first": first, "again": again, "cpu": first_cpu - again_cpu, "kernels": kernels, "top": top}}))
"""


def run_path(name: str, cache: str) -> dict:
    """Times of path ``name`` in a fresh process whose numba cache is ``cache``."""
    setup, call = PATHS[name]
    source = _RUNNER.format(setup=setup, call=textwrap.indent(call, "    "))
    env = dict(os.environ, NUMBA_CACHE_DIR=cache)
    done = subprocess.run([sys.executable, "-c", source], env=env, capture_output=True, text=True)
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise SystemExit(f"{name}: the path failed: {last}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--paths", nargs="+", choices=sorted(PATHS), default=list(PATHS), metavar="PATH")
    parser.add_argument("--list", action="store_true", help="print each path's call and stop")
    parser.add_argument("--top", type=int, default=0, help="also print each path's N slowest compilations")
    args = parser.parse_args()
    if args.list:
        for name, (_, call) in PATHS.items():
            print(f"{name:11s} {call.splitlines()[0]}")
        return
    one, five, fifteen = os.getloadavg()
    print(f"load average {one:.2f} {five:.2f} {fifteen:.2f} on {os.cpu_count()} cores; python {sys.version.split()[0]}")
    print(
        f"{'path':11s} {'cold [s]':>9s} {'warm [s]':>9s} {'compile [s]':>12s} {'cpu [s]':>8s} "
        f"{'cached [s]':>11s} {'kernels':>8s}"
    )
    worst = worst_cpu = 0.0
    for name in args.paths:
        with tempfile.TemporaryDirectory(prefix="encircle-numba-") as cache:
            cold = run_path(name, cache)
            cached = run_path(name, cache)
        compile_s = cold["first"] - cold["again"]
        worst = max(worst, compile_s)
        worst_cpu = max(worst_cpu, cold["cpu"])
        print(
            f"{name:11s} {cold['first']:9.1f} {cold['again']:9.2f} {compile_s:12.1f} {cold['cpu']:8.1f} "
            f"{cached['first']:11.2f} {cold['kernels']:8d}",
            flush=True,
        )
        for key, own in cold["top"][: args.top]:
            print(f"    {own:6.2f} s  {key}")
    one, five, fifteen = os.getloadavg()
    print(f"longest first-use compile: {worst:.1f} s wall, {worst_cpu:.1f} s CPU (target: at most 15 s)")
    print(f"load average {one:.2f} {five:.2f} {fifteen:.2f} at the end")


if __name__ == "__main__":
    main()
