"""One trial as data: a frozen, hashable spec and a function that runs it.

Everything that compares or sweeps (``encircle compare``, ``encircle sweep``) describes a
trial by a :class:`TrialSpec` and runs it with :func:`run_trial`, in this process or in
a worker: the same seeds, scenario, dynamics and metrics for every strategy.
"""

from __future__ import annotations

import hashlib
import json
import time
from dataclasses import asdict, dataclass, field
from typing import Any

from ..core import DEFAULT_EVADER, DEFAULT_PURSUERS

__all__ = ["TrialSpec", "run_trial"]


def _frozen(d: dict[str, Any] | None) -> tuple[tuple[str, Any], ...]:
    return tuple(sorted((d or {}).items()))


@dataclass(frozen=True)
class TrialSpec:
    """What defines a trial. ``scenario`` is a built-in name or a scenario file path;
    parameter mappings are stored as sorted tuples so specs hash and compare by value."""

    scenario: str
    seed: int
    pursuers: str = DEFAULT_PURSUERS
    evader: str = DEFAULT_EVADER
    scenario_params: tuple[tuple[str, Any], ...] = field(default=())
    pursuer_params: tuple[tuple[str, Any], ...] = field(default=())
    evader_params: tuple[tuple[str, Any], ...] = field(default=())
    dynamics: str | None = None
    max_time: float | None = None

    @classmethod
    def make(
        cls,
        scenario: str,
        seed: int,
        pursuers: str = DEFAULT_PURSUERS,
        evader: str = DEFAULT_EVADER,
        *,
        scenario_params: dict[str, Any] | None = None,
        pursuer_params: dict[str, Any] | None = None,
        evader_params: dict[str, Any] | None = None,
        dynamics: str | None = None,
        max_time: float | None = None,
    ) -> TrialSpec:
        return cls(
            str(scenario),
            int(seed),
            pursuers,
            evader,
            _frozen(scenario_params),
            _frozen(pursuer_params),
            _frozen(evader_params),
            dynamics,
            max_time,
        )

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        for k in ("scenario_params", "pursuer_params", "evader_params"):
            d[k] = dict(getattr(self, k))
        return d

    @property
    def key(self) -> str:
        """A stable identity (hex digest) of the trial, for stores and caches."""
        text = json.dumps(self.to_dict(), sort_keys=True, default=str)
        return hashlib.sha256(text.encode()).hexdigest()[:32]


def run_trial(spec: TrialSpec) -> dict[str, Any]:
    """Run one trial; returns its metrics as a dict plus ``wall_time_s`` (the whole trial,
    scenario building included) and ``sim_time_s`` (the simulation loop and metrics)."""
    from ..sim import simulate
    from ..world import load_scenario

    t0 = time.perf_counter()
    scenario = load_scenario(spec.scenario, seed=spec.seed, **dict(spec.scenario_params))
    t1 = time.perf_counter()
    result = simulate(
        scenario,
        spec.pursuers,
        spec.evader,
        seed=spec.seed,
        pursuer_params=dict(spec.pursuer_params),
        evader_params=dict(spec.evader_params),
        max_time=spec.max_time,
        dynamics=spec.dynamics,
    )
    t2 = time.perf_counter()
    return result.metrics.to_dict() | {"wall_time_s": t2 - t0, "sim_time_s": t2 - t1}
