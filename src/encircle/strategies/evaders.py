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

Several evaders (``several_evaders``: all but ``random-walk`` and ``waypoints``, whose
state is one evader's, and ``predictive``): each evader still in the game plans as if
alone (the policy's wish from that evader's own Observation) on its own cell, which is
also cut by Eq. (10) lines buffered by the radii with every other evader
(:func:`encircle.cells.evader_cells_multi_kernel`), so evaders never collide either.
An evader out of the game stays put.

Limited sensing (``limited_sensing``: all but ``predictive``, whose memory is of every
pursuer): each evader plans as above on its own View — the pursuers, evaders and
obstacles it senses within R_s (:meth:`EvaderStrategy._plan_views`); one that senses no
pursuer has nothing to flee and stays put.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..cells import evader_cell_kernel, evader_cells_multi_kernel, project_into
from ..core import Observation, Plan, observe
from ..errors import InputError
from ..world.scene import Scene
from .base import Strategy, register

__all__ = ["EvaderStrategy", "FleeNearest", "RandomWalk", "Static", "VoronoiCentroid", "Waypoints"]


class EvaderStrategy(Strategy):
    """Shared machinery: the evader's cell and projection of a wish onto it."""

    side = "evader"
    #: Plans for several evaders (each one's wish from its own Observation).
    several_evaders: ClassVar[bool] = True
    limited_sensing: ClassVar[bool] = True

    def reset(self, scene: Scene, rng: np.random.Generator) -> None:
        super().reset(scene, rng)
        sc = scene.scenario
        self._radius = float(sc.evader.radii[0])
        self._radii = np.ascontiguousarray(sc.evader.radii, dtype=np.float64)
        self._world = sc.world.as_array()
        self._step_length = sc.evader.max_speed * sc.dt

    def wish(self, obs: Observation, centroid: np.ndarray) -> np.ndarray:
        """Where the policy would like to be (projected onto the cell afterwards)."""
        raise NotImplementedError  # pragma: no cover

    def plan(self, obs: Observation) -> Plan:
        if obs.evader_views is not None:
            return self._plan_views(obs)
        if obs.several:
            return self._plan_several(obs)
        return self._plan_one(obs, self.scene.packed)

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
            return self._plan_one(own, v.obstacles, still=v.obs is None)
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
                wish = np.asarray(self.wish(observe(obs.t, obs.step, v.pursuers, E[k]), centroids[v.me]))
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
            self.scene.packed,
            self.scene.max_vertices,
        )
        goals = E.copy()
        for k in np.flatnonzero(obs.free):
            own = observe(obs.t, obs.step, obs.pursuers, E[k])
            wish = np.asarray(self.wish(own, centroids[k]), dtype=np.float64)
            goals[k] = project_into(cells[k], counts[k], E[k], wish)
        return Plan(goals, cells, counts)


@register
class VoronoiCentroid(EvaderStrategy):
    """Eq. (20): full speed toward the centroid of its own world-bounded Voronoi cell."""

    name = "voronoi-centroid"
    summary = "Eq. 20: toward the centroid of its own Voronoi cell, bounded by the world box (default)"

    def wish(self, obs, centroid):
        return centroid if math.isfinite(centroid[0]) else obs.evader


def _direction_step(origin: np.ndarray, direction: np.ndarray, length: float) -> np.ndarray:
    norm = math.hypot(direction[0], direction[1])
    if norm == 0.0:
        return origin.copy()
    return origin + direction * (length / norm)


@register
class FleeNearest(EvaderStrategy):
    """One full step straight away from the nearest pursuer."""

    name = "flee-nearest"
    summary = "one full-speed step straight away from the nearest pursuer"

    def wish(self, obs, centroid):
        d = obs.pursuers - obs.evader
        i = int(np.argmin(np.hypot(d[:, 0], d[:, 1])))
        return _direction_step(obs.evader, obs.evader - obs.pursuers[i], self._step_length)


@register
class RandomWalk(EvaderStrategy):
    """A correlated random walk: the heading turns by N(0, turn_sigma²) [rad] each step."""

    name = "random-walk"
    several_evaders = False  # one heading
    summary = "correlated random walk at full speed (heading noise turn_sigma per step)"

    @dataclass(frozen=True)
    class Params:
        turn_sigma: float = 0.5

        def __post_init__(self):
            if not self.turn_sigma >= 0:
                raise InputError(f"turn_sigma: must be non-negative, got {self.turn_sigma}")

    def reset(self, scene, rng):
        super().reset(scene, rng)
        self._heading = float(rng.uniform(0.0, 2.0 * math.pi))

    def wish(self, obs, centroid):
        self._heading += float(self.rng.normal(0.0, self.params.turn_sigma))
        heading = np.array([math.cos(self._heading), math.sin(self._heading)])
        return _direction_step(obs.evader, heading, self._step_length)


@register
class Static(EvaderStrategy):
    """Does not move."""

    name = "static"
    summary = "does not move"

    def wish(self, obs, centroid):
        return obs.evader


@register
class Waypoints(EvaderStrategy):
    """Visits ``points`` in order at full speed; ``loop`` cycles, otherwise it stops at the last."""

    name = "waypoints"
    several_evaders = False  # one route
    summary = "visits the scripted points in order (param points=[[x,y],...], loop=true|false)"

    @dataclass(frozen=True)
    class Params:
        points: tuple = ()
        loop: bool = False
        tolerance: float = 0.05

        def __post_init__(self):
            try:
                pts = np.asarray(self.points, dtype=float).reshape(-1, 2)
            except (TypeError, ValueError):
                raise InputError(f"points: expected [[x, y], ...], got {self.points!r}") from None
            if len(pts) == 0 or not np.all(np.isfinite(pts)):
                raise InputError("points: give at least one finite [x, y] waypoint")
            object.__setattr__(self, "points", tuple(map(tuple, pts.tolist())))

    def reset(self, scene, rng):
        super().reset(scene, rng)
        self._next = 0
        self._points = np.asarray(self.params.points, dtype=float)

    def wish(self, obs, centroid):
        target = self._points[self._next]
        if math.hypot(*(target - obs.evader)) <= self.params.tolerance:
            if self._next + 1 < len(self._points):
                self._next += 1
            elif self.params.loop:
                self._next = 0
            target = self._points[self._next]
        return target
