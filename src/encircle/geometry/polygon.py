"""Convex polygons as (k, 2) arrays: validation, clipping, area, centroid, distances.

Thin, documented numpy front-ends to the compiled kernels in ``_kernels``; the
simulator calls the kernels directly, users and tests call these.
"""

from __future__ import annotations

import math

import numpy as np

from . import _kernels as K

__all__ = [
    "area_centroid",
    "as_convex_polygon",
    "clip_halfplane",
    "closest_point",
    "convex_hull",
    "encirclement_distance",
    "in_hull",
    "signed_distance",
]


def _xy(poly) -> tuple[np.ndarray, np.ndarray]:
    p = np.asarray(poly, dtype=np.float64).reshape(-1, 2)
    return np.ascontiguousarray(p[:, 0]), np.ascontiguousarray(p[:, 1])


def as_convex_polygon(vertices, name: str = "polygon", tol: float = 1e-12) -> np.ndarray:
    """Validate a convex polygon and return it counter-clockwise, as (k, 2) float64.

    Repeated consecutive vertices (and a repeated closing vertex) are dropped and
    clockwise input is reversed. Raises ValueError naming ``name`` for fewer than three
    distinct vertices, zero area, a non-convex or a self-intersecting polygon.
    Collinear middle vertices are kept (they do no harm).
    """
    p = np.asarray(vertices, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2:
        raise ValueError(f"{name}: expected a list of [x, y] vertices, got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        raise ValueError(f"{name}: vertices must be finite numbers")
    if len(p) < 3:
        raise ValueError(f"{name}: needs at least 3 distinct vertices, got {len(p)}")
    keep = [0] + [i for i in range(1, len(p)) if not np.array_equal(p[i], p[i - 1])]
    p = p[keep]
    if len(p) > 1 and np.array_equal(p[0], p[-1]):
        p = p[:-1]
    if len(np.unique(p, axis=0)) < 3:
        raise ValueError(f"{name}: needs at least 3 distinct vertices, got {len(np.unique(p, axis=0))}")
    if len(np.unique(p, axis=0)) != len(p):
        raise ValueError(f"{name}: self-intersecting (a vertex repeats)")
    if _edges_cross(p):
        raise ValueError(f"{name}: self-intersecting (two edges cross)")
    scale = float(np.abs(p - p.mean(axis=0)).max())
    q = p - p[0]
    area2 = float(np.sum(q[:-1, 0] * q[1:, 1] - q[1:, 0] * q[:-1, 1]))
    if abs(area2) <= tol * scale * scale:
        raise ValueError(f"{name}: degenerate (zero area)")
    if area2 < 0:
        p = p[::-1].copy()
    e = np.roll(p, -1, axis=0) - p
    turn = e[:, 0] * np.roll(e[:, 1], -1) - e[:, 1] * np.roll(e[:, 0], -1)
    if np.any(turn < -tol * scale * scale):
        raise ValueError(f"{name}: not convex (split it into convex pieces)")
    # All left turns can still wind twice around (a pentagram): total turning must be 2π.
    ang = np.arctan2(e[:, 1], e[:, 0])
    winding = np.sum(np.mod(np.roll(ang, -1) - ang + math.pi, 2 * math.pi) - math.pi)
    if abs(winding - 2 * math.pi) > 1e-6:
        raise ValueError(f"{name}: self-intersecting")
    return np.ascontiguousarray(p)


def _edges_cross(p: np.ndarray) -> bool:
    """True when two non-adjacent edges of the closed polygon ``p`` properly cross."""
    k = len(p)

    def orient(a, b, c):
        return np.sign((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))

    for i in range(k):
        a, b = p[i], p[(i + 1) % k]
        for j in range(i + 2, k):
            if i == 0 and j == k - 1:
                continue
            c, d = p[j], p[(j + 1) % k]
            if orient(a, b, c) * orient(a, b, d) < 0 and orient(c, d, a) * orient(c, d, b) < 0:
                return True
    return False


def clip_halfplane(polygon, normal, offset: float) -> np.ndarray:
    """The part of a convex CCW polygon (k, 2) where ``normal · p ≤ offset``, as (k', 2).

    Examples
    --------
    >>> clip_halfplane([[0, 0], [2, 0], [2, 2], [0, 2]], [1.0, 0.0], 1.0).tolist()
    [[0.0, 0.0], [1.0, 0.0], [1.0, 2.0], [0.0, 2.0]]
    """
    p = np.asarray(polygon, dtype=np.float64).reshape(-1, 2)
    k = p.shape[0]
    src = np.ascontiguousarray(p.T)
    out = np.empty((2, k + 1))
    m = K.clip_halfplane(src, 0, k, float(normal[0]), float(normal[1]), float(offset), out, 0)
    if m < 0:
        return p.copy()
    return out[:, :m].T.copy()


def area_centroid(polygon) -> tuple[float, np.ndarray]:
    """Area [m²] and centroid (2,) of a convex CCW polygon (vertex mean if area is 0).

    >>> area_centroid([[0, 0], [2, 0], [2, 2], [0, 2]])
    (4.0, array([1., 1.]))
    """
    xs, ys = _xy(polygon)
    a, cx, cy, _ = K.area_centroid(xs, ys, xs.shape[0])
    return float(a), np.array([cx, cy])


def closest_point(polygon, point) -> np.ndarray:
    """The point (2,) of the convex polygon's boundary-or-interior nearest ``point``.

    Inside the polygon the point itself is returned.
    """
    xs, ys = _xy(polygon)
    qx, qy, d = K.closest_point_polygon(xs, ys, 0, xs.shape[0], float(point[0]), float(point[1]))
    return np.array(point, dtype=np.float64) if d < 0 else np.array([qx, qy])


def signed_distance(polygon, point) -> float:
    """Distance [m] from ``point`` to the convex polygon; minus the depth inside."""
    xs, ys = _xy(polygon)
    return float(K.closest_point_polygon(xs, ys, 0, xs.shape[0], float(point[0]), float(point[1]))[2])


def convex_hull(points) -> np.ndarray:
    """Indices (h,) of the convex hull vertices of (n, 2) points, CCW."""
    xs, ys = _xy(points)
    return K.convex_hull(xs, ys)


def encirclement_distance(pursuers, evader) -> float:
    """Signed distance d_e (Eq. 1) from the evader to the pursuers' hull boundary [m].

    Negative when the evader is strictly inside conv{p_i} (encircled), positive outside;
    with fewer than three non-collinear pursuers never negative.

    >>> encirclement_distance([[-1, -1], [1, -1], [0, 1]], [0, 0])
    -0.4472135954999579
    """
    p = np.ascontiguousarray(pursuers, dtype=np.float64).reshape(-1, 2)
    return float(K.encirclement_distance(p, float(evader[0]), float(evader[1])))


def in_hull(pursuers, evader) -> bool:
    """True when the evader is strictly inside the pursuers' convex hull (§4)."""
    return encirclement_distance(pursuers, evader) < 0.0
