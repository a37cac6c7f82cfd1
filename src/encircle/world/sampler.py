"""Compiled layout sampling for the random built-in scenarios (``fig5``, ``open``,
``forest-random``, ``large-world``, ``multi-fig5``, and the fixed trees of ``forest`` and
``multi``).

The builders of :mod:`encircle.world.builtin` and the batched engine's resets
(:mod:`encircle.batch.world`) draw every layout here, so the two give the same
robots and obstacles for the same seed. Each function takes the layout's
``numpy.random.Generator`` and draws from it exactly the numbers the rejection samplers
drew when they were written in numpy (the same methods in the same order: numba's
``Generator`` methods consume the bit generator's stream as numpy's do), and leaves it
where numpy would.

A :class:`Recipe` says how one family's layout is drawn; :func:`draw_layout` draws it.
The compiled functions take either a Generator or a :func:`encircle.world.pcg64.seeded`
state (the same generator, built inside compiled code: the batch restarts many trials
in one call).

Why a drawn layout is valid by construction (what :func:`encircle.world.scenario.validate`
would check, so the batch needs no Python validation on a reset):

- robots: every pursuer is drawn in the square [lo, hi]² inside the world, pairwise at
  least 2r + 0.1 m apart, and every evader more than r_c + 0.1 m from every pursuer
  (several evaders also ``evader_gap`` apart); a draw that fails is drawn again;
- obstacles: obstacle o's vertices lie on a circle of radius r_o about c_o, at angles
  sorted ascending (so CCW) with every gap in (0.35, π − 0.2) rad (so 3–6 distinct
  vertices in strictly convex position, the centre inside); the circle lies inside the
  world box (c_o is drawn in [min + r_o, max − r_o]); its distance to every robot is at
  least r_o + ``clearance`` (clearance > the robot radius), and to every earlier
  obstacle's circle at least 0.3 m, so obstacles neither overlap robots nor each other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..errors import InputError
from .pcg64 import integers, uniform

__all__ = ["PLACE_FIXED", "PLACE_ONE_EVADER", "PLACE_SEVERAL", "Recipe", "convex_polygon_into", "draw_layout"]

#: How the robots are placed: drawn (one evader, its own square), drawn (several evaders,
#: the pursuers' square), or given.
PLACE_ONE_EVADER, PLACE_SEVERAL, PLACE_FIXED = 0, 1, 2
#: Tries before a layout is given up (as the numpy samplers did).
ROBOT_TRIES = 10_000
OBSTACLE_TRIES = 200_000
#: Status codes of :func:`layout_kernel`.
OK, NO_ROBOTS, NO_OBSTACLES = 0, 1, 2


@dataclass(frozen=True)
class Recipe:
    """How one layout is drawn (all lengths in metres).

    placement : :data:`PLACE_ONE_EVADER`, :data:`PLACE_SEVERAL` or :data:`PLACE_FIXED`;
    pursuers, evaders : counts n, m; lo, hi : the pursuers' square [lo, hi]² (and the
    evaders' with several); evader_lo, evader_hi : the one evader's square; radius : the
    robots' radius; capture_radius : r_c; evader_gap : the evaders' least distance;
    fixed : (n + m, 2) the given robots (PLACE_FIXED); obstacles : how many; clearance :
    the least gap between an obstacle's circle and a robot's centre; r_lo, r_hi : the
    obstacles' circle radii; world : (xmin, ymin, xmax, ymax) the box they lie in.
    """

    placement: int
    pursuers: int
    evaders: int
    obstacles: int
    world: tuple[float, float, float, float]
    lo: float = 0.0
    hi: float = 0.0
    evader_lo: float = 0.0
    evader_hi: float = 0.0
    radius: float = 0.0
    capture_radius: float = 0.0
    evader_gap: float = 0.0
    fixed: tuple[tuple[float, ...], ...] = ()
    clearance: float = 0.0
    r_lo: float = 0.0
    r_hi: float = 0.0

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The recipe as :func:`layout_kernel` takes it: ints (4,), floats (13,), fixed (n + m, 2)."""
        ints = np.array([self.placement, self.pursuers, self.evaders, self.obstacles], dtype=np.int64)
        floats = np.array(
            [self.lo, self.hi, self.evader_lo, self.evader_hi, self.radius, self.capture_radius, self.evader_gap,
             self.clearance, self.r_lo, self.r_hi, *self.world],
            dtype=np.float64,
        )  # fmt: skip
        fixed = np.array(self.fixed, dtype=np.float64).reshape(-1, 2)
        if fixed.shape[0] == 0:
            fixed = np.zeros((self.pursuers + self.evaders, 2))
        return ints, floats, fixed


#: The most vertices of a generated obstacle (:func:`convex_polygon_into`).
MAX_VERTICES = 6


@njit(cache=True, error_model="numpy")
def convex_polygon_into(rng, cx, cy, radius, k_min, k_max, out):
    """A convex CCW polygon of k_min..k_max vertices on the circle of ``radius`` about
    (cx, cy), into ``out[:k]`` (≥ k_max, 2); returns k. Points on a circle are in convex
    position; the angle gaps stay in (0.35, π − 0.2) rad so no vertex is degenerate."""
    k = integers(rng, k_min, k_max + 1)
    ang = np.empty(k)
    while True:
        for i in range(k):
            ang[i] = uniform(rng, 0.0, 2 * math.pi)
        ang.sort()
        smallest = ang[0] + 2 * math.pi - ang[k - 1]
        largest = smallest
        for i in range(k - 1):
            gap = ang[i + 1] - ang[i]
            smallest = min(smallest, gap)
            largest = max(largest, gap)
        if smallest > 0.35 and largest < math.pi - 0.2:
            break
    for i in range(k):
        out[i, 0] = cx + radius * math.cos(ang[i])
        out[i, 1] = cy + radius * math.sin(ang[i])
    return k


