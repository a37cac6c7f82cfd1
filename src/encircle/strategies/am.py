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
edge of V_e on the bisector of (p_i, p_e)  :func:`shared_edges`: vertices with |a·v − b| ≤ tol
goal (a + b)/2, else p_e                   :meth:`AreaMinimisation.desired`
several evaders: cells, nearest neighbour  ``cells.evader_cells_multi_kernel`` (no obstacles,
                                           no buffers), :meth:`AreaMinimisation.desired_several`
=========================================  ===============================================
"""

from __future__ import annotations

import numpy as np

from ..cells import evader_cell_kernel, evader_cells_multi_kernel
from ..core import Observation
from ..geometry.obstacles import pack_obstacles
from ..world.scene import Scene
from .base import builtin
from .safety import ProjectedPursuer, step_toward

__all__ = ["AreaMinimisation", "evader_voronoi_cell", "shared_edges"]

_NO_OBSTACLES = pack_obstacles([])


def evader_voronoi_cell(pursuers: np.ndarray, evader: np.ndarray, world: np.ndarray) -> np.ndarray:
    """(k, 2) CCW vertices of the evader's Voronoi cell among the pursuers inside the
    world box ``[x_lo, y_lo, x_hi, y_hi]`` (no obstacles, no buffers)."""
    p = np.ascontiguousarray(pursuers, dtype=np.float64)
    e = np.ascontiguousarray(evader, dtype=np.float64)
    polygon = np.empty((2, 4 + 4 + len(p) + 1))
    k, _, _, _ = evader_cell_kernel(p, e, 0.0, np.asarray(world, dtype=np.float64), _NO_OBSTACLES.packed, polygon)
    return polygon[:, :k].T.copy()


def shared_edges(pursuers: np.ndarray, evader: np.ndarray, cell: np.ndarray):
    """The edge of the evader's cell on each pursuer's bisector with the evader.

    pursuers : (n, 2); evader : (2,); cell : (k, 2) the evader's cell. Returns
    (shares (n,) bool, midpoints (n, 2), NaN where no edge is shared). An edge counts
    when it is longer than 1e-9 of the cell's size.
    """
    n = len(pursuers)
    shares = np.zeros(n, dtype=bool)
    mids = np.full((n, 2), np.nan)
    if len(cell) < 2:
        return shares, mids
    rel = pursuers - evader
    dist = np.hypot(rel[:, 0], rel[:, 1])
    local = cell - evader
    scale = 1.0 + float(np.abs(local).max())
    tol = 1e-9 * scale
    for i in range(n):
        if dist[i] <= 0.0:
            continue
        a = rel[i] / dist[i]
        on = np.abs(local @ a - 0.5 * dist[i]) <= tol
        if on.sum() < 2:
            continue
        along = local[on] @ np.array([-a[1], a[0]])
        lo, hi = int(np.argmin(along)), int(np.argmax(along))
        if along[hi] - along[lo] <= tol:
            continue
        shares[i] = True
        mids[i] = evader + 0.5 * (local[on][lo] + local[on][hi])
    return shares, mids


@builtin("am")
class AreaMinimisation(ProjectedPursuer):
    """Toward the midpoint of the edge shared with the evader's cell, else at the evader."""


    def reset(self, scene: Scene, rng: np.random.Generator) -> None:
        super().reset(scene, rng)
        self._world = scene.scenario.world.as_array()

    def desired(self, obs: Observation):
        cell = evader_voronoi_cell(obs.pursuers, obs.evader, self._world)
        shares, mids = shared_edges(obs.pursuers, obs.evader, cell)
        targets = np.where(shares[:, None], mids, obs.evader[None, :])
        return step_toward(obs.pursuers, targets, self._reach)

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
        cells, counts, _ = evader_cells_multi_kernel(P, E, zero, zero, free, self._world, _NO_OBSTACLES.packed, K)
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
