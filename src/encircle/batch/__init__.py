"""The batched engine: many independent trials stepped together in compiled code.

>>> from encircle.batch import BatchTrial, run_batch
>>> from encircle.world import load_scenario
>>> trials = [BatchTrial(load_scenario("fig5", seed=s), s) for s in range(64)]  # doctest: +SKIP
>>> result = run_batch(trials, threads=2)                                        # doctest: +SKIP
>>> result.outcomes[:3], result.metrics[0].capture_time                          # doctest: +SKIP

See ``docs/batch.md`` for what it covers, the step-wise :class:`BatchWorld` and figures.
"""

from .engine import BatchResult, BatchTrial, Packed, coverage, pack, run_batch, set_threads
from .world import LEARNERS, BatchWorld

__all__ = [
    "LEARNERS",
    "BatchResult",
    "BatchTrial",
    "BatchWorld",
    "Packed",
    "coverage",
    "pack",
    "run_batch",
    "set_threads",
]
