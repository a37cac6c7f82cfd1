"""Several evaders: the measurements behind docs/multi.md.

    python benchmarks/multi.py report     # seeds 0-99: OA-ECBVC vs am vs greedy (the table)
    python benchmarks/multi.py tune       # seeds 1000-1099: the assignment rule's parameters
    python benchmarks/multi.py variants   # seeds 1000-1099: what holds OA-ECBVC back

Each prints, per strategy on multi-fig5 (8 pursuers, 2 evaders, 16 obstacles): trials
that captured every evader with the Wilson interval, the mean time to capture all, the
paired ratio of that time against the first strategy with its bootstrap interval, the
mean number of evaders caught, escapes and timeouts. ``x-early`` (OA-ECBVC shrinking E
by Eq. 15 from the first step) is an experiment registered here, not an option.
"""

from __future__ import annotations

import argparse
import dataclasses

import encircle
from encircle.experiments.compare import compare
from encircle.strategies.oa_ecbvc import CAPTURING, OAECBVC

REPORTED = range(100)
TUNING = range(1000, 1100)  # disjoint from REPORTED


@encircle.register
class ShrinkFromStart(OAECBVC):
    """OA-ECBVC with the capture-phase shrink of Eq. (15) from the first step (every group)."""

    name = "x-early"
    summary = "experiment: OA-ECBVC shrinking E from the first step"

    def reset(self, scene, rng):
        super().reset(scene, rng)
        self.phase = CAPTURING
        self.params = dataclasses.replace(self.params, loss_hysteresis=1e9)


def table(title: str, strategies, seeds, pursuer_params=None, jobs: int = 2) -> None:
    c = compare(
        "multi-fig5",
        strategies,
        seeds,
        scenario_params={"pursuers": 8, "evaders": 2},
        pursuer_params=pursuer_params,
        jobs=jobs,
    )
    print(f"\n{title} (seeds {seeds.start}-{seeds.stop - 1})")
    print(
        f"{'strategy':<10} {'all caught':>10} {'95 % CI':>13} {'t_all mean':>10} {'ratio [95 %]':>24} "
        f"{'caught/trial':>12} {'escapes':>7} {'timeouts':>8}"
    )
    for s in c.summary:
        r = s["tc_ratio"]
        lo, hi = s["capture_ci"]
        ratio = f"{r['ratio']:.3f} [{r['lo']:.3f}-{r['hi']:.3f}] n={r['n']}"
        print(
            f"{s['strategy']:<10} {s['captured']:>6}/{s['trials']:<3} {100 * lo:>6.1f}-{100 * hi:<5.1f} "
            f"{s['tc_mean']:>10.2f} {ratio:>24} {s['evaders_captured_mean']:>12.2f} {s['escapes']:>7} "
            f"{s['timeouts']:>8}"
        )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("what", choices=["report", "tune", "variants", "all"])
    what = ap.parse_args().what
    if what in ("report", "all"):
        table("reported: OA-ECBVC vs area minimisation vs greedy", ["oa-ecbvc", "am", "greedy"], REPORTED)
    if what in ("tune", "all"):
        for h in (0.0, 0.2, 0.5, 1.0):
            table(f"oa-ecbvc reassign_hysteresis={h}", ["oa-ecbvc"], TUNING, {"oa-ecbvc": {"reassign_hysteresis": h}})
        for g in (2, 3, 4, 5):
            table(f"oa-ecbvc min_group={g}", ["oa-ecbvc"], TUNING, {"oa-ecbvc": {"min_group": g}})
    if what in ("variants", "all"):
        table("the capture-phase shrink from the first step", ["oa-ecbvc", "x-early", "am", "greedy"], TUNING, jobs=1)


if __name__ == "__main__":
    main()
