"""Compiled parts of the game: every robot's observation in one pass, and overlap checks.

Layout of an observation: :mod:`encircle.envs.game`. :func:`observe_into` and
:func:`rejects` apply them to one trial of the batched engine's arrays (the compiled
step of :mod:`encircle.envs.fused`).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ..geometry._kernels import closest_point_polygon
from ..geometry.obstacles import nearest_obstacle_distance, obstacle_count, unpack
from ..metrics import COLLISION_TOLERANCE

__all__ = ["observation_table", "observe_into", "overlaps", "rejects"]


@njit(cache=True, error_model="numpy")
def observation_table(positions, velocities, obstacles, slots, world, d_e, left, low, high, rows):
    """The observations (len(rows), size) as float32 of the robots ``rows`` (indices
    into ``positions``; layout in :mod:`encircle.envs.game`).

    positions, velocities : (R, 2), pursuers then the evader; obstacles :
    ``ObstacleSet.packed``; world : (4,) box.
    """
    R = positions.shape[0]
    size = 4 + 2 * (R - 1) + 3 * slots + 4 + 2
    out = np.zeros((rows.shape[0], size))
    m = obstacle_count(obstacles)
    vx, vy, _, _, _, _, offsets, _, _ = unpack(obstacles)
    d = np.empty(max(m, 1))
    qx = np.empty(max(m, 1))
    qy = np.empty(max(m, 1))
    for r in range(rows.shape[0]):
        a = rows[r]
        px = positions[a, 0]
        py = positions[a, 1]
        out[r, 0] = px
        out[r, 1] = py
        out[r, 2] = velocities[a, 0]
        out[r, 3] = velocities[a, 1]
        c = 4
        for b in range(R):
            if b != a:
                out[r, c] = positions[b, 0] - px
                out[r, c + 1] = positions[b, 1] - py
                c += 2
        if m > 0 and slots > 0:
            for o in range(m):
                qx[o], qy[o], d[o] = closest_point_polygon(vx, vy, offsets[o], offsets[o + 1], px, py)
            order = np.argsort(d[:m])
            for s in range(min(slots, m)):
                o = order[s]
                out[r, c + 3 * s] = qx[o] - px
                out[r, c + 3 * s + 1] = qy[o] - py
                out[r, c + 3 * s + 2] = 1.0
        c += 3 * slots
        out[r, c] = px - world[0]
        out[r, c + 1] = world[2] - px
        out[r, c + 2] = py - world[1]
        out[r, c + 3] = world[3] - py
        out[r, c + 4] = d_e
        out[r, c + 5] = left
        for t in range(size):
            out[r, t] = min(max(out[r, t], low[t]), high[t])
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


@njit(cache=True, error_model="numpy")
def observe_into(
    b, pursuers, evader, velocities, obstacles, slots, worlds, d_e, steps, max_steps, low, high, rows, out
):
    """Trial b's :func:`observation_table` rows ``rows`` (robot indices, the evader is n)
    into ``out[b]`` (L, size) float32. pursuers (B, n, 2), evader (B, 2), velocities
    (B, n + 1, 2); obstacles : trial b's ``ObstacleSet.packed``; worlds (B, 4); d_e (B,);
    steps, max_steps (B,) (the time left is 1 − k / max_steps); low, high : the
    observation bounds (float64); rows (L,)."""
    n = pursuers.shape[1]
    positions = np.empty((n + 1, 2))
    for i in range(n):
        positions[i, 0] = pursuers[b, i, 0]
        positions[i, 1] = pursuers[b, i, 1]
    positions[n, 0] = evader[b, 0]
    positions[n, 1] = evader[b, 1]
    left = 1.0 - steps[b] / max_steps[b]
    table = observation_table(positions, velocities[b], obstacles, slots, worlds[b], d_e[b], left, low, high, rows)
    for j in range(rows.shape[0]):
        for t in range(table.shape[1]):
            out[b, j, t] = table[j, t]


@njit(cache=True, error_model="numpy")
def rejects(b, pursuers, evader, a, radii, evader_radii, obstacles):
    """Whether robot ``a`` of trial b (the evader is n) overlaps an obstacle or (a
    pursuer) another pursuer: the game's rejection test (:func:`overlaps`)."""
    n = pursuers.shape[1]
    if a == n:
        return overlaps(pursuers[b], evader[b], np.int64(-1), radii[b], evader_radii[b, 0], obstacles)
    return overlaps(pursuers[b], pursuers[b, a], a, radii[b], radii[b, a], obstacles)
