"""One trial as data: a frozen, hashable spec and a function that runs it.

Everything that compares or sweeps (``encircle compare``, ``encircle sweep``) describes a
trial by a :class:`TrialSpec` and runs it with :func:`run_trial`, in this process or in
a worker: the same seeds, scenario, dynamics and metrics for every strategy.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import time
import warnings
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from typing import Any

from ..core import DEFAULT_EVADER, DEFAULT_PURSUERS
from ..errors import InputError

__all__ = ["TrialSpec", "check_trials", "describe", "run_trial"]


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
    result = simulate(scenario, spec.pursuers, spec.evader, **_run_arguments(spec))
    t2 = time.perf_counter()
    return result.metrics.to_dict() | {"wall_time_s": t2 - t0, "sim_time_s": t2 - t1}


def _run_arguments(spec: TrialSpec) -> dict[str, Any]:
    """The keyword arguments of :func:`encircle.simulate` (and ``prepare``) for ``spec``."""
    return {
        "seed": spec.seed,
        "pursuer_params": dict(spec.pursuer_params),
        "evader_params": dict(spec.evader_params),
        "max_time": spec.max_time,
        "dynamics": spec.dynamics,
    }


def describe(spec: TrialSpec) -> str:
    """A trial in one line, for messages: its strategies, scenario, parameters and seed."""

    def params(items: tuple[tuple[str, Any], ...]) -> str:
        return f" {json.dumps(dict(items), default=str)}" if items else ""

    extra = "".join(
        f", {name} {value}" for name, value in (("dynamics", spec.dynamics), ("max_time", spec.max_time)) if value
    )
    return (
        f"{spec.pursuers}{params(spec.pursuer_params)} vs {spec.evader}{params(spec.evader_params)} on "
        f"{spec.scenario}{params(spec.scenario_params)}, seed {spec.seed}{extra}"
    )


def check_trials(specs: Iterable[TrialSpec], source: str) -> None:
    """Refuse ``specs`` unless every trial passes the checks a single ``encircle run``
    passes before its first step (:func:`encircle.sim.simulator.prepare`: the scenario
    and its parameters, strategy parameters and files, capabilities, dynamics, bounds):
    an InputError naming ``source`` and the first bad trial.

    Cheap: each distinct trial but for its seed is set up once (with its first seed; no
    step is run), so a policy file is loaded once and a layout built once per grid point.
    A trial can still fail at run time, for what only running it shows (a layout one
    seed cannot place, a non-finite state).
    """
    from ..sim.simulator import prepare
    from ..world import load_scenario

    seen: set[TrialSpec] = set()
    for spec in specs:
        ident = dataclasses.replace(spec, seed=0)
        if ident in seen:
            continue
        seen.add(ident)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # the trial itself warns, once it runs
                scenario = load_scenario(spec.scenario, seed=spec.seed, **dict(spec.scenario_params))
                prepare(scenario, spec.pursuers, spec.evader, **_run_arguments(spec))
        except Exception as e:  # any reason it cannot start is the experiment's error, before anything runs
            why = str(e) if isinstance(e, InputError) else f"{type(e).__name__}: {e}"
            raise InputError(f"{source}: trial {describe(spec)}: {why.splitlines()[0] if why else ''}") from None
