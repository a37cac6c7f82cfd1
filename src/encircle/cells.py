"""The paper's cells: safe set S_i, box E, OA-ECBVC and the evader's cell.

Reference: Wang et al., "OA-ECBVC: A Cooperative Collision-free Encirclement and
Capture Approach in Cluttered Environments", §III, Eqs. (6)–(12), as corrected in
ALGORITHM.md §2.

Equation-to-code map
--------------------
=====================  ==================================================================
Eqs. (6)–(7) box E     ``box`` argument, ``[x_lo, y_lo, x_hi, y_hi]``
Eq. (8) half-sizes     :func:`eq8_half` (absolute values, not a 2-norm of a scalar)
Eq. (10) bisector      ``_site_polygon``: a = (p_j − p_i)/‖p_j − p_i‖,
                       a·(p − p_i) ≤ (‖p_j − p_i‖ − r_i − r_j)/2 (= a·(p_i+p_j)/2 − r_i
                       for equal radii; splits the free gap for unequal ones)
Eq. (11) obstacle QP   closed form: q = closest point of O to p_i, a = (q − p_i)/‖q − p_i‖,
                       a·p ≤ a·q − r_i (``closest_point_polygon``); no QP solver
Eq. (12) OA-ECBVC      V_i = S_i ∩ E (:func:`pursuer_cells_kernel`), evader cell with
                       unbuffered bisectors and obstacles buffered by r_e
several evaders        S_i cut by every robot, V_i = S_i ∩ E of the pursuer's evader
                       (:func:`pursuer_cells_multi_kernel`); each evader's cell also
                       cut by Eq. (10) lines with the others (:func:`evader_cells_multi_kernel`)
=====================  ==================================================================

All clipping happens in a frame centred on the cell's own robot, so scenes far from
the origin keep their digits (ALGORITHM.md §2 "Numerics").
"""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence
from itertools import pairwise

import numpy as np
from numba import njit

from .geometry._kernels import TWO, ZERO, area_centroid, clip_halfplane, closest_point_polygon, farthest_vertex_distance
from .geometry.obstacles import ObstacleSet, grid_candidates, obstacle_count, pack_obstacles, unpack

__all__ = [
    "GOAL_CENTROID",
    "GOAL_DEGENERATE",
    "GOAL_EMPTY",
    "eq8_half",
    "evader_cell_kernel",
    "evader_cells_multi_kernel",
    "max_vertices",
    "oa_ecbvc_cells",
    "project_into",
    "pursuer_cells_kernel",
    "pursuer_cells_multi_kernel",
    "robot_neighbours",
]

#: Goal flags written by the kernels: the cell's area centroid; a zero-area cell and an
#: empty one, both aiming at the point of S_i nearest the evader (ALGORITHM.md §3).
GOAL_CENTROID, GOAL_DEGENERATE, GOAL_EMPTY = 0, 1, 2


@njit(cache=True, error_model="numpy")
def max_vertices(n_pursuers, n_obstacles):
    """Vertex capacity K of the cell buffers: a bound on any cell's vertex count, 4 box
    corners plus one per half-plane (n_pursuers + 1 robots, n_obstacles obstacles, the
    4 sides of E). The kernels size their buffers with it; callers that pass a buffer
    (:func:`evader_cell_kernel`) use it too."""
    return 4 + 4 + n_pursuers + 1 + n_obstacles


@njit(cache=True, error_model="numpy")
def eq8_half(pursuers, evader):
    """Half-sizes (Δx, Δy) of E from Eq. (8): max_i |x_i − x_e|, max_i |y_i − y_e| [m].

    pursuers : (n, 2) float64; evader : (2,) float64. Returns a tuple of two floats.
    """
    hx = 0.0
    hy = 0.0
    for i in range(pursuers.shape[0]):
        hx = max(hx, abs(pursuers[i, 0] - evader[0]))
        hy = max(hy, abs(pursuers[i, 1] - evader[1]))
    return hx, hy


#: Offsets between −ROUND_OFF and 0 [m] are round-off: floored at 0 so the robot keeps
#: itself in its set. Deeper violations (a sensed position inside an inflated buffer,
#: ALGORITHM.md §8 uncertainty) are kept: the robot must then move out.
ROUND_OFF = 1e-9


