"""Compiled geometry kernels (numba).

Every kernel works on plain float64 arrays and is pure. Polygons are convex and
counter-clockwise, stored as separate x and y buffers with an explicit vertex count,
so clipping never allocates. Callers translate coordinates so that the point of
interest is at the origin before clipping (ALGORITHM.md §2 "Numerics"): cell sizes,
not absolute positions such as 1e4 m, then set the round-off.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Two clipped vertices closer than this [m] (in the local frame) are merged.
MERGE_TOL = 1e-13


@njit(cache=True, error_model="numpy")
def clip_halfplane(xs, ys, k, ax, ay, b, out_x, out_y):
    """Clip the convex polygon (xs[:k], ys[:k]) by a·p ≤ b into out_x/out_y.

    Returns the new vertex count (0: nothing left), or -1 when the half-plane contains
    the whole polygon (then out_x/out_y hold a copy and the caller may keep its own).
    Sutherland–Hodgman for one plane; a convex polygon gains at most one vertex.
    """
    m = 0
    cut = False
    s_i = ax * xs[0] + ay * ys[0] - b
    for i in range(k):
        j = i + 1
        if j == k:
            j = 0
        s_j = ax * xs[j] + ay * ys[j] - b
        if s_i <= 0.0:
            m = _emit(out_x, out_y, m, xs[i], ys[i])
        else:
            cut = True
        if (s_i < 0.0 < s_j) or (s_j < 0.0 < s_i):
            t = s_i / (s_i - s_j)
            m = _emit(out_x, out_y, m, xs[i] + t * (xs[j] - xs[i]), ys[i] + t * (ys[j] - ys[i]))
        s_i = s_j
    if not cut:
        return -1
    return m


@njit(cache=True, error_model="numpy")
def _emit(out_x, out_y, m, x, y):
    if m > 0 and abs(out_x[m - 1] - x) <= MERGE_TOL and abs(out_y[m - 1] - y) <= MERGE_TOL:
        return m
    out_x[m] = x
    out_y[m] = y
    return m + 1


@njit(cache=True, error_model="numpy")
def area_centroid(xs, ys, k):
    """Area and centroid of a convex CCW polygon, robust for slivers.

    The triangle fan is taken about vertex 0 and the sums are made relative to it,
    so no digits are lost to cancellation; negative fan weights (round-off on a
    convex polygon) are dropped, which keeps the centroid a convex combination of
    points of the polygon. Returns (area, cx, cy, ok); ok is False when the area is
    zero (k < 3 or collinear), and then (cx, cy) is the vertex mean (k ≥ 1).
    """
    if k == 0:
        return 0.0, math.nan, math.nan, False
    x0 = xs[0]
    y0 = ys[0]
    w_sum = 0.0
    cx = 0.0
    cy = 0.0
    for i in range(1, k - 1):
        ux = xs[i] - x0
        uy = ys[i] - y0
        vx = xs[i + 1] - x0
        vy = ys[i + 1] - y0
        w = ux * vy - uy * vx
        if w > 0.0:
            w_sum += w
            cx += w * (ux + vx)
            cy += w * (uy + vy)
    if w_sum > 0.0:
        return 0.5 * w_sum, x0 + cx / (3.0 * w_sum), y0 + cy / (3.0 * w_sum), True
    mx = 0.0
    my = 0.0
    for i in range(k):
        mx += xs[i]
        my += ys[i]
    return 0.0, mx / k, my / k, False


@njit(cache=True, error_model="numpy")
def closest_point_polygon(vx, vy, start, stop, px, py):
    """Closest point of the convex CCW polygon vx/vy[start:stop] to (px, py).

    Returns (qx, qy, signed_distance): distance ≥ 0 outside, the negative distance
    to the boundary inside (and then q is the nearest boundary point).
    """
    best = math.inf
    qx = px
    qy = py
    inside = True
    k = stop - start
    for e in range(k):
        i = start + e
        j = start + (e + 1) % k
        ex = vx[j] - vx[i]
        ey = vy[j] - vy[i]
        wx = px - vx[i]
        wy = py - vy[i]
        if ex * wy - ey * wx < 0.0:
            inside = False
        ee = ex * ex + ey * ey
        t = 0.0
        if ee > 0.0:
            t = (wx * ex + wy * ey) / ee
            if t < 0.0:
                t = 0.0
            elif t > 1.0:
                t = 1.0
        cx = vx[i] + t * ex
        cy = vy[i] + t * ey
        d2 = (px - cx) * (px - cx) + (py - cy) * (py - cy)
        if d2 < best:
            best = d2
            qx = cx
            qy = cy
    d = math.sqrt(best)
    if inside and k >= 3:
        return qx, qy, -d
    return qx, qy, d


@njit(cache=True, error_model="numpy")
def convex_hull(px, py):
    """Indices of the convex hull of the points, CCW, collinear points dropped (Andrew)."""
    n = px.shape[0]
    order = np.argsort(px + 0.0 * py, kind="mergesort")
    # Stable tie-break on y for equal x.
    for a in range(1, n):
        b = a
        while b > 0 and px[order[b - 1]] == px[order[b]] and py[order[b - 1]] > py[order[b]]:
            tmp = order[b - 1]
            order[b - 1] = order[b]
            order[b] = tmp
            b -= 1
    hull = np.empty(2 * n + 1, dtype=np.int64)
    h = 0
    for idx in range(n):
        i = order[idx]
        while h >= 2 and _cross(px, py, hull[h - 2], hull[h - 1], i) <= 0.0:
            h -= 1
        hull[h] = i
        h += 1
    lower = h + 1
    for idx in range(n - 2, -1, -1):
        i = order[idx]
        while h >= lower and _cross(px, py, hull[h - 2], hull[h - 1], i) <= 0.0:
            h -= 1
        hull[h] = i
        h += 1
    if n > 1:
        h -= 1
    return hull[:h].copy()


@njit(cache=True, error_model="numpy")
def _cross(px, py, o, a, b):
    return (px[a] - px[o]) * (py[b] - py[o]) - (py[a] - py[o]) * (px[b] - px[o])


@njit(cache=True, error_model="numpy")
def encirclement_distance(points, ex, ey):
    """Signed distance d_e (Eq. 1) from the evader to the pursuers' hull boundary.

    Coordinates are translated to the evader first. Negative strictly inside, positive
    outside; with fewer than three non-collinear pursuers the hull has no interior and
    d_e is the (non-negative) distance to it.
    """
    n = points.shape[0]
    lx = points[:, 0] - ex
    ly = points[:, 1] - ey
    hull = convex_hull(lx, ly)
    h = hull.shape[0]
    hx = np.empty(h)
    hy = np.empty(h)
    for i in range(h):
        hx[i] = lx[hull[i]]
        hy[i] = ly[hull[i]]
    if n == 0:
        return math.inf
    _, _, d = closest_point_polygon(hx, hy, 0, h, 0.0, 0.0)
    return d
