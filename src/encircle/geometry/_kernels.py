"""Compiled geometry kernels (numba).

Every kernel works on plain float64 arrays and is pure. Polygons are convex and
counter-clockwise with an explicit vertex count k: either separate x and y buffers, or
rows (r, r + 1) of a (R, K) work array, the form :func:`clip_halfplane` reads and
writes, so clipping never allocates. Callers translate coordinates so that the point of
interest is at the origin before clipping (ALGORITHM.md §2 "Numerics"): cell sizes,
not absolute positions such as 1e4 m, then set the round-off.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: Two clipped vertices closer than this [m] (in the local frame) are merged.
MERGE_TOL = 1e-13

#: Integer arguments of kernel-to-kernel calls (row 0, start 0, ...). numba compiles a
#: separate copy of the callee for each pattern of literal integer arguments
#: (``f(W, 0, 4)`` and ``f(W, cur, k)`` are two compilations, a third of a second each
#: on a cold cache); an ``np.int64`` global is typed plain int64, so one copy serves all.
ZERO = np.int64(0)
ONE = np.int64(1)
TWO = np.int64(2)


@njit(cache=True, error_model="numpy")
def _emit(dst, d, m, x, y):
    if m > 0 and abs(dst[d, m - 1] - x) <= MERGE_TOL and abs(dst[d + 1, m - 1] - y) <= MERGE_TOL:
        return m
    dst[d, m] = x
    dst[d + 1, m] = y
    return m + 1


@njit(cache=True, error_model="numpy")
def clip_halfplane(src, s, k, ax, ay, b, dst, d):
    """Clip a convex CCW polygon by the half-plane a·p ≤ b (Sutherland–Hodgman, one plane).

    Parameters
    ----------
    src : (R, K) float64, the polygon's x in row ``s`` and y in row ``s + 1`` [m], k vertices.
    ax, ay, b : the half-plane's normal (any length) and offset [m × |a|].
    dst : (R', K') float64, receives the clipped polygon in rows ``d`` and ``d + 1``;
        K' ≥ k + 1 (a convex polygon gains at most one vertex). ``dst`` may be ``src``
        with other rows (two ping-pong buffers in one work array: no copies, no views).

    Returns the new vertex count (0: nothing left), or -1 when the half-plane holds the
    whole polygon: then the caller keeps ``src`` and the rows of ``dst`` are scratch.
    Consecutive output vertices within :data:`MERGE_TOL` are merged.
    """
    m = ZERO
    cut = False
    s_i = ax * src[s, 0] + ay * src[s + 1, 0] - b
    for i in range(k):
        j = i + 1
        if j == k:
            j = 0
        s_j = ax * src[s, j] + ay * src[s + 1, j] - b
        if s_i <= 0.0:
            m = _emit(dst, d, m, src[s, i], src[s + 1, i])
        else:
            cut = True
        if (s_i < 0.0 < s_j) or (s_j < 0.0 < s_i):
            t = s_i / (s_i - s_j)
            x = src[s, i] + t * (src[s, j] - src[s, i])
            y = src[s + 1, i] + t * (src[s + 1, j] - src[s + 1, i])
            m = _emit(dst, d, m, x, y)
        s_i = s_j
    if not cut:
        return -1
    return m


@njit(cache=True, error_model="numpy")
def farthest_vertex_distance(polygon, r, k):
    """Distance [m] from the origin to the farthest of the k vertices in rows r (x) and
    r + 1 (y) of ``polygon`` (R, K); 0 for k = 0. A line farther than this from the
    origin cannot cut the polygon."""
    r2 = 0.0
    for t in range(k):
        r2 = max(r2, polygon[r, t] * polygon[r, t] + polygon[r + 1, t] * polygon[r + 1, t])
    return math.sqrt(r2)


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
def closest_point_segment(px, py, ax, ay, bx, by):
    """Closest point of the segment ab to p, and the squared distance.

    All arguments are coordinates [m]. Returns (qx, qy, ‖q − p‖²) [m, m, m²]; a
    zero-length segment is the point a.
    """
    ex = bx - ax
    ey = by - ay
    ee = ex * ex + ey * ey
    t = 0.0
    if ee > 0.0:
        t = ((px - ax) * ex + (py - ay) * ey) / ee
        t = min(max(t, 0.0), 1.0)
    cx = ax + t * ex
    cy = ay + t * ey
    return cx, cy, (px - cx) ** 2 + (py - cy) ** 2


@njit(cache=True, error_model="numpy")
def point_segment_distance(px, py, ax, ay, bx, by):
    """Distance [m] from p to the segment ab (coordinates [m])."""
    qx, qy, _ = closest_point_segment(px, py, ax, ay, bx, by)
    return math.hypot(qx - px, qy - py)


@njit(cache=True, error_model="numpy")
def point_triangle_distance(px, py, x1, y1, x2, y2, x3, y3):
    """Distance [m] from p to the triangle (x1, y1), (x2, y2), (x3, y3) of either
    orientation; 0 inside or on it. Coordinates [m]."""
    c1 = (x2 - x1) * (py - y1) - (y2 - y1) * (px - x1)
    c2 = (x3 - x2) * (py - y2) - (y3 - y2) * (px - x2)
    c3 = (x1 - x3) * (py - y3) - (y1 - y3) * (px - x3)
    if (c1 >= 0.0 and c2 >= 0.0 and c3 >= 0.0) or (c1 <= 0.0 and c2 <= 0.0 and c3 <= 0.0):
        return 0.0
    return min(
        point_segment_distance(px, py, x1, y1, x2, y2),
        point_segment_distance(px, py, x2, y2, x3, y3),
        point_segment_distance(px, py, x3, y3, x1, y1),
    )


@njit(cache=True, error_model="numpy")
def closest_pair(ax, ay, na, bx, by, nb):
    """Closest points of two disjoint convex polygons, and their distance.

    Parameters
    ----------
    ax, ay : (≥ na,) float64, vertices of A in order (CCW or CW) [m]; na ≥ 1
        (1: a point, 2: a segment).
    bx, by : (≥ nb,) float64, the same for B; nb ≥ 1.

    Returns (ca_x, ca_y, cb_x, cb_y, distance) [m]: c_a ∈ A and c_b ∈ B with
    ‖c_a − c_b‖ = dist(A, B). For disjoint convex sets the minimum is reached between a
    vertex of one and an edge of the other, so O(na · nb). Overlapping sets do not give 0.
    """
    best = math.inf
    r0 = ax[0]
    r1 = ay[0]
    r2 = bx[0]
    r3 = by[0]
    for i in range(na):
        for e in range(nb):
            f = e + 1 if e + 1 < nb else 0
            cx, cy, d2 = closest_point_segment(ax[i], ay[i], bx[e], by[e], bx[f], by[f])
            if d2 < best:
                best = d2
                r0, r1, r2, r3 = ax[i], ay[i], cx, cy
    for i in range(nb):
        for e in range(na):
            f = e + 1 if e + 1 < na else 0
            cx, cy, d2 = closest_point_segment(bx[i], by[i], ax[e], ay[e], ax[f], ay[f])
            if d2 < best:
                best = d2
                r0, r1, r2, r3 = cx, cy, bx[i], by[i]
    return r0, r1, r2, r3, math.sqrt(best)


#: Points this far [m] outside an edge (per metre of edge length) still count as inside
#: :func:`point_in_polygon` (round-off).
INSIDE_TOLERANCE = 1e-12


@njit(cache=True, error_model="numpy")
def point_in_polygon(polygon, k, x, y, origin):
    """Whether the point (x, y) [m] is in the convex CCW polygon, boundary included.

    polygon : (2, K) float64, x in row 0 and y in row 1 [m], k vertices (k < 3: False).
    origin : (2,) float64 [m], the frame the test is computed in (a point of or near the
    polygon, for full precision far from the origin). A point up to
    :data:`INSIDE_TOLERANCE` times an edge's length outside it counts as inside;
    zero-length edges are ignored.
    """
    if k < 3:
        return False
    ox = origin[0]
    oy = origin[1]
    qx = x - ox
    qy = y - oy
    for i in range(k):
        j = i + 1 if i + 1 < k else 0
        xi = polygon[0, i] - ox
        yi = polygon[1, i] - oy
        ex = (polygon[0, j] - ox) - xi
        ey = (polygon[1, j] - oy) - yi
        length = math.hypot(ex, ey)
        if length > 0.0 and not (ex * (qy - yi) - ey * (qx - xi) >= -INSIDE_TOLERANCE * length):
            return False
    return True


@njit(cache=True, error_model="numpy")
def convex_hull(px, py):
    """Indices of the convex hull of the points, CCW, collinear points dropped (Andrew)."""
    n = px.shape[0]
    # Insertion sort by (x, y), stable: the order a stable argsort on x followed by a
    # stable sort on y within equal x gives, without compiling numba's mergesort (the
    # point sets are robots or tail samples, tens of points).
    order = np.arange(n)
    for a in range(1, n):
        b = a
        while b > 0 and _before(px, py, order[b], order[b - 1]):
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
def _before(px, py, i, j):
    """Point i sorts strictly before point j: smaller x, or equal x and smaller y."""
    return px[i] < px[j] or (px[i] == px[j] and py[i] < py[j])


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
    _, _, d = closest_point_polygon(hx, hy, ZERO, h, 0.0, 0.0)
    return d