@njit(cache=True, error_model="numpy")
def _floor(b):
    return 0.0 if -ROUND_OFF < b < 0.0 else b


@njit(cache=True, error_model="numpy")
def _clip_cell(cell, k, ax, ay, b, W):
    """Clip the polygon in ``cell`` (2, K) by a·p ≤ b in place (rows 0–1 of W as scratch);
    returns the new vertex count."""
    m = clip_halfplane(cell, ZERO, k, ax, ay, b, W, ZERO)
    if m < 0:
        return k
    for t in range(m):
        cell[0, t] = W[0, t]
        cell[1, t] = W[1, t]
    return m


@njit(cache=True, error_model="numpy")
def _site_polygon(sx, sy, site_radius, nbr, nbr_radius, skip, box, obstacle_buffer, obstacles, seen, cand, W, cell):
    """Clip box ∩ bisectors ∩ obstacle half-planes around site s, in s's frame.

    Separating line with neighbour q (Eq. 10, corrected): a = (q − s)/‖q − s‖ and
    a·x ≤ (‖q − s‖ − r_s − r_q)/2, the line that splits the free gap between the two
    discs equally. For equal radii it is ALGORITHM.md's a·p ≤ a·(p_s + p_q)/2 − r_s;
    unlike that form it keeps s in its own set for unequal radii whenever
    ‖q − s‖ ≥ r_s + r_q. Neighbours with a negative ``nbr_radius`` are unbuffered
    (a·x ≤ ‖q − s‖/2, the evader's bisectors of Eq. 12).
    Obstacle (Eq. 11 in closed form): a = (c − s)/‖c − s‖ with c the closest point,
    a·x ≤ ‖c − s‖ − obstacle_buffer. Offsets are floored at 0 so the site stays in its
    own set when round-off has put it a hair inside a buffer. Half-planes whose line
    is farther from s than the polygon's farthest vertex cannot cut it and are skipped.
    ``obstacles`` is ``ObstacleSet.packed``; ``seen``, ``cand``, the (4, K) work array
    ``W`` and the (2, K) output ``cell`` come from :func:`clip_workspace`.
    Returns the vertex count; the polygon is in rows 0 (x) and 1 (y) of ``cell``, relative to s.
    """
    # Rows (0, 1) and (2, 3) of W hold the two ping-pong polygons, picked by an index:
    # swapping array variables instead costs reference-count updates on every clip.
    W[0, 0] = box[0] - sx
    W[1, 0] = box[1] - sy
    W[0, 1] = box[2] - sx
    W[1, 1] = box[1] - sy
    W[0, 2] = box[2] - sx
    W[1, 2] = box[3] - sy
    W[0, 3] = box[0] - sx
    W[1, 3] = box[3] - sy
    k = np.int64(4)  # int64, not a literal: see geometry._kernels.ZERO
    cur = ZERO
    reach = farthest_vertex_distance(W, cur, k)
    for j in range(nbr.shape[0]):
        if j == skip:
            continue
        dx = nbr[j, 0] - sx
        dy = nbr[j, 1] - sy
        d = math.sqrt(dx * dx + dy * dy)
        if d <= 0.0:
            continue  # coincident robots: no defined bisector, the state is already invalid
        if nbr_radius[j] < 0.0:
            b = 0.5 * d
        else:
            b = _floor(0.5 * (d - site_radius - nbr_radius[j]))
        if b >= reach:
            continue
        kk = clip_halfplane(W, cur, k, dx / d, dy / d, b, W, 2 - cur)
        if kk == 0:
            return 0
        if kk > 0:
            k = kk
            cur = 2 - cur
            reach = farthest_vertex_distance(W, cur, k)
    if obstacle_count(obstacles) > 0:
        vx, vy, cx, cy, obs_r, meta, offsets, start, items = unpack(obstacles)
        c = grid_candidates(meta, start, items, sx, sy, reach + obstacle_buffer, seen, cand)
        for t in range(c):
            o = cand[t]
            if math.sqrt((cx[o] - sx) ** 2 + (cy[o] - sy) ** 2) - obs_r[o] - obstacle_buffer >= reach:
                continue
            qx, qy, d = closest_point_polygon(vx, vy, offsets[o], offsets[o + 1], sx, sy)
            if d <= 0.0:
                continue  # site inside the obstacle: no separating line exists
            b = _floor(d - obstacle_buffer)
            if b >= reach:
                continue
            kk = clip_halfplane(W, cur, k, (qx - sx) / d, (qy - sy) / d, b, W, 2 - cur)
            if kk == 0:
                return 0
            if kk > 0:
                k = kk
                cur = 2 - cur
                reach = farthest_vertex_distance(W, cur, k)
    for t in range(k):
        cell[0, t] = W[cur, t]
        cell[1, t] = W[cur + 1, t]
    return k


