"""Evaders that look for a way out (the paper's §VIII asks for
"various unknown escape policies").

Both share :class:`~encircle.strategies.evaders.EvaderStrategy`: the wish is projected
onto the evader's own cell (unbuffered bisectors with every pursuer, obstacle half-planes
buffered by r_e, bounded by the world box — the cell ``voronoi-centroid`` uses, Eq. 20),
so every step stays inside that convex cell, which contains the evader: no evader step
crosses an obstacle's buffer or a bisector with a pursuer.

==========================  ==========================================================
``gap-seeking``             inside conv{p_i}: through the widest gap between hull
                            neighbours (its midpoint, ``overshoot`` beyond it);
                            outside: straight away from the hull's nearest point
``predictive``              Eq. (20) on the pursuers extrapolated ``horizon`` seconds
                            ahead at their last observed velocity
==========================  ==========================================================
"""

from __future__ import annotations

import math

import numpy as np

from ..cells import evader_cell_kernel
from ..core import Observation
from ..geometry.polygon import closest_point, convex_hull
from .base import builtin
from .evaders import EvaderStrategy, _direction_step

__all__ = ["GapSeeking", "Predictive", "widest_gap"]


def widest_gap(pursuers: np.ndarray, evader: np.ndarray, distance_weight: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The hull edge the evader should break through: (midpoint (2,), outward unit
    normal (2,)) [m] of the edge [p_a, p_b] of conv{p_i} (CCW) maximising
    ‖p_b − p_a‖ − ``distance_weight`` · (distance from the evader to the midpoint).

    pursuers : (n, 2) with n ≥ 3 and a hull with an interior; evader : (2,).
    """
    hull = pursuers[convex_hull(pursuers)]
    a = hull
    b = np.roll(hull, -1, axis=0)
    width = np.hypot(*(b - a).T)
    mid = 0.5 * (a + b)
    score = width - distance_weight * np.hypot(*(mid - evader).T)
    j = int(np.argmax(score))
    edge = b[j] - a[j]
    normal = np.array([edge[1], -edge[0]]) / max(width[j], 1e-300)  # CCW hull: outward
    return mid[j], normal


@builtin("gap-seeking")
class GapSeeking(EvaderStrategy):
    """Heads for the widest gap of the pursuers' hull, or straight away from the hull."""

    def wish(self, obs: Observation, centroid: np.ndarray) -> np.ndarray:
        e = obs.evader
        if len(obs.pursuers) >= 3 and obs.encirclement_distance < 0.0:
            mid, normal = widest_gap(obs.pursuers, e, self.params.distance_weight)
            return mid + self.params.overshoot * normal
        # Outside the hull (or no hull interior): away from its nearest point.
        hull = obs.pursuers[convex_hull(obs.pursuers)]
        q = closest_point(hull, e) if len(hull) >= 3 else obs.pursuers[np.argmin(np.hypot(*(obs.pursuers - e).T))]
        return _direction_step(e, e - q, self._step_length)


@builtin("predictive")
class Predictive(EvaderStrategy):
    """Eq. (20) against where the pursuers will be: the centroid of the evader's cell
    among the pursuers extrapolated ``horizon`` seconds at their last velocity."""

    def reset(self, scene, rng):
        super().reset(scene, rng)
        self._dt = scene.scenario.dt
        n = scene.scenario.pursuers.size
        #: Each pursuer's position at the last wish (by team index), and whether it was seen then.
        self._last = np.zeros((n, 2))
        self._seen = np.zeros(n, dtype=bool)
        self._scratch = np.empty((2, scene.max_vertices))

    def wish(self, obs: Observation, centroid: np.ndarray) -> np.ndarray:
        p = obs.pursuers
        ids = np.arange(len(p)) if obs.members is None else obs.members
        seen = self._seen[ids]
        velocity = np.where(seen[:, None], (p - self._last[ids]) / self._dt, 0.0) if seen.any() else np.zeros_like(p)
        self._seen[:] = False
        self._seen[ids] = True
        self._last[ids] = p
        predicted = np.ascontiguousarray(p + self.params.horizon * velocity)
        k, gx, gy, _ = evader_cell_kernel(
            predicted, obs.evader, self._radius, self._world, self._obstacles, self._scratch
        )
        if k > 0 and math.isfinite(gx):
            return np.array([gx, gy])
        # A predicted pursuer at (or past) the evader: flee their predicted positions.
        d = obs.evader - predicted
        w = 1.0 / np.maximum((d**2).sum(axis=1), 1e-12)
        return _direction_step(obs.evader, (d * w[:, None]).sum(axis=0), self._step_length)
