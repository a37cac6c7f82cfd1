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
    :func:`encircle.geometry.as_convex_polygon`.
    """
    if isinstance(polygons, ObstacleSet):
        return polygons
    polys = [np.ascontiguousarray(p, dtype=np.float64).reshape(-1, 2) for p in polygons]
    m = len(polys)
    offsets = np.zeros(m + 1, dtype=np.int64)
    for o, p in enumerate(polys):
        offsets[o + 1] = offsets[o] + p.shape[0]
    vertices = np.concatenate(polys) if m else np.zeros((0, 2))
    centres = np.zeros((m, 2))
    radii = np.zeros(m)
    for o, p in enumerate(polys):
        lo, hi = p.min(axis=0), p.max(axis=0)
        c = 0.5 * (lo + hi)
        centres[o] = c
        # Inflate by a hair so the circle test never culls an obstacle it touches.
        radii[o] = float(np.sqrt(((p - c) ** 2).sum(axis=1)).max()) * (1 + 1e-12) + 1e-12
    meta, start, items = _build_grid(centres, radii)
    vx = np.ascontiguousarray(vertices[:, 0])
    vy = np.ascontiguousarray(vertices[:, 1])
    header = np.array([m, vx.shape[0], start.shape[0] - 1, items.shape[0]], dtype=np.int64)
    floats = np.concatenate([vx, vy, centres[:, 0], centres[:, 1], radii, meta])
    # One buffer: the integers, then the floats bit for bit (read back as float64 by unpack).
    packed = np.concatenate([header, offsets, start, items, floats.view(np.int64)])
    return ObstacleSet(vx, vy, offsets, centres, radii, meta, start, items, packed)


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


def _build_grid(centres: np.ndarray, radii: np.ndarray):
    m = centres.shape[0]
    if m == 0:
        return np.array([0.0, 0.0, 1.0, 1.0, 1.0]), np.zeros(2, dtype=np.int64), np.zeros(0, dtype=np.int64)
    lo = (centres - radii[:, None]).min(axis=0)
    hi = (centres + radii[:, None]).max(axis=0)
    extent = hi - lo
    # About one obstacle per bucket, never buckets smaller than a typical obstacle.
    cell = max(2.0 * float(np.median(radii)), math.sqrt(float(extent[0] * extent[1]) / m) if m else 1.0, 1e-9)
    nx = int(min(max(1, math.ceil(extent[0] / cell)), 4096))
    ny = int(min(max(1, math.ceil(extent[1] / cell)), 4096))
    cell = max(cell, float(extent[0]) / nx, float(extent[1]) / ny)
    buckets: list[list[int]] = [[] for _ in range(nx * ny)]
    for o in range(m):
        x0, y0 = centres[o] - radii[o]
        x1, y1 = centres[o] + radii[o]
        i0, i1 = _bucket(x0, lo[0], cell, nx), _bucket(x1, lo[0], cell, nx)
        j0, j1 = _bucket(y0, lo[1], cell, ny), _bucket(y1, lo[1], cell, ny)
        for j in range(j0, j1 + 1):
            for i in range(i0, i1 + 1):
                buckets[j * nx + i].append(o)
    start = np.zeros(nx * ny + 1, dtype=np.int64)
    for b, items in enumerate(buckets):
        start[b + 1] = start[b] + len(items)
    members = np.array([o for bucket in buckets for o in bucket], dtype=np.int64)
    return np.array([lo[0], lo[1], cell, nx, ny], dtype=np.float64), start, members


def _bucket(x: float, x0: float, cell: float, n: int) -> int:
    return min(max(math.floor((x - x0) / cell), 0), n - 1)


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
