"""Compiled parts of the game: every robot's observation in one pass, and overlap checks.

Layout of an observation: :mod:`encircle.envs.game`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..geometry._kernels import closest_point_polygon
from ..geometry.obstacles import nearest_obstacle_distance, obstacle_count, unpack
from ..metrics import COLLISION_TOLERANCE

__all__ = ["observation_table", "overlaps"]


@njit(cache=True, error_model="numpy")
def observation_table(positions, velocities, obstacles, slots, world, d_e, left, low, high):
    """Every robot's observation (R, size) as float32 (layout in the module docstring).

    positions, velocities : (R, 2), pursuers then the evader; obstacles :
    ``ObstacleSet.packed``; world : (4,) box.
    """
    R = positions.shape[0]
    size = 4 + 2 * (R - 1) + 3 * slots + 4 + 2
    out = np.zeros((R, size))
    m = obstacle_count(obstacles)
    vx, vy, _, _, _, _, offsets, _, _ = unpack(obstacles)
    d = np.empty(max(m, 1))
    qx = np.empty(max(m, 1))
    qy = np.empty(max(m, 1))
    for a in range(R):
        px = positions[a, 0]
        py = positions[a, 1]
        out[a, 0] = px
        out[a, 1] = py
        out[a, 2] = velocities[a, 0]
        out[a, 3] = velocities[a, 1]
        c = 4
        for b in range(R):
            if b != a:
                out[a, c] = positions[b, 0] - px
                out[a, c + 1] = positions[b, 1] - py
                c += 2
        if m > 0 and slots > 0:
            for o in range(m):
                qx[o], qy[o], d[o] = closest_point_polygon(vx, vy, offsets[o], offsets[o + 1], px, py)
            order = np.argsort(d[:m])
            for s in range(min(slots, m)):
                o = order[s]
                out[a, c + 3 * s] = qx[o] - px
                out[a, c + 3 * s + 1] = qy[o] - py
                out[a, c + 3 * s + 2] = 1.0
        c += 3 * slots
        out[a, c] = px - world[0]
        out[a, c + 1] = world[2] - px
        out[a, c + 2] = py - world[1]
        out[a, c + 3] = world[3] - py
        out[a, c + 4] = d_e
        out[a, c + 5] = left
        for t in range(size):
            out[a, t] = min(max(out[a, t], low[t]), high[t])
    return out.astype(np.float32)


@njit(cache=True, error_model="numpy")
def overlaps(pursuers, p, index, radii, radius, obstacles):
    """p (radius) inside an obstacle (``ObstacleSet.packed``), or within r_i + r_j of
    pursuer j ≠ index."""
    tol = COLLISION_TOLERANCE
    if nearest_obstacle_distance(obstacles, p[0], p[1]) < radius - tol:
        return True
    if index < 0:
        return False
    for j in range(pursuers.shape[0]):
        if j != index and math.hypot(pursuers[j, 0] - p[0], pursuers[j, 1] - p[1]) < radius + radii[j] - tol:
            return True
    return False