@njit(cache=True, error_model="numpy")
def _apart(A, first, count, limit):
    """Whether robots A[first:first + count] are pairwise at least ``limit`` apart."""
    for i in range(first, first + count):
        for j in range(first, first + count):
            if i != j:
                d = np.hypot(A[i, 0] - A[j, 0], A[i, 1] - A[j, 1])
                if d < limit:
                    return False
    return True


@njit(cache=True, error_model="numpy")
def _reach_ok(A, n, m, limit):
    """Whether every evader A[n:n + m] is more than ``limit`` from every pursuer A[:n]."""
    for i in range(n):
        for j in range(n, n + m):
            if not np.hypot(A[i, 0] - A[j, 0], A[i, 1] - A[j, 1]) > limit:
                return False
    return True


@njit(cache=True, error_model="numpy")
def _place(rng, ints, floats, fixed, robots):
    """The robots (n + m, 2), pursuers then evaders, into ``robots``; False if no draw fits."""
    placement, n, m = ints[0], ints[1], ints[2]
    lo, hi, e_lo, e_hi, radius, rc, gap = floats[0], floats[1], floats[2], floats[3], floats[4], floats[5], floats[6]
    if placement == PLACE_FIXED:
        robots[:] = fixed
        return True
    for _ in range(ROBOT_TRIES):
        for i in range(n):
            robots[i, 0] = uniform(rng, lo, hi)
            robots[i, 1] = uniform(rng, lo, hi)
        for j in range(n, n + m):
            if placement == PLACE_ONE_EVADER:
                robots[j, 0] = uniform(rng, e_lo, e_hi)
                robots[j, 1] = uniform(rng, e_lo, e_hi)
            else:
                robots[j, 0] = uniform(rng, lo, hi)
                robots[j, 1] = uniform(rng, lo, hi)
        if not _apart(robots, 0, n, 2 * radius + 0.1):
            continue
        if placement == PLACE_SEVERAL and not _apart(robots, n, m, gap):
            continue
        if _reach_ok(robots, n, m, rc + 0.1):
            return True
    return False


@njit(cache=True, error_model="numpy")
def _scatter(rng, count, floats, robots, vertices, sizes):
    """``count`` obstacles clear of ``robots`` and of each other (module docstring) into
    ``vertices`` (count, MAX_VERTICES, 2) and ``sizes`` (count,); False if they do not fit."""
    clearance, r_lo, r_hi = floats[7], floats[8], floats[9]
    xmin, ymin, xmax, ymax = floats[10], floats[11], floats[12], floats[13]
    centres = np.empty((count, 2))
    radii = np.empty(count)
    placed = 0
    tries = 0
    while placed < count:
        tries += 1
        if tries > OBSTACLE_TRIES:
            return False
        r = uniform(rng, r_lo, r_hi)
        cx = uniform(rng, xmin + r, xmax - r)
        cy = uniform(rng, ymin + r, ymax - r)
        clear = True
        for i in range(robots.shape[0]):
            if np.hypot(robots[i, 0] - cx, robots[i, 1] - cy) < r + clearance:
                clear = False
                break
        if not clear:
            continue
        for o in range(placed):
            if np.hypot(centres[o, 0] - cx, centres[o, 1] - cy) - radii[o] < r + 0.3:
                clear = False
                break
        if not clear:
            continue
        sizes[placed] = convex_polygon_into(rng, cx, cy, r, 3, MAX_VERTICES, vertices[placed])
        centres[placed, 0] = cx
        centres[placed, 1] = cy
        radii[placed] = r
        placed += 1
    return True


@njit(cache=True, error_model="numpy")
def layout_kernel(rng, ints, floats, fixed, robots, vertices, sizes):
    """One layout of the recipe (``Recipe.arrays``): robots (n + m, 2), obstacles
    ``vertices`` (count, MAX_VERTICES, 2) with ``sizes`` (count,) vertices each. Returns
    :data:`OK`, :data:`NO_ROBOTS` or :data:`NO_OBSTACLES`."""
    if not _place(rng, ints, floats, fixed, robots):
        return NO_ROBOTS
    if not _scatter(rng, ints[3], floats, robots, vertices, sizes):
        return NO_OBSTACLES
    return OK


def draw_layout(recipe: Recipe, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, tuple[np.ndarray, ...]]:
    """The layout of ``recipe`` drawn from ``rng``: pursuers (n, 2), evaders (m, 2) and
    the obstacles, each (k, 2) CCW. A recipe whose robots or obstacles do not fit is an
    InputError."""
    ints, floats, fixed = recipe.arrays()
    n, m, count = recipe.pursuers, recipe.evaders, recipe.obstacles
    robots = np.empty((n + m, 2))
    vertices = np.empty((count, MAX_VERTICES, 2))
    sizes = np.zeros(count, dtype=np.int64)
    status = layout_kernel(rng, ints, floats, fixed, robots, vertices, sizes)
    raise_status(status, recipe)
    return robots[:n], robots[n:], tuple(vertices[o, : sizes[o]].copy() for o in range(count))


def raise_status(status: int, recipe: Recipe) -> None:
    """The InputError of a :func:`layout_kernel` status other than OK."""
    if status == NO_ROBOTS:
        n, m, r = recipe.pursuers, recipe.evaders, recipe.radius
        if recipe.placement == PLACE_SEVERAL:
            raise InputError(f"cannot place {n} pursuers and {m} evaders of radius {r:g} m in the arena")
        raise InputError(f"cannot place {n} pursuers of radius {r:g} m and the evader in the arena")
    if status == NO_OBSTACLES:
        raise InputError(f"cannot fit {recipe.obstacles} obstacles into the arena")
