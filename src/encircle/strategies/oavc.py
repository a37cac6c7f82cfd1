"""``oavc``: obstacle-aware Voronoi cells (Pierson & Rus, MRS 2017; ALGORITHM.md §6).

Each pursuer's cell is its buffered Voronoi cell among the pursuers with the obstacle
half-planes of §2, bounded by the world box (the paper's modification for polygonal
obstacles); it moves to the centroid of the cell weighted by a Gaussian information
density of the evader, clamped as in §3. The cell is convex and contains the pursuer, so
the step is collision-free by construction (no projection needed).

Equation-to-code map
--------------------
==============================================  ==========================================
V_i = W ∩ {buffered bisectors} ∩ {obstacles}    ``cells._site_polygon`` in :func:`oavc_kernel`
φ(q) = exp(−‖q − p_e‖² / (2σ²))                 :mod:`encircle.geometry.quadrature`
C_i = ∫_V q φ dq / ∫_V φ dq                     :func:`encircle.geometry.quadrature.gaussian_centroid`
==============================================  ==========================================

Several evaders: each pursuer chases the evader the assignment rule gives it
(``assignment``, :class:`~encircle.strategies.base.ChaseParams`): φ is centred on that
evader, and the cell is also cut by every evader (the unbuffered bisector of Eq. 12 with
an evader in the game, the buffered line of Eq. 10 with the disc held by one out of it,
``cells.robot_neighbours``), so no pursuer can run into another evader either
(:func:`oavc_multi_kernel`).

The integrals are computed by quadrature on triangles, exact for polynomials of degree
≤ 15, not sampled (:mod:`encircle.geometry.quadrature`): the centroid is good to about
1e-8 m on a 10 m cell, and a cell far from the evader keeps its digits.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..cells import _site_polygon, box_holding, clip_workspace, max_vertices, robot_neighbours, store_polygon
from ..core import Observation, Plan
from ..geometry._kernels import ZERO
from ..geometry.obstacles import obstacle_count
from ..geometry.quadrature import default_rule, gaussian_centroid
from ..world.scene import Scene
from .assignment import Groups
from .base import Strategy, builtin
from .catalogue import MIN_SIGMA

__all__ = ["MIN_SIGMA", "OAVC", "oavc_kernel", "oavc_multi_kernel"]


@njit(cache=True, error_model="numpy")
def oavc_kernel(pursuers, radii, evader, world, sigma, obstacles, rule):
    """Every pursuer's OAVC cell and its φ-weighted centroid.

    pursuers : (n, 2) [m]; radii : (n,) [m]; evader : (2,) [m]; world : (4,) bounding
    box [m]; sigma : σ [m]; obstacles : ``ObstacleSet.packed``; rule : the triangle rule
    (:func:`encircle.geometry.quadrature.default_rule`). Returns polygons (n, 2, K)
    absolute with K = ``max_vertices(n, m)``, counts (n,), goals (n, 2) (p_i for an
    empty cell, which a collision-free state never gives).
    """
    n = pursuers.shape[0]
    K = max_vertices(n, obstacle_count(obstacles))
    targets = np.zeros(n, dtype=np.int64)
    centre = np.empty((1, 2))
    centre[0, 0] = evader[0]
    centre[0, 1] = evader[1]
    return _oavc_cells(pursuers, radii, pursuers, radii, centre, targets, world, sigma, obstacles, rule, K)


@njit(cache=True, error_model="numpy")
def oavc_multi_kernel(pursuers, radii, evaders, evader_radii, free, targets, world, sigma, obstacles, rule):
    """:func:`oavc_kernel` in a game of several evaders: pursuer i's φ is centred on
    evader ``targets[i]``, and its cell is also cut by every evader (``robot_neighbours``:
    the unbuffered bisector with an evader in the game (``free``), the buffered line with
    the held disc ``evader_radii`` of one out of it). evaders : (m, 2) [m];
    evader_radii : (m,) [m]; free : (m,) bool; targets : (n,) int64. K =
    ``max_vertices(n + m − 1, m_obstacles)``."""
    n = pursuers.shape[0]
    nbr, nbr_radius = robot_neighbours(pursuers, radii, evaders, evader_radii, free)
    K = max_vertices(n + evaders.shape[0] - 1, obstacle_count(obstacles))
    return _oavc_cells(pursuers, radii, nbr, nbr_radius, evaders, targets, world, sigma, obstacles, rule, K)


@njit(cache=True, error_model="numpy")
def _oavc_cells(pursuers, radii, nbr, nbr_radius, centres, targets, world, sigma, obstacles, rule, K):
    """The loop of :func:`oavc_kernel` over the pursuers, cut by the robots ``nbr``, φ of
    pursuer i centred on ``centres[targets[i]]``."""
    n = pursuers.shape[0]
    polygons = np.zeros((n, 2, K))
    counts = np.zeros(n, dtype=np.int64)
    goals = np.empty((n, 2))
    seen, cand, W, cell = clip_workspace(K, obstacles)
    bb = np.empty(4)
    for i in range(n):
        sx = pursuers[i, 0]
        sy = pursuers[i, 1]
        box_holding(bb, world, sx, sy)
        k = _site_polygon(sx, sy, radii[i], nbr, nbr_radius, i, bb, radii[i], obstacles, seen, cand, W, cell)
        counts[i] = k
        store_polygon(polygons[i], ZERO, cell, k, sx, sy)
        if k == 0:
            goals[i, 0] = sx
            goals[i, 1] = sy
            continue
        c = centres[targets[i]]
        gx, gy, _ = gaussian_centroid(cell[0], cell[1], k, c[0] - sx, c[1] - sy, sigma, rule)
        goals[i, 0] = sx + gx
        goals[i, 1] = sy + gy
    return polygons, counts, goals


@builtin("oavc")
class OAVC(Strategy):
    """To the evader-density-weighted centroid of the obstacle-aware buffered Voronoi cell."""

    def reset(self, scene: Scene, rng: np.random.Generator) -> None:
        super().reset(scene, rng)
        sc = scene.scenario
        self._radii = np.ascontiguousarray(sc.pursuers.radii, dtype=np.float64)
        self._world = sc.world.as_array()
        self._obstacles = scene.packed
        #: Several evaders: the assignment (no per-group state: the law has none).
        self._groups = Groups(self.mind, self.params.assigner())

    def know(self, radii, obstacles, members, evaders) -> None:
        super().know(radii, obstacles, members, evaders)
        self._groups.know(members, evaders, self.params.assigner())

    def plan(self, obs: Observation) -> Plan:
        sigma = float(self.params.sigma)
        if obs.several:
            assert obs.evaders is not None and obs.free is not None and obs.evader_radii is not None
            targets = self._groups.assigner(obs.pursuers, obs.evaders, obs.free)
            polygons, counts, goals = oavc_multi_kernel(
                obs.pursuers, self._radii, obs.evaders, obs.evader_radii, obs.free, targets, self._world, sigma,
                self._obstacles, default_rule(),
            )
            return Plan(goals, polygons, counts, info={"assignment": targets.copy()})
        polygons, counts, goals = oavc_kernel(
            obs.pursuers, self._radii, obs.evader, self._world, sigma, self._obstacles, default_rule()
        )
        return Plan(goals, polygons, counts)
