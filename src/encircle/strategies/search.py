"""Searching for an evader no pursuer knows of (limited sensing, docs/sensing.md).

The rule, deterministic: a pursuer that knows of no evader still in the game — none
sensed by it or shared with it, none remembered (a remembered position is approached
as the evader's until the pursuer is within R_s / 2 of it,
:mod:`encircle.sim.knowledge`) — sweeps its own part of the arena:

1. the search area (the escape window, else the world box) is cut into n vertical
   strips of equal width, strip i for pursuer i, so the team spreads out;
2. each strip is covered by vertical lanes 2·R_s apart (the first R_s inside the strip,
   at least one, in its middle if the strip is narrower), walked up and down end to
   end, R_s inside the area's bottom and top (a boustrophedon: everything within R_s of
   the path is sensed);
3. starting a search, a pursuer heads for the waypoint of its sweep nearest to it, then
   follows the sweep cyclically; a waypoint counts as reached within
   max(R_s / 2, v_p·Δt), or after 2·d/(v_p·Δt) + 20 steps spent on it (d its distance
   when it became the target: an obstacle may block it).

Each step moves toward the waypoint inside the pursuer's safe set S_i, cut by every
robot it knows and every obstacle it senses (:func:`search_step_kernel`): the clamped
step stays in S_i, as every other step does.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..cells import _site_polygon, clip_workspace, store_polygon
from ..geometry._kernels import ZERO, closest_point_polygon
from ..world.scenario import Scenario

__all__ = ["Sweep", "search_step_kernel", "sweep_waypoints"]


@njit(cache=True, error_model="numpy")
def search_step_kernel(i, pursuers, radii, robots, robot_radii, target, reach, obstacles, K):
    """Pursuer ``i``'s safe polygon S_i ∩ R_i and the point of it nearest ``target``.

    pursuers : (k, 2) [m] the known pursuers, radii (k,) [m]; robots : (j, 2) [m] the
    known evaders, robot_radii (j,) [m] (−1: unbuffered bisector, Eq. 12; else a held
    disc, Eq. 10); target : (2,) [m]; reach : half-size of the reachable box R_i about
    p_i, v_p·Δt [m]; obstacles : ``ObstacleSet.packed``; K : vertex capacity.
    Returns polygon (2, K) absolute, its vertex count, and the goal (2,) (p_i when the
    polygon is empty, which a collision-free state never gives).
    """
    k_p = pursuers.shape[0]
    nbr = np.empty((k_p + robots.shape[0], 2))
    nbr_radius = np.empty(k_p + robots.shape[0])
    for a in range(k_p):
        nbr[a, 0] = pursuers[a, 0]
        nbr[a, 1] = pursuers[a, 1]
        nbr_radius[a] = radii[a]
    for b in range(robots.shape[0]):
        nbr[k_p + b, 0] = robots[b, 0]
        nbr[k_p + b, 1] = robots[b, 1]
        nbr_radius[k_p + b] = robot_radii[b]
    sx = pursuers[i, 0]
    sy = pursuers[i, 1]
    box = np.empty(4)
    box[0] = sx - reach
    box[1] = sy - reach
    box[2] = sx + reach
    box[3] = sy + reach
    seen, cand, W, cell = clip_workspace(K, obstacles)
    k = _site_polygon(sx, sy, radii[i], nbr, nbr_radius, i, box, radii[i], obstacles, seen, cand, W, cell)
    polygon = np.zeros((2, K))
    store_polygon(polygon, ZERO, cell, k, sx, sy)
    goal = np.empty(2)
    goal[0] = sx
    goal[1] = sy
    if k > 0:
        qx, qy, d = closest_point_polygon(cell[0], cell[1], ZERO, k, target[0] - sx, target[1] - sy)
        goal[0] = sx + (qx if d > 0.0 else target[0] - sx)
        goal[1] = sy + (qy if d > 0.0 else target[1] - sy)
    return polygon, k, goal


def sweep_waypoints(
    area: tuple[float, float, float, float], strips: int, strip: int, sensing_range: float
) -> np.ndarray:
    """(w, 2) [m] the boustrophedon of ``strip`` of ``strips`` over ``area`` [x_lo, y_lo,
    x_hi, y_hi] with lanes 2·R_s apart (module docstring, rule 2)."""
    x_lo, y_lo, x_hi, y_hi = area
    width = (x_hi - x_lo) / strips
    a, b = x_lo + strip * width, x_lo + (strip + 1) * width
    R = sensing_range
    lanes = list(np.arange(a + R, b, 2.0 * R)) if width >= 2.0 * R else [0.5 * (a + b)]
    bottom, top = (y_lo + R, y_hi - R) if y_hi - y_lo >= 2.0 * R else ((y_lo + y_hi) / 2,) * 2
    points = []
    for j, x in enumerate(lanes):
        ends = (bottom, top) if j % 2 == 0 else (top, bottom)
        points += [(x, ends[0]), (x, ends[1])]
    return np.array(points, dtype=np.float64)


class Sweep:
    """The search state of one pursuer (the rule of the module docstring)."""

    def __init__(self, scenario: Scenario, pursuer: int, sensing_range: float):
        box = scenario.escape or scenario.world
        self.waypoints = sweep_waypoints(
            (box.xmin, box.ymin, box.xmax, box.ymax), scenario.pursuers.size, pursuer, sensing_range
        )
        self.step_length = scenario.pursuers.max_speed * scenario.dt
        self.tolerance = max(0.5 * sensing_range, self.step_length)
        self.searching = False
        self.target = 0
        self.budget = 0

    def _aim(self, index: int, position: np.ndarray) -> None:
        self.target = index % len(self.waypoints)
        d = math.hypot(*(self.waypoints[self.target] - position))
        self.budget = int(2.0 * d / self.step_length) + 20

    def stop(self) -> None:
        """The pursuer knows of an evader again: the next search starts afresh."""
        self.searching = False

    def waypoint(self, position: np.ndarray) -> np.ndarray:
        """(2,) [m] where the pursuer at ``position`` heads this step."""
        if not self.searching:
            self.searching = True
            self._aim(int(np.argmin(np.hypot(*(self.waypoints - position).T))), position)
        elif math.hypot(*(self.waypoints[self.target] - position)) <= self.tolerance or self.budget <= 0:
            self._aim(self.target + 1, position)
        self.budget -= 1
        return self.waypoints[self.target]
