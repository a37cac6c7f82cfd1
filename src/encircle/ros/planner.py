"""One robot's planner, free of DDS: poses in, this robot's plan (and velocity command) out.

A :class:`RobotPlanner` owns its side's strategy (OA-ECBVC for a pursuer, a registered
evader policy for the evader), seeded and given the scene exactly as
:class:`encircle.sim.loop.World` gives them (:func:`~encircle.sim.loop.trial_rngs`,
:func:`~encircle.sim.loop.planner_scene`), and keeps only its own row of the side's
:class:`~encircle.Plan`. Every robot therefore runs the same deterministic computation
on the same poses as the centralised loop, and the team's rows put together are the
loop's plans. The row (goal and safe polygon) is what the simulated world executes
with the scenario's robot model; :attr:`Command.velocity` is the single integrator's
velocity command for a real base.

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
from ..core import observe
from ..dynamics.single import landing_velocity
from ..geometry.polygon import clip_halfplane, closest_point
from ..sim.loop import planner_scene, trial_rngs
from ..strategies.base import Strategy
from ..world.scenario import Scenario

__all__ = ["Command", "RobotPlanner"]


@dataclass(frozen=True, eq=False)
class Command:
    """A planned step of one robot.

    velocity (2,) [m/s]: the single integrator's command toward the goal; goal (2,) [m];
    safe (k, 2) [m]: the convex safe polygon (CCW), tightened when teammates' poses are
    stale (``tightened``); phase, box: the side's plan facts (pursuers' phase and E).
    """

    velocity: np.ndarray
    goal: np.ndarray
    safe: np.ndarray
    tightened: bool
    phase: int = -1
    box: np.ndarray | None = None


class RobotPlanner:
    """Plans for robot ``index`` (0 … n−1 a pursuer, n the evader) with ``strategy``.

    ``strategy`` is the side's Strategy instance (``make_strategy``); ``seed`` the trial
    seed, split per side as in ``simulate``; ``scenario`` carries the model and the
    uncertainty (whose declared error bound inflates the radii the strategy plans with);
    ``keep_inside`` keeps a pursuer inside the world box (module docstring).
    """

    def __init__(self, scenario: Scenario, index: int, strategy: Strategy, seed: int = 0, keep_inside: bool = False):
        n = scenario.pursuers.size
        if not 0 <= index <= n:
            raise ValueError(f"robot index {index} out of range 0..{n}")
        self.scenario = scenario
        self.index = index
        self.is_evader = index == n
        if strategy.side != ("evader" if self.is_evader else "pursuer"):
            raise ValueError(f"strategy {strategy.name!r} plans for the {strategy.side}s")
        self.strategy = strategy
        self.scene = planner_scene(scenario)
        strategy.reset(self.scene, trial_rngs(seed).side(strategy.side))
        team = self.scene.scenario.evader if self.is_evader else self.scene.scenario.pursuers
        self.max_speed = team.max_speed
        self.radius = float(team.radii[0 if self.is_evader else index])
        self.keep_inside = bool(keep_inside) and not self.is_evader

    def command(self, step: int, positions: np.ndarray, ages: np.ndarray | None = None) -> Command:
        """Plan step ``step`` on ``positions`` (n + 1, 2) [m] (pursuers, then the evader).

        ages : (n + 1,) how old each pose is [s] (0 = current); only a pursuer uses them.
        """
        sc = self.scenario
        n = sc.pursuers.size
        P = np.ascontiguousarray(positions[:n], dtype=np.float64)
        e = np.ascontiguousarray(positions[n], dtype=np.float64)
        plan = self.strategy.plan(observe(step * sc.dt, step, P, e))
        row = 0 if self.is_evader else self.index
        goal = plan.goals[row]
        p = e if self.is_evader else P[self.index]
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
        )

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
