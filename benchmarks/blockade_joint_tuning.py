"""A joint search of ``blockade``'s parameters for several evaders and limited sensing,
on tuning seeds only (the reported tables use seeds 0–199).

    python benchmarks/blockade_joint_tuning.py                       # the search (defaults below)
    python benchmarks/blockade_joint_tuning.py --candidates 0        # the defaults alone
    python benchmarks/blockade_joint_tuning.py --check "escape_weight=16,lead_max=8" --seeds 1100:1200

The cells (CELLS below) are those of ``paper/multi`` (multi-fig5, 8 pursuers, 2 evaders)
and ``paper/sensing`` (fig5-16, R_s = 2, 4, 6 m, communication ``neighbours``), each
against ``voronoi-centroid`` and ``gap-seeking``. The candidates are the defaults and
``--candidates`` points of a Latin hypercube over SPACE (seeded by ``--sample-seed``:
the same command prints the same table, for any ``--jobs``). Successive halving: every
candidate runs the first ``--rounds`` seed count of ``--seeds``; the best ``--keep``
(and always the defaults) run the next count, and so on. A candidate's score is that of
``strongest_tuning.py``: mean t_c with a trial that does not capture (every evader)
counted as 120 s, so capturing more scores better than capturing sooner. Every trial is
one :func:`encircle.experiments.trials.run_trial` (the ``simulate`` engine), each
(candidate, cell, seed) run once and reused by the later rounds.
"""

from __future__ import annotations

import argparse
import json
from multiprocessing import Pool
from pathlib import Path

import numpy as np
from strongest_tuning import _trial

from encircle.experiments.compare import parse_seeds
from encircle.settings import parse_items

#: How the pursuers share what they sense in ``paper/sensing``.
SHARING = "neighbours"

#: The tuning cells: name → (scenario, its parameters, evader).
_MULTI = ("multi-fig5", {"pursuers": 8, "evaders": 2})
CELLS = {
    f"{tag} {short}": (*where, evader)
    for tag, where in [
        ("multi", _MULTI),
        *((f"Rs{r}", ("fig5", {"obstacles": 16, "sensing_range": r, "communication": SHARING})) for r in (2, 4, 6)),
    ]
    for short, evader in [("gap", "gap-seeking"), ("vc", "voronoi-centroid")]
}

#: The single-evader global-information cells the defaults were tuned on (docs/strongest.md).
GLOBAL_CELLS = {
    f"{tag} {evader}": (scenario, sparams, evader)
    for tag, scenario, sparams in [("open", "open", {}), ("fig5-16", "fig5", {"obstacles": 16})]
    for evader in ("voronoi-centroid", "flee-nearest", "gap-seeking", "predictive")
}

#: blockade's defaults (``BlockadeParams`` and ``ChaseParams``), the first candidate.
DEFAULTS = {
    "escape_weight": 8.0,
    "lead_max": 4.0,
    "lead_radius": True,
    "cell_weight": 0.0,
    "shrink_gain": 4.0,
    "spread": 0.0,
    "assignment": "balanced",
    "min_group": 3,
    "reassign_hysteresis": 0.2,
}

#: The search space: a (low, high) interval (uniform) or a list of choices. ``shrink_gain``
#: acts only through the cell term; ``min_group`` 2–4 all make two groups of 4 of the 8
#: pursuers of multi-fig5, 5 chases one evader at a time; the assignment acts only with
#: several evaders.
SPACE: dict[str, tuple[float, float] | list] = {
    "escape_weight": (0.0, 24.0),
    "lead_max": (0.0, 8.0),
    "lead_radius": [True, False],
    "cell_weight": (0.0, 0.3),
    "shrink_gain": (1.0, 8.0),
    "spread": (0.0, 0.2),
    "assignment": ["balanced", "nearest"],
    "min_group": [3, 5],
    "reassign_hysteresis": (0.0, 1.0),
}


