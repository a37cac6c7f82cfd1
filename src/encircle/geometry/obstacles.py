"""Convex obstacles packed once per scene, with a uniform grid for culling.

An :class:`ObstacleSet` flattens the vertex arrays of m convex CCW polygons into one
(V, 2) array with offsets, stores a bounding circle per obstacle and buckets the
obstacles into a uniform grid. Queries ("every obstacle that could come within
distance R of p") then touch only nearby obstacles, so the cost of a cell grows
little with the obstacle count.

The compiled kernels take the whole set as one value, ``ObstacleSet.packed``: a single
int64 buffer whose parts :func:`unpack` returns by name (:class:`ObstacleArrays`). One
plain array is the cheapest argument a compiled function can take and caches like any
array; a named tuple or a structure reference costs about 0.6–0.8 µs more per call
(``benchmarks/step.py`` makes two such calls per simulated step).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import njit

from ._kernels import closest_point_polygon

__all__ = [
    "ObstacleArrays",
    "ObstacleSet",
    "grid_candidates",
    "nearest_obstacle_distance",
    "obstacle_count",
    "pack_into",
    "pack_obstacles",
    "unpack",
]

#: Leading entries of ``ObstacleSet.packed``: m, V, the bucket count and the item count.
_HEADER = 4


class ObstacleArrays(NamedTuple):
    """The parts of ``ObstacleSet.packed``, as :func:`unpack` returns them (views).

    vx, vy : (V,) float64 vertices [m]; centre_x, centre_y, radii : (m,) bounding circles
    [m]; grid_meta : (5,) ``x0, y0, cell, nx, ny``; offsets : (m + 1,) int64;
    grid_start : (nx · ny + 1,) int64 and grid_items : int64, the buckets (CSR).
    """

    vx: np.ndarray
    vy: np.ndarray
    centre_x: np.ndarray
    centre_y: np.ndarray
    radii: np.ndarray
    grid_meta: np.ndarray
    offsets: np.ndarray
    grid_start: np.ndarray
    grid_items: np.ndarray


@dataclass(frozen=True, eq=False)
class ObstacleSet:
    """m convex obstacles, packed for the compiled kernels.

    Attributes
    ----------
    vx, vy : (V,) float64, x and y of all vertices, each polygon CCW.
    offsets : (m + 1,) int64, polygon o is ``vertices[offsets[o]:offsets[o + 1]]``.
    centres, radii : (m, 2), (m,) bounding circle of each polygon [m].
    grid_meta : (5,) float64, ``x0, y0, cell, nx, ny`` of the bucket grid.
    grid_start : (nx * ny + 1,) int64 and grid_items : int64, bucket contents (CSR).
    packed : (L,) int64, the same data in one buffer, the single value the compiled
        kernels take (``obstacles`` in their signatures); :func:`unpack` names its parts.
    """

    vx: np.ndarray
    vy: np.ndarray
    offsets: np.ndarray
    centres: np.ndarray
    radii: np.ndarray
    grid_meta: np.ndarray
    grid_start: np.ndarray
    grid_items: np.ndarray
    packed: np.ndarray

    @property
    def vertices(self) -> np.ndarray:
        """(V, 2) all vertices."""
        return np.column_stack([self.vx, self.vy])

    @property
    def count(self) -> int:
        return int(self.offsets.shape[0] - 1)

    def polygon(self, o: int) -> np.ndarray:
        """Vertices (k, 2) of obstacle ``o``."""
        a, b = self.offsets[o], self.offsets[o + 1]
        return np.column_stack([self.vx[a:b], self.vy[a:b]])

    def polygons(self) -> list[np.ndarray]:
        return [self.polygon(o) for o in range(self.count)]


def pack_obstacles(polygons: Sequence[np.ndarray] | ObstacleSet) -> ObstacleSet:
    """Pack convex CCW polygons (each (k, 2), k ≥ 3) into an :class:`ObstacleSet`.

    The polygons are taken as given; validation (convexity, orientation) belongs to
    :func:`encircle.geometry.as_convex_polygon`. The buffer is :func:`pack_into`'s.
    """
    if isinstance(polygons, ObstacleSet):
        return polygons
    polys = [np.ascontiguousarray(p, dtype=np.float64).reshape(-1, 2) for p in polygons]
    m = len(polys)
    offsets = np.zeros(m + 1, dtype=np.int64)
    for o, p in enumerate(polys):
        offsets[o + 1] = offsets[o] + p.shape[0]
    vertices = np.concatenate(polys) if m else np.zeros((0, 2))
    vx = np.ascontiguousarray(vertices[:, 0])
    vy = np.ascontiguousarray(vertices[:, 1])
    packed = np.zeros(pack_into(vx, vy, offsets, np.zeros(0, dtype=np.int64)), dtype=np.int64)
    pack_into(vx, vy, offsets, packed)
    a = unpack(packed)
    centres = np.column_stack([a.centre_x, a.centre_y])
    return ObstacleSet(a.vx, a.vy, a.offsets, centres, a.radii, a.grid_meta, a.grid_start, a.grid_items, packed)


@njit(cache=True, error_model="numpy")
def _bucket(x, x0, cell, n):
    return min(max(math.floor((x - x0) / cell), 0), n - 1)


@njit(cache=True, error_model="numpy")
def pack_into(vx, vy, offsets, out):
    """``ObstacleSet.packed`` of the polygons ``vx, vy`` (V,) [m] with ``offsets`` (m + 1,)
    into ``out[:L]`` (int64); returns L. When ``out`` is shorter than L nothing is
    written (call again with room). Anything after ``out[L]`` is left alone, and
    :func:`unpack` ignores it, so a trial's obstacles can live in a fixed-size slot.

    Each obstacle's bounding circle is its box's centre and the farthest vertex (inflated
    by a hair so the circle test never culls an obstacle it touches); the obstacles are
    bucketed into a uniform grid of about one obstacle per bucket, never buckets smaller
    than a typical obstacle.
    """
    m = offsets.shape[0] - 1
    nv = vx.shape[0]
    cx = np.empty(m)
    cy = np.empty(m)
    radii = np.empty(m)
    for o in range(m):
        a, b = offsets[o], offsets[o + 1]
        lox, hix, loy, hiy = vx[a], vx[a], vy[a], vy[a]
        for v in range(a + 1, b):
            lox, hix = min(lox, vx[v]), max(hix, vx[v])
            loy, hiy = min(loy, vy[v]), max(hiy, vy[v])
        cx[o] = 0.5 * (lox + hix)
        cy[o] = 0.5 * (loy + hiy)
        far = 0.0
        for v in range(a, b):
            dx = vx[v] - cx[o]
            dy = vy[v] - cy[o]
            far = max(far, math.sqrt(dx * dx + dy * dy))
        radii[o] = far * (1 + 1e-12) + 1e-12
    meta = np.array([0.0, 0.0, 1.0, 1.0, 1.0])
    nx = ny = 1
    lo0 = lo1 = cell = 0.0
    if m > 0:
        lo0, lo1, hi0, hi1 = np.inf, np.inf, -np.inf, -np.inf
        for o in range(m):
            lo0, lo1 = min(lo0, cx[o] - radii[o]), min(lo1, cy[o] - radii[o])
            hi0, hi1 = max(hi0, cx[o] + radii[o]), max(hi1, cy[o] + radii[o])
        e0, e1 = hi0 - lo0, hi1 - lo1
        ordered = np.sort(radii)
        h = m // 2
        median = ordered[h] if m % 2 == 1 else (ordered[h - 1] + ordered[h]) / 2.0
        cell = max(2.0 * median, math.sqrt(e0 * e1 / m), 1e-9)
        nx = min(max(1, math.ceil(e0 / cell)), 4096)
        ny = min(max(1, math.ceil(e1 / cell)), 4096)
        cell = max(cell, e0 / nx, e1 / ny)
        meta[0], meta[1], meta[2], meta[3], meta[4] = lo0, lo1, cell, nx, ny
    nb = nx * ny if m > 0 else 1
    start = np.zeros(nb + 1, dtype=np.int64)
    span = np.empty((m, 4), dtype=np.int64)
    for o in range(m):
        span[o, 0] = _bucket(cx[o] - radii[o], lo0, cell, nx)
        span[o, 1] = _bucket(cx[o] + radii[o], lo0, cell, nx)
        span[o, 2] = _bucket(cy[o] - radii[o], lo1, cell, ny)
        span[o, 3] = _bucket(cy[o] + radii[o], lo1, cell, ny)
        for j in range(span[o, 2], span[o, 3] + 1):
            for i in range(span[o, 0], span[o, 1] + 1):
                start[j * nx + i + 1] += 1
    for k in range(nb):
        start[k + 1] += start[k]
    ni = start[nb]
    length = _HEADER + (m + 1) + (nb + 1) + ni + 2 * nv + 3 * m + 5
    if out.shape[0] < length:
        return length
    out[0], out[1], out[2], out[3] = m, nv, nb, ni
    a = _HEADER
    out[a : a + m + 1] = offsets
    a += m + 1
    out[a : a + nb + 1] = start
    a += nb + 1
    fill = start[:nb].copy()
    for o in range(m):  # each bucket lists its obstacles in order
        for j in range(span[o, 2], span[o, 3] + 1):
            for i in range(span[o, 0], span[o, 1] + 1):
                out[a + fill[j * nx + i]] = o
                fill[j * nx + i] += 1
    a += ni
    floats = out[a:length].view(np.float64)
    floats[:nv] = vx
    floats[nv : 2 * nv] = vy
    floats[2 * nv : 2 * nv + m] = cx
    floats[2 * nv + m : 2 * nv + 2 * m] = cy
    floats[2 * nv + 2 * m : 2 * nv + 3 * m] = radii
    floats[2 * nv + 3 * m :] = meta
    return length


@njit(cache=True, error_model="numpy")
def obstacle_count(obstacles):
    """Number m of obstacles in ``ObstacleSet.packed``."""
    return obstacles[0]


@njit(cache=True, error_model="numpy")
def unpack(obstacles):
    """The parts of ``ObstacleSet.packed`` (L,) int64, as an :class:`ObstacleArrays` of views.

    Layout: m, V, B (buckets), I (items); offsets (m + 1); grid_start (B + 1); grid_items
    (I); then, bit for bit, the float64 vx, vy (V each), centre_x, centre_y, radii (m each)
    and grid_meta (5).
    """
    m = obstacles[0]
    nv = obstacles[1]
    nb = obstacles[2]
    ni = obstacles[3]
    a = _HEADER
    offsets = obstacles[a : a + m + 1]
    a += m + 1
    start = obstacles[a : a + nb + 1]
    a += nb + 1
    items = obstacles[a : a + ni]
    a += ni
    floats = obstacles[a:].view(np.float64)
    vx = floats[:nv]
    vy = floats[nv : 2 * nv]
    cx = floats[2 * nv : 2 * nv + m]
    cy = floats[2 * nv + m : 2 * nv + 2 * m]
    radii = floats[2 * nv + 2 * m : 2 * nv + 3 * m]
    meta = floats[2 * nv + 3 * m : 2 * nv + 3 * m + 5]
    return ObstacleArrays(vx, vy, cx, cy, radii, meta, offsets, start, items)


@njit(cache=True, error_model="numpy")
def grid_candidates(meta, start, items, px, py, reach, seen, out):
    """Write into ``out`` the obstacles whose buckets meet the square |q − p|∞ ≤ reach.

    ``seen`` is a (m,) bool scratch array, returned to all False. Returns the count.
    """
    x0 = meta[0]
    y0 = meta[1]
    cell = meta[2]
    nx = int(meta[3])
    ny = int(meta[4])
    i0 = _clamp_index(math.floor((px - reach - x0) / cell), nx)
    i1 = _clamp_index(math.floor((px + reach - x0) / cell), nx)
    j0 = _clamp_index(math.floor((py - reach - y0) / cell), ny)
    j1 = _clamp_index(math.floor((py + reach - y0) / cell), ny)
    c = 0
    # Squares entirely outside the grid on one side have nothing.
    if px + reach < x0 or py + reach < y0 or px - reach > x0 + nx * cell or py - reach > y0 + ny * cell:
        return 0
    for j in range(j0, j1 + 1):
        for i in range(i0, i1 + 1):
            b = j * nx + i
            for t in range(start[b], start[b + 1]):
                o = items[t]
                if not seen[o]:
                    seen[o] = True
                    out[c] = o
                    c += 1
    for t in range(c):
        seen[out[t]] = False
    return c


@njit(cache=True, error_model="numpy")
def _clamp_index(f, n):
    if f < 0:
        return 0
    if f > n - 1:
        return n - 1
    return int(f)


@njit(cache=True, error_model="numpy")
def nearest_obstacle_distance(obstacles, px, py):
    """Centre-to-obstacle distance (Eq. 3) [m] from (px, py) [m] to the nearest obstacle.

    ``obstacles`` is ``ObstacleSet.packed``. Negative inside an obstacle (minus the
    depth); +inf with no obstacles.
    """
    vx, vy, cx, cy, radii, meta, offsets, start, items = unpack(obstacles)
    m = offsets.shape[0] - 1
    if m == 0:
        return math.inf
    seen = np.zeros(m, dtype=np.bool_)
    cand = np.empty(m, dtype=np.int64)
    reach = meta[2]
    best = math.inf
    while True:
        c = grid_candidates(meta, start, items, px, py, reach, seen, cand)
        for t in range(c):
            o = cand[t]
            dc = math.sqrt((px - cx[o]) ** 2 + (py - cy[o]) ** 2) - radii[o]
            if dc >= best:
                continue
            _, _, d = closest_point_polygon(vx, vy, offsets[o], offsets[o + 1], px, py)
            best = min(best, d)
        if best <= reach or c == m:
            return best
        reach *= 2.0
