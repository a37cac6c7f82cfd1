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
φ(q) = exp(−‖q − p_e‖² / (2σ²))                 ``_density_moments``
C_i = ∫_V q φ dq / ∫_V φ dq                     :func:`gaussian_centroid`
==============================================  ==========================================

The integrals are computed by quadrature, not sampled: the cell is fanned into
triangles, each is split in four until the exponent of φ changes by at most 12 across a
piece (nearest pieces first; a piece whose whole weight is below 1e-15 of the mass found
so far is taken as it is — the rule's weights are positive, so its error is below that
weight), and each piece is integrated with a Stroud conical-product Gauss rule
(Gauss–Jacobi × Gauss–Legendre, 8 × 8 points) that integrates polynomials of total
degree ≤ 15 exactly. The centroid is then good to about 1e-8 m on a 10 m cell. φ is
scaled by its largest value on the cell (at the cell's nearest point to p_e), so a cell
far from the evader keeps its digits instead of underflowing. As σ → ∞ the goal tends to
the plain area centroid.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..cells import _site_polygon, box_holding, clip_workspace, store_polygon
from ..core import Observation, Plan
from ..errors import InputError
from ..geometry._kernels import area_centroid, closest_point_polygon
from ..world.scene import Scene
from .base import Strategy, register

__all__ = ["OAVC", "RULE_DEGREE", "gaussian_centroid", "oavc_kernel", "triangle_rule"]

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
def _rule() -> np.ndarray:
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
        near = _triangle_distance(x1, y1, x2, y2, x3, y3, ex, ey)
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
def _segment_distance(ax, ay, bx, by, px, py):
    """Distance from p to the segment ab."""
    ux = bx - ax
    uy = by - ay
    uu = ux * ux + uy * uy
    t = 0.0 if uu <= 0.0 else min(max(((px - ax) * ux + (py - ay) * uy) / uu, 0.0), 1.0)
    return math.hypot(ax + t * ux - px, ay + t * uy - py)


@njit(cache=True, error_model="numpy")
def _triangle_distance(x1, y1, x2, y2, x3, y3, px, py):
    """Distance from p to the triangle (0 inside)."""
    c1 = (x2 - x1) * (py - y1) - (y2 - y1) * (px - x1)
    c2 = (x3 - x2) * (py - y2) - (y3 - y2) * (px - x2)
    c3 = (x1 - x3) * (py - y3) - (y1 - y3) * (px - x3)
    if (c1 >= 0.0 and c2 >= 0.0 and c3 >= 0.0) or (c1 <= 0.0 and c2 <= 0.0 and c3 <= 0.0):
        return 0.0
    return min(
        _segment_distance(x1, y1, x2, y2, px, py),
        _segment_distance(x2, y2, x3, y3, px, py),
        _segment_distance(x3, y3, x1, y1, px, py),
    )


@njit(cache=True, error_model="numpy")
def gaussian_centroid(xs, ys, k, ex, ey, sigma, rule):
    """φ-weighted centroid of the convex CCW polygon (xs[:k], ys[:k]).

    φ(q) = exp(−‖q − (ex, ey)‖²/(2σ²)), σ [m] > 0. Returns (cx, cy, ok); when the
    weighted mass is zero (k < 3, zero area) the plain area centroid (or vertex mean) is
    returned with ok False. Work in a frame near the polygon for full precision.
    """
    if k < 3:
        _, cx, cy, _ = area_centroid(xs, ys, k)
        return cx, cy, False
    _, _, d = closest_point_polygon(xs, ys, 0, k, ex, ey)
    d0 = max(d, 0.0)
    shift = d0 * d0 * 0.5 / (sigma * sigma)  # φ / φ(nearest point): at most 1 on the cell
    stack = np.empty((3 * _MAX_DEPTH + 4, 7))
    m0 = 0.0
    mx = 0.0
    my = 0.0
    # Fan triangles nearest p_e first: the mass found early lets the far ones be cheap.
    near = np.empty(k - 2)
    for t in range(1, k - 1):
        near[t - 1] = _segment_distance(xs[t], ys[t], xs[t + 1], ys[t + 1], ex, ey)
    for t in np.argsort(near) + 1:
        a, b, c = _triangle_moments(xs[0], ys[0], xs[t], ys[t], xs[t + 1], ys[t + 1], ex, ey, sigma, shift, rule, stack, m0)
        m0 += a
        mx += b
        my += c
    if not m0 > 0.0:
        _, cx, cy, _ = area_centroid(xs, ys, k)
        return cx, cy, False
    return mx / m0, my / m0, True


@njit(cache=True, error_model="numpy")
def oavc_kernel(pursuers, radii, evader, world, sigma, floats, ints, K, rule):
    """Every pursuer's OAVC cell and its φ-weighted centroid.

    pursuers : (n, 2) [m]; radii : (n,) [m]; evader : (2,) [m]; world : (4,) bounding
    box [m]; sigma : σ [m]; floats, ints : ``ObstacleSet.packed``; K : vertex capacity;
    rule : :func:`triangle_rule`. Returns polygons (n, 2, K) absolute, counts (n,),
    goals (n, 2) (p_i for an empty cell, which a collision-free state never gives).
    """
    n = pursuers.shape[0]
    polygons = np.zeros((n, 2, K))
    counts = np.zeros(n, dtype=np.int64)
    goals = np.empty((n, 2))
    seen, cand, W, xs, ys = clip_workspace(K, ints)
    bb = np.empty(4)
    for i in range(n):
        sx = pursuers[i, 0]
        sy = pursuers[i, 1]
        box_holding(bb, world, sx, sy)
        k = _site_polygon(sx, sy, radii[i], pursuers, radii, i, bb, radii[i], floats, ints, seen, cand, W, xs, ys)
        counts[i] = k
        store_polygon(polygons[i], 0, xs, ys, k, sx, sy)
        if k == 0:
            goals[i, 0] = sx
            goals[i, 1] = sy
            continue
        gx, gy, _ = gaussian_centroid(xs, ys, k, evader[0] - sx, evader[1] - sy, sigma, rule)
        goals[i, 0] = sx + gx
        goals[i, 1] = sy + gy
    return polygons, counts, goals


@register
class OAVC(Strategy):
    """To the evader-density-weighted centroid of the obstacle-aware buffered Voronoi cell."""

    name = "oavc"
    side = "pursuer"
    summary = "OAVC (Pierson & Rus 2017): to the Gaussian-weighted centroid of the obstacle-aware BVC (baseline)"

    @dataclass(frozen=True)
    class Params:
        """sigma: σ of the evader's information density φ [m]."""

        sigma: float = 2.0

        def __post_init__(self):
            if not self.sigma > 0:
                raise InputError(f"sigma: must be positive, got {self.sigma}")

    def reset(self, scene: Scene, rng: np.random.Generator) -> None:
        super().reset(scene, rng)
        sc = scene.scenario
        self._radii = np.ascontiguousarray(sc.pursuers.radii, dtype=np.float64)
        self._world = sc.world.as_array()
        self._packed = scene.packed
        self._K = scene.max_vertices

    def plan(self, obs: Observation) -> Plan:
        polygons, counts, goals = oavc_kernel(
            obs.pursuers, self._radii, obs.evader, self._world, float(self.params.sigma), *self._packed, self._K, _rule()
        )
        return Plan(goals, polygons, counts)
