"""Tune a pursuer strategy's parameters on the tuning seeds (never the evaluation seeds).

    python benchmarks/strongest_tuning.py blockade --jobs 2         # the project's own
    python benchmarks/strongest_tuning.py oavc sh am greedy --jobs 2  # the baselines
    python benchmarks/strongest_tuning.py sh --seeds 1000:1100 --settings open,fig5-16,large-world

For the default point of the strategy's grid (GRIDS below: the paper's default first;
for ``blockade``, the chosen default) and each axis varied alone from it (``--full``:
every point; ``--set KEY=VALUE`` fixes an axis, for a second round from the first
round's best) it runs every setting × evader (default ``open`` and ``fig5``-16 against
the four evaders) on the same tuning seeds (default 1000–1049; the evaluation uses 0–99)
and prints captures and the score: mean t_c with a trial that does not capture counted
as max_time (so capturing more always scores better than capturing sooner). The best
point (lowest score, ties to the default) is printed last; it is chosen once for all
settings. Deterministic: the same command prints the same table, for any ``--jobs``.
"""

from __future__ import annotations

import argparse
import itertools
import math
from multiprocessing import Pool

from encircle.experiments.compare import parse_seeds
from encircle.experiments.trials import TrialSpec, run_trial
from encircle.settings import parse_items

#: Tuning settings: (scenario, its parameters, dynamics).
SETTINGS = {
    "open": ("open", {}, "single"),
    "fig5-0": ("fig5", {"obstacles": 0}, "single"),
    "fig5-16": ("fig5", {"obstacles": 16}, "single"),
    "fig5-32": ("fig5", {"obstacles": 32}, "single"),
    "forest-random": ("forest-random", {}, "single"),
    "large-world": ("large-world", {}, "single"),
    "fig5-16-triple": ("fig5", {"obstacles": 16}, "triple"),
    "fig5-16-unicycle": ("fig5", {"obstacles": 16}, "unicycle"),
}

#: The look-ahead of the projected laws (blockade, sh, am, greedy) [s], None for one step:
#: tuned per dynamics (movers that plan over a horizon want a goal further out).
LOOKAHEADS = [None, 0.5, 1.0, 2.0, 4.0, 8.0]

#: The score of a trial that does not capture [s] (max_time of every tuning setting).
MISSED = 120.0

#: Each strategy's search grid; the first point of every axis is the paper's default.
GRIDS = {
    "blockade": {
        "lead_max": [4.0, 0.0, 1.0, 2.0],
        "spread": [0.0, 0.25, 0.5, 1.0],
        "cell_weight": [0.0, 0.1, 0.3],
        "escape_weight": [8.0, 0.0, 2.0, 4.0, 16.0],
        "lead_radius": [True, False],
        "lookahead": LOOKAHEADS,
    },
    "oavc": {"sigma": [2.0, 0.1, 0.125, 0.25, 0.5, 1.0, 4.0]},
    "sh": {
        "deviation": [math.pi / 2, math.pi / 4, math.pi / 8, math.pi / 16, 0.0],
        "gain": [1.0, 2.0, 4.0],
        "lookahead": LOOKAHEADS,
    },
    "am": {"lookahead": LOOKAHEADS},  # AM has no gain to tune (only the look-ahead of the projection)
    "greedy": {"lookahead": LOOKAHEADS},
    "oa-ecbvc": {"shrink_gain": [1.0]},
}


def points(grid: dict, full: bool = False) -> list[dict]:
    """The default point, then each axis varied alone (``full``: the whole product)."""
    keys = list(grid)
    if full:
        return [dict(zip(keys, values)) for values in itertools.product(*(grid[k] for k in keys))]
    default = {k: grid[k][0] for k in keys}
    return [default] + [default | {k: v} for k in keys for v in grid[k][1:]]


def _trial(args) -> tuple[bool, float]:
    strategy, params, scenario, sparams, dynamics, evader, seed = args
    spec = TrialSpec.make(
        scenario, seed, strategy, evader, scenario_params=sparams, pursuer_params=params, dynamics=dynamics
    )
    m = run_trial(spec)
    return bool(m["captured"]), float(m["capture_time"]) if m["captured"] else MISSED


def score(strategy: str, params: dict, settings: list[str], evaders: list[str], seeds: list[int], pool=None):
    """(captures, trials, score [s]) of one point over settings × evaders × seeds."""
    pp = {k: v for k, v in params.items() if v is not None}
    work = [(strategy, pp, *SETTINGS[s], e, seed) for s in settings for e in evaders for seed in seeds]
    results = list(pool.map(_trial, work) if pool else map(_trial, work))
    return sum(c for c, _ in results), len(results), sum(t for _, t in results) / len(results)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("strategies", nargs="+", choices=sorted(GRIDS))
    ap.add_argument("--seeds", default="1000:1050")
    ap.add_argument("--settings", default="open,fig5-16")
    ap.add_argument("--evaders", default="voronoi-centroid,flee-nearest,gap-seeking,predictive")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (the table is the same for any)")
    ap.add_argument("--full", action="store_true", help="the whole grid, not one axis at a time")
    ap.add_argument("--axes", help="vary only these axes (comma-separated), the others at their default")
    ap.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="fix a parameter (after a first round)"
    )
    args = ap.parse_args()
    seeds = parse_seeds(args.seeds)
    settings = args.settings.split(",")
    evaders = args.evaders.split(",")
    fixed = parse_items(args.set, "--set")
    pool = Pool(args.jobs) if args.jobs > 1 else None
    for strategy in args.strategies:
        print(f"## {strategy}: settings {settings}, evaders {evaders}, seeds {args.seeds}")
        best = None
        axes = args.axes.split(",") if args.axes else list(GRIDS[strategy])
        grid = {k: ([fixed[k]] if k in fixed else v if k in axes else v[:1]) for k, v in GRIDS[strategy].items()}
        for params in points(grid, args.full):
            c, n, s = score(strategy, params, settings, evaders, seeds, pool)
            print(f"{params}  captured {c}/{n}  score {s:.2f} s", flush=True)
            if best is None or s < best[1] - 1e-9:
                best = (params, s)
        print(f"best {strategy}: {best[0]}  score {best[1]:.2f} s\n", flush=True)


if __name__ == "__main__":
    main()
