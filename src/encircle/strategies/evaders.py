"""Evader policies (paper §VI, Eq. 20; ALGORITHM.md §5).

Every policy computes the evader's own cell — unbuffered bisectors with every pursuer,
obstacle half-planes buffered by r_e, bounded by the world box — and keeps its goal
inside it, so the evader never hits an obstacle either.

==========================  ==========================================================
``voronoi-centroid``        Eq. (20): the area centroid of the cell (default)
``flee-nearest``            one full-speed step straight away from the nearest pursuer
``random-walk``             a heading that turns by N(0, turn_sigma²) each step
``static``                  stays put
``waypoints``               visits ``points`` in order (``loop`` to cycle)
==========================  ==========================================================
Goals off the cell are projected onto it (its closest point).

The wishes of ``voronoi-centroid``, ``flee-nearest``, ``random-walk`` and ``static`` are
compiled (:func:`evader_wish`, one function for the four), that of ``waypoints`` too
(:func:`waypoint_wish`), so the batched engine (:mod:`encircle.batch`) runs the very same
rules; ``random-walk`` draws its heading noise here, from the strategy's generator.
Several evaders: each evader still in the game plans as if alone (the policy's wish
from that evader's own Observation, with its own state: evader k > 0 has its own mind,
:meth:`EvaderStrategy.mind_of`) on its own cell, which is also cut by Eq. (10) lines
buffered by the radii with every other evader
(:func:`encircle.cells.evader_cells_multi_kernel`), so evaders never collide either.
An evader out of the game stays put.

Limited sensing: each evader plans as above on its own View — the pursuers, evaders and
obstacles it senses within R_s (:meth:`EvaderStrategy._plan_views`); one that senses no
pursuer has nothing to flee and stays put.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numba import njit

from ..cells import evader_cell_kernel, evader_cells_multi_kernel, project_into
from ..core import Observation, Plan, observe
from ..geometry.exact import python_hypot
from ..world.scene import Scene
from .base import Strategy, builtin

__all__ = [
    "EVADER_RULES",
    "EvaderStrategy",
    "FleeNearest",
    "RandomWalk",
    "Static",
    "VoronoiCentroid",
    "Waypoints",
    "evader_wish",
    "waypoint_wish",
]

#: The compiled wishes of :func:`evader_wish`, by strategy name.
EVADER_RULES = {"voronoi-centroid": 0, "flee-nearest": 1, "random-walk": 2, "static": 3}
_CENTROID, _FLEE, _HEADING, _STAY = (np.int64(v) for v in EVADER_RULES.values())


@njit(cache=True, error_model="numpy")
def direction_step(ox, oy, dx, dy, length):
    """(x, y): ``length`` [m] from (ox, oy) along (dx, dy); the origin for a zero direction.
    The norm is Python's ``math.hypot`` (:func:`~encircle.geometry.exact.python_hypot`)."""
    norm = python_hypot(dx, dy)
    if norm == 0.0:
        return ox, oy
    f = length / norm
    return ox + dx * f, oy + dy * f


@njit(cache=True, error_model="numpy")
def evader_wish(rule, pursuers, evader, cx, cy, length, heading):
    """(x, y) the evader wishes to reach, before projection onto its cell [m].

    rule : an :data:`EVADER_RULES` value; pursuers : (n, 2), evader : (2,) [m];
    (cx, cy) : its cell's centroid (NaN for an empty cell); length : v_e,max·Δt [m];
    heading : the random walk's heading [rad] after this step's turn.
    """
    ex = evader[0]
    ey = evader[1]
    if rule == _CENTROID:
        if math.isfinite(cx):
            return cx, cy
        return ex, ey
    if rule == _FLEE:
        # The first nearest pursuer (numpy's argmin of the C library's hypot).
        best = math.inf
        near = 0
        for i in range(pursuers.shape[0]):
            d = math.hypot(pursuers[i, 0] - ex, pursuers[i, 1] - ey)
            if d < best:
                best = d
                near = i
        return direction_step(ex, ey, ex - pursuers[near, 0], ey - pursuers[near, 1], length)
    if rule == _HEADING:
        return direction_step(ex, ey, math.cos(heading), math.sin(heading), length)
    return ex, ey


