"""Built-in scenarios: ``forest`` (Fig. 3) and its random layouts ``forest-random``,
``fig5`` (Fig. 5), ``open``, ``large-world`` (Fig. 5's layout, a 100 m world), ``tunnel`` (Fig. 7),
and games of several evaders: ``multi`` (a fixed layout) and ``multi-fig5`` (random per seed).

Each is a function ``build(seed, **params) -> Scenario`` registered in :data:`LAYOUTS`
under the name :mod:`encircle.world.catalogue` declares with its summary and parameters.
Random layouts draw from ``numpy.random.default_rng(seed)`` only, so a (name, seed,
params) triple always gives the same scenario.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from ..errors import InputError
from .catalogue import BUILTIN_SCENARIOS, MAX_COUNTS, BuiltinScenario, builtin_scenario
from .scenario import Box, Scenario, Team

# The catalogue's names are importable from here too, as before it held them.
__all__ = [
    "BUILTIN_SCENARIOS",
    "LAYOUTS",
    "MAX_COUNTS",
    "MAX_GENERATED_VERTICES",
    "BuiltinScenario",
    "builtin_scenario",
    "random_convex_polygon",
]

# Paper defaults (ALGORITHM.md §1).
SIM = {"radius": 0.15, "pursuer_speed": 1.0, "evader_speed": 0.9, "dt": 0.1, "capture_radius": 1.0}


#: The most vertices of a generated obstacle (:func:`random_convex_polygon`).
MAX_GENERATED_VERTICES = 6

#: Each built-in's layout by name: ``build(seed, **params) -> Scenario``, its name,
#: summary and parameters declared in :data:`~encircle.world.catalogue.BUILTIN_SCENARIOS`.
LAYOUTS: dict[str, Callable[..., Scenario]] = {}


def _layout(name: str):
    """Register the decorated function as the layout of the declared built-in ``name``."""
    if name not in BUILTIN_SCENARIOS:
        raise ValueError(f"{name!r} is not declared in encircle.world.catalogue")

    def deco(fn):
        LAYOUTS[name] = fn
        return fn

    return deco


def random_convex_polygon(
    rng: np.random.Generator, centre, radius: float, k_min: int = 3, k_max: int = MAX_GENERATED_VERTICES
) -> np.ndarray:
    """A convex CCW polygon with 3..6 vertices on the circle of ``radius`` about ``centre``.

    Points on a circle are always in convex position; angles keep a minimum gap so no
    vertex is degenerate.
    """
    k = int(rng.integers(k_min, k_max + 1))
    while True:
        ang = np.sort(rng.uniform(0, 2 * math.pi, k))
        a = ang.tolist()  # the gaps in plain floats: the same numbers, a tenth of the time
        gaps = [a[i + 1] - a[i] for i in range(k - 1)]
        gaps.append(a[0] + 2 * math.pi - a[-1])
        if min(gaps) > 0.35 and max(gaps) < math.pi - 0.2:
            break
    return np.column_stack([centre[0] + radius * np.cos(ang), centre[1] + radius * np.sin(ang)])


def _place_robots(rng, lo, hi, n, radius, evader_lo, evader_hi, capture_radius):
    """Rejection-sample n pursuers in [lo, hi]² and an evader, none overlapping."""
    for _ in range(10_000):
        P = rng.uniform(lo, hi, size=(n, 2))
        e = rng.uniform(evader_lo, evader_hi, size=2)
        d = np.hypot(*(P[:, None] - P[None]).transpose(2, 0, 1))
        np.fill_diagonal(d, np.inf)
        if d.min() >= 2 * radius + 0.1 and np.hypot(*(P - e).T).min() > capture_radius + 0.1:
            return P, e
    raise InputError(f"cannot place {n} pursuers of radius {radius:g} m and the evader in the arena")


def _scatter_obstacles(rng, count, world: Box, robots, clearance, r_range):
    """``count`` random convex obstacles in ``world``, clear of the robots and each other."""
    polys: list[np.ndarray] = []
    centres = np.empty((count, 2))  # rows [0, len(polys)) are the placed obstacles'
    radii = np.empty(count)
    rx, ry = np.ascontiguousarray(robots[:, 0]), np.ascontiguousarray(robots[:, 1])
    tries = 0
    while len(polys) < count:
        tries += 1
        if tries > 200_000:
            raise InputError(f"cannot fit {count} obstacles into the arena")
        r = rng.uniform(*r_range)
        c = rng.uniform([world.xmin + r, world.ymin + r], [world.xmax - r, world.ymax - r])
        if np.hypot(rx - c[0], ry - c[1]).min() < r + clearance:
            continue
        m = len(polys)
        if m and (np.hypot(centres[:m, 0] - c[0], centres[:m, 1] - c[1]) - radii[:m]).min() < r + 0.3:
            continue
        polys.append(random_convex_polygon(rng, c, r))
        centres[m] = c
        radii[m] = r
    return tuple(polys)


@_layout("fig5")
def _fig5(seed: int, obstacles: int, pursuers: int) -> Scenario:
    rng = np.random.default_rng(seed)
    world = Box(0.0, 0.0, 20.0, 20.0)
    P, e = _place_robots(rng, 10.0, 15.0, pursuers, SIM["radius"], 10.0, 15.0, SIM["capture_radius"])
    obs = _scatter_obstacles(rng, obstacles, world, np.vstack([P, e]), SIM["radius"] + 0.25, (0.4, 1.0))
    return _sim_scenario(f"fig5-{obstacles}", world, Box(0.1, 0.1, 19.9, 19.9), P, e, obs, 120.0)


@_layout("open")
def _open(seed: int, pursuers: int) -> Scenario:
    rng = np.random.default_rng(seed)
    P, e = _place_robots(rng, 10.0, 15.0, pursuers, SIM["radius"], 10.0, 15.0, SIM["capture_radius"])
    world = Box(0.0, 0.0, 20.0, 20.0)
    return _sim_scenario("open", world, Box(0.1, 0.1, 19.9, 19.9), P, e, (), 120.0)


# Fig. 3: the pursuers start bunched south-west of the evader (not encircled), in a
# forest of 16 convex trees laid out once with a fixed generator.
_FOREST_PURSUERS = [[3.0, 3.0], [5.0, 2.5], [2.5, 5.5], [7.0, 3.5], [4.5, 6.5], [8.5, 1.5], [1.5, 8.5]]
_FOREST_EVADER = [11.5, 11.0]


@_layout("forest")
def _forest(seed: int) -> Scenario:
    world = Box(0.0, 0.0, 20.0, 20.0)
    P = np.array(_FOREST_PURSUERS)
    e = np.array(_FOREST_EVADER)
    obs = _scatter_obstacles(np.random.default_rng(3), 16, world, np.vstack([P, e]), 0.6, (0.5, 1.1))
    return _sim_scenario("forest", world, Box(0.1, 0.1, 19.9, 19.9), P, e, obs, 120.0)


@_layout("forest-random")
def _forest_random(seed: int, obstacles: int) -> Scenario:
    # Fig. 3's start (the pursuers bunched south-west, not encircled) with the trees of
    # ``forest`` drawn afresh from the seed; obstacle sizes as in ``forest``.
    rng = np.random.default_rng(seed)
    world = Box(0.0, 0.0, 20.0, 20.0)
    P = np.array(_FOREST_PURSUERS)
    e = np.array(_FOREST_EVADER)
    obs = _scatter_obstacles(rng, obstacles, world, np.vstack([P, e]), 0.6, (0.5, 1.1))
    return _sim_scenario(f"forest-random-{obstacles}", world, Box(0.1, 0.1, 19.9, 19.9), P, e, obs, 120.0)


#: The large world: the evader's cell (and OAVC's, AM's) is bounded by a 100 m box around
#: the 20 m arena, and escape still means leaving the arena's 19.8 m window.
LARGE_WORLD = Box(-40.0, -40.0, 60.0, 60.0)


@_layout("large-world")
def _large_world(seed: int, obstacles: int, pursuers: int) -> Scenario:
    small = _fig5(seed, obstacles, pursuers)  # the same robots and obstacles as fig5, seed for seed
    return replace(small, name=f"large-world-{obstacles}", world=LARGE_WORLD)


def _place_several(rng, lo, hi, n, m, radius, capture_radius, evader_gap):
    """Rejection-sample n pursuers and m evaders in [lo, hi]²: no two robots overlapping,
    every evader beyond capture range (+0.1 m) and the evaders ``evader_gap`` [m] apart."""
    for _ in range(10_000):
        P = rng.uniform(lo, hi, size=(n, 2))
        E = rng.uniform(lo, hi, size=(m, 2))
        d = np.hypot(*(P[:, None] - P[None]).transpose(2, 0, 1))
        np.fill_diagonal(d, np.inf)
        de = np.hypot(*(E[:, None] - E[None]).transpose(2, 0, 1))
        np.fill_diagonal(de, np.inf)
        reach = np.hypot(*(P[:, None] - E[None]).transpose(2, 0, 1))
        if d.min() >= 2 * radius + 0.1 and de.min() >= evader_gap and reach.min() > capture_radius + 0.1:
            return P, E
    raise InputError(f"cannot place {n} pursuers and {m} evaders of radius {radius:g} m in the arena")


@_layout("multi-fig5")
def _multi_fig5(seed: int, obstacles: int, pursuers: int, evaders: int) -> Scenario:
    rng = np.random.default_rng(seed)
    world = Box(0.0, 0.0, 20.0, 20.0)
    P, E = _place_several(rng, 7.0, 13.0, pursuers, evaders, SIM["radius"], SIM["capture_radius"], 2.0)
    obs = _scatter_obstacles(rng, obstacles, world, np.vstack([P, E]), SIM["radius"] + 0.25, (0.4, 1.0))
    return _sim_scenario(f"multi-fig5-{obstacles}", world, Box(0.1, 0.1, 19.9, 19.9), P, E, obs, 120.0)


# ``multi``: the pursuers start in two rows in the middle of the arena, one evader to the
# north-west and one to the south-east; 16 trees laid out once with a fixed generator.
_MULTI_PURSUERS = [
    [8.0, 9.0],
    [9.5, 9.0],
    [11.0, 9.0],
    [12.5, 9.0],
    [8.0, 11.0],
    [9.5, 11.0],
    [11.0, 11.0],
    [12.5, 11.0],
]
_MULTI_EVADERS = [[5.0, 15.0], [15.5, 5.0]]


@_layout("multi")
def _multi(seed: int) -> Scenario:
    world = Box(0.0, 0.0, 20.0, 20.0)
    P, E = np.array(_MULTI_PURSUERS), np.array(_MULTI_EVADERS)
    obs = _scatter_obstacles(np.random.default_rng(5), 16, world, np.vstack([P, E]), 0.6, (0.5, 1.1))
    return _sim_scenario("multi", world, Box(0.1, 0.1, 19.9, 19.9), P, E, obs, 120.0)


def _sim_scenario(name, world, escape, P, e, obs, max_time) -> Scenario:
    """The paper's robots (:data:`SIM`) at ``P`` (n, 2) and the evader(s) at ``e``
    ((2,) for one, (m, 2) for several)."""
    n = len(P)
    E = np.asarray(e, float).reshape(-1, 2)
    return Scenario(
        name=name,
        dt=SIM["dt"],
        max_time=max_time,
        capture_radius=SIM["capture_radius"],
        world=world,
        escape=escape,
        pursuers=Team(np.asarray(P, float), np.full(n, SIM["radius"]), SIM["pursuer_speed"]),
        evader=Team(E, np.full(len(E), SIM["radius"]), SIM["evader_speed"]),
        obstacles=tuple(np.asarray(o, float) for o in obs),
    )


def _rect(x0, y0, x1, y1) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=float)


@_layout("tunnel")
def _tunnel(seed: int) -> Scenario:
    world = Box(0.0, 0.0, 8.0, 16.0)
    walls = (
        _rect(-1.0, -1.0, 0.0, 17.0),
        _rect(8.0, -1.0, 9.0, 17.0),
        _rect(0.0, -1.0, 8.0, 0.0),
        _rect(0.0, 16.0, 8.0, 17.0),
        _rect(0.0, 6.0, 3.0, 10.0),
        _rect(5.0, 6.0, 8.0, 10.0),
    )
    P = np.array([[2.0, 1.5], [3.4, 1.0], [4.6, 1.0], [6.0, 1.5]])
    # Hardware (ALGORITHM.md §1): r = 0.3 m, v_p = 0.3 m/s, v_e = 0.2 m/s, Δt = 0.25 s.
    return Scenario(
        name="tunnel",
        dt=0.25,
        max_time=240.0,
        capture_radius=1.0,
        world=world,
        escape=None,
        pursuers=Team(P, np.full(4, 0.3), 0.3),
        evader=Team(np.array([[4.0, 13.0]]), np.array([0.3]), 0.2),
        obstacles=walls,
    )
