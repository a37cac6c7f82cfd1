"""The paper's cells: safe set S_i, box E, OA-ECBVC and the evader's cell.

Reference: Wang et al., "OA-ECBVC: A Cooperative Collision-free Encirclement and
Capture Approach in Cluttered Environments", §III, Eqs. (6)–(12), as corrected in
ALGORITHM.md §2.

Equation-to-code map
--------------------
=====================  ==================================================================
Eqs. (6)–(7) box E     ``box`` argument, ``[x_lo, y_lo, x_hi, y_hi]``
Eq. (8) half-sizes     :func:`eq8_box_half` (absolute values, not a 2-norm of a scalar)
Eq. (10) bisector      ``_site_polygon``: a = (p_j − p_i)/‖p_j − p_i‖, a·p ≤ a·(p_i+p_j)/2 − r_i
Eq. (11) obstacle QP   closed form: q = closest point of O to p_i, a = (q − p_i)/‖q − p_i‖,
                       a·p ≤ a·q − r_i (``closest_point_polygon``); no QP solver
Eq. (12) OA-ECBVC      V_i = S_i ∩ E (:func:`pursuer_cells_kernel`), evader cell with
                       unbuffered bisectors and obstacles buffered by r_e
=====================  ==================================================================

All clipping happens in a frame centred on the cell's own robot, so scenes far from
the origin keep their digits (ALGORITHM.md §2 "Numerics").
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numba import njit

from .geometry._kernels import area_centroid, clip_halfplane, closest_point_polygon
from .geometry.obstacles import ObstacleSet, grid_candidates, pack_obstacles

__all__ = [
    "GOAL_CENTROID",
    "GOAL_DEGENERATE",
    "GOAL_EMPTY",
    "oa_ecbvc_cells",
    "eq8_box_half",
    "max_vertices",
    "pursuer_cells_kernel",
    "evader_cell_kernel",
    "pursuer_buffers",
]

#: Goal flags written by the kernels: the cell's area centroid; the vertex mean of a
#: zero-area cell; the point of the safe polygon nearest the evader (empty cell, §3).
GOAL_CENTROID, GOAL_DEGENERATE, GOAL_EMPTY = 0, 1, 2


def max_vertices(n_pursuers: int, n_obstacles: int) -> int:
    """Upper bound on a cell's vertex count: 4 box edges plus one per half-plane."""
    return 4 + 4 + n_pursuers + 1 + n_obstacles


def eq8_box_half(pursuers: np.ndarray, evader: np.ndarray) -> np.ndarray:
    """Half-sizes (Δx, Δy) of E from Eq. (8): max_i |x_i − x_e|, max_i |y_i − y_e|."""
    return np.abs(np.asarray(pursuers, float) - np.asarray(evader, float)).max(axis=0)


@njit(cache=True, inline="always")
def _radius(xs, ys, k):
    r2 = 0.0
    for t in range(k):
        d2 = xs[t] * xs[t] + ys[t] * ys[t]
        if d2 > r2:
            r2 = d2
    return math.sqrt(r2)


@njit(cache=True, inline="always")
def _clip(xs, ys, k, ax, ay, b, tx, ty):
    m = clip_halfplane(xs, ys, k, ax, ay, b, tx, ty)
    if m < 0:
        return k, False
    for t in range(m):
        xs[t] = tx[t]
        ys[t] = ty[t]
    return m, True


