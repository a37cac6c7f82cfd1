"""Env-steps per second of the batched engine (``encircle.batch``) beside ``simulate`` and
the PettingZoo ``ParallelEnv``, the Fig. 5 recipe through the batch, and peak memory.

    python benchmarks/batch.py            # B = 1, 64, 1024, 8192 and the Fig. 5 recipe
    python benchmarks/batch.py --quick    # B = 1, 64, 256; no recipe; fewer reference steps
    python benchmarks/batch.py --threads 1
    python benchmarks/batch.py --recipe-both   # the recipe through simulate too (--jobs = threads)
    python benchmarks/batch.py --quick --batch-only --pursuers sh --evader gap-seeking   # another pair
    python benchmarks/batch.py --cold     # first use of run_batch from an empty numba cache

Every case is ``fig5`` with 16 obstacles and 4 pursuers, OA-ECBVC against the
voronoi-centroid evader (the batch cases: ``--pursuers``/``--evader``), seeds 0..B−1
(each trial runs to its end: capture, escape or 120 s). A batch's env-steps/s is its
trials' steps over the compiled loop's wall time;
"with packing" adds the per-trial Python set-up (strategies, packed obstacles), and
building the scenarios themselves is timed apart. ``simulate`` runs the same scenes one
after another; the ParallelEnv case is ``benchmarks/env_steps.py``'s "evader learning vs
OA-ECBVC" (random actions). Peak memory is ``ru_maxrss`` of this process after the
largest batch. The machine's load (``os.getloadavg``) is printed first and last: on a
shared machine the figures move with it.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

import encircle
from encircle.batch import BatchTrial, run_batch, set_threads
from encircle.world import load_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
from env_steps import env_rate

RECIPE = "paper/fig5"  # the shipped recipe (encircle recipes)


def load() -> str:
    one, five, fifteen = os.getloadavg()
    return f"load average {one:.2f} {five:.2f} {fifteen:.2f} on {os.cpu_count()} cores"


Pair = tuple[str | None, str | None]


def scenes(count: int, first: int = 0, pair: Pair = (None, None)) -> tuple[list[BatchTrial], float]:
    t0 = time.perf_counter()
    trials = [BatchTrial(load_scenario("fig5", seed=s, obstacles=16), s, *pair) for s in range(first, first + count)]
    return trials, time.perf_counter() - t0


def batch_case(size: int, threads: int | None, pair: Pair = (None, None)) -> str:
    repeats = 1 if size > 1 else 32  # B = 1: many single-trial batches, one after another
    trials, building = scenes(size * repeats, pair=pair)
    steps = loop = whole = 0.0
    for r in range(repeats):
        result = run_batch(trials[r * size : (r + 1) * size], threads=threads)
        steps += float(result.steps.sum())
        loop += result.loop_time_s
        whole += result.wall_time_s
    return (
        f"  batch B = {size:5d}: {steps / loop:9.0f} env-steps/s ({steps / whole:7.0f} with packing; "
        f"{steps:,.0f} steps; scenarios built in {building:.1f} s)"
    )


def simulate_rate(trials: list[BatchTrial]) -> float:
    done = elapsed = 0.0
    for t in trials:
        t0 = time.perf_counter()
        r = encircle.simulate(t.scenario, seed=t.seed)
        elapsed += time.perf_counter() - t0
        done += r.metrics.steps
    return done / elapsed


def recipe(threads: int, engine: str = "batch") -> str:
    from encircle.experiments.spec import load_experiment
    from encircle.experiments.sweep import run_sweep

    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        summary = run_sweep(load_experiment(RECIPE), Path(tmp) / "fig5.sqlite", jobs=threads, engine=engine)
        wall = time.perf_counter() - t0
    return f"  Fig. 5 recipe ({summary.ran} trials, --engine {engine}, --jobs {threads}): {wall:.1f} s end to end"


COLD = """
import resource, sys, time
from encircle.batch import BatchTrial, run_batch
from encircle.world import load_scenario
trials = [BatchTrial(load_scenario("fig5", seed=0, obstacles=16), 0, max_time=2.0)]
cpu, t0 = resource.getrusage(resource.RUSAGE_SELF).ru_utime, time.perf_counter()
run_batch(trials, threads=1)
print(f"{time.perf_counter() - t0:.1f} {resource.getrusage(resource.RUSAGE_SELF).ru_utime - cpu:.1f}")
"""


def cold_start() -> str:
    """The first run_batch of a fresh process with an empty numba cache: it compiles the
    whole compiled loop (every rule is in it, whatever the pair)."""
    import subprocess

    with tempfile.TemporaryDirectory() as cache:
        env = os.environ | {"NUMBA_CACHE_DIR": cache}
        out = subprocess.run([sys.executable, "-c", COLD], env=env, check=True, capture_output=True, text=True)
    wall, cpu = out.stdout.split()
    return f"  first run_batch, empty numba cache: {wall} s wall, {cpu} s CPU"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller batches, no Fig. 5 recipe")
    ap.add_argument("--threads", type=int, default=None, help="threads of the batch [default: every core]")
    ap.add_argument("--recipe-both", action="store_true", help="also run the Fig. 5 recipe through simulate")
    ap.add_argument("--pursuers", default="oa-ecbvc", help="the batch cases' pursuer strategy [oa-ecbvc]")
    ap.add_argument("--evader", default="voronoi-centroid", help="the batch cases' evader strategy [voronoi-centroid]")
    ap.add_argument("--batch-only", action="store_true", help="only the batch cases (no simulate, env or recipe)")
    ap.add_argument("--cold", action="store_true", help="only time the first run_batch from an empty numba cache")
    args = ap.parse_args()
    if args.cold:
        print(f"{load()}\n{cold_start()}\n  {load()}")
        return
    threads = set_threads(args.threads)
    sizes = [1, 64, 256] if args.quick else [1, 64, 1024, 8192]
    pair = (args.pursuers, args.evader)
    print(f"fig5, 16 obstacles, 4 pursuers, {args.pursuers} vs {args.evader} (batch); {threads} threads; {load()}")
    warm, _ = scenes(2, 10_000, pair)
    run_batch(warm, threads=threads)  # compile or load the kernels
    if args.batch_only:
        for size in sizes:
            print(batch_case(size, threads, pair), flush=True)
        print(f"  {load()}")
        return
    encircle.simulate(warm[0].scenario, seed=warm[0].seed)
    env_rate(["evader_0"], 50, 0)
    reference, _ = scenes(4 if args.quick else 12, 20_000)
    print(f"  {'encircle.simulate (one trial after another)':40s}: {simulate_rate(reference):9.0f} env-steps/s")
    env_steps = 500 if args.quick else 2000
    rate = env_rate(["evader_0"], env_steps, 100)
    print(f"  {'ParallelEnv, evader learning vs OA-ECBVC':40s}: {rate:9.0f} env-steps/s")
    if not args.quick:
        print(recipe(threads), flush=True)
        if args.recipe_both:
            print(recipe(threads, "simulate"), flush=True)
    for size in sizes:
        print(batch_case(size, threads, pair), flush=True)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024**2  # KiB on Linux
    print(f"  peak memory (ru_maxrss) after B = {sizes[-1]}: {peak:.2f} GiB")
    print(f"  {load()}")


if __name__ == "__main__":
    main()
