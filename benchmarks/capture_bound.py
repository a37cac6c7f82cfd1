"""How far each strategy's captures are from the fastest capture of the same evader path.

    python benchmarks/capture_bound.py fig5 --param obstacles=16 --evader voronoi-centroid
    python benchmarks/capture_bound.py open --evader predictive --strategies blockade,greedy --seeds 0:100

For every captured trial it takes the path e(t) the evader actually ran and the hindsight
bound (:func:`encircle.experiments.bounds.hindsight_time`)

    t_lb = the first sample t with  min_i ‖p_i(0) − e(t)‖ − r_c ≤ v_p · t,

the earliest moment any pursuer, flying straight at full speed from its start through no
obstacle, could be within r_c of that path: no team could have caught *that* path sooner.
Per strategy it prints Σ t_c / Σ t_lb over its captures (1 is the hindsight optimum) and
the mean of the per-trial ratios. A strategy whose Σ t_c is within a factor f of its own
bound cannot be beaten by more than f on the paths it faced; a rival can do better only
by making the evader run a different path (the evader reacts to the pursuers).

Extra parameters as ``--param oavc.sigma=0.25`` (strategy.key=value).
"""

from __future__ import annotations

import argparse

import numpy as np

import encircle
from encircle.experiments.bounds import hindsight_time
from encircle.experiments.compare import parse_seeds
from encircle.settings import parse_items
from encircle.world import load_scenario


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenario")
    ap.add_argument("--param", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--evader", default="voronoi-centroid")
    ap.add_argument("--strategies", default="blockade,oavc,sh,greedy,am")
    ap.add_argument("--seeds", default="0:100")
    args = ap.parse_args()
    scenario_params: dict = {}
    strategy_params: dict[str, dict] = {}
    for key, value in parse_items(args.param, "--param").items():
        name, _, sub = key.rpartition(".")
        (strategy_params.setdefault(name, {}) if name else scenario_params)[sub] = value
    seeds = parse_seeds(args.seeds)
    print(f"{args.scenario} {scenario_params} evader {args.evader}, seeds {args.seeds}")
    print("| strategy | captured | Σ t_c [s] | Σ t_lb [s] | Σ t_c / Σ t_lb | mean t_c / t_lb |")
    print("|---|---|---|---|---|---|")
    for name in args.strategies.split(","):
        tc, lb = [], []
        for seed in seeds:
            sc = load_scenario(args.scenario, seed=seed, **scenario_params)
            r = encircle.simulate(sc, name, args.evader, seed=seed, pursuer_params=strategy_params.get(name))
            if r.metrics.captured:
                tc.append(r.metrics.capture_time)
                lb.append(hindsight_time(r.trajectory))
                assert lb[-1] <= tc[-1] + 1e-9, (name, seed, lb[-1], tc[-1])
        tc_a, lb_a = np.array(tc), np.maximum(np.array(lb), 1e-9)
        print(
            f"| {name} | {len(tc)}/{len(seeds)} | {tc_a.sum():.1f} | {lb_a.sum():.1f} | "
            f"{tc_a.sum() / lb_a.sum():.3f} | {np.mean(tc_a / lb_a):.3f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