def latin_hypercube(n: int, seed: int, keep: float = 0.5) -> list[dict]:
    """``n`` points of SPACE, one per stratum of every axis (intervals rounded to 2
    significant digits; a list of choices cycled over the strata), each axis of each
    point then left at its default with probability ``keep``: a joint search about the
    defaults that still moves several axes at once (about half of the nine per point)."""
    rng = np.random.default_rng(seed)
    out: list[dict] = [{} for _ in range(n)]
    for key, dom in SPACE.items():
        strata = rng.permutation(n)
        u = (strata + rng.random(n)) / n
        stay = rng.random(n) < keep
        for i in range(n):
            if stay[i]:
                out[i][key] = DEFAULTS[key]
            elif isinstance(dom, list):
                out[i][key] = dom[int(strata[i]) % len(dom)]
            else:
                v = dom[0] + u[i] * (dom[1] - dom[0])
                out[i][key] = float(f"{v:.2g}") if v else 0.0
    return out


def label(params: dict) -> str:
    """The parameters that differ from the defaults, ``defaults`` when none does."""
    diff = {k: v for k, v in params.items() if DEFAULTS.get(k) != v}
    return ", ".join(f"{k}={v}" for k, v in diff.items()) or "defaults"


#: The parameters of the several-evader chase (no effect with one evader).
CHASE = ("assignment", "min_group", "reassign_hysteresis")


def group(cell: str) -> str:
    """The setting a cell belongs to: ``multi``, ``sensing`` or ``global``."""
    return cell.split()[0] if cell.startswith("multi") else "sensing" if cell.startswith("Rs") else "global"


def effective(params: dict, cell: str) -> str:
    """The label of what ``params`` change in ``cell``: ``shrink_gain`` acts only through
    the cell term (``cell_weight`` > 0), the chase only with several evaders; trials of
    points that differ only there are the same trials, run once."""
    p = dict(params)
    if not p["cell_weight"]:
        p["shrink_gain"] = DEFAULTS["shrink_gain"]
    if not cell.startswith("multi"):
        p.update({k: DEFAULTS[k] for k in CHASE})
    return label(p)


class Runner:
    """Runs (candidate, cell, seed) trials once each, in a fixed order, and keeps them."""

    def __init__(self, cells: dict, pool=None, cache: Path | None = None):
        self.cells, self.pool, self.cache = cells, pool, cache
        self.done: dict[tuple[str, str, int], tuple[bool, float]] = {}
        if cache is not None and cache.exists():  # our own earlier trials: plain JSON rows
            for key, seed, cell, captured, t in json.loads(cache.read_text()):
                self.done[key, cell, seed] = (bool(captured), float(t))

    def run(self, candidates: list[dict], seeds: list[int]) -> None:
        todo = {}
        for params in candidates:
            for c in self.cells:
                for s in seeds:
                    key = (effective(params, c), c, s)
                    if key not in self.done and key not in todo:
                        todo[key] = ("blockade", params, *self._cell(c), s)
        results = self.pool.imap(_trial, todo.values()) if self.pool else map(_trial, todo.values())
        for key, r in zip(todo, results):
            self.done[key] = r
        if self.cache is not None:
            rows = [[k, s, c, r[0], r[1]] for (k, c, s), r in sorted(self.done.items())]
            self.cache.write_text(json.dumps(rows))

    def _cell(self, cell: str) -> tuple:
        scenario, sparams, evader = self.cells[cell]
        return scenario, sparams, "single", evader

    def row(self, params: dict, seeds: list[int]) -> tuple[dict[str, int], dict[str, float], int, int, float]:
        """(captures per cell, score per group of cells [s], captures, trials, score [s])
        over the cells × ``seeds``; the groups: ``multi`` and ``sensing`` (:func:`group`)."""
        done = {(c, s): self.done[effective(params, c), c, s] for c in self.cells for s in seeds}
        per = {c: sum(done[c, s][0] for s in seeds) for c in self.cells}
        groups: dict[str, list[float]] = {}
        for (c, _), (_, t) in done.items():
            groups.setdefault(group(c), []).append(t)
        group_score = {g: sum(v) / len(v) for g, v in groups.items()}
        times = [t for _, t in done.values()]
        return per, group_score, sum(per.values()), len(times), sum(times) / len(times)


