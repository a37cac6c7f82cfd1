"""What every front end hands the planners, built the same way for each: the trial's
random streams (:func:`trial_rngs`), the scene they plan in (:func:`planner_scene`), the
strategy each side runs (:func:`team_strategy`, :func:`check_capable`) and the
Observation they plan on (:func:`planning_observation`).

:class:`~encircle.sim.loop.World`, :func:`encircle.simulate`, the batched engine and each
robot's node of the ROS 2 runtime (:class:`encircle.ros.planner.RobotPlanner`) use them.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core import DEFAULT_STRATEGIES, Observation, Side, observe, observe_several
from ..errors import InputError
from ..strategies.base import STRATEGIES, Strategy, make_strategy
from ..world.scenario import Scenario, Team
from ..world.scene import Scene
from .knowledge import Knowledge

__all__ = ["TrialRngs", "check_capable", "planner_scene", "planning_observation", "team_strategy", "trial_rngs"]

@dataclass(frozen=True, eq=False)
class TrialRngs:
    """The independent random streams of one trial (one per consumer)."""

    pursuer: np.random.Generator
    evader: np.random.Generator
    sensing: np.random.Generator

    def side(self, side: Side) -> np.random.Generator:
        return self.pursuer if side == "pursuer" else self.evader


def trial_rngs(seed: int) -> TrialRngs:
    """The generators of trial ``seed``: children 0, 1, 2 of ``SeedSequence(seed)``."""
    p, e, s = (np.random.default_rng(c) for c in np.random.SeedSequence(seed).spawn(3))
    return TrialRngs(p, e, s)


def planner_scene(scenario: Scenario) -> Scene:
    """The scene the planners and movers use: under a declared error bound β every robot's
    radius is inflated by β (ALGORITHM.md §8), so the gaps absorb sensing and actuation
    error; otherwise the scenario's own."""
    u = scenario.uncertainty
    if u is not None and u.active and u.inflation > 0:
        by = u.inflation
        scenario = dataclasses.replace(
            scenario,
            pursuers=dataclasses.replace(scenario.pursuers, radii=scenario.pursuers.radii + by),
            evader=dataclasses.replace(scenario.evader, radii=scenario.evader.radii + by),
        )
    return Scene.from_scenario(scenario)


def team_strategy(
    spec: str | Strategy | None, team: Team, side: Side, params: dict[str, Any] | None = None
) -> Strategy:
    """The strategy one side runs: ``spec`` (a name or an instance), else the scenario
    team's ``strategy``, else :data:`~encircle.core.DEFAULT_STRATEGIES`. The team's
    ``params`` belong to the team's own strategy (or the default one): they are merged
    under ``params`` only when that one runs."""
    if isinstance(spec, Strategy):
        if params:
            raise ValueError("pass params to the Strategy's constructor, not to simulate")
        return spec
    own = team.strategy or DEFAULT_STRATEGIES[side]
    name = spec or own
    merged = (dict(team.params) if name == own else {}) | dict(params or {})
    return make_strategy(name, side, merged)


def planning_observation(
    t: float,
    step: int,
    pursuers: np.ndarray,
    evaders: np.ndarray,
    free: np.ndarray,
    evader_radii: np.ndarray,
    knowledge: Knowledge | None = None,
) -> Observation:
    """The Observation the robots plan on at sample ``step`` (time ``t`` [s]) from the
    sensed positions ``pursuers`` (n, 2) and ``evaders`` (m, 2) [m]: the shared one, with
    each robot's View under limited sensing (``knowledge``, whose memory it updates).

    free : (m,) bool, the evaders in the game; evader_radii : (m,) [m], the disc each is
    kept clear by (:func:`~encircle.sim.outcomes.held_radius` once out of it); both are
    read only with m > 1 or a ``knowledge``. :meth:`~encircle.sim.loop.World.observe`
    and each robot's node of the ROS 2 runtime
    (:class:`encircle.ros.planner.RobotPlanner`) build it here.
    """
    if evaders.shape[0] > 1:
        base = observe_several(t, step, pursuers, evaders, free, evader_radii.copy())
    else:
        base = observe(t, step, pursuers, evaders[0])
    if knowledge is None:
        return base
    views = knowledge.views(t, step, pursuers, evaders, free, evader_radii)
    return dataclasses.replace(base, views=views[0], evader_views=views[1])


def check_capable(strategy: Strategy, scenario: Scenario) -> Strategy:
    """``strategy``, if it can play ``scenario``. Every built-in plays every game but
    ``policy`` under a ``sensing`` key: a trained network has an input for every robot's
    position and none for a robot it cannot see. A strategy that does not declare
    ``limited_sensing`` is refused there, by name, with the strategies that can."""
    if scenario.sensing is not None and not strategy.limited_sensing:
        able = sorted(
            k for k, v in STRATEGIES.items() if v.side == strategy.side and getattr(v.factory, "limited_sensing", True)
        )
        raise InputError(
            f"{strategy.side} strategy {strategy.name!r}: was trained on every robot's position, the scenario has a "
            f"sensing key (strategies for limited sensing: {', '.join(able)})"
        )
    return strategy
