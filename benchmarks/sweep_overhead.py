"""What the sweep machinery costs per trial, and the wall time of the Fig. 5 recipe.

    python benchmarks/sweep_overhead.py              # overhead, then the recipe paper/fig5
    python benchmarks/sweep_overhead.py --no-fig5    # overhead only
    python benchmarks/sweep_overhead.py --trials 1000 --jobs 2

Overhead: a sweep of N very short trials (``open``, 3 steps each) into a fresh
database. Per trial it is the core time not spent in the simulation,
``(jobs × wall − Σ sim_time_s) / N``, where ``sim_time_s`` is run_trial's own timing of
the simulation loop; so it includes scenario building, pickling, the pool's queues,
the SQLite commit of each row and the progress callback. Printed with and without the
pool's start-up (steady state: from the first stored trial to the last), and for a pool
also the driver's own CPU time per trial, which other load on the machine does not
inflate (wall-clock shares do: on a busy machine sim_time_s grows and the steady figure
can even turn negative). Then the whole
``fig5.yaml`` recipe (720 trials: 9 obstacle counts × 40 seeds × OA-ECBVC and OAVC) on
``--jobs`` local processes. Both run with ``engine="simulate"`` (the process pool's
machinery); ``benchmarks/batch.py`` times the recipe through the batched engine.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from encircle.experiments.spec import experiment_from_dict, load_experiment
from encircle.experiments.sweep import run_sweep

RECIPE = "paper/fig5"  # the shipped recipe (encircle recipes)


def overhead(n: int, jobs: int, tmp: Path) -> None:
    exp = experiment_from_dict(
        {"name": f"overhead-{jobs}", "scenarios": ["open"], "seeds": n, "max_time": 0.3}
    )
    stamps, sims, own = [], [], []

    def on_result(spec, outcome):
        stamps.append(time.perf_counter())
        sims.append(outcome["sim_time_s"])
        own.append(outcome["wall_time_s"])

    t0, c0 = time.perf_counter(), time.process_time()
    summary = run_sweep(exp, tmp / f"overhead-{jobs}.sqlite", jobs=jobs, on_result=on_result, engine="simulate")
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    assert summary.ran == n and summary.failed == 0
    total = (jobs * wall - sum(sims)) / n
    steady = (jobs * (stamps[-1] - stamps[0]) - sum(sims[1:])) / (n - 1)
    machinery = (jobs * (stamps[-1] - stamps[0]) - sum(own[1:])) / (n - 1)
    print(
        f"jobs={jobs}: {n} trials in {wall:.2f} s; mean sim_time_s {1e3 * sum(sims) / n:.2f} ms; "
        f"overhead per trial {1e3 * total:.2f} ms with start-up, {1e3 * steady:.2f} ms steady "
        f"({1e3 * machinery:.2f} ms beyond run_trial's own wall time)"
    )
    if jobs > 1:
        print(
            f"  the driver's own CPU per trial (dispatch, result, commit): {1e3 * cpu / n:.2f} ms; "
            f"first trial stored {stamps[0] - t0:.2f} s after the start (the pool's start-up)"
        )


def fig5(jobs: int, tmp: Path) -> None:
    exp = load_experiment(RECIPE)
    t0 = time.perf_counter()
    summary = run_sweep(exp, tmp / "fig5.sqlite", jobs=jobs, engine="simulate")
    wall = time.perf_counter() - t0
    print(f"fig5.yaml: {summary.ran} trials on {jobs} processes in {wall:.1f} s ({summary.failed} failed)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=400)
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--no-fig5", action="store_true")
    args = ap.parse_args()
    print(f"{os.cpu_count()} cores")
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        run_sweep(experiment_from_dict({"name": "warm", "scenarios": ["open"], "seeds": 1}), tmp / "w.sqlite")
        for jobs in sorted({1, args.jobs}):
            overhead(args.trials, jobs, tmp)
        if not args.no_fig5:
            fig5(args.jobs, tmp)


if __name__ == "__main__":
    main()