def table(runner: Runner, candidates: list[dict], alive: list[int], seeds: list[int], title: str):
    """Print the table of the candidates ``alive`` (best score first); returns their
    rows ``(score, group scores, index)``, sorted."""
    rows = sorted(((runner.row(candidates[i], seeds), i) for i in alive), key=lambda r: (r[0][4], r[1]))
    cells = list(runner.cells)
    groups = list(rows[0][0][1])
    print(f"\n### {title}: {len(seeds)} seeds {seeds[0]}–{seeds[-1]}, {len(cells)} cells (captures of {len(seeds)})")
    head = " | ".join(cells) + " | " + " | ".join(f"{g} score" for g in groups)
    print(f"| # | candidate | {head} | captured | score [s] |")
    print("|---|---|" + "---|" * (len(cells) + len(groups)) + "---|---|")
    for (per, gs, c, n, s), i in rows:
        cols = " | ".join(str(per[k]) for k in cells) + " | " + " | ".join(f"{gs[g]:.2f}" for g in groups)
        print(f"| {i} | {label(candidates[i])} | {cols} | {c}/{n} | {s:.2f} |", flush=True)
    return [(r[0][4], r[0][1], r[1]) for r in rows]


def parse_point(text: str) -> dict:
    """``KEY=VALUE,...`` over the defaults (values read as the settings read them)."""
    point = dict(DEFAULTS)
    point.update(parse_items([t for t in text.split(",") if t], "--check"))
    unknown = set(point) - set(DEFAULTS)
    if unknown:
        raise SystemExit(f"--check: unknown parameter {sorted(unknown)[0]!r}")
    return point


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", default="1000:1100", help="the tuning seeds (disjoint from the reported 0–199)")
    ap.add_argument("--candidates", type=int, default=24, help="Latin-hypercube points besides the defaults")
    ap.add_argument("--sample-seed", type=int, default=22)
    ap.add_argument("--rounds", default="16,48,100", help="seeds per candidate in each round (a prefix of --seeds)")
    ap.add_argument("--keep", default="4,1", help="candidates kept after each round but the last (and the defaults)")
    ap.add_argument(
        "--check", action="append", default=[], metavar="K=V,...", help="only these points (and the defaults)"
    )
    ap.add_argument("--global", dest="global_cells", action="store_true", help="the single-evader global cells instead")
    ap.add_argument("--cells", help="only these cells (comma-separated names, as in the table's head)")
    ap.add_argument("--cache", type=Path, help="a JSON file of the trials run so far, read and extended")
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (the table is the same for any)")
    args = ap.parse_args()
    seeds = parse_seeds(args.seeds)
    cells = GLOBAL_CELLS if args.global_cells else CELLS
    if args.cells:
        unknown = [c for c in args.cells.split(",") if c not in cells]
        if unknown:
            raise SystemExit(f"--cells: unknown cell {unknown[0]!r}; expected one of {', '.join(cells)}")
        cells = {c: cells[c] for c in args.cells.split(",")}
    if args.check:
        candidates = [dict(DEFAULTS), *(parse_point(t) for t in args.check)]
        rounds, keep = [len(seeds)], []
    else:
        candidates = [dict(DEFAULTS), *latin_hypercube(args.candidates, args.sample_seed)]
        rounds = [int(r) for r in args.rounds.split(",")]
        keep = [int(k) for k in args.keep.split(",")] if args.keep else []
    pool = Pool(args.jobs) if args.jobs > 1 else None
    runner = Runner(cells, pool, args.cache)
    alive = list(range(len(candidates)))
    for r, count in enumerate(rounds):
        use = seeds[: min(count, len(seeds))]
        runner.run([candidates[i] for i in alive], use)
        ranked = table(runner, candidates, alive, use, f"round {r + 1}")
        if r < len(keep):
            # the defaults, the best `keep` overall and the best of each group of cells
            best_of = {min(ranked, key=lambda x, g=g: (x[1][g], x[2]))[2] for g in ranked[0][1]}
            alive = sorted({0} | {i for _, _, i in ranked[: keep[r]]} | best_of)
    score, _, i = ranked[0]
    print(f"\nbest: #{i} {label(candidates[i])}  score {score:.2f} s", flush=True)
    if pool:
        pool.close()


if __name__ == "__main__":
    main()