@njit(cache=True, error_model="numpy")
def store_polygon(dst, row, cell, k, sx, sy):
    """Write the polygon in rows 0–1 of ``cell`` (2, K), k vertices in the frame of s,
    into rows (row, row + 1) of ``dst`` (R, K), in absolute coordinates [m]."""
    for t in range(k):
        dst[row, t] = cell[0, t] + sx
        dst[row + 1, t] = cell[1, t] + sy


@njit(cache=True, error_model="numpy")
def box_holding(out, box, sx, sy):
    """Write into ``out`` (4,) the smallest box [x_lo, y_lo, x_hi, y_hi] holding ``box`` and (sx, sy)."""
    out[0] = min(box[0], sx)
    out[1] = min(box[1], sy)
    out[2] = max(box[2], sx)
    out[3] = max(box[3], sy)


@njit(cache=True, error_model="numpy")
def pursuer_neighbours(pursuers, radii, evader):
    """Every robot a pursuer's cell is cut by: (n + 1, 2) positions, pursuers then the
    evader, and their radii for ``_site_polygon`` (-1: the unbuffered evader, Eq. 12)."""
    n = pursuers.shape[0]
    nbr = np.empty((n + 1, 2))
    nbr_radius = np.empty(n + 1)
    # Element loops, not slice assignment: numba's array-to-slice copy compiles a
    # broadcast check with string formatting, seconds on a cold cache.
    for i in range(n):
        nbr_radius[i] = radii[i]
        nbr[i, 0] = pursuers[i, 0]
        nbr[i, 1] = pursuers[i, 1]
    nbr_radius[n] = -1.0
    nbr[n, 0] = evader[0]
    nbr[n, 1] = evader[1]
    return nbr, nbr_radius


@njit(cache=True, error_model="numpy")
def clip_workspace(K, obstacles):
    """Scratch arrays for ``_site_polygon``: obstacle marks and candidates for the packed
    ``obstacles``, the (4, K) ping-pong work array and the (2, K) output cell."""
    m = max(obstacle_count(obstacles), 1)
    return np.zeros(m, dtype=np.bool_), np.empty(m, dtype=np.int64), np.empty((4, K)), np.empty((2, K))


@njit(cache=True, error_model="numpy")
def pursuer_cells_kernel(pursuers, radii, evader, box, obstacles):
    """Every pursuer's safe polygon, OA-ECBVC and goal, in one call.

    Parameters
    ----------
    pursuers : (n, 2) positions [m]; radii : (n,) safety radii r_i [m];
    evader : (2,) position [m]; box : (4,) E as ``[x_lo, y_lo, x_hi, y_hi]`` [m];
    obstacles : ``ObstacleSet.packed``. The vertex capacity is K = ``max_vertices(n, m)``.

    Returns (absolute coordinates)
    ------------------------------
    polygons : (n, 4, K) — rows 0–1 the x, y of S_i ∩ B_i, with B_i the smallest box
        holding E and p_i (it contains p_i and V_i, so a controller kept inside it is
        safe, ALGORITHM.md §2); rows 2–3 the x, y of V_i = S_i ∩ E (Eq. 12).
    goals : (n, 2) — centroid of V_i (Eqs. 13–14); for an empty or zero-area V_i the
        point of S_i nearest the evader (ALGORITHM.md §3), and then the safe polygon is
        S_i clipped to the square of half-size ‖p_e − p_i‖ about p_e (it holds both).
    counts : (n, 3) int64 — vertex counts of the two polygons, and the goal flag
        (GOAL_CENTROID, GOAL_DEGENERATE or GOAL_EMPTY).
    """
    n = pursuers.shape[0]
    K = max_vertices(n, obstacle_count(obstacles))
    polygons = np.empty((n, 4, K))
    goals = np.empty((n, 2))
    counts = np.zeros((n, 3), dtype=np.int64)
    nbr, nbr_radius = pursuer_neighbours(pursuers, radii, evader)
    seen, cand, W, cell = clip_workspace(K, obstacles)
    bb = np.empty(4)
    for i in range(n):
        _pursuer_cell(
            i,
            pursuers,
            radii,
            nbr,
            nbr_radius,
            evader,
            box,
            obstacles,
            seen,
            cand,
            W,
            cell,
            bb,
            polygons,
            goals,
            counts,
        )
    return polygons, goals, counts


