"""Robot models and uncertainty on ``fig5`` with 16 obstacles: two tables.

1. single integrator vs triple integrator vs differential drive, same seeds:
   capture rate, mean t_c, collisions, fallbacks of the receding-horizon planner;
2. collisions and capture rate against the sensing noise σ ∈ {0, 0.02, 0.05, 0.1} m
   (single integrator, noise truncated at 2σ), without and with radii inflated by 2σ.

    python benchmarks/dynamics.py [--seeds 40] [--noise-seeds 40] [--max-time 60]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from encircle import simulate
from encircle.experiments.trials import TrialSpec, run_trial
from encircle.world import load_scenario


def _row(name: str, ms: list[dict]) -> str:
    tc = [m["capture_time"] for m in ms if m["captured"]]
    fb = [m.get("fallbacks") for m in ms if m.get("fallbacks") is not None]
    rate = np.mean([m["captured"] for m in ms])
    return (
        f"| {name:<12} | {len(ms):>6} | {rate:>7.0%} | {np.mean(tc) if tc else float('nan'):>7.1f} | "
        f"{sum(m['collisions'] for m in ms):>10} | {(sum(fb) if fb else '—')!s:>9} |"
    )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=40)
    ap.add_argument("--noise-seeds", type=int, default=40)
    ap.add_argument("--max-time", type=float, default=None)
    ap.add_argument("--models", default="single,triple,unicycle", help="rows of the first table ('' to skip it)")
    ap.add_argument("--noise-dynamics", default="single", help="robot model of the noise table ('' to skip it)")
    args = ap.parse_args()
    t0 = time.perf_counter()
    models = [m for m in args.models.split(",") if m]
    if models:
        print(f"fig5, 16 obstacles, oa-ecbvc vs voronoi-centroid, seeds 0..{args.seeds - 1}")
        print("| dynamics     | trials | capture | t_c [s] | collisions | fallbacks |")
        print("|--------------|--------|---------|---------|------------|-----------|")
    for dyn in models:
        ms = [
            run_trial(TrialSpec.make("fig5", s, scenario_params={"obstacles": 16}, dynamics=dyn, max_time=args.max_time))
            for s in range(args.seeds)
        ]
        print(_row(dyn, ms), flush=True)
    if not args.noise_dynamics:
        return
    print()
    print(f"sensing noise ({args.noise_dynamics}, |ε| ≤ 2σ), seeds 0..{args.noise_seeds - 1}")
    print("| σ [m] | inflation [m] | capture | t_c [s] | collisions | trials with a collision |")
    print("|-------|---------------|---------|---------|------------|-------------------------|")
    for sigma in (0.0, 0.02, 0.05, 0.1):
        for inflate in (False, True):
            if sigma == 0.0 and inflate:
                continue
            ms = []
            for s in range(args.noise_seeds):
                sc = load_scenario("fig5", seed=s, obstacles=16)
                unc = {"position_noise": sigma, "noise_bound": 2 * sigma} if sigma > 0 else None
                if unc and inflate:
                    unc["error_bound"] = 2 * sigma
                ms.append(simulate(sc, seed=s, max_time=args.max_time, uncertainty=unc, dynamics=args.noise_dynamics).metrics.to_dict())
            tc = [m["capture_time"] for m in ms if m["captured"]]
            hit = sum(m["collisions"] > 0 for m in ms)
            print(
                f"| {sigma:<5} | {2 * sigma if inflate else 0.0:<13} | {np.mean([m['captured'] for m in ms]):>7.0%} | "
                f"{np.mean(tc) if tc else float('nan'):>7.1f} | {sum(m['collisions'] for m in ms):>10} | {hit:>23} |",
                flush=True,
            )
    print(f"\n({time.perf_counter() - t0:.0f} s)")


if __name__ == "__main__":
    main()