@njit(cache=True)
def _site_polygon(
    sx, sy, site_buffer, nbr_x, nbr_y, nbr_buffered, skip, box,
    obstacle_buffer, vx, vy, offsets, centres, obs_r, meta, start, items,
    seen, cand, xs, ys, tx, ty,
):  # fmt: skip
    """Clip box ∩ bisectors ∩ obstacle half-planes around site s, in s's frame.

    Bisector with neighbour q (Eq. 10, corrected): a = (q − s)/‖q − s‖,
    a·x ≤ ‖q − s‖/2 − β with β = site_buffer for buffered neighbours, else 0.
    Obstacle (Eq. 11 in closed form): a = (c − s)/‖c − s‖ with c the closest point,
    a·x ≤ ‖c − s‖ − obstacle_buffer. Offsets are floored at 0 so the site stays in its
    own set when round-off has put it a hair inside a buffer. Half-planes that cannot reach the current
    polygon (their line is farther from s than its farthest vertex) are skipped.
    Returns the vertex count; the polygon is in xs/ys relative to s.
    """
    xs[0] = box[0] - sx
    ys[0] = box[1] - sy
    xs[1] = box[2] - sx
    ys[1] = box[1] - sy
    xs[2] = box[2] - sx
    ys[2] = box[3] - sy
    xs[3] = box[0] - sx
    ys[3] = box[3] - sy
    k = 4
    reach = _radius(xs, ys, k)
    for j in range(nbr_x.shape[0]):
        if j == skip:
            continue
        dx = nbr_x[j] - sx
        dy = nbr_y[j] - sy
        d = math.hypot(dx, dy)
        if d <= 0.0:
            continue  # coincident robots: no defined bisector, the state is already invalid
        # max(·, 0): a robot already on its buffer line (to round-off) keeps itself in
        # its set and can only move away (ALGORITHM.md §2 "Numerics").
        b = max(0.5 * d - (site_buffer if nbr_buffered[j] else 0.0), 0.0)
        if b >= reach:
            continue
        k, cut = _clip(xs, ys, k, dx / d, dy / d, b, tx, ty)
        if k == 0:
            return 0
        if cut:
            reach = _radius(xs, ys, k)
    m = offsets.shape[0] - 1
    if m == 0:
        return k
    c = grid_candidates(meta, start, items, sx, sy, reach + obstacle_buffer, seen, cand)
    for t in range(c):
        o = cand[t]
        if math.hypot(centres[o, 0] - sx, centres[o, 1] - sy) - obs_r[o] - obstacle_buffer >= reach:
            continue
        qx, qy, d = closest_point_polygon(vx, vy, offsets[o], offsets[o + 1], sx, sy)
        if d <= 0.0:
            continue  # site inside the obstacle: no separating line exists
        b = max(d - obstacle_buffer, 0.0)
        if b >= reach:
            continue
        k, cut = _clip(xs, ys, k, (qx - sx) / d, (qy - sy) / d, b, tx, ty)
        if k == 0:
            return 0
        if cut:
            reach = _radius(xs, ys, k)
    return k