@njit(cache=True, error_model="numpy")
def _pursuer_cell(
    i, pursuers, radii, nbr, nbr_radius, evader, box, obstacles, seen, cand, W, cell, bb, polygons, goals, counts
):
    """Pursuer ``i``'s safe polygon, V_i = S_i ∩ E and goal into row i of ``polygons``,
    ``goals``, ``counts`` (the layout of :func:`pursuer_cells_kernel`); S_i is cut by every
    robot of ``nbr`` but i, ``evader`` (2,) is the evader whose box ``box`` (4,) is E."""
    xs = cell[0]
    ys = cell[1]
    sx = pursuers[i, 0]
    sy = pursuers[i, 1]
    box_holding(bb, box, sx, sy)
    k = _site_polygon(sx, sy, radii[i], nbr, nbr_radius, i, bb, radii[i], obstacles, seen, cand, W, cell)
    counts[i, 0] = k
    store_polygon(polygons[i], ZERO, cell, k, sx, sy)
    # V_i = (S_i ∩ B_i) ∩ E: only differs when p_i lies outside E (W is free here).
    if sx < box[0]:
        k = _clip_cell(cell, k, -1.0, 0.0, sx - box[0], W)
    if sx > box[2]:
        k = _clip_cell(cell, k, 1.0, 0.0, box[2] - sx, W)
    if sy < box[1]:
        k = _clip_cell(cell, k, 0.0, -1.0, sy - box[1], W)
    if sy > box[3]:
        k = _clip_cell(cell, k, 0.0, 1.0, box[3] - sy, W)
    counts[i, 1] = k
    store_polygon(polygons[i], TWO, cell, k, sx, sy)
    ok = False
    if k > 0:
        _, gx, gy, ok = area_centroid(xs, ys, k)
    if ok:
        goals[i, 0] = sx + gx
        goals[i, 1] = sy + gy
        counts[i, 2] = GOAL_CENTROID
        return
    # Empty or zero-area V_i (ALGORITHM.md §3): aim at the point of S_i nearest p_e.
    # It lies within ‖p_e − p_i‖ of p_e (p_i ∈ S_i), so S_i clipped to that square
    # around p_e holds it, and holds p_i: that clipped set is the safe polygon.
    counts[i, 2] = GOAL_DEGENERATE if k > 0 else GOAL_EMPTY
    reach_e = math.sqrt((evader[0] - sx) ** 2 + (evader[1] - sy) ** 2) * (1.0 + 1e-9) + 1e-12
    bb[0] = evader[0] - reach_e
    bb[1] = evader[1] - reach_e
    bb[2] = evader[0] + reach_e
    bb[3] = evader[1] + reach_e
    ks = _site_polygon(sx, sy, radii[i], nbr, nbr_radius, i, bb, radii[i], obstacles, seen, cand, W, cell)
    counts[i, 0] = ks
    store_polygon(polygons[i], ZERO, cell, ks, sx, sy)
    if ks == 0:
        # Unreachable from a collision-free state (S_i ∋ p_i); stay put, which is safe.
        goals[i, 0] = sx
        goals[i, 1] = sy
        return
    qx, qy, _ = closest_point_polygon(xs, ys, ZERO, ks, evader[0] - sx, evader[1] - sy)
    goals[i, 0] = sx + qx
    goals[i, 1] = sy + qy


