"""Built-in scenarios: ``forest`` (Fig. 3) and its random layouts ``forest-random``,
``fig5`` (Fig. 5), ``open``, ``large-world`` (Fig. 5's layout, a 100 m world), ``tunnel`` (Fig. 7),
and games of several evaders: ``multi`` (a fixed layout) and ``multi-fig5`` (random per seed).

Each is a function ``build(seed, **params) -> Scenario`` registered in :data:`LAYOUTS`
under the name :mod:`encircle.world.catalogue` declares with its summary and parameters.
Random layouts draw from ``numpy.random.default_rng(seed)`` only, so a (name, seed,
params) triple always gives the same scenario; the drawing is compiled
(:mod:`encircle.world.sampler`, one :data:`RECIPES` entry per family), and the batched
engine's resets draw the same recipes from the same seeds.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np

from .catalogue import BUILTIN_SCENARIOS, MAX_COUNTS, SHARED_PARAMS, BuiltinScenario, builtin_scenario
from .sampler import PLACE_FIXED, PLACE_ONE_EVADER, PLACE_SEVERAL, Recipe, convex_polygon_into, draw_layout
from .scenario import Box, Scenario, Team

# The catalogue's names are importable from here too, as before it held them.
__all__ = [
    "BUILTIN_SCENARIOS",
    "LAYOUTS",
    "MAX_COUNTS",
    "MAX_GENERATED_VERTICES",
    "RECIPES",
    "BuiltinScenario",
    "builtin_scenario",
    "layout_recipe",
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
    vertex is degenerate (:func:`encircle.world.sampler.convex_polygon_into`).
    """
    out = np.empty((k_max, 2))
    k = convex_polygon_into(rng, float(centre[0]), float(centre[1]), float(radius), int(k_min), int(k_max), out)
    return out[:k].copy()


# The arena of the random layouts, and the obstacles' clearance from the robots' centres.
_ARENA = (0.0, 0.0, 20.0, 20.0)
_CLEARANCE = SIM["radius"] + 0.25

# Fig. 3: the pursuers start bunched south-west of the evader (not encircled), in a
# forest of 16 convex trees laid out once with a fixed generator.
_FOREST_PURSUERS = [[3.0, 3.0], [5.0, 2.5], [2.5, 5.5], [7.0, 3.5], [4.5, 6.5], [8.5, 1.5], [1.5, 8.5]]
_FOREST_EVADER = [11.5, 11.0]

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


def _fig5_recipe(obstacles: int, pursuers: int) -> Recipe:
    """n pursuers and the evader in [10, 15]², obstacles of radius 0.4–1.0 m."""
    return Recipe(
        PLACE_ONE_EVADER, pursuers, 1, obstacles, _ARENA, lo=10.0, hi=15.0, evader_lo=10.0, evader_hi=15.0,
        radius=SIM["radius"], capture_radius=SIM["capture_radius"], clearance=_CLEARANCE, r_lo=0.4, r_hi=1.0,
    )  # fmt: skip


def _open_recipe(pursuers: int) -> Recipe:
    return _fig5_recipe(0, pursuers)


def _forest_recipe(obstacles: int) -> Recipe:
    """Fig. 3's start with ``obstacles`` trees of radius 0.5–1.1 m."""
    fixed = tuple(map(tuple, [*_FOREST_PURSUERS, _FOREST_EVADER]))
    return Recipe(
        PLACE_FIXED, len(_FOREST_PURSUERS), 1, obstacles, _ARENA, fixed=fixed, clearance=0.6, r_lo=0.5, r_hi=1.1
    )


def _multi_fig5_recipe(obstacles: int, pursuers: int, evaders: int) -> Recipe:
    """n pursuers and m evaders in [7, 13]², the evaders 2 m apart; obstacles as fig5's."""
    return Recipe(
        PLACE_SEVERAL, pursuers, evaders, obstacles, _ARENA, lo=7.0, hi=13.0, radius=SIM["radius"],
        capture_radius=SIM["capture_radius"], evader_gap=2.0, clearance=_CLEARANCE, r_lo=0.4, r_hi=1.0,
    )  # fmt: skip


