"""Gaussian-weighted centroids of convex polygons by exact-rule quadrature on triangles.

φ(q) = exp(−‖q − e‖²/(2σ²)) is integrated, not sampled: the polygon is fanned into
triangles, each is split in four until the exponent of φ changes by at most 12 across a
piece (nearest pieces first; a piece whose whole weight is below 1e-15 of the mass found
so far is taken as it is — the rule's weights are positive, so its error is below that
weight), and each piece is integrated with a Stroud conical-product Gauss rule
(Gauss–Jacobi × Gauss–Legendre, 8 × 8 points, :func:`triangle_rule`) that integrates
polynomials of total degree ≤ 15 exactly. The centroid is then good to about 1e-8 m on a
10 m polygon. φ is scaled by its largest value on the polygon (at its nearest point to
e), so a polygon far from e keeps its digits instead of underflowing. As σ → ∞ the
result tends to the plain area centroid.

Used by the OAVC baseline (Pierson & Rus 2017; ALGORITHM.md §6) for
C_i = ∫_V q φ dq / ∫_V φ dq.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

from ._kernels import ZERO, area_centroid, closest_point_polygon, point_segment_distance, point_triangle_distance

__all__ = ["RULE_DEGREE", "default_rule", "gaussian_centroid", "triangle_rule"]

#: Points per direction of the conical-product rule; exact to degree 2·N − 1.
_RULE_POINTS = 8
RULE_DEGREE = 2 * _RULE_POINTS - 1
#: A triangle is integrated whole once ``h · g / σ² ≤ _SPAN`` (h its longest edge, g its
#: farthest vertex from p_e, which bounds ‖q − p_e‖ on it): the exponent of φ then changes
#: by at most _SPAN across it; with the degree-15 rule the centroid is good to ~1e-8 m
#: on cells of 10 m (6 gives ~1e-11 m at three times the cost).
_SPAN = 12.0
#: Triangles where the scaled φ is provably below e^−80 everywhere are dropped.
_NEGLIGIBLE = 80.0
#: A triangle whose whole weight (bound on φ × area) is below this fraction of the mass
#: found so far is integrated without subdividing: the rule's weights are positive, so
#: its error cannot exceed that weight.
_SMALL_PART = 1e-15
_MAX_DEPTH = 24


def triangle_rule(points: int = _RULE_POINTS) -> np.ndarray:
    """(points², 3) rows (λ_1, λ_2, w) of a Gauss rule on the reference triangle
    {λ_1, λ_2 ≥ 0, λ_1 + λ_2 ≤ 1}, weights summing to its area 1/2; exact for
    polynomials of total degree ≤ 2·points − 1 (Stroud's conical product)."""
    from scipy.special import roots_jacobi, roots_legendre  # imported here: keeps `import encircle` light

    xj, wj = roots_jacobi(points, 1.0, 0.0)  # weight (1 − x) on [−1, 1]
    xl, wl = roots_legendre(points)
    s = 0.5 * (1.0 + xj)
    t = 0.5 * (1.0 + xl)
    S, T = np.meshgrid(s, t, indexing="ij")
    W = np.outer(0.25 * wj, 0.5 * wl)
    return np.column_stack([S.ravel(), ((1.0 - S) * T).ravel(), W.ravel()])


@functools.cache
def default_rule() -> np.ndarray:
    """The (64, 3) rule of :func:`triangle_rule` at the default 8 points, computed once
    (shared: do not modify it)."""
    return np.ascontiguousarray(triangle_rule())


@njit(cache=True, error_model="numpy")
def _density_moments(ax, ay, bx, by, cx, cy, ex, ey, inv2s2, shift, rule):
    """∫ φ̃, ∫ x φ̃, ∫ y φ̃ over triangle abc with φ̃ = exp(shift − ‖q − e‖²/(2σ²))."""
    ux = bx - ax
    uy = by - ay
    vx = cx - ax
    vy = cy - ay
    jac = abs(ux * vy - uy * vx)
    m0 = 0.0
    mx = 0.0
    my = 0.0
    for r in range(rule.shape[0]):
        qx = ax + rule[r, 0] * ux + rule[r, 1] * vx
        qy = ay + rule[r, 0] * uy + rule[r, 1] * vy
        dx = qx - ex
        dy = qy - ey
        f = rule[r, 2] * math.exp(shift - (dx * dx + dy * dy) * inv2s2)
        m0 += f
        mx += f * qx
        my += f * qy
    return jac * m0, jac * mx, jac * my


@njit(cache=True, error_model="numpy")
def _triangle_moments(ax, ay, bx, by, cx, cy, ex, ey, sigma, shift, rule, stack, prior):
    """Moments over one triangle, subdividing (4-way, depth-first, nearest piece first)
    where φ varies fast; ``prior`` is the mass already found on the cell."""
    inv2s2 = 0.5 / (sigma * sigma)
    m0 = 0.0
    mx = 0.0
    my = 0.0
    top = 0
    stack[0, 0] = ax
    stack[0, 1] = ay
    stack[0, 2] = bx
    stack[0, 3] = by
    stack[0, 4] = cx
    stack[0, 5] = cy
    stack[0, 6] = 0.0
    top = 1
    while top > 0:
        top -= 1
        x1 = stack[top, 0]
        y1 = stack[top, 1]
        x2 = stack[top, 2]
        y2 = stack[top, 3]
        x3 = stack[top, 4]
        y3 = stack[top, 5]
        depth = stack[top, 6]
        h = max(math.hypot(x2 - x1, y2 - y1), math.hypot(x3 - x2, y3 - y2), math.hypot(x1 - x3, y1 - y3))
        d1 = math.hypot(x1 - ex, y1 - ey)
        d2 = math.hypot(x2 - ex, y2 - ey)
        d3 = math.hypot(x3 - ex, y3 - ey)
        near = point_triangle_distance(ex, ey, x1, y1, x2, y2, x3, y3)
        bound = shift - near * near * inv2s2
        if bound < -_NEGLIGIBLE:
            continue
        far = max(d1, d2, d3)
        area = 0.5 * abs((x2 - x1) * (y3 - y1) - (y2 - y1) * (x3 - x1))
        small = math.exp(bound) * area <= _SMALL_PART * (prior + m0)
        if small or h * far <= _SPAN * sigma * sigma or depth >= _MAX_DEPTH:
            a, b, c = _density_moments(x1, y1, x2, y2, x3, y3, ex, ey, inv2s2, shift, rule)
            m0 += a
            mx += b
            my += c
            continue
        m12x = 0.5 * (x1 + x2)
        m12y = 0.5 * (y1 + y2)
        m23x = 0.5 * (x2 + x3)
        m23y = 0.5 * (y2 + y3)
        m31x = 0.5 * (x3 + x1)
        m31y = 0.5 * (y3 + y1)
        # The corner pieces go on the stack farthest first, so the nearest is taken next.
        top = _push(stack, top, m12x, m12y, m23x, m23y, m31x, m31y, depth + 1)
        first = top
        top = _push(stack, top, x1, y1, m12x, m12y, m31x, m31y, depth + 1)
        top = _push(stack, top, m12x, m12y, x2, y2, m23x, m23y, depth + 1)
        top = _push(stack, top, m31x, m31y, m23x, m23y, x3, y3, depth + 1)
        _order_corners(stack, first, d1, d2, d3)
    return m0, mx, my


@njit(cache=True, error_model="numpy")
def _order_corners(stack, first, d1, d2, d3):
    """Sort the three corner pieces at stack[first:first + 3] by decreasing distance of
    their corner vertex to p_e (insertion sort on three rows)."""
    key = np.array([d1, d2, d3])
    for i in range(1, 3):
        j = i
        while j > 0 and key[j - 1] < key[j]:
            key[j - 1], key[j] = key[j], key[j - 1]
            for c in range(7):
                tmp = stack[first + j - 1, c]
                stack[first + j - 1, c] = stack[first + j, c]
                stack[first + j, c] = tmp
            j -= 1


@njit(cache=True, error_model="numpy")
def _push(stack, top, x1, y1, x2, y2, x3, y3, depth):
    stack[top, 0] = x1
    stack[top, 1] = y1
    stack[top, 2] = x2
    stack[top, 3] = y2
    stack[top, 4] = x3
    stack[top, 5] = y3
    stack[top, 6] = depth
    return top + 1


@njit(cache=True, error_model="numpy")
def gaussian_centroid(xs, ys, k, ex, ey, sigma, rule):
    """φ-weighted centroid C = ∫ q φ dq / ∫ φ dq of a convex CCW polygon.

    Parameters
    ----------
    xs, ys : (≥ k,) float64, the polygon's vertices [m], k of them; work in a frame near
        the polygon (e.g. relative to a vertex or a robot) for full precision.
    ex, ey : the density's centre e [m]; φ(q) = exp(−‖q − e‖²/(2σ²)).
    sigma : σ [m] > 0.
    rule : (R, 3) float64 rows (λ_1, λ_2, w) of a triangle rule, :func:`default_rule`.

    Returns (cx, cy, ok) [m, m, -]; when the weighted mass is zero (k < 3, zero area)
    the plain area centroid (the vertex mean, or NaN for k = 0) with ok False.
    """
    if k < 3:
        _, cx, cy, _ = area_centroid(xs, ys, k)
        return cx, cy, False
    _, _, d = closest_point_polygon(xs, ys, ZERO, k, ex, ey)
    d0 = max(d, 0.0)
    shift = d0 * d0 * 0.5 / (sigma * sigma)  # φ / φ(nearest point): at most 1 on the cell
    stack = np.empty((3 * _MAX_DEPTH + 4, 7))
    m0 = 0.0
    mx = 0.0
    my = 0.0
    # Fan triangles nearest p_e first: the mass found early lets the far ones be cheap.
    near = np.empty(k - 2)
    for t in range(1, k - 1):
        near[t - 1] = point_segment_distance(ex, ey, xs[t], ys[t], xs[t + 1], ys[t + 1])
    for t in np.argsort(near) + 1:
        a, b, c = _triangle_moments(
            xs[0], ys[0], xs[t], ys[t], xs[t + 1], ys[t + 1], ex, ey, sigma, shift, rule, stack, m0
        )
        m0 += a
        mx += b
        my += c
    if not m0 > 0.0:
        _, cx, cy, _ = area_centroid(xs, ys, k)
        return cx, cy, False
    return mx / m0, my / m0, True