@njit(cache=True, error_model="numpy")
def robot_neighbours(pursuers, radii, evaders, evader_radii, free):
    """Every robot of a game of several evaders, for ``_site_polygon``: (n + m, 2)
    positions, pursuers then evaders, and their radii as a pursuer's cell sees them —
    r_i for pursuers, −1 (the unbuffered bisector of Eq. 12) for an evader still in the
    game (``free``), and ``evader_radii`` (its held disc) for one that left it."""
    n = pursuers.shape[0]
    m = evaders.shape[0]
    nbr = np.empty((n + m, 2))
    nbr_radius = np.empty(n + m)
    for i in range(n):
        nbr_radius[i] = radii[i]
        nbr[i, 0] = pursuers[i, 0]
        nbr[i, 1] = pursuers[i, 1]
    for k in range(m):
        nbr_radius[n + k] = -1.0 if free[k] else evader_radii[k]
        nbr[n + k, 0] = evaders[k, 0]
        nbr[n + k, 1] = evaders[k, 1]
    return nbr, nbr_radius


@njit(cache=True, error_model="numpy")
def pursuer_cells_multi_kernel(pursuers, radii, evaders, evader_radii, free, targets, boxes, obstacles):
    """:func:`pursuer_cells_kernel` for several evaders: S_i is cut by every pursuer and
    every evader (:func:`robot_neighbours`), V_i = S_i ∩ E_g with g = ``targets[i]`` the
    evader pursuer i is assigned to and E_g = ``boxes[g]``.

    pursuers : (n, 2) [m]; radii : (n,) [m]; evaders : (m, 2) [m]; evader_radii : (m,)
    [m] the held discs of evaders out of the game; free : (m,) bool; targets : (n,)
    int64 in [0, m); boxes : (m, 4) [m]. Returns the layout of
    :func:`pursuer_cells_kernel` with K = ``max_vertices(n + m − 1, obstacles)``.
    """
    n = pursuers.shape[0]
    m = evaders.shape[0]
    K = max_vertices(n + m - 1, obstacle_count(obstacles))
    polygons = np.empty((n, 4, K))
    goals = np.empty((n, 2))
    counts = np.zeros((n, 3), dtype=np.int64)
    nbr, nbr_radius = robot_neighbours(pursuers, radii, evaders, evader_radii, free)
    seen, cand, W, cell = clip_workspace(K, obstacles)
    bb = np.empty(4)
    for i in range(n):
        g = targets[i]
        _pursuer_cell(
            i,
            pursuers,
            radii,
            nbr,
            nbr_radius,
            evaders[g],
            boxes[g],
            obstacles,
            seen,
            cand,
            W,
            cell,
            bb,
            polygons,
            goals,
            counts,
        )
    return polygons, goals, counts


@njit(cache=True, error_model="numpy")
def evader_cell_kernel(pursuers, evader, evader_radius, bound, obstacles, polygon):
    """The evader's cell: unbuffered bisectors with every pursuer, obstacle half-planes
    buffered by r_e, inside ``bound`` ([x_lo, y_lo, x_hi, y_hi], the world box in
    Eq. 20).

    pursuers : (n, 2) [m]; evader : (2,) [m]; evader_radius : r_e [m]; bound : (4,) [m];
    obstacles : ``ObstacleSet.packed``; polygon : (2, K) output, K ≥ ``max_vertices(n, m)``.
    Writes the polygon (absolute) into ``polygon`` and returns (k, cx, cy, ok) with the
    area centroid (the vertex mean when ok is False, NaN when k = 0).
    """
    n = pursuers.shape[0]
    unbuffered = np.full(n, -1.0)
    seen, cand, W, cell = clip_workspace(polygon.shape[1], obstacles)
    sx = evader[0]
    sy = evader[1]
    no_skip = np.int64(-1)  # not a literal: see geometry._kernels.ZERO
    k = _site_polygon(sx, sy, 0.0, pursuers, unbuffered, no_skip, bound, evader_radius, obstacles, seen, cand, W, cell)
    gx = math.nan
    gy = math.nan
    ok = False
    if k > 0:
        _, gx, gy, ok = area_centroid(cell[0], cell[1], k)
        gx += sx
        gy += sy
    store_polygon(polygon, ZERO, cell, k, sx, sy)
    return k, gx, gy, ok