class EvaderStrategy(Strategy):
    """Shared machinery: the evader's cell and projection of a wish onto it."""

    side = "evader"

    def reset(self, scene: Scene, rng: np.random.Generator) -> None:
        super().reset(scene, rng)
        sc = scene.scenario
        self._radius = float(sc.evader.radii[0])
        self._radii = np.ascontiguousarray(sc.evader.radii, dtype=np.float64)
        self._world = sc.world.as_array()
        self._step_length = sc.evader.max_speed * sc.dt
        self._obstacles = scene.packed  # the obstacles it knows (its View's, under limited sensing)
        #: Several evaders: evader k's own planner state (k ≥ 1; evader 0's is this one).
        self._others: dict[int, EvaderStrategy] = {}

    def mind_of(self, k: int) -> EvaderStrategy:
        """Evader ``k``'s own planner state: this strategy for evader 0, a mind of its own
        (:meth:`~encircle.strategies.base.Strategy.mind`, made on first use) for the others."""
        if k == 0:
            return self
        if k not in self._others:
            mind = self.mind()
            assert isinstance(mind, EvaderStrategy)
            self._others[k] = mind
        return self._others[k]

    def wish(self, obs: Observation, centroid: np.ndarray) -> np.ndarray:
        """Where the policy would like to be (projected onto the cell afterwards)."""
        raise NotImplementedError  # pragma: no cover

    def plan(self, obs: Observation) -> Plan:
        if obs.evader_views is not None:
            return self._plan_views(obs)
        if obs.several:
            return self._plan_several(obs)
        return self._plan_one(obs, self._obstacles)

    def _plan_one(self, obs: Observation, obstacles: np.ndarray, still: bool = False) -> Plan:
        """The one evader's cell (bisectors with ``obs.pursuers``, ``obstacles`` packed)
        and goal: the policy's wish, or its own position when ``still``."""
        cell = np.empty((1, 2, self.scene.max_vertices))
        k, gx, gy, _ = evader_cell_kernel(obs.pursuers, obs.evader, self._radius, self._world, obstacles, cell[0])
        goal = obs.evader if still else self.wish(obs, np.array([gx, gy]))
        # The cell contains the evader: the projected goal keeps the step inside it.
        goal = project_into(cell[0], k, obs.evader, np.asarray(goal, dtype=np.float64))
        return Plan(goal[None, :], cell, np.array([k]))

    def _plan_views(self, obs: Observation) -> Plan:
        """Every evader plans on its own View (limited sensing): its cell from the robots
        and obstacles it senses, the policy's wish when it senses a pursuer and is in the
        game, else its own position. With every position sensed, the plan of
        :meth:`plan` on global information, bit for bit."""
        assert obs.evader_views is not None
        views = obs.evader_views
        if not obs.several:
            v = views[0]
            own = v.obs or Observation(obs.t, obs.step, v.pursuers, obs.evader, math.inf)
            self._obstacles = v.obstacles
            return self._plan_one(dataclasses.replace(own, members=v.members), v.obstacles, still=v.obs is None)
        assert obs.evaders is not None and obs.free is not None and obs.evader_radii is not None
        E, K = obs.evaders, self.scene.max_vertices
        goals = E.copy()
        cells = np.zeros((len(E), 2, K))
        counts = np.zeros(len(E), dtype=np.int64)
        for k, v in enumerate(views):
            polygons, c, centroids = evader_cells_multi_kernel(
                v.pursuers,
                v.evader_positions,
                self._radii[v.evaders],
                obs.evader_radii[v.evaders],
                obs.free[v.evaders],
                self._world,
                v.obstacles,
                K,
            )
            cells[k], counts[k] = polygons[v.me], c[v.me]
            if obs.free[k] and v.obs is not None:
                own = dataclasses.replace(observe(obs.t, obs.step, v.pursuers, E[k]), members=v.members)
                mind = self.mind_of(k)
                mind._obstacles = v.obstacles
                wish = np.asarray(mind.wish(own, centroids[v.me]))
                goals[k] = project_into(cells[k], counts[k], E[k], wish)
        return Plan(goals, cells, counts)

    def _plan_several(self, obs: Observation) -> Plan:
        """Every evader's cell and goal: the policy's wish on each one in the game, the
        evader's own position for one out of it."""
        assert obs.evaders is not None and obs.free is not None and obs.evader_radii is not None
        E = obs.evaders
        cells, counts, centroids = evader_cells_multi_kernel(
            obs.pursuers,
            E,
            self._radii,
            obs.evader_radii,
            obs.free,
            self._world,
            self._obstacles,
            self.scene.max_vertices,
        )
        goals = E.copy()
        for k in np.flatnonzero(obs.free):
            own = observe(obs.t, obs.step, obs.pursuers, E[k])
            wish = np.asarray(self.mind_of(int(k)).wish(own, centroids[k]), dtype=np.float64)
            goals[k] = project_into(cells[k], counts[k], E[k], wish)
        return Plan(goals, cells, counts)


