"""One side's plan composed from its robots' plans: the planning contract of every strategy.

Every robot plans from its own view (docs/algorithm.md, "Writing a strategy"):

- **Global information** (no ``sensing`` key): every robot's view is the whole state, the
  same for every robot of the side. A strategy is deterministic in what it is shown, so
  every robot's planner state ("mind") evolves identically, and one call of
  ``Strategy.plan`` on the shared Observation gives every robot's row — the plan each
  robot would make for itself, computed once.
- **Limited sensing** (``Observation.views``): pursuer i's mind (its own instance of the
  strategy, :meth:`~encircle.strategies.base.Strategy.mind`) is told what i knows
  (:meth:`~encircle.strategies.base.Strategy.know`: the known pursuers' radii, the known
  evaders, the known obstacles) and plans on i's View; i keeps its own row. A pursuer
  that knows of no evader searches (:mod:`encircle.strategies.search`), whatever its
  strategy, and starts its mind afresh when it re-acquires one. Evader strategies plan
  each evader on its own View themselves
  (:meth:`~encircle.strategies.evaders.EvaderStrategy.plan`).

The rows put together are the side's :class:`~encircle.core.Plan`; with every position
known, every mind sees the team's Observation and the plan is the one of global
information, bit for bit (``tests/test_sensing.py``).
"""

from __future__ import annotations

import math

import numpy as np

from ..core import Observation, Plan
from ..strategies.base import Strategy
from ..strategies.search import Sweep, search_step_kernel
from ..world.scene import Scene

__all__ = ["Side"]


class Side:
    """The robots of one side planning with ``strategy`` (reset by :meth:`reset`).

    ``plan(obs)`` returns the side's Plan for the World's Observation ``obs``.
    """

    def __init__(self, strategy: Strategy):
        self.strategy = strategy
        self._minds: list[Strategy] = []
        self._sweeps: list[Sweep] = []

    @property
    def name(self) -> str:
        return self.strategy.name

    @property
    def side(self) -> str:
        return self.strategy.side

    def reset(self, scene: Scene, rng: np.random.Generator) -> None:
        self.strategy.reset(scene, rng)
        self.scene = scene
        self._minds = []
        self._sweeps = []

    def plan(self, obs: Observation) -> Plan:
        if obs.views is None or self.side == "evader":
            return self.strategy.plan(obs)
        return self._plan_views(obs)

    def _plan_views(self, obs: Observation) -> Plan:
        """Every pursuer plans on its own View (module docstring)."""
        assert obs.views is not None
        sc = self.scene.scenario
        n, m, K = sc.pursuers.size, sc.evader.size, self.scene.max_vertices
        if not self._minds:
            R = sc.sensing.range if sc.sensing is not None and sc.sensing.range is not None else math.inf
            self._minds = [self.strategy.mind() for _ in range(n)]
            span = max(sc.world.xmax - sc.world.xmin, sc.world.ymax - sc.world.ymin)
            self._sweeps = [Sweep(sc, i, min(R, span)) for i in range(n)]
        radii_all = sc.pursuers.radii
        goals = np.empty((n, 2))
        safe = np.zeros((n, 2, K))
        safe_k = np.zeros(n, dtype=np.int64)
        cell = np.zeros((n, 2, K))
        cell_k = np.zeros(n, dtype=np.int64)
        flags = np.zeros(n, dtype=np.int64)
        assignment = np.full(n, -1, dtype=np.int16)
        phases = np.full(m, -1, dtype=np.int8)
        boxes = np.full((m, 4), np.nan)
        lead: dict = {}
        step_length = sc.pursuers.max_speed * sc.dt
        for i, view in enumerate(obs.views):
            radii = np.ascontiguousarray(radii_all[view.members], dtype=np.float64)
            sweep = self._sweeps[i]
            if view.obs is None:
                if not sweep.searching:
                    self._minds[i] = self.strategy.mind()  # its state starts afresh on re-acquiring
                target = sweep.waypoint(view.pursuers[view.me])
                polygon, k, goal = search_step_kernel(
                    view.me, view.pursuers, radii, view.evader_positions, view.evader_radii, target, step_length,
                    view.obstacles, K,
                )
                goals[i], safe[i], cell[i], safe_k[i], cell_k[i] = goal, polygon, polygon, k, k
                continue
            sweep.stop()
            mind = self._minds[i]
            mind.know(radii, view.obstacles, view.members, view.evaders)
            plan = mind.plan(view.obs)
            me = view.me
            goals[i] = plan.goals[me]
            drawn, drawn_k = (plan.safe, plan.safe_k) if plan.cell is None else (plan.cell, plan.cell_k)
            assert drawn_k is not None
            safe_k[i], cell_k[i] = plan.safe_k[me], drawn_k[me]
            safe[i, :, : plan.safe.shape[2]] = plan.safe[me]
            cell[i, :, : drawn.shape[2]] = drawn[me]
            if "goal_flags" in plan.info:
                flags[i] = plan.info["goal_flags"][me]
            if m > 1 and "assignment" in plan.info:
                assignment[i] = view.evaders[plan.info["assignment"][me]]
            if not lead:
                lead = plan.info
                if m > 1 and "phases" in lead:
                    phases[view.evaders] = lead["phases"]
                    boxes[view.evaders] = lead["boxes"]
        info: dict = {"goal_flags": flags, "searching": int(sum(v.obs is None for v in obs.views))}
        if m > 1:
            info |= {"assignment": assignment, "phases": phases, "boxes": boxes}
            info |= {"phase": int(phases[0]), "box": boxes[0]}
        elif "phase" in lead:
            info |= {"phase": lead["phase"], "box": lead["box"]}
        return Plan(goals, safe, safe_k, cell, cell_k, info)
