"""Trials of a sweep or a comparison through the batched engine (:mod:`encircle.batch`).

``engine`` picks how trials run:

``auto`` (default)
    every trial the batch covers (:func:`encircle.batch.coverage`) runs there; the others
    run through :func:`~encircle.experiments.trials.run_trial` (``simulate``), one by one.
``batch``
    the same, but a trial the batch does not cover is an InputError naming it.
``simulate``
    every trial through ``run_trial``, as before the batch existed.

The rows are the same either way (the batch equals ``simulate`` bit for bit, see
``tests/test_batch.py``), except the timing columns: a batched trial's
``planner_ms_per_step`` is the compiled loop's wall time per step of its chunk times
the threads (planning and moving together; each chunk holds one pursuer strategy, so
that is the strategy's own cost, averaged over the chunk's trials: not the planner
alone, which ``simulate`` times), and ``wall_time_s`` / ``sim_time_s`` are
its share of the chunk's wall time (with / without building the scenarios). A trial
that stops on a non-finite state is run again through ``run_trial``, so its failed row
(and error) is the one ``simulate`` gives.

Trials are batched in chunks of :data:`CHUNK`, one pursuer strategy a chunk, in the
order given: a chunk's rows come back when it ends, so a sweep killed mid-chunk loses that chunk's trials (stored
nothing, rerun next time) and duplicates none.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Any

from ..errors import InputError
from .trials import TrialSpec, describe

__all__ = ["CHUNK", "ENGINES", "batch_trial", "check_covered", "check_engine", "run_batched"]

ENGINES = ("auto", "batch", "simulate")
#: Trials per call of the batched engine: its memory, and the most a kill can lose.
CHUNK = 256


def check_engine(engine: str, where: str = "engine") -> str:
    """``engine`` if it is one of :data:`ENGINES`, else an InputError naming ``where``."""
    if engine not in ENGINES:
        raise InputError(f"{where}: expected one of {', '.join(ENGINES)}, got {engine!r}")
    return engine


def batch_trial(spec: TrialSpec) -> tuple[Any, str | None]:
    """(the BatchTrial of ``spec``, None) when the batch covers it, else (None, why).
    A spec whose scenario or strategies cannot be built is not covered: ``run_trial``
    then reports the error as it always has."""
    from ..batch import BatchTrial, coverage
    from ..world import load_scenario

    try:
        scenario = load_scenario(spec.scenario, seed=spec.seed, **dict(spec.scenario_params))
        trial = BatchTrial(
            scenario,
            spec.seed,
            spec.pursuers,
            spec.evader,
            dict(spec.pursuer_params),
            dict(spec.evader_params),
            spec.max_time,
            spec.dynamics,
        )
        why = coverage(trial)
    except Exception as e:  # reported by run_trial, in the row or by raising as before
        return None, f"{type(e).__name__}: {e}".splitlines()[0]
    return (trial, None) if why is None else (None, why)


def run_batched(
    specs: Iterable[TrialSpec],
    engine: str = "auto",
    threads: int | None = None,
    begin: Callable[[list[TrialSpec]], None] | None = None,
) -> Iterator[tuple[TrialSpec, dict[str, Any] | None]]:
    """Run ``specs`` by ``engine`` and yield ``(spec, row)`` as chunks finish;
    ``begin(chunk)`` is called with a chunk's trials just before it runs.

    ``row`` is what :func:`~encircle.experiments.trials.run_trial` returns (metrics and
    timings); None for a trial the batch did not run (not covered, or stopped on a
    non-finite state): the caller runs those through ``run_trial`` itself, in its own
    executor. Covered trials come first, chunk by chunk; the others follow in order.
    """
    check_engine(engine)
    if engine == "simulate":
        for spec in specs:
            yield spec, None
        return
    rest: list[TrialSpec] = []
    # One chunk per pursuer strategy: a chunk's time per step is then that strategy's own.
    chunks: dict[str, list[tuple[TrialSpec, Any]]] = {}
    loading: dict[str, float] = {}
    for spec in specs:
        t0 = time.perf_counter()
        trial, why = batch_trial(spec)
        if trial is None:
            if engine == "batch":
                raise InputError(f"--engine batch: trial {describe(spec)}: {why}")
            rest.append(spec)
            continue
        chunk = chunks.setdefault(spec.pursuers, [])
        chunk.append((spec, trial))
        loading[spec.pursuers] = loading.get(spec.pursuers, 0.0) + time.perf_counter() - t0
        if len(chunk) >= CHUNK:
            yield from _run_chunk(chunks.pop(spec.pursuers), threads, loading.pop(spec.pursuers), begin)
    for name, chunk in chunks.items():
        yield from _run_chunk(chunk, threads, loading[name], begin)
    for spec in rest:
        yield spec, None


def check_covered(specs: Iterable[TrialSpec], source: str) -> None:
    """For ``engine="batch"``: an InputError naming ``source`` and the first trial the
    batch does not cover, checked before any runs (each distinct trial but for its seed once)."""
    seen: set[TrialSpec] = set()
    for spec in specs:
        ident = dataclasses.replace(spec, seed=0)
        if ident not in seen:
            seen.add(ident)
            trial, why = batch_trial(spec)
            if trial is None:
                raise InputError(f"{source}: --engine batch: trial {describe(spec)}: {why}")


def _run_chunk(chunk, threads, loading: float, begin=None) -> Iterator[tuple[TrialSpec, dict[str, Any] | None]]:
    from ..batch import run_batch

    if begin:
        begin([spec for spec, _ in chunk])
    result = run_batch([trial for _, trial in chunk], threads=threads)
    share = result.wall_time_s / len(chunk)
    load_share = loading / len(chunk)
    for (spec, _), metrics in zip(chunk, result.metrics):
        if metrics is None:
            yield spec, None
        else:
            yield spec, metrics.to_dict() | {"wall_time_s": share + load_share, "sim_time_s": share}
