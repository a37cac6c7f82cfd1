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
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..cells import evader_cell_kernel, project_into
from ..core import Observation, Plan
from ..errors import InputError
from ..world.scene import Scene
from .base import Strategy, register

__all__ = ["EvaderStrategy", "FleeNearest", "RandomWalk", "Static", "VoronoiCentroid", "Waypoints"]


class EvaderStrategy(Strategy):
    """Shared machinery: the evader's cell and projection of a wish onto it."""

    side = "evader"

    def reset(self, scene: Scene, rng: np.random.Generator) -> None:
        super().reset(scene, rng)
        sc = scene.scenario
        self._radius = float(sc.evader.radii[0])
        self._world = sc.world.as_array()
        self._step_length = sc.evader.max_speed * sc.dt

    def wish(self, obs: Observation, centroid: np.ndarray) -> np.ndarray:
        """Where the policy would like to be (projected onto the cell afterwards)."""
        raise NotImplementedError  # pragma: no cover

    def plan(self, obs: Observation) -> Plan:
        cell = np.empty((1, 2, self.scene.max_vertices))
        k, gx, gy, _ = evader_cell_kernel(
            obs.pursuers, obs.evader, self._radius, self._world, self.scene.packed, cell[0]
        )
        goal = self.wish(obs, np.array([gx, gy]))
        # The cell contains the evader: the projected goal keeps the step inside it.
        goal = project_into(cell[0], k, obs.evader, np.asarray(goal, dtype=np.float64))
        return Plan(goal[None, :], cell, np.array([k]))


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
    summary = "correlated random walk at full speed (heading noise turn_sigma per step)"

    @dataclass(frozen=True)
    class Params:
        turn_sigma: float = 0.5

        def __post_init__(self):
            # Beyond a few radians the heading is uniform anyway; the bound keeps the
            # summed heading finite over any run (MAX_STEPS turns of 1000 σ).
            if not 0 <= self.turn_sigma <= 1000:
                raise InputError(f"turn_sigma: must be between 0 and 1000 rad, got {self.turn_sigma}")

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
