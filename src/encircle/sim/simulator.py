"""Simulate one trial: both sides planned by their strategies, stepped by :class:`~encircle.sim.loop.World`.

>>> from encircle import simulate
>>> result = simulate("forest")          # doctest: +SKIP
>>> result.metrics.captured, result.metrics.capture_time  # doctest: +SKIP

Fixed step Δt; the trial ends on capture (d_c ≤ r_c), escape (the evader leaves the
escape window) or timeout (max_time). Both sides plan on the same observation, then
move simultaneously. Randomness comes only from ``seed`` (one child generator per
strategy and one for the uncertainty models), so a scenario and seed give a
bit-identical trajectory.
"""

from __future__ import annotations

import copy
import dataclasses
import time
from dataclasses import dataclass
from typing import Any

from ..core import Plan
from ..metrics import Metrics, compute_metrics
from ..strategies.base import Strategy
from ..world.scenario import Scenario
from ..world.uncertainty import Uncertainty
from .loop import World
from .planning import check_capable, team_strategy
from .side import Side
from .trajectory import Trajectory

__all__ = ["Result", "prepare", "simulate"]

#: The clock of ``planner_ms_per_step`` (a module attribute so tests can watch it).
_clock = time.perf_counter


#: (strategy class, scene has obstacles) pairs already warmed in this process.
_WARMED: set[tuple[type, bool]] = set()


def warm_up(sides: tuple[Side, ...], obs) -> None:
    """Plan once on copies of ``sides`` (their state and generators untouched), so that
    compiling or loading their kernels happens before the planner is timed. Once per
    strategy class (with and without obstacles) and process: the copy costs about 0.4 ms,
    a twentieth of a forest trial."""
    for side in sides:
        key = (type(side.strategy), side.strategy.scene.obstacles.count > 0)
        if key not in _WARMED:
            copy.deepcopy(side).plan(copy.deepcopy(obs))
            _WARMED.add(key)


@dataclass(frozen=True, eq=False)
class Result:
    """A finished trial: its trajectory and its metrics (and the last plans)."""

    trajectory: Trajectory
    metrics: Metrics
    pursuer_plan: Plan | None = None
    evader_plan: Plan | None = None


def prepare(
    scenario: Scenario | str,
    pursuers: str | Strategy | None = None,
    evader: str | Strategy | None = None,
    *,
    seed: int = 0,
    pursuer_params: dict[str, Any] | None = None,
    evader_params: dict[str, Any] | None = None,
    max_time: float | None = None,
    dynamics: str | None = None,
    uncertainty: Uncertainty | dict[str, Any] | None = None,
) -> tuple[World, tuple[Side, Side]]:
    """The world of a trial at its first sample and its two sides, reset: every check a
    trial passes before its first step (strategy parameters and files, capabilities,
    dynamics, scale). The arguments are :func:`simulate`'s."""
    if not isinstance(scenario, Scenario):
        from ..world.loader import load_scenario

        scenario = load_scenario(scenario, seed=seed)
    strategies = (
        team_strategy(pursuers, scenario.pursuers, "pursuer", pursuer_params),
        team_strategy(evader, scenario.evader, "evader", evader_params),
    )
    for strategy in strategies:
        check_capable(strategy, scenario)
    world = World(scenario, seed=seed, dynamics=dynamics, uncertainty=uncertainty, max_time=max_time)
    sides = (Side(strategies[0]), Side(strategies[1]))
    for side, rng in zip(sides, (world.rngs.pursuer, world.rngs.evader)):
        side.reset(world.scene, rng)
    return world, sides


def simulate(
    scenario: Scenario | str,
    pursuers: str | Strategy | None = None,
    evader: str | Strategy | None = None,
    *,
    seed: int = 0,
    pursuer_params: dict[str, Any] | None = None,
    evader_params: dict[str, Any] | None = None,
    max_time: float | None = None,
    dynamics: str | None = None,
    uncertainty: Uncertainty | dict[str, Any] | None = None,
) -> Result:
    """Run one trial and return its trajectory and metrics.

    Parameters
    ----------
    scenario : a Scenario, or a built-in name / scenario file (loaded with ``seed``).
    pursuers, evader : strategy names (or instances); default the scenario's own
        ``strategy`` keys, else :data:`~encircle.core.DEFAULT_STRATEGIES`.
    seed : int, seeds the random layout of built-ins and every generator of the trial.
    pursuer_params, evader_params : strategy parameters by name (merged over the
        scenario's ``params``).
    max_time : overrides the scenario's ``max_time`` [s].
    dynamics : robot model of both sides (a name in ``encircle.control.MOVERS``);
        default the scenario's ``dynamics`` (``single``).
    uncertainty : sensing/actuation uncertainty (:class:`~encircle.world.uncertainty.Uncertainty`
        or its mapping); default the scenario's ``uncertainty`` (none).
    """
    world, sides = prepare(
        scenario,
        pursuers,
        evader,
        seed=seed,
        pursuer_params=pursuer_params,
        evader_params=evader_params,
        max_time=max_time,
        dynamics=dynamics,
        uncertainty=uncertainty,
    )
    p_side, e_side = sides
    planning = 0.0
    if world.outcome == "running":
        warm_up(sides, world.observe())
    while world.outcome == "running":
        obs = world.observe()
        t0 = _clock()
        p_plan = p_side.plan(obs)
        e_plan = e_side.plan(obs)
        planning += _clock() - t0
        world.advance(p_plan, e_plan)
    traj = world.trajectory({"pursuers": p_side.name, "evader": e_side.name})
    metrics = compute_metrics(traj, world.scene.obstacles, 1e3 * planning / max(world.step, 1))
    stats = world.solver_stats()
    if stats is not None:
        metrics = dataclasses.replace(metrics, **stats.summary())
    last = world.plans or (None, None)
    return Result(traj, metrics, *last)