@njit(cache=True)
def pursuer_cells_kernel(
    pursuers, radii, evader, box, vx, vy, offsets, centres, obs_r, meta, start, items,
    safe_x, safe_y, safe_k, cell_x, cell_y, cell_k, goals, flags,
):  # fmt: skip
    """Every pursuer's safe polygon, OA-ECBVC and goal, in one call.

    Parameters
    ----------
    pursuers : (n, 2) positions [m]; radii : (n,) safety radii r_i [m];
    evader : (2,) position [m]; box : (4,) E as ``[x_lo, y_lo, x_hi, y_hi]`` [m];
    vx ... items : the packed :class:`~encircle.geometry.obstacles.ObstacleSet`.

    Outputs (written in place, absolute coordinates)
    -------------------------------------------------
    safe_x, safe_y : (n, K) and safe_k : (n,) — S_i ∩ B_i, with B_i the smallest box
        holding E and p_i; it contains p_i and V_i, so a controller kept inside it is
        safe (ALGORITHM.md §2).
    cell_x, cell_y : (n, K) and cell_k : (n,) — V_i = S_i ∩ E (Eq. 12).
    goals : (n, 2) — centroid of V_i (Eqs. 13–14); the vertex mean of a zero-area V_i;
        for an empty V_i the point of the safe polygon nearest the evader (§3).
    flags : (n,) int64 — GOAL_CENTROID, GOAL_DEGENERATE or GOAL_EMPTY.
    """
    n = pursuers.shape[0]
    nbr_x = np.empty(n + 1)
    nbr_y = np.empty(n + 1)
    buffered = np.ones(n + 1, dtype=np.bool_)
    for j in range(n):
        nbr_x[j] = pursuers[j, 0]
        nbr_y[j] = pursuers[j, 1]
    nbr_x[n] = evader[0]
    nbr_y[n] = evader[1]
    buffered[n] = False
    m = offsets.shape[0] - 1
    seen = np.zeros(max(m, 1), dtype=np.bool_)
    cand = np.empty(max(m, 1), dtype=np.int64)
    K = safe_x.shape[1]
    xs = np.empty(K)
    ys = np.empty(K)
    tx = np.empty(K)
    ty = np.empty(K)
    bb = np.empty(4)
    for i in range(n):
        sx = pursuers[i, 0]
        sy = pursuers[i, 1]
        bb[0] = min(box[0], sx)
        bb[1] = min(box[1], sy)
        bb[2] = max(box[2], sx)
        bb[3] = max(box[3], sy)
        k = _site_polygon(
            sx, sy, radii[i], nbr_x, nbr_y, buffered, i, bb,
            radii[i], vx, vy, offsets, centres, obs_r, meta, start, items,
            seen, cand, xs, ys, tx, ty,
        )  # fmt: skip
        safe_k[i] = k
        for t in range(k):
            safe_x[i, t] = xs[t] + sx
            safe_y[i, t] = ys[t] + sy
        # V_i = (S_i ∩ B_i) ∩ E: only differs when p_i lies outside E.
        if sx < box[0]:
            k, _ = _clip(xs, ys, k, -1.0, 0.0, sx - box[0], tx, ty)
        if sx > box[2]:
            k, _ = _clip(xs, ys, k, 1.0, 0.0, box[2] - sx, tx, ty)
        if sy < box[1]:
            k, _ = _clip(xs, ys, k, 0.0, -1.0, sy - box[1], tx, ty)
        if sy > box[3]:
            k, _ = _clip(xs, ys, k, 0.0, 1.0, box[3] - sy, tx, ty)
        cell_k[i] = k
        for t in range(k):
            cell_x[i, t] = xs[t] + sx
            cell_y[i, t] = ys[t] + sy
        if k > 0:
            _, cx, cy, ok = area_centroid(xs, ys, k)
            goals[i, 0] = sx + cx
            goals[i, 1] = sy + cy
            flags[i] = GOAL_CENTROID if ok else GOAL_DEGENERATE
        elif safe_k[i] == 0:
            # Unreachable from a collision-free state (S_i ∋ p_i); stay put, which is safe.
            goals[i, 0] = sx
            goals[i, 1] = sy
            flags[i] = GOAL_EMPTY
        else:
            ks = safe_k[i]
            for t in range(ks):
                xs[t] = safe_x[i, t] - sx
                ys[t] = safe_y[i, t] - sy
            qx, qy, _ = closest_point_polygon(xs, ys, 0, ks, evader[0] - sx, evader[1] - sy)
            goals[i, 0] = sx + qx
            goals[i, 1] = sy + qy
            flags[i] = GOAL_EMPTY


