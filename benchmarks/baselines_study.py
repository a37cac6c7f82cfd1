"""Why OA-ECBVC is slower than the baselines in `encircle compare`: the experiments behind
docs/baselines.md ("Measured").

    python benchmarks/baselines_study.py shrink      # rule D variants (via --param)
    python benchmarks/baselines_study.py phase       # Eq. (15) shrink from the first step
    python benchmarks/baselines_study.py world       # the evader's cell in a 100 m box
    python benchmarks/baselines_study.py ebox        # the evader's cell bounded by E (Eq. 12)
    python benchmarks/baselines_study.py flee        # the flee-nearest evader
    python benchmarks/baselines_study.py all

Each prints, per strategy on the same 100 seeds: captures with the Wilson interval, mean
t_c, the paired t_c ratio against the first strategy, escapes, timeouts and
encirclements. The variants registered here (``x-early``, ``x-voronoi-e``) are
experiments, not options of the library.
"""

from __future__ import annotations

import argparse
import dataclasses
from multiprocessing import Pool

import numpy as np

import encircle
from encircle.cells import eq8_half, evader_cell_kernel, project_into
from encircle.core import Plan
from encircle.experiments.stats import paired_ratio, wilson_interval
from encircle.strategies.evaders import VoronoiCentroid
from encircle.strategies.oa_ecbvc import CAPTURING, OAECBVC
from encircle.world import load_scenario
from encircle.world.scenario import Box

BIG_WORLD = (-40.0, -40.0, 60.0, 60.0)


@encircle.register
class ShrinkFromStart(OAECBVC):
    """OA-ECBVC with the capture-phase shrink of Eq. (15) from the first step."""

    name = "x-early"
    summary = "experiment: OA-ECBVC shrinking E from the first step"

    def reset(self, scene, rng):
        super().reset(scene, rng)
        self.phase = CAPTURING
        self.params = dataclasses.replace(self.params, loss_hysteresis=1e9)


@encircle.register
class BoxBoundedEvader(VoronoiCentroid):
    """Eq. (20) with the evader's cell bounded by E of Eq. (8) (as in Eq. 12), not the world."""

    name = "x-voronoi-e"
    summary = "experiment: Voronoi-centroid evader inside E"

    def plan(self, obs):
        hx, hy = eq8_half(obs.pursuers, obs.evader)
        e, w = obs.evader, self._world
        box = np.array([max(e[0] - hx, w[0]), max(e[1] - hy, w[1]), min(e[0] + hx, w[2]), min(e[1] + hy, w[3])])
        cell = np.empty((1, 2, self.scene.max_vertices))
        k, gx, gy, _ = evader_cell_kernel(obs.pursuers, e, self._radius, box, self.scene.packed, cell[0])
        goal = np.array([gx, gy]) if np.isfinite(gx) else e
        return Plan(project_into(cell[0], k, e, goal)[None, :], cell, np.array([k]))


def _trial(job):
    scenario, params, strategy, pursuer_params, seed, world, evader = job
    sc = load_scenario(scenario, seed=seed, **params)
    if world is not None:
        sc = dataclasses.replace(sc, world=Box(*world))
    m = encircle.simulate(sc, strategy, evader, seed=seed, pursuer_params=pursuer_params).metrics
    return m.captured, m.capture_time, m.escaped, m.timed_out, m.encirclement_time is not None


def study(title, scenario, params, strategies, *, world=None, evader="voronoi-centroid", seeds=range(100), jobs=2):
    """strategies: list of (label, name, pursuer_params)."""
    runs = [(scenario, params, name, pp, s, world, evader) for s in seeds for _, name, pp in strategies]
    with Pool(jobs) as pool:
        rows = pool.map(_trial, runs, chunksize=8)
    k = len(strategies)
    by = [rows[i::k] for i in range(k)]
    print(f"## {title}: {scenario} {params or ''} evader={evader}" + (f" world={world}" if world else ""))
    ref = by[0]
    for (label, _, _), res in zip(strategies, by):
        n = len(res)
        cap = [r[1] for r in res if r[0]]
        pairs = [(a[1], b[1]) for a, b in zip(ref, res) if a[0] and b[0]]
        ratio = paired_ratio([a for a, _ in pairs], [b for _, b in pairs])
        lo, hi = wilson_interval(len(cap), n)
        print(
            f"  {label:22s} captured {len(cap):3d}/{n} [{lo:.2f}–{hi:.2f}]  t_c mean {np.mean(cap) if cap else float('nan'):6.2f} s"
            f"  ratio {ratio.ratio:.3f} [{ratio.lo:.3f}–{ratio.hi:.3f}] n={ratio.n}"
            f"  escapes {sum(r[2] for r in res):3d}  timeouts {sum(r[3] for r in res):3d}  encircled {sum(r[4] for r in res):3d}"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("which", choices=["shrink", "phase", "world", "ebox", "flee", "all"])
    ap.add_argument("--jobs", type=int, default=2)
    which = ap.parse_args().which
    jobs = ap.parse_args().jobs
    fig5 = {"obstacles": 16}
    base = [("oa-ecbvc", "oa-ecbvc", {})]
    if which in ("shrink", "all"):
        variants = [
            ("shrink_gain=2", {"shrink_gain": 2.0}),
            ("shrink_gain=4", {"shrink_gain": 4.0}),
            ("shrink=displacement", {"shrink": "displacement"}),
            ("encircle_min_half=None", {"encircle_min_half": None}),
        ]
        study("rule D", "open", {}, base + [(f"oa-ecbvc {lab}", "oa-ecbvc", pp) for lab, pp in variants], jobs=jobs)
    if which in ("phase", "all"):
        for sc, params, rivals in (("open", {}, ["sh", "greedy"]), ("fig5", fig5, ["oavc", "greedy"])):
            study("phase switch", sc, params, base + [("x-early", "x-early", {})] + [(r, r, {}) for r in rivals], jobs=jobs)
    every = ["sh", "am", "greedy", "oavc"]
    if which in ("world", "all"):
        for sc, params in (("open", {}), ("fig5", fig5)):
            study("evader box", sc, params, base + [(r, r, {}) for r in every], world=BIG_WORLD, jobs=jobs)
    if which in ("ebox", "all"):
        for sc, params in (("open", {}), ("fig5", fig5)):
            study("evader in E", sc, params, base + [(r, r, {}) for r in every], evader="x-voronoi-e", jobs=jobs)
    if which in ("flee", "all"):
        for sc, params in (("open", {}), ("fig5", fig5)):
            study("flee-nearest", sc, params, base + [(r, r, {}) for r in every], evader="flee-nearest", jobs=jobs)


if __name__ == "__main__":
    main()
