"""Paired comparison of pursuer strategies: same scenario, seeds, evader, dynamics, metrics.

Every strategy runs the trial :class:`~encircle.experiments.trials.TrialSpec` of every
seed (only ``pursuers`` differs), so each row of the summary is paired with the first
strategy's by seed.

>>> from encircle.experiments.compare import compare
>>> result = compare("open", ["oa-ecbvc", "greedy"], range(4), jobs=1)  # doctest: +SKIP
>>> result.summary[1]["tc_ratio"]                                        # doctest: +SKIP

Summary fields (one dict per strategy, in order): ``trials``, ``captured``,
``capture_rate`` and its Wilson 95 % interval ``capture_ci``; ``tc_mean``, ``tc_median``
[s] over captured trials; ``tc_km_median`` [s], the Kaplan–Meier median over every
trial (a trial without a capture is censored, so it is None when half the trials or
more never captured); ``tc_ratio`` = Σ t_c / Σ t_c of the first strategy over the
seeds both captured, with a bootstrap 95 % interval (> 1: slower than the first);
``encircled``, ``encirclement_rate``, ``te_mean`` [s]; ``escapes``, ``timeouts``,
``collisions`` (events, summed) and ``trials_with_collisions``; ``d_mo_min``,
``d_mo_mean``, ``d_mp_min``, ``d_mp_mean`` [m] (min and mean over trials of each trial's
minimum); ``planner_ms`` (mean per step).
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core import DEFAULT_EVADER
from ..errors import InputError
from ..settings import number
from .batched import check_covered, check_engine, run_batched
from .spec import MAX_JOBS, MAX_TRIALS
from .stats import km_quantile, paired_ratio, wilson_interval
from .trials import TrialSpec, check_trials, run_trial

__all__ = ["LOOKAHEAD_HORIZON_MOVERS", "Comparison", "compare", "parse_seeds", "summarise"]

#: Look-ahead [s] given to projected laws (sh, am, greedy: parameter ``lookahead``) when
#: the dynamics are not the single integrator, unless set explicitly.
LOOKAHEAD_HORIZON_MOVERS = 1.0


def parse_seeds(text: str, where: str = "seeds") -> list[int]:
    """Seeds from ``"0:100"`` (a half-open range, optional ``:step``), ``"1,5,9"`` or a
    mix ``"0:10,42"``. Duplicates and empty sets are errors naming ``where`` (seeds pair
    the strategies).

    >>> parse_seeds("0:3,10")
    [0, 1, 2, 10]
    """
    seeds: list[int] = []
    for item in str(text).split(","):
        item = item.strip()
        try:
            if ":" in item:
                parts = [int(p) for p in item.split(":")]
                if len(parts) > 3 or (len(parts) == 3 and parts[2] <= 0):
                    raise ValueError
                start, stop, step = ([0, *parts, 1] if len(parts) == 1 else [*parts, 1])[:3]
                if len(seeds) + max(0, -(-(stop - start) // step)) > MAX_TRIALS:  # counted before any is made
                    raise InputError(f"{where} {text!r}: more than {MAX_TRIALS:,} seeds")
                seeds.extend(range(start, stop, step))
            else:
                seeds.append(int(item))
        except InputError:
            raise
        except ValueError:
            raise InputError(f"{where} {text!r}: expected START:STOP[:STEP] or a comma list of integers") from None
    if not seeds:
        raise InputError(f"{where} {text!r}: no seeds")
    if any(s < 0 for s in seeds):
        raise InputError(f"{where} {text!r}: seeds must be non-negative")
    for s in seeds:
        number(s, f"{where} {text!r}", integer=True, non_negative=True)  # 64 bits, as stored
    if len(set(seeds)) != len(seeds):
        raise InputError(f"{where} {text!r}: a seed appears twice")
    return seeds


@dataclass(frozen=True)
class Comparison:
    """The outcome of :func:`compare`: the trials (metric dicts in seed order, per
    strategy), one summary dict per strategy (see the module docstring) and the
    parameters each strategy ran with."""

    scenario: str
    strategies: tuple[str, ...]
    seeds: tuple[int, ...]
    evader: str
    dynamics: str | None
    unsafe: bool
    trials: dict[str, list[dict[str, Any]]]
    summary: list[dict[str, Any]]
    pursuer_params: dict[str, dict[str, Any]] = dataclasses.field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "scenario": self.scenario,
            "strategies": list(self.strategies),
            "seeds": list(self.seeds),
            "evader": self.evader,
            "dynamics": self.dynamics,
            "unsafe": self.unsafe,
            "pursuer_params": self.pursuer_params,
            "summary": self.summary,
            "trials": dict(self.trials),
        }


def _mean(xs: Sequence[float]) -> float | None:
    return float(np.mean(xs)) if len(xs) else None


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def _median(xs: Sequence[float]) -> float | None:
    return float(np.median(xs)) if len(xs) else None


def summarise(trials: dict[str, list[dict[str, Any]]]) -> list[dict[str, Any]]:
    """One summary dict per strategy (insertion order; the first is the reference)."""
    names = list(trials)
    reference = trials[names[0]]
    out = []
    for name in names:
        rows = trials[name]
        n = len(rows)
        tc = [r["capture_time"] for r in rows if r["captured"]]
        te = [r["encirclement_time"] for r in rows if r["encirclement_time"] is not None]
        both = [
            (a["capture_time"], b["capture_time"]) for a, b in zip(reference, rows) if a["captured"] and b["captured"]
        ]
        ratio = paired_ratio([a for a, _ in both], [b for _, b in both])
        lo, hi = wilson_interval(len(tc), n)
        d_mo = [r["min_obstacle_distance"] for r in rows if r["min_obstacle_distance"] is not None]
        d_mp = [r["min_pursuer_distance"] for r in rows if r["min_pursuer_distance"] is not None]
        planner = [r["planner_ms_per_step"] for r in rows if math.isfinite(r["planner_ms_per_step"])]
        out.append(
            {
                "strategy": name,
                "trials": n,
                "captured": len(tc),
                "capture_rate": len(tc) / n if n else None,
                "capture_ci": [lo, hi],
                "tc_mean": _mean(tc),
                "tc_median": _median(tc),
                # Every trial counts: one that ends without a capture is censored after every
                # capture time (a timeout at max_time; an escape is never captured).
                "tc_km_median": _finite_or_none(
                    km_quantile(
                        [r["capture_time"] if r["captured"] else math.inf for r in rows],
                        [bool(r["captured"]) for r in rows],
                    )
                ),
                "tc_ratio": ratio.to_dict(),
                "encircled": len(te),
                "encirclement_rate": len(te) / n if n else None,
                "te_mean": _mean(te),
                "escapes": sum(bool(r["escaped"]) for r in rows),
                "timeouts": sum(bool(r["timed_out"]) for r in rows),
                "collisions": sum(int(r["collisions"]) for r in rows),
                "trials_with_collisions": sum(int(r["collisions"]) > 0 for r in rows),
                "d_mo_min": min(d_mo) if d_mo else None,
                "d_mo_mean": _mean(d_mo),
                "d_mp_min": min(d_mp) if d_mp else None,
                "d_mp_mean": _mean(d_mp),
                "planner_ms": _mean(planner),
            }
            # Several evaders: how many each trial caught, on average (absent with one).
            | (
                {"evaders_captured_mean": _mean([r["evaders_captured"] for r in rows])}
                if rows and "evaders" in rows[0]
                else {}
            )
        )
    return out


def _check(
    scenario: str,
    strategies: Sequence[str],
    seeds: Sequence[int],
    evader: str,
    pursuer_params,
    evader_params,
    scenario_params,
    dynamics,
):
    """Fail early, in this process, with one line naming the bad item (each strategy's
    trials are then set up once by :func:`~encircle.experiments.trials.check_trials`)."""
    from ..strategies.base import make_strategy
    from ..world import load_scenario
    from ..world.scenario import check_dynamics

    if not strategies:
        raise InputError("strategies: give at least one pursuer strategy")
    if len(set(strategies)) != len(strategies):
        raise InputError(f"strategies: a strategy appears twice in {', '.join(strategies)}")
    for name in strategies:
        make_strategy(name, "pursuer", pursuer_params.get(name))
    make_strategy(evader, "evader", evader_params)
    if dynamics is not None:
        check_dynamics(dynamics)
    return load_scenario(scenario, seed=seeds[0], **scenario_params)


def compare(
    scenario: str,
    strategies: Sequence[str],
    seeds: Iterable[int],
    *,
    evader: str = DEFAULT_EVADER,
    scenario_params: dict[str, Any] | None = None,
    pursuer_params: dict[str, dict[str, Any]] | None = None,
    evader_params: dict[str, Any] | None = None,
    dynamics: str | None = None,
    max_time: float | None = None,
    unsafe: bool = False,
    jobs: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    engine: str = "auto",
) -> Comparison:
    """Run every strategy on every seed and summarise, paired by seed.

    Parameters
    ----------
    scenario : built-in name or scenario file; strategies : pursuer strategy names, the
        first is the reference of the t_c ratios; seeds : trial seeds.
    evader : evader strategy; scenario_params : built-in scenario parameters;
    pursuer_params : {strategy: {param: value}}; evader_params : {param: value}.
    dynamics : mover name (None: the scenario's); max_time : override [s].
    unsafe : run laws that are made safe by projection (those with a ``safe``
        parameter: sh, am, greedy) raw, so their collisions show.
        With dynamics other than ``single``, laws with a ``lookahead`` parameter get
        :data:`LOOKAHEAD_HORIZON_MOVERS` unless it is set (their goal is then the
        law's motion over 1 s, not one step, which a braking planner would creep to).
    jobs : worker processes (None: every core; 1: this process, so strategies
        registered at run time are found); the batched engine's threads.
        progress : called with (done, total).
    engine : ``auto`` (covered trials through the batched engine, the rest through
        ``simulate``), ``batch`` (every trial must be covered) or ``simulate``
        (:mod:`encircle.experiments.batched`); the rows are the same but for timings.
    """
    from ..strategies.base import STRATEGIES

    strategies = tuple(strategies)
    seeds = tuple(int(s) for s in seeds)
    if not seeds:
        raise InputError("seeds: no seeds")
    pursuer_params = {k: dict(v) for k, v in (pursuer_params or {}).items()}
    scenario_params = dict(scenario_params or {})
    evader_params = dict(evader_params or {})
    if jobs is not None:
        jobs = number(jobs, "jobs", integer=True, positive=True, at_most=MAX_JOBS)
    if max_time is not None:
        max_time = number(max_time, "max_time", positive=True)
    check_engine(engine)
    sc = _check(scenario, strategies, seeds, evader, pursuer_params, evader_params, scenario_params, dynamics)
    for name in strategies:
        fields = {f.name for f in dataclasses.fields(STRATEGIES[name].params_type)}
        own = pursuer_params.setdefault(name, {})
        if unsafe and "safe" in fields:
            own["safe"] = False
        if (dynamics or sc.dynamics) != "single" and "lookahead" in fields and own.get("lookahead") is None:
            # Movers that plan over a horizon stop at their goal: a one-step goal creeps.
            own["lookahead"] = LOOKAHEAD_HORIZON_MOVERS
    specs = [
        TrialSpec.make(
            scenario,
            seed,
            name,
            evader,
            scenario_params=scenario_params,
            pursuer_params=pursuer_params.get(name),
            evader_params=evader_params,
            dynamics=dynamics,
            max_time=max_time,
        )
        for seed in seeds
        for name in strategies
    ]
    check_trials(specs, scenario)  # each strategy's trial set up once, before any runs
    if engine == "batch":
        check_covered(specs, scenario)
    results = _run(specs, jobs or os.cpu_count() or 1, progress, engine)
    trials: dict[str, list[dict[str, Any]]] = {name: [] for name in strategies}
    for spec, row in zip(specs, results):
        trials[spec.pursuers].append({"seed": spec.seed} | row)
    return Comparison(scenario, strategies, seeds, evader, dynamics, unsafe, trials, summarise(trials), pursuer_params)


def _run(specs: list[TrialSpec], jobs: int, progress, engine: str = "simulate") -> list[dict[str, Any]]:
    """The rows of ``specs``, in order: through the batched engine where ``engine`` lets
    it (:func:`~encircle.experiments.batched.run_batched`), the rest through run_trial."""
    total = len(specs)
    rows: dict[int, dict[str, Any]] = {}
    where = {id(spec): i for i, spec in enumerate(specs)}
    others: list[int] = []
    for spec, row in run_batched(specs, engine, threads=jobs):
        if row is None:
            others.append(where[id(spec)])
            continue
        rows[where[id(spec)]] = row
        if progress:
            progress(len(rows), total)
    rest = [specs[i] for i in others]
    if jobs == 1 or len(rest) <= 1:
        for i, spec in zip(others, rest):
            rows[i] = run_trial(spec)
            if progress:
                progress(len(rows), total)
        return [rows[i] for i in range(total)]
    from .pool import worker_pool

    chunk = max(1, len(rest) // (jobs * 16))
    with worker_pool(min(jobs, len(rest)), "fork") as pool:  # workers that die with this process
        for i, row in zip(others, pool.map(run_trial, rest, chunksize=chunk)):
            rows[i] = row
            if progress:
                progress(len(rows), total)
    return [rows[i] for i in range(total)]
