"""Fig. 5 in miniature: OA-ECBVC on `fig5` with 0, 16 and 32 obstacles, 40 seeds each.

    python benchmarks/fig5.py                    # the default shrink rule
    python benchmarks/fig5.py --shrink-study     # also the alternatives for D (Eq. 15)

Prints, per obstacle count, the capture rate, the mean capture time t_c over captured
trials, escapes, timeouts and collisions (which must be 0). ``--shrink-study`` runs the
same seeds under each candidate shrink rule, the measurement behind the default.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from concurrent.futures import ProcessPoolExecutor

from encircle.experiments.trials import TrialSpec, run_trial

RULES = {
    "speed ×1.0 (default)": {"shrink": "speed", "shrink_gain": 1.0},
    "speed ×0.5": {"shrink": "speed", "shrink_gain": 0.5},
    "speed ×2.0": {"shrink": "speed", "shrink_gain": 2.0},
    "displacement ×1.0": {"shrink": "displacement", "shrink_gain": 1.0},
}
FLOORS = {
    "Eq. 8 alone (paper)": {"encircle_min_half": None},
    "Δ ≥ 0.5 m while encircling (default)": {"encircle_min_half": 0.5},
    "Δ ≥ 1 m while encircling": {"encircle_min_half": 1.0},
    "Δ ≥ 2 m while encircling": {"encircle_min_half": 2.0},
    "Δ ≥ 4 m while encircling": {"encircle_min_half": 4.0},
}


def table(label: str, counts, seeds, params, jobs: int) -> None:
    specs = [
        TrialSpec.make("fig5", s, scenario_params={"obstacles": m}, pursuer_params=params) for m in counts for s in seeds
    ]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(jobs) as pool:
        rows = list(pool.map(run_trial, specs, chunksize=8))
    wall = time.perf_counter() - t0
    print(f"\n{label}   ({len(specs)} trials in {wall:.1f} s on {jobs} processes)")
    print(f"{'obstacles':>9} {'capture rate':>13} {'mean t_c [s]':>13} {'escapes':>8} {'timeouts':>9} {'collisions':>11}")
    for m in counts:
        sub = [r for spec, r in zip(specs, rows) if dict(spec.scenario_params)["obstacles"] == m]
        caught = [r["capture_time"] for r in sub if r["captured"]]
        rate = len(caught) / len(sub)
        mean_tc = statistics.mean(caught) if caught else float("nan")
        print(
            f"{m:9d} {rate:13.3f} {mean_tc:13.2f} {sum(r['escaped'] for r in sub):8d} "
            f"{sum(r['timed_out'] for r in sub):9d} {sum(r['collisions'] for r in sub):11d}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--shrink-study", action="store_true", help="compare rules for D (Eq. 15)")
    ap.add_argument("--floor-study", action="store_true", help="compare floors on E while encircling")
    args = ap.parse_args()
    seeds = range(args.seeds)
    counts = (0, 16, 32)
    if args.shrink_study or args.floor_study:
        for label, params in (RULES if args.shrink_study else FLOORS).items():
            table(label, counts, seeds, params, args.jobs)
    else:
        table("oa-ecbvc vs voronoi-centroid", counts, seeds, {}, args.jobs)


if __name__ == "__main__":
    main()
