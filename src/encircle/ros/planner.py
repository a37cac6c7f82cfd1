"""One robot's planner, free of DDS: poses in, this robot's plan (and velocity command) out.

A :class:`RobotPlanner` owns its side's strategy (a registered pursuer strategy, or an
evader strategy for one of the evaders), seeded and given the scene exactly as
:class:`encircle.sim.loop.World` gives them (:func:`~encircle.sim.planning.trial_rngs`,
:func:`~encircle.sim.planning.planner_scene`), builds the Observation as the loop does
(:func:`~encircle.sim.planning.planning_observation`), plans through the loop's
:class:`~encircle.sim.side.Side`, and keeps only its own row of the side's
:class:`~encircle.Plan`. The row (goal and safe polygon) is what the simulated world
executes with the scenario's robot model; :attr:`Command.velocity` is the single
integrator's velocity command for a real base.

What a robot plans on (docs/ros.md, "What a node reads"):

- **Global information** (no ``sensing`` key): every robot's view is the whole state,
  so the robot runs its side's strategy on every position (each evader's own mind,
  :meth:`~encircle.strategies.evaders.EvaderStrategy.mind_of`, included) and keeps its
  row: the same deterministic computation on the same poses as the centralised loop,
  so the team's rows put together are the loop's plans.
- **Limited sensing** (a ``sensing`` key): the robot's View is built from the poses by
  the simulator's own :class:`~encircle.sim.knowledge.Knowledge` — what lies within its
  sensing range, what the teammates within communication reach sense, and its memory of
  each evader's last-known position — and a pursuer plans on its View alone
  (:meth:`~encircle.sim.side.Side.plan_robot`: its own mind, its own search). An evader
  plans its side's plan on the evaders' Views (:meth:`EvaderStrategy.plan`) and keeps its
  row: its row depends on its own View only, but a ``random-walk`` side draws every
  evader's heading from one generator, in evader order, as the simulator does.
- **Several evaders**: which evaders are still in the game and the disc each is kept
  clear by (``game``: the world's :class:`~encircle.ros.messages.GameState`) come from
  the referee, as capture does.

Stale teammates. A pursuer that last heard of teammate j ``age_j`` seconds ago only
knows that j lies within δ_j = age_j · v_max of the reported pose, so it treats j as a
disc of radius r_j + δ_j: it tightens its safe polygon by the half-plane
a·(x − p_i) ≤ max((‖p_j − p_i‖ − r_i − r_j − δ_j)/2, 0), a = (p_j − p_i)/‖p_j − p_i‖ —
the gap-splitting line of Eq. (10) for the grown disc — and projects its goal into it.
The polygon still contains p_i, so the step stays inside the original safe set as
well. With fresh poses (all ages 0) nothing changes.

Inside the world box. With ``keep_inside`` a pursuer's safe polygon is also clipped by
the world box's four half-planes moved in by its radius, x_lo + r_i ≤ x ≤ x_hi − r_i and
likewise in y (each offset floored at the robot's own position, so the polygon keeps
p_i), and its goal projected into the result: the robot's disc never leaves the arena
by its own step. Off by default, so the rows equal the centralised loop's (the box
then only bounds the evader's cell, Eq. 20); ``encircle ros node`` turns it on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..control.clamp import clamped_step
from ..dynamics.single import landing_velocity
from ..geometry.polygon import clip_halfplane, closest_point
from ..sim.knowledge import Knowledge
from ..sim.outcomes import IN_GAME
from ..sim.planning import check_capable, planner_scene, planning_observation, trial_rngs
from ..sim.side import Side
from ..strategies.base import Strategy
from ..world.scenario import Scenario

__all__ = ["Command", "RobotPlanner"]


@dataclass(frozen=True, eq=False)
class Command:
    """A planned step of one robot.

    velocity (2,) [m/s]: the single integrator's command toward the goal; goal (2,) [m];
    safe (k, 2) [m]: the convex safe polygon (CCW), tightened when teammates' poses are
    stale (``tightened``); phase, box: the side's plan facts (pursuers' phase and E);
    searching: planned by the search rule, knowing of no evader (limited sensing);
    target: several evaders, the team index of the evader this pursuer chases (−1:
    none); phases (m,), boxes (m, 4) [m]: several evaders, each evader's group phase and
    box as its side's plan says them (None: not planned).
    """

    velocity: np.ndarray
    goal: np.ndarray
    safe: np.ndarray
    tightened: bool
    phase: int = -1
    box: np.ndarray | None = None
    searching: bool = False
    target: int = -1
    phases: np.ndarray | None = None
    boxes: np.ndarray | None = None


class RobotPlanner:
    """Plans for robot ``index`` (0 … n−1 the pursuers, n … n+m−1 the evaders) with ``strategy``.

    ``strategy`` is the side's Strategy instance (``make_strategy``), checked to play the
    scenario as ``encircle run`` checks it; ``seed`` the trial seed, split per side as in
    ``simulate``; ``scenario`` carries the model, the uncertainty (whose declared error
    bound inflates the radii the strategy plans with) and the ``sensing`` key;
    ``keep_inside`` keeps a pursuer inside the world box (module docstring).
    """

    def __init__(self, scenario: Scenario, index: int, strategy: Strategy, seed: int = 0, keep_inside: bool = False):
        n, m = scenario.pursuers.size, scenario.evader.size
        if not 0 <= index < n + m:
            raise ValueError(f"robot index {index} out of range 0..{n + m - 1}")
        self.scenario = scenario
        self.index = index
        self.is_evader = index >= n
        #: The robot's row in its side's plan (its index in its team).
        self.row = index - n if self.is_evader else index
        if strategy.side != ("evader" if self.is_evader else "pursuer"):
            raise ValueError(f"strategy {strategy.name!r} plans for the {strategy.side}s")
        self.strategy = check_capable(strategy, scenario)
        self.scene = planner_scene(scenario)
        self.side = Side(strategy)
        self.side.reset(self.scene, trial_rngs(seed).side(strategy.side))
        #: What each robot knows under limited sensing (None: every position).
        self.knowledge = Knowledge(self.scene, scenario.sensing) if scenario.sensing is not None else None
        team = self.scene.scenario.evader if self.is_evader else self.scene.scenario.pursuers
        self.max_speed = team.max_speed
        self.radius = float(team.radii[self.row])
        self.keep_inside = bool(keep_inside) and not self.is_evader
        #: Every evader in the game, each kept clear by its planning radius (the world's
        #: start); ``command``'s ``game`` replaces it.
        self._game = (np.zeros(m, dtype=np.int8), np.array(self.scene.scenario.evader.radii, dtype=np.float64))

    def command(
        self,
        step: int,
        positions: np.ndarray,
        ages: np.ndarray | None = None,
        game: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> Command:
        """Plan step ``step`` on ``positions`` (n + m, 2) [m] (pursuers, then the evaders).

        ages : (n + m,) how old each pose is [s] (0 = current); only a pursuer uses them.
        game : with several evaders, (status (m,) int8: 0 in the game, 1 captured, 2
            escaped; held (m,) [m]: the disc each evader is kept clear by), as the world
            decided them at this step; None: the last given (at first, every evader in
            the game).
        """
        sc = self.scenario
        n = sc.pursuers.size
        if game is not None:
            self._game = (np.asarray(game[0], dtype=np.int8), np.asarray(game[1], dtype=np.float64))
        status, held = self._game
        P = np.ascontiguousarray(positions[:n], dtype=np.float64)
        E = np.ascontiguousarray(positions[n:], dtype=np.float64)
        obs = planning_observation(step * sc.dt, step, P, E, status == IN_GAME, held, self.knowledge)
        if obs.views is not None and not self.is_evader:
            plan, row = self.side.plan_robot(obs, self.index), 0  # its own View alone
        else:
            plan, row = self.side.plan(obs), self.row
        goal = plan.goals[row]
        p = E[self.row] if self.is_evader else P[self.index]
        safe = plan.safe_polygon(row)
        tightened = False
        if self.keep_inside:
            safe, goal = self._inside_box(safe, goal, p)
        if not self.is_evader and ages is not None and np.any(ages[:n] > 0):
            safe, goal, tightened = self._tighten(safe, goal, p, P, ages[:n])
        target = clamped_step(p[None, :], goal[None, :], self.max_speed, sc.dt)[0]
        box = plan.info.get("box")
        return Command(
            landing_velocity(p, target, sc.dt),
            goal,
            safe,
            tightened,
            int(plan.info.get("phase", -1)),
            None if box is None else np.asarray(box, dtype=np.float64),
            bool(plan.info.get("searching", 0)) and obs.views is not None and not self.is_evader,
            *self._several_facts(plan.info, row),
        )

    def _several_facts(self, info: dict, row: int) -> tuple[int, np.ndarray | None, np.ndarray | None]:
        """(target, phases, boxes) of a pursuer's row in a game of several evaders, from
        its plan's ``info`` (the side's, or under limited sensing its own, team-indexed)."""
        if self.is_evader or self.scenario.evader.size == 1:
            return -1, None, None
        target = int(info["assignment"][row]) if "assignment" in info else -1
        if "phases" not in info:
            return target, None, None
        return target, np.asarray(info["phases"]), np.asarray(info["boxes"], dtype=np.float64)

    def _inside_box(self, polygon, goal, p):
        lo_x, lo_y, hi_x, hi_y = self.scenario.world.as_array()
        r = self.radius
        walls = (
            ((1.0, 0.0), hi_x - r - p[0]),
            ((-1.0, 0.0), p[0] - lo_x - r),
            ((0.0, 1.0), hi_y - r - p[1]),
            ((0.0, -1.0), p[1] - lo_y - r),
        )
        return _restrict(polygon, goal, p, walls)

    def _tighten(self, polygon, goal, p, P, ages):
        radii = self.scene.scenario.pursuers.radii  # as the strategy plans: inflated by any error bound
        lines = []
        for j in np.flatnonzero(ages > 0):
            if j == self.index:
                continue
            d_vec = P[j] - p
            d = math.hypot(d_vec[0], d_vec[1])
            if d <= 0.0:
                continue
            slack = ages[j] * self.scenario.pursuers.max_speed
            lines.append((d_vec / d, 0.5 * (d - self.radius - radii[j] - slack)))
        return (*_restrict(polygon, goal, p, lines), True)


def _restrict(polygon: np.ndarray, goal: np.ndarray, p: np.ndarray, halfplanes) -> tuple[np.ndarray, np.ndarray]:
    """``polygon`` (k, 2) clipped by the half-planes a·(x − p) ≤ max(b, 0) (floored at 0,
    so each keeps ``p``) that cut it, and ``goal`` projected into the result; both as
    given when none cuts. A polygon clipped away leaves the robot at ``p``."""
    local = polygon - p
    clipped = False
    for normal, offset in halfplanes:
        a, b = np.asarray(normal, dtype=np.float64), max(offset, 0.0)
        if len(local) and np.max(local @ a) > b:
            local = clip_halfplane(local, a, b)
            clipped = True
    if not clipped:
        return polygon, goal
    if len(local) == 0:
        return np.array([p]), p.copy()
    return p + local, p + closest_point(local, goal - p)