@njit(cache=True, error_model="numpy")
def evader_cells_multi_kernel(pursuers, evaders, radii, held, free, bound, obstacles, K):
    """Every evader's cell in a game of several: unbuffered bisectors with every pursuer
    (Eq. 12), separating lines buffered by the radii with every other evader (Eq. 10:
    ``radii`` r_k for one in the game, its ``held`` disc for one out of it), obstacle
    half-planes buffered by r_k, inside ``bound`` (4,) (the world box, Eq. 20).

    pursuers : (n, 2) [m]; evaders : (m, 2) [m]; radii, held : (m,) [m]; free : (m,) bool;
    obstacles : ``ObstacleSet.packed``; K ≥ ``max_vertices(n + m − 1, obstacles)``.
    Returns polygons (m, 2, K) absolute, counts (m,) int64 and centroids (m, 2) (NaN for
    an empty cell; the vertex mean for a zero-area one).
    """
    n = pursuers.shape[0]
    m = evaders.shape[0]
    nbr = np.empty((n + m, 2))
    nbr_radius = np.empty(n + m)
    for i in range(n):
        nbr_radius[i] = -1.0
        nbr[i, 0] = pursuers[i, 0]
        nbr[i, 1] = pursuers[i, 1]
    for k in range(m):
        nbr_radius[n + k] = radii[k] if free[k] else held[k]
        nbr[n + k, 0] = evaders[k, 0]
        nbr[n + k, 1] = evaders[k, 1]
    polygons = np.zeros((m, 2, K))
    counts = np.zeros(m, dtype=np.int64)
    centroids = np.full((m, 2), np.nan)
    seen, cand, W, cell = clip_workspace(K, obstacles)
    for k in range(m):
        sx = evaders[k, 0]
        sy = evaders[k, 1]
        c = _site_polygon(sx, sy, radii[k], nbr, nbr_radius, n + k, bound, radii[k], obstacles, seen, cand, W, cell)
        counts[k] = c
        if c > 0:
            _, gx, gy, _ = area_centroid(cell[0], cell[1], c)
            centroids[k, 0] = sx + gx
            centroids[k, 1] = sy + gy
        store_polygon(polygons[k], ZERO, cell, c, sx, sy)
    return polygons, counts, centroids


@njit(cache=True, error_model="numpy")
def project_into(polygon, k, origin, point):
    """The point of the convex polygon (2, K) with k vertices nearest ``point`` (itself
    if inside), computed in the frame of ``origin`` (a point of the polygon). (2,)."""
    out = np.empty(2)
    out[0] = point[0]
    out[1] = point[1]
    if k == 0:
        return out
    xs = polygon[0, :k] - origin[0]
    ys = polygon[1, :k] - origin[1]
    qx, qy, d = closest_point_polygon(xs, ys, ZERO, k, point[0] - origin[0], point[1] - origin[1])
    if d > 0.0:
        out[0] = origin[0] + qx
        out[1] = origin[1] + qy
    return out


@njit(cache=True, error_model="numpy")
def _cells_of(pursuers, radii, evader, evader_radius, box, bound, obstacles):
    """Both kernels for :func:`oa_ecbvc_cells`: ``(vertices, centroids, offsets)``, the
    (V, 2) vertices of all n + 1 cells one after the other (cell i is rows
    ``offsets[i]:offsets[i + 1]``), the (n + 1, 2) centroids with NaN for an empty
    pursuer cell, and the (n + 2,) offsets."""
    n = pursuers.shape[0]
    polygons, goals, counts = pursuer_cells_kernel(pursuers, radii, evader, box, obstacles)
    K = max(polygons.shape[2], max_vertices(n, obstacle_count(obstacles)))
    ev = np.empty((2, K))
    k, cx, cy, _ = evader_cell_kernel(pursuers, evader, evader_radius, bound, obstacles, ev)
    offsets = np.empty(n + 2, dtype=np.int64)
    offsets[0] = 0
    for i in range(n):
        offsets[i + 1] = offsets[i] + counts[i, 1]
    offsets[n + 1] = offsets[n] + k
    vertices = np.empty((offsets[n + 1], 2))
    centroids = np.empty((n + 1, 2))
    for i in range(n):
        a = offsets[i]
        for j in range(counts[i, 1]):
            vertices[a + j, 0] = polygons[i, 2, j]
            vertices[a + j, 1] = polygons[i, 3, j]
        empty = counts[i, 2] == GOAL_EMPTY
        centroids[i, 0] = np.nan if empty else goals[i, 0]
        centroids[i, 1] = np.nan if empty else goals[i, 1]
    a = offsets[n]
    for j in range(k):
        vertices[a + j, 0] = ev[0, j]
        vertices[a + j, 1] = ev[1, j]
    centroids[n, 0] = cx
    centroids[n, 1] = cy
    return vertices, centroids, offsets