@njit(cache=True)
def evader_cell_kernel(
    pursuers, evader, evader_radius, bound, vx, vy, offsets, centres, obs_r, meta, start, items,
    cell_x, cell_y,
):  # fmt: skip
    """The evader's cell: unbuffered bisectors with every pursuer, obstacle half-planes
    buffered by r_e, inside ``bound`` ([x_lo, y_lo, x_hi, y_hi], the world box in
    Eq. 20). Writes the polygon (absolute) into cell_x/cell_y (K,) and returns
    (k, cx, cy, ok) with the area centroid (vertex mean when ok is False).
    """
    n = pursuers.shape[0]
    nbr_x = np.ascontiguousarray(pursuers[:, 0])
    nbr_y = np.ascontiguousarray(pursuers[:, 1])
    buffered = np.zeros(n, dtype=np.bool_)
    m = offsets.shape[0] - 1
    seen = np.zeros(max(m, 1), dtype=np.bool_)
    cand = np.empty(max(m, 1), dtype=np.int64)
    K = cell_x.shape[0]
    tx = np.empty(K)
    ty = np.empty(K)
    sx = evader[0]
    sy = evader[1]
    k = _site_polygon(
        sx, sy, 0.0, nbr_x, nbr_y, buffered, -1, bound,
        evader_radius, vx, vy, offsets, centres, obs_r, meta, start, items,
        seen, cand, cell_x, cell_y, tx, ty,
    )  # fmt: skip
    cx = math.nan
    cy = math.nan
    ok = False
    if k > 0:
        _, cx, cy, ok = area_centroid(cell_x, cell_y, k)
        cx += sx
        cy += sy
    for t in range(k):
        cell_x[t] += sx
        cell_y[t] += sy
    return k, cx, cy, ok


def _as_radii(value, n: int, name: str) -> np.ndarray:
    r = np.broadcast_to(np.asarray(value, dtype=np.float64), (n,)).copy()
    if not np.all(np.isfinite(r)) or np.any(r < 0):
        raise ValueError(f"{name} must be finite and non-negative, got {value!r}")
    return r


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
    centroids : (n + 1, 2) area centroids; the vertex mean for a zero-area cell and
        NaN for an empty one.

    Examples
    --------
    >>> import numpy as np
    >>> cells, c = oa_ecbvc_cells([[-1.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [0.0, 0.2])
    >>> len(cells), c.shape
    (4, (4, 2))
    """
    p = np.ascontiguousarray(pursuers, dtype=np.float64).reshape(-1, 2)
    e = np.ascontiguousarray(evader, dtype=np.float64).reshape(2)
    n = p.shape[0]
    radii = _as_radii(pursuer_radius, n, "pursuer_radius")
    r_e = float(_as_radii(evader_radius, 1, "evader_radius")[0])
    half = eq8_box_half(p, e) if box_half is None else np.broadcast_to(np.asarray(box_half, float), (2,))
    box = np.array([e[0] - half[0], e[1] - half[1], e[0] + half[0], e[1] + half[1]])
    obs = pack_obstacles(obstacles)
    K = max_vertices(n, obs.count)
    out = pursuer_buffers(n, K)
    pursuer_cells_kernel(p, radii, e, box, *_obstacle_args(obs), *out)
    _, _, _, cell_x, cell_y, cell_k, goals, flags = out
    cells = [np.column_stack([cell_x[i, : cell_k[i]], cell_y[i, : cell_k[i]]]) for i in range(n)]
    centroids = np.full((n + 1, 2), np.nan)
    centroids[:n] = np.where((flags != GOAL_EMPTY)[:, None], goals, np.nan)
    bound = box if world is None else np.asarray(world, dtype=np.float64).reshape(4)
    ex, ey = np.empty(K), np.empty(K)
    k, cx, cy, _ = evader_cell_kernel(p, e, r_e, bound, *_obstacle_args(obs), ex, ey)
    cells.append(np.column_stack([ex[:k], ey[:k]]))
    centroids[n] = (cx, cy)
    return cells, centroids


def _obstacle_args(obs: ObstacleSet):
    return (obs.vx, obs.vy, obs.offsets, obs.centres, obs.radii, obs.grid_meta, obs.grid_start, obs.grid_items)


def pursuer_buffers(n: int, K: int):
    """Fresh output arrays for :func:`pursuer_cells_kernel` (safe, cell, goals, flags)."""
    return (
        np.empty((n, K)), np.empty((n, K)), np.zeros(n, dtype=np.int64),
        np.empty((n, K)), np.empty((n, K)), np.zeros(n, dtype=np.int64),
        np.empty((n, 2)), np.zeros(n, dtype=np.int64),
    )  # fmt: skip
