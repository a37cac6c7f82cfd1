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

from ..core import Observation, Plan, View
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

    def plan_robot(self, obs: Observation, i: int) -> Plan:
        """Pursuer ``i``'s own plan under limited sensing, from its View ``obs.views[i]``
        alone (and its mind): a one-row Plan whose info is what :meth:`plan` takes from
        the first pursuer that knows of an evader (nothing while ``i`` searches). Row
        ``i`` of :meth:`plan`, bit for bit: what one robot computes for itself (the ROS 2
        runtime's node, :class:`encircle.ros.planner.RobotPlanner`)."""
        assert obs.views is not None and self.side == "pursuer"
        self._make_minds()
        K, m = self.scene.max_vertices, self.scene.scenario.evader.size
        row = self._plan_view(i, obs.views[i])
        goal, safe, safe_k, cell, cell_k, flag, target, lead = row
        info: dict = {"goal_flags": np.array([flag]), "searching": int(obs.views[i].obs is None)}
        if m > 1:
            info["assignment"] = np.array([target], dtype=np.int16)
        info |= _lead_facts(lead, obs.views[i], m)
        return Plan(goal[None, :], _padded(safe, K), np.array([safe_k]), _padded(cell, K), np.array([cell_k]), info)

    def _make_minds(self) -> None:
        """Each pursuer's mind and search sweep, made on the first step under limited sensing."""
        if self._minds:
            return
        sc = self.scene.scenario
        R = sc.sensing.range if sc.sensing is not None and sc.sensing.range is not None else math.inf
        self._minds = [self.strategy.mind() for _ in range(sc.pursuers.size)]
        span = max(sc.world.xmax - sc.world.xmin, sc.world.ymax - sc.world.ymin)
        self._sweeps = [Sweep(sc, i, min(R, span)) for i in range(sc.pursuers.size)]

    def _plan_view(self, i: int, view: View) -> tuple:
        """Pursuer ``i``'s row planned on its ``view``: (goal (2,), safe (2, k), safe_k,
        cell (2, k'), cell_k, goal flag, chased evader's team index (−1: none), the info of
        its mind's plan (None while it searches))."""
        sc = self.scene.scenario
        K, m = self.scene.max_vertices, sc.evader.size
        radii = np.ascontiguousarray(sc.pursuers.radii[view.members], dtype=np.float64)
        sweep = self._sweeps[i]
        if view.obs is None:
            if not sweep.searching:
                self._minds[i] = self.strategy.mind()  # its state starts afresh on re-acquiring
            target = sweep.waypoint(view.pursuers[view.me])
            step_length = sc.pursuers.max_speed * sc.dt
            polygon, k, goal = search_step_kernel(
                view.me, view.pursuers, radii, view.evader_positions, view.evader_radii, target, step_length,
                view.obstacles, K,
            )
            return goal, polygon, k, polygon, k, 0, -1, None
        sweep.stop()
        mind = self._minds[i]
        mind.know(radii, view.obstacles, view.members, view.evaders)
        plan = mind.plan(view.obs)
        me = view.me
        drawn, drawn_k = (plan.safe, plan.safe_k) if plan.cell is None else (plan.cell, plan.cell_k)
        assert drawn_k is not None
        flag = plan.info["goal_flags"][me] if "goal_flags" in plan.info else 0
        chased = int(view.evaders[plan.info["assignment"][me]]) if m > 1 and "assignment" in plan.info else -1
        return plan.goals[me], plan.safe[me], plan.safe_k[me], drawn[me], drawn_k[me], flag, chased, plan.info

    def _plan_views(self, obs: Observation) -> Plan:
        """Every pursuer plans on its own View (module docstring)."""
        assert obs.views is not None
        sc = self.scene.scenario
        n, m, K = sc.pursuers.size, sc.evader.size, self.scene.max_vertices
        self._make_minds()
        goals = np.empty((n, 2))
        safe = np.zeros((n, 2, K))
        safe_k = np.zeros(n, dtype=np.int64)
        cell = np.zeros((n, 2, K))
        cell_k = np.zeros(n, dtype=np.int64)
        flags = np.zeros(n, dtype=np.int64)
        assignment = np.full(n, -1, dtype=np.int16)
        lead: dict = {}
        lead_view = None
        for i, view in enumerate(obs.views):
            row = self._plan_view(i, view)
            goals[i], s_i, safe_k[i], c_i, cell_k[i], flags[i], assignment[i], info = row
            safe[i, :, : s_i.shape[1]] = s_i
            cell[i, :, : c_i.shape[1]] = c_i
            if not lead and info is not None:
                lead, lead_view = info, view
        info = {"goal_flags": flags, "searching": int(sum(v.obs is None for v in obs.views))}
        if m > 1:
            info["assignment"] = assignment
        return Plan(goals, safe, safe_k, cell, cell_k, info | _lead_facts(lead, lead_view, m))


def _padded(polygon: np.ndarray, K: int) -> np.ndarray:
    """(1, 2, K): one row's polygon (2, k) in a plan's layout."""
    out = np.zeros((1, 2, K))
    out[0, :, : polygon.shape[1]] = polygon
    return out


def _lead_facts(lead: dict | None, view: View | None, m: int) -> dict:
    """The side's phase and box (with several evaders, each evader's group phase and box,
    by team index) from the plan info ``lead`` of the first pursuer that knows of an
    evader, planned on ``view``; nothing when none does."""
    if m > 1:
        phases = np.full(m, -1, dtype=np.int8)
        boxes = np.full((m, 4), np.nan)
        if lead is not None and view is not None and "phases" in lead:
            phases[view.evaders] = lead["phases"]
            boxes[view.evaders] = lead["boxes"]
        return {"phases": phases, "boxes": boxes, "phase": int(phases[0]), "box": boxes[0]}
    if lead is not None and "phase" in lead:
        return {"phase": lead["phase"], "box": lead["box"]}
    return {}
