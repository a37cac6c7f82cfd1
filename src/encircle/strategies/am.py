"""``am``: area minimisation (Huang 2011; Zhou, Zhang, Ding, Huang, Tomlin, Automatica 2016;
Pierson, Wang, Schwager, RA-L 2016; ALGORITHM.md §6).

The evader's Voronoi cell V_e (bisectors with every pursuer, bounded by the world box) is
the region it reaches first. A pursuer whose bisector with the evader carries an edge
[a, b] of V_e moves at full speed toward the edge's midpoint (a + b)/2, the steepest
descent of the cell's area for that pursuer; a pursuer with no shared edge heads straight
at the evader. The references work in free space, so V_e ignores obstacles; each step is
projected into S_i (:mod:`encircle.strategies.safety`), ``safe=false`` runs it raw.

Several evaders (Pierson, Wang, Schwager, "Intercepting rogue robots: an algorithm for
capturing multiple evaders with multiple pursuers", RA-L 2017): each evader's cell is its
Voronoi cell among every robot (bisectors with every pursuer and every other evader,
world box); the gradient of its area with respect to a pursuer lies along the normal of
their shared edge, with the edge's length, so each pursuer steps toward the midpoint of
that edge. A pursuer that shares edges with several evaders' cells works on the nearest
of them; one that shares none heads at the nearest evader still in the game.

=========================================  ===============================================
V_e (bisectors, world box)                 ``cells.evader_cell_kernel`` with no obstacles
edge of V_e on the bisector of (p_i, p_e)  :func:`shared_edges_kernel`: vertices with
                                           |a·v − b| ≤ tol
goal (a + b)/2, else p_e                   :func:`am_desired` (compiled: the strategy and
                                           the batched engine :mod:`encircle.batch` call it)
several evaders: cells, nearest neighbour  ``cells.evader_cells_multi_kernel`` (no obstacles,
                                           no buffers), :meth:`AreaMinimisation.desired_several`
=========================================  ===============================================
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..cells import evader_cell_kernel, evader_cells_multi_kernel, max_vertices
from ..core import Observation
from ..geometry.obstacles import pack_obstacles
from ..world.scene import Scene
from .base import builtin
from .safety import ProjectedPursuer, step_toward, step_toward_into

__all__ = ["AreaMinimisation", "am_desired", "evader_voronoi_cell", "shared_edges", "shared_edges_kernel"]

#: No obstacles (``ObstacleSet.packed``): the references' cell ignores them.
_NO_OBSTACLES = pack_obstacles([]).packed


def evader_voronoi_cell(pursuers: np.ndarray, evader: np.ndarray, world: np.ndarray) -> np.ndarray:
    """(k, 2) CCW vertices of the evader's Voronoi cell among the pursuers inside the
    world box ``[x_lo, y_lo, x_hi, y_hi]`` (no obstacles, no buffers)."""
    p = np.ascontiguousarray(pursuers, dtype=np.float64)
    e = np.ascontiguousarray(evader, dtype=np.float64)
    polygon, k = _voronoi_cell(p, e, np.asarray(world, dtype=np.float64))
    return polygon[:, :k].T.copy()


@njit(cache=True, error_model="numpy")
def _voronoi_cell(pursuers, evader, world):
    """The evader's Voronoi cell (2, K) absolute and its vertex count."""
    polygon = np.empty((2, max_vertices(pursuers.shape[0], 0)))
    # A copy: numba types a global array read-only, which would compile the cell kernels
    # a second time.
    no_obstacles = _NO_OBSTACLES.copy()
    k, _, _, _ = evader_cell_kernel(pursuers, evader, 0.0, world, no_obstacles, polygon)
    return polygon, k


def shared_edges(pursuers: np.ndarray, evader: np.ndarray, cell: np.ndarray):
    """The edge of the evader's cell on each pursuer's bisector with the evader.

    pursuers : (n, 2); evader : (2,); cell : (k, 2) the evader's cell. Returns
    (shares (n,) bool, midpoints (n, 2), NaN where no edge is shared). An edge counts
    when it is longer than 1e-9 of the cell's size (:func:`shared_edges_kernel`).
    """
    p = np.ascontiguousarray(pursuers, dtype=np.float64)
    e = np.ascontiguousarray(evader, dtype=np.float64)
    xy = np.ascontiguousarray(np.asarray(cell, dtype=np.float64).reshape(-1, 2).T)
    return shared_edges_kernel(p, e, xy, xy.shape[1])