def _multi_recipe() -> Recipe:
    fixed = tuple(map(tuple, [*_MULTI_PURSUERS, *_MULTI_EVADERS]))
    return Recipe(PLACE_FIXED, len(_MULTI_PURSUERS), 2, 16, _ARENA, fixed=fixed, clearance=0.6, r_lo=0.5, r_hi=1.1)


#: The layout recipe of each built-in drawn afresh from the seed, by name:
#: ``recipe(**params) -> Recipe`` (the family's own parameters, not the shared ones).
#: The builders below draw these; so does the batch's compiled reset
#: (:func:`layout_recipe`), the same layout for the same seed.
RECIPES: dict[str, Callable[..., Recipe]] = {
    "fig5": _fig5_recipe,
    "open": _open_recipe,
    "forest-random": _forest_recipe,
    "large-world": _fig5_recipe,
    "multi-fig5": _multi_fig5_recipe,
}


def layout_recipe(name: str, params: dict) -> Recipe | None:
    """The :class:`~encircle.world.sampler.Recipe` of the seeded built-in ``name`` with
    ``params`` (checked as its builder checks them; the shared ones, ``dt`` and sensing,
    do not change the layout), or None for a scenario without one."""
    if name not in RECIPES:
        return None
    merged = BUILTIN_SCENARIOS[name].parameters(dict(params))
    return RECIPES[name](**{k: v for k, v in merged.items() if k not in SHARED_PARAMS})


@_layout("fig5")
def _fig5(seed: int, obstacles: int, pursuers: int) -> Scenario:
    P, E, obs = draw_layout(_fig5_recipe(obstacles, pursuers), np.random.default_rng(seed))
    world = Box(*_ARENA)
    return _sim_scenario(f"fig5-{obstacles}", world, Box(0.1, 0.1, 19.9, 19.9), P, E, obs, 120.0)


@_layout("open")
def _open(seed: int, pursuers: int) -> Scenario:
    P, E, _ = draw_layout(_open_recipe(pursuers), np.random.default_rng(seed))
    world = Box(*_ARENA)
    return _sim_scenario("open", world, Box(0.1, 0.1, 19.9, 19.9), P, E, (), 120.0)


@_layout("forest")
def _forest(seed: int) -> Scenario:
    P, E, obs = draw_layout(_forest_recipe(16), np.random.default_rng(3))
    return _sim_scenario("forest", Box(*_ARENA), Box(0.1, 0.1, 19.9, 19.9), P, E, obs, 120.0)


@_layout("forest-random")
def _forest_random(seed: int, obstacles: int) -> Scenario:
    # Fig. 3's start (the pursuers bunched south-west, not encircled) with the trees of
    # ``forest`` drawn afresh from the seed; obstacle sizes as in ``forest``.
    P, E, obs = draw_layout(_forest_recipe(obstacles), np.random.default_rng(seed))
    world = Box(*_ARENA)
    return _sim_scenario(f"forest-random-{obstacles}", world, Box(0.1, 0.1, 19.9, 19.9), P, E, obs, 120.0)


#: The large world: the evader's cell (and OAVC's, AM's) is bounded by a 100 m box around
#: the 20 m arena, and escape still means leaving the arena's 19.8 m window.
LARGE_WORLD = Box(-40.0, -40.0, 60.0, 60.0)


@_layout("large-world")
def _large_world(seed: int, obstacles: int, pursuers: int) -> Scenario:
    small = _fig5(seed, obstacles, pursuers)  # the same robots and obstacles as fig5, seed for seed
    return replace(small, name=f"large-world-{obstacles}", world=LARGE_WORLD)


@_layout("multi-fig5")
def _multi_fig5(seed: int, obstacles: int, pursuers: int, evaders: int) -> Scenario:
    P, E, obs = draw_layout(_multi_fig5_recipe(obstacles, pursuers, evaders), np.random.default_rng(seed))
    world = Box(*_ARENA)
    return _sim_scenario(f"multi-fig5-{obstacles}", world, Box(0.1, 0.1, 19.9, 19.9), P, E, obs, 120.0)


@_layout("multi")
def _multi(seed: int) -> Scenario:
    P, E, obs = draw_layout(_multi_recipe(), np.random.default_rng(5))
    return _sim_scenario("multi", Box(*_ARENA), Box(0.1, 0.1, 19.9, 19.9), P, E, obs, 120.0)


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