@njit(cache=True, error_model="numpy")
def _cells_of_call(
    pursuers, evader, radius, radii, evader_radius, eq8, half_x, half_y, bounded, x_lo, y_lo, x_hi, y_hi, obstacles
):
    """:func:`_cells_of` from the scalars :func:`oa_ecbvc_cells` takes, so no small array
    is built in Python: ``radii`` of length 0 means every pursuer has ``radius``; with
    ``eq8`` the half-sizes of E come from Eq. (8), else (``half_x``, ``half_y``); with
    ``bounded`` the evader's cell is bounded by ``[x_lo, y_lo, x_hi, y_hi]`` (Eq. 20),
    else by E (Eq. 12)."""
    n = pursuers.shape[0]
    if radii.shape[0] == 0:
        radii = np.full(n, radius)
    if eq8:
        half_x, half_y = eq8_half(pursuers, evader)
    box = np.empty(4)
    box[0] = evader[0] - half_x
    box[1] = evader[1] - half_y
    box[2] = evader[0] + half_x
    box[3] = evader[1] + half_y
    bound = box
    if bounded:
        bound = np.empty(4)
        bound[0] = x_lo
        bound[1] = y_lo
        bound[2] = x_hi
        bound[3] = y_hi
    vertices, centroids, offsets = _cells_of(pursuers, radii, evader, evader_radius, box, bound, obstacles)
    # The offsets as a list: cheaper to hand to Python than an array and its .tolist().
    starts = [0] * offsets.shape[0]
    for i in range(offsets.shape[0]):
        starts[i] = offsets[i]
    return vertices, centroids, starts


#: ``radii`` for :func:`_cells_of_call` when one radius holds for every pursuer.
_ONE_RADIUS = np.empty(0)
_NUMBER = (float, int)
_F64 = np.dtype(np.float64)
_INF = math.inf


def _as_radii(value, n: int, name: str) -> np.ndarray:
    r = np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)).copy()
    if not np.all(np.isfinite(r)) or np.any(r < 0):
        raise ValueError(f"{name} must be finite and non-negative, got {value!r}")
    return r


def _box(value) -> tuple[float, float, float, float]:
    """``[x_lo, y_lo, x_hi, y_hi]`` as four floats; a list or tuple of four numbers
    without building an array."""
    if type(value) in (list, tuple) and len(value) == 4:
        try:
            x_lo, y_lo, x_hi, y_hi = map(float, value)
            return x_lo, y_lo, x_hi, y_hi
        except TypeError:  # e.g. nested sequences: numpy decides below
            pass
    x_lo, y_lo, x_hi, y_hi = np.asarray(value, dtype=np.float64).reshape(4).tolist()
    return x_lo, y_lo, x_hi, y_hi


#: Obstacle lists packed lately, most recent first: (bytes, dtypes and sizes, set); see :func:`_packed`.
_PACKED: list[tuple[bytes, tuple, ObstacleSet]] = []
_PACKED_SIZE = 8
_dtype_size = operator.attrgetter("dtype", "size")