@njit(cache=True, error_model="numpy")
def shared_edges_kernel(pursuers, evader, cell, k):
    """:func:`shared_edges` on the cell (2, ≥k) absolute with k vertices: (shares (n,),
    midpoints (n, 2)). A vertex is on the bisector when |a·(v − p_e) − ρ/2| ≤ tol, tol =
    1e-9 (1 + max |v − p_e|); the edge is the extent of those vertices along the bisector
    (the first lowest and highest)."""
    n = pursuers.shape[0]
    shares = np.zeros(n, dtype=np.bool_)
    mids = np.full((n, 2), np.nan)
    if k < 2:
        return shares, mids
    lx = np.empty(k)
    ly = np.empty(k)
    largest = 0.0
    for t in range(k):
        lx[t] = cell[0, t] - evader[0]
        ly[t] = cell[1, t] - evader[1]
        largest = max(largest, abs(lx[t]), abs(ly[t]))
    tol = 1e-9 * (1.0 + largest)
    for i in range(n):
        rx = pursuers[i, 0] - evader[0]
        ry = pursuers[i, 1] - evader[1]
        dist = math.hypot(rx, ry)
        if dist <= 0.0:
            continue
        ax = rx / dist
        ay = ry / dist
        on = 0
        lo = hi = -1
        low = high = 0.0
        for t in range(k):
            if not abs((lx[t] * ax + ly[t] * ay) - 0.5 * dist) <= tol:
                continue
            along = lx[t] * -ay + ly[t] * ax
            if on == 0 or along < low:
                lo, low = t, along
            if on == 0 or along > high:
                hi, high = t, along
            on += 1
        if on < 2 or high - low <= tol:
            continue
        shares[i] = True
        mids[i, 0] = evader[0] + 0.5 * (lx[lo] + lx[hi])
        mids[i, 1] = evader[1] + 0.5 * (ly[lo] + ly[hi])
    return shares, mids


@njit(cache=True, error_model="numpy")
def am_desired(pursuers, evader, world, reach):
    """(n, 2) [m]: each pursuer ``reach`` toward the midpoint of its edge of the evader's
    Voronoi cell in the box ``world`` (4,), else toward the evader; the strategy and the
    batched engine (:mod:`encircle.batch`) call it."""
    polygon, k = _voronoi_cell(pursuers, evader, world)
    shares, mids = shared_edges_kernel(pursuers, evader, polygon, k)
    targets = np.empty_like(pursuers)
    for i in range(pursuers.shape[0]):
        targets[i, 0] = mids[i, 0] if shares[i] else evader[0]
        targets[i, 1] = mids[i, 1] if shares[i] else evader[1]
    out = np.empty_like(pursuers)
    step_toward_into(pursuers, targets, reach, out)
    return out


@builtin("am")
class AreaMinimisation(ProjectedPursuer):
    """Toward the midpoint of the edge shared with the evader's cell, else at the evader."""


    def reset(self, scene: Scene, rng: np.random.Generator) -> None:
        super().reset(scene, rng)
        self._world = scene.scenario.world.as_array()

    def desired(self, obs: Observation):
        return am_desired(
            np.ascontiguousarray(obs.pursuers, dtype=np.float64), np.ascontiguousarray(obs.evader, dtype=np.float64),
            self._world, self._reach,
        )

    def desired_several(self, obs: Observation):
        """Pierson, Wang and Schwager's own rule for several evaders, in place of the
        assignment (their pursuers choose by the cells): each pursuer toward the
        midpoint of its edge with the nearest evader whose Voronoi cell it shares an
        edge with, else at the nearest evader in the game."""
        assert obs.evaders is not None and obs.free is not None
        P, E, free = obs.pursuers, obs.evaders, obs.free
        m = len(E)
        zero = np.zeros(m)
        K = self.scene.max_vertices
        cells, counts, _ = evader_cells_multi_kernel(P, E, zero, zero, free, self._world, _NO_OBSTACLES, K)
        dist = np.hypot(*(P[:, None, :] - E[None, :, :]).transpose(2, 0, 1))  # (n, m)
        chosen = np.argmin(np.where(free[None, :], dist, np.inf), axis=1)  # no shared edge: the nearest
        targets = E[chosen].copy()
        edge_dist = np.full(len(P), np.inf)
        for k in np.flatnonzero(free):
            shares, mids = shared_edges(P, E[k], cells[k, :, : counts[k]].T)
            better = shares & (dist[:, k] < edge_dist)
            targets[better] = mids[better]
            edge_dist[better] = dist[better, k]
            chosen[better] = k
        self.assignment = chosen
        return step_toward(P, targets, self._reach)
