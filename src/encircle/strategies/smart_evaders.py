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
                            (:func:`gap_seeking_wish`, :func:`widest_gap_kernel`)
``predictive``              Eq. (20) on the pursuers extrapolated ``horizon`` seconds
                            ahead at their last observed velocity
                            (:func:`predictive_wish`)
==========================  ==========================================================

The wishes are compiled: the strategies and the batched engine (:mod:`encircle.batch`)
call the same functions.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..cells import evader_cell_kernel
from ..core import Observation
from ..geometry._kernels import closest_point_polygon
from ..geometry._kernels import convex_hull as convex_hull_kernel
from .base import builtin
from .evaders import EvaderStrategy, direction_step

__all__ = ["GapSeeking", "Predictive", "gap_seeking_wish", "predictive_wish", "widest_gap", "widest_gap_kernel"]


def widest_gap(pursuers: np.ndarray, evader: np.ndarray, distance_weight: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The hull edge the evader should break through: (midpoint (2,), outward unit
    normal (2,)) [m] of the edge [p_a, p_b] of conv{p_i} (CCW) maximising
    ‖p_b − p_a‖ − ``distance_weight`` · (distance from the evader to the midpoint).

    pursuers : (n, 2) with n ≥ 3 and a hull with an interior; evader : (2,).
    (:func:`widest_gap_kernel`, compiled.)
    """
    xs, ys = (np.ascontiguousarray(c, dtype=np.float64) for c in np.asarray(pursuers, dtype=np.float64).T)
    e = np.asarray(evader, dtype=np.float64)
    mx, my, nx, ny = widest_gap_kernel(xs, ys, convex_hull_kernel(xs, ys), float(e[0]), float(e[1]), distance_weight)
    return np.array([mx, my]), np.array([nx, ny])


@njit(cache=True, error_model="numpy")
def widest_gap_kernel(xs, ys, hull, ex, ey, distance_weight):
    """:func:`widest_gap` on the points (xs, ys) (n,) with hull indices ``hull`` (h,) CCW:
    (mx, my, nx, ny), the midpoint and outward normal of the first best edge."""
    h = hull.shape[0]
    best = -math.inf
    j = -1
    for t in range(h):
        a = hull[t]
        b = hull[(t + 1) % h]
        width = math.hypot(xs[b] - xs[a], ys[b] - ys[a])
        mx = 0.5 * (xs[a] + xs[b])
        my = 0.5 * (ys[a] + ys[b])
        score = width - distance_weight * math.hypot(mx - ex, my - ey)
        if j < 0 or score > best or (math.isnan(score) and not math.isnan(best)):  # numpy's argmax
            best = score
            j = t
    a = hull[j]
    b = hull[(j + 1) % h]
    edge_x = xs[b] - xs[a]
    edge_y = ys[b] - ys[a]
    width = math.hypot(edge_x, edge_y)
    scale = 1e-300 if width < 1e-300 else width  # CCW hull: (edge_y, −edge_x) points out
    return 0.5 * (xs[a] + xs[b]), 0.5 * (ys[a] + ys[b]), edge_y / scale, -edge_x / scale


@njit(cache=True, error_model="numpy")
def gap_seeking_wish(pursuers, evader, d_e, distance_weight, overshoot, length):
    """(x, y) [m] the gap-seeking evader wishes to reach: inside conv{p_i} (d_e < 0, n ≥ 3)
    ``overshoot`` [m] beyond the midpoint of :func:`widest_gap_kernel`'s edge; outside,
    ``length`` [m] straight away from the hull's nearest point (the first nearest pursuer
    when the hull has no interior). The strategy and the batched engine call it."""
    n = pursuers.shape[0]
    ex = evader[0]
    ey = evader[1]
    xs = pursuers[:, 0].copy()
    ys = pursuers[:, 1].copy()
    hull = convex_hull_kernel(xs, ys)
    if n >= 3 and d_e < 0.0:
        mx, my, nx, ny = widest_gap_kernel(xs, ys, hull, ex, ey, distance_weight)
        return mx + overshoot * nx, my + overshoot * ny
    h = hull.shape[0]
    if h >= 3:
        qx, qy, d = closest_point_polygon(xs[hull], ys[hull], 0, h, ex, ey)
        if d < 0.0:  # inside (no interior to break out of): stay
            qx = ex
            qy = ey
    else:
        near = 0
        nearest = math.inf
        for i in range(n):
            d = math.hypot(pursuers[i, 0] - ex, pursuers[i, 1] - ey)
            if d < nearest:
                nearest = d
                near = i
        qx = pursuers[near, 0]
        qy = pursuers[near, 1]
    return direction_step(ex, ey, ex - qx, ey - qy, length)


@njit(cache=True, error_model="numpy")
def predictive_wish(pursuers, ids, memory, evader, radius, world, obstacles, scratch, dt, horizon, length):
    """(x, y) [m] the predictive evader wishes to reach: the centroid of its cell among
    the pursuers extrapolated ``horizon`` [s] at their velocity since the last wish (zero
    for one not seen then), else ``length`` [m] away from them (inverse-square weights).

    pursuers : (k, 2) the pursuers seen, team indices ``ids`` (k,) int64; memory :
    (3 n,) per team index its last x, y and 1.0 if seen then (updated here); evader :
    (2,); radius : r_e [m]; world : (4,); obstacles : ``ObstacleSet.packed``; scratch :
    (2, K) the cell buffer; dt : Δt [s]. The strategy and the batched engine call it.
    """
    k = pursuers.shape[0]
    predicted = np.empty((k, 2))
    any_seen = False
    for r in range(k):
        any_seen = any_seen or memory[3 * ids[r] + 2] == 1.0
    for r in range(k):
        j = ids[r]
        if any_seen and memory[3 * j + 2] == 1.0:
            vx = (pursuers[r, 0] - memory[3 * j]) / dt
            vy = (pursuers[r, 1] - memory[3 * j + 1]) / dt
        else:
            vx = 0.0
            vy = 0.0
        predicted[r, 0] = pursuers[r, 0] + horizon * vx
        predicted[r, 1] = pursuers[r, 1] + horizon * vy
    for j in range(memory.shape[0] // 3):
        memory[3 * j + 2] = 0.0
    for r in range(k):
        j = ids[r]
        memory[3 * j] = pursuers[r, 0]
        memory[3 * j + 1] = pursuers[r, 1]
        memory[3 * j + 2] = 1.0
    cells, gx, gy, _ = evader_cell_kernel(predicted, evader, radius, world, obstacles, scratch)
    if cells > 0 and math.isfinite(gx):
        return gx, gy
    # A predicted pursuer at (or past) the evader: flee their predicted positions.
    fx = 0.0
    fy = 0.0
    for r in range(k):
        dx = evader[0] - predicted[r, 0]
        dy = evader[1] - predicted[r, 1]
        w = 1.0 / max(dx * dx + dy * dy, 1e-12)
        if r == 0:
            fx = dx * w
            fy = dy * w
        else:
            fx += dx * w
            fy += dy * w
    return direction_step(evader[0], evader[1], fx, fy, length)


@builtin("gap-seeking")
class GapSeeking(EvaderStrategy):
    """Heads for the widest gap of the pursuers' hull, or straight away from the hull."""

    def wish(self, obs: Observation, centroid: np.ndarray) -> np.ndarray:
        p = self.params
        pursuers = np.ascontiguousarray(obs.pursuers, dtype=np.float64)
        evader = np.ascontiguousarray(obs.evader, dtype=np.float64)
        d_e = float(obs.encirclement_distance)
        return np.array(
            gap_seeking_wish(pursuers, evader, d_e, float(p.distance_weight), float(p.overshoot), self._step_length)
        )


@builtin("predictive")
class Predictive(EvaderStrategy):
    """Eq. (20) against where the pursuers will be: the centroid of the evader's cell
    among the pursuers extrapolated ``horizon`` seconds at their last velocity."""

    def reset(self, scene, rng):
        super().reset(scene, rng)
        self._dt = scene.scenario.dt
        n = scene.scenario.pursuers.size
        #: Per team index: the pursuer's x, y at the last wish and 1.0 if it was seen then.
        self._memory = np.zeros(3 * n)
        self._scratch = np.empty((2, scene.max_vertices))

    def wish(self, obs: Observation, centroid: np.ndarray) -> np.ndarray:
        p = np.ascontiguousarray(obs.pursuers, dtype=np.float64)
        ids = np.arange(len(p)) if obs.members is None else np.asarray(obs.members, dtype=np.int64)
        return np.array(
            predictive_wish(
                p, ids, self._memory, np.ascontiguousarray(obs.evader, dtype=np.float64), self._radius, self._world,
                self._obstacles, self._scratch, self._dt, float(self.params.horizon), self._step_length,
            )
        )