@builtin("voronoi-centroid")
class VoronoiCentroid(EvaderStrategy):
    """Eq. (20): full speed toward the centroid of its own world-bounded Voronoi cell."""


    def wish(self, obs, centroid):
        return np.array(evader_wish(_CENTROID, obs.pursuers, obs.evader, centroid[0], centroid[1], 0.0, 0.0))


@builtin("flee-nearest")
class FleeNearest(EvaderStrategy):
    """One full step straight away from the nearest pursuer."""


    def wish(self, obs, centroid):
        return np.array(evader_wish(_FLEE, obs.pursuers, obs.evader, centroid[0], centroid[1], self._step_length, 0.0))


@builtin("random-walk")
class RandomWalk(EvaderStrategy):
    """A correlated random walk: the heading turns by N(0, turn_sigma²) [rad] each step."""

    def reset(self, scene, rng):
        super().reset(scene, rng)
        self._heading = float(rng.uniform(0.0, 2.0 * math.pi))

    def wish(self, obs, centroid):
        self._heading += float(self.rng.normal(0.0, self.params.turn_sigma))
        return np.array(
            evader_wish(_HEADING, obs.pursuers, obs.evader, centroid[0], centroid[1], self._step_length, self._heading)
        )


@builtin("static")
class Static(EvaderStrategy):
    """Does not move."""


    def wish(self, obs, centroid):
        return np.array(evader_wish(_STAY, obs.pursuers, obs.evader, centroid[0], centroid[1], 0.0, 0.0))


@builtin("waypoints")
class Waypoints(EvaderStrategy):
    """Visits ``points`` in order at full speed; ``loop`` cycles, otherwise it stops at the last."""

    def reset(self, scene, rng):
        super().reset(scene, rng)
        self._next = 0
        #: The points (m, 2) flattened: x0, y0, x1, y1, ... [m].
        self._points = np.asarray(self.params.points, dtype=np.float64).reshape(-1)

    def wish(self, obs, centroid):
        e = obs.evader
        x, y, self._next = waypoint_wish(self._points, self._next, float(e[0]), float(e[1]),
                                         float(self.params.tolerance), bool(self.params.loop))
        return np.array([x, y])


@njit(cache=True, error_model="numpy")
def waypoint_wish(points, current, ex, ey, tolerance, loop):
    """(x, y, index): the waypoint to head for and its index. points : (2 m,) x0, y0, x1,
    ... [m]; current : the index of the last target; (ex, ey) : the evader [m]. Within
    ``tolerance`` [m] of it the next one (the first again with ``loop``, else the last
    stays). The strategy and the batched engine call it."""
    if python_hypot(points[2 * current] - ex, points[2 * current + 1] - ey) <= tolerance:
        if current + 1 < points.shape[0] // 2:
            current += 1
        elif loop:
            current = 0
    return points[2 * current], points[2 * current + 1], current