def _packed(obstacles) -> ObstacleSet:
    """``obstacles`` packed, reusing the set packed for the same content lately.

    The key is the bytes of all the arrays and each one's dtype and shape, so an array
    changed in place is packed again. Of the shape only the element count enters:
    packing reshapes each array to (-1, 2), so arrays with equal dtype, element count
    and bytes pack alike, and reading the count is cheaper than building a shape.
    Keys are compared, not hashed (bytes first, which tells most different lists apart
    at their lengths): a few µs per call against a few hundred µs to pack 16
    obstacles. Arrays of objects are never cached (their bytes are references, not
    values), nor sequences other than lists and tuples.
    """
    if isinstance(obstacles, ObstacleSet):
        return obstacles
    if type(obstacles) not in (list, tuple):  # e.g. an iterator, which a key would use up
        return pack_obstacles(obstacles)
    try:
        meta = tuple(map(_dtype_size, obstacles))
        try:
            data = b"".join(obstacles)  # C-contiguous arrays: their buffers, no copies
        except TypeError:
            data = b"".join(map(np.ndarray.tobytes, obstacles))
    except (AttributeError, TypeError):  # not all arrays (nested lists): pack without caching
        return pack_obstacles(obstacles)
    for t, (known_data, known_meta, found) in enumerate(_PACKED):
        if known_data == data and known_meta == meta:
            if t:
                _PACKED.insert(0, _PACKED.pop(t))
            return found
    found = pack_obstacles(obstacles)
    if not any(dtype.hasobject for dtype, _ in meta):
        _PACKED.insert(0, (data, meta, found))
        del _PACKED[_PACKED_SIZE:]
    return found


def oa_ecbvc_cells(
    pursuers,
    evader,
    obstacles: Sequence[np.ndarray] | ObstacleSet = (),
    *,
    pursuer_radius=0.0,
    evader_radius=0.0,
    box_half=None,
    world=None,
) -> tuple[list[np.ndarray], np.ndarray]:
    """The n + 1 OA-ECBVCs of a configuration (Eq. 12), pursuers in order, evader last.

    Parameters
    ----------
    pursuers : (n, 2) array_like, pursuer positions [m].
    evader : (2,) array_like, evader position [m].
    obstacles : sequence of (k, 2) convex CCW vertex arrays, or a packed ObstacleSet.
    pursuer_radius : float or (n,) safety radii r_i [m].
    evader_radius : float, r_e [m]; buffers the evader's obstacle half-planes.
    box_half : (2,) half-sizes (Δx, Δy) of E [m], or None for Eq. (8).
    world : (4,) ``[x_lo, y_lo, x_hi, y_hi]`` bounding the evader's cell (Eq. 20), or
        None to bound it by E as in Eq. (12).

    Returns
    -------
    cells : list of n + 1 arrays (k, 2), counter-clockwise; (0, 2) for an empty cell.
    centroids : (n + 1, 2). Rows 0..n−1, the pursuers: the area centroid of V_i
        (Eqs. 13–14); for a zero-area V_i the goal :func:`pursuer_cells_kernel` falls
        back to, the point of S_i nearest the evader (ALGORITHM.md §3); NaN for an
        empty V_i. Row n, the evader's cell: its area centroid, the vertex mean when it
        has zero area, NaN when it is empty.

    Examples
    --------
    >>> import numpy as np
    >>> cells, c = oa_ecbvc_cells([[-1.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [0.0, 0.2])
    >>> len(cells), c.shape
    (4, (4, 2))
    """
    p = np.ascontiguousarray(pursuers, dtype=_F64)  # an array that already is one as it is
    if p.ndim != 2 or p.shape[1] != 2:
        p = p.reshape(-1, 2)
    e = np.ascontiguousarray(evader, dtype=_F64)
    if e.shape != (2,):
        e = e.reshape(2)
    # Scalar radii (the common case) are checked here, anything else by _as_radii.
    if isinstance(pursuer_radius, _NUMBER) and 0.0 <= pursuer_radius < _INF:
        radius, radii = float(pursuer_radius), _ONE_RADIUS
    else:
        radius, radii = 0.0, _as_radii(pursuer_radius, p.shape[0], "pursuer_radius")
    if isinstance(evader_radius, _NUMBER) and 0.0 <= evader_radius < _INF:
        r_e = float(evader_radius)
    else:
        r_e = float(_as_radii(evader_radius, 1, "evader_radius")[0])
    eq8 = box_half is None
    hx, hy = (0.0, 0.0) if eq8 else np.broadcast_to(np.asarray(box_half, dtype=np.float64), (2,)).tolist()
    bounded = world is not None
    x_lo, y_lo, x_hi, y_hi = _box(world) if bounded else (0.0, 0.0, 0.0, 0.0)
    vertices, centroids, offsets = _cells_of_call(
        p, e, radius, radii, r_e, eq8, hx, hy, bounded, x_lo, y_lo, x_hi, y_hi, _packed(obstacles).packed
    )
    return [vertices[a:b] for a, b in pairwise(offsets)], centroids
