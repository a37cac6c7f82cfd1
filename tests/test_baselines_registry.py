"""Every registered pursuer strategy, on every built-in scenario and on hard random scenes,
never collides when made safe; run raw (``safe=false``) a law's collisions are reported."""

import numpy as np
import pytest
import shapely
from scenes import random_scene

import encircle
from encircle.strategies import STRATEGIES, strategy_names
from encircle.world import BUILTIN_SCENARIOS
from encircle.world.scenario import Box, Scenario, Team

TOL = 1e-9


def _clearance(traj) -> float:
    """Worst clearance [m] of the recorded pursuers, recomputed with shapely."""
    sc = traj.scenario
    P = traj.pursuers
    T, n, _ = P.shape
    pts = shapely.points(P.reshape(-1, 2))
    worst = np.inf
    for poly in sc.obstacles:
        d = shapely.distance(pts, shapely.Polygon(poly)).reshape(T, n)
        inside = shapely.contains(shapely.Polygon(poly), pts).reshape(T, n)
        d = np.where(inside, -1.0, d)
        worst = min(worst, float((d - sc.pursuers.radii[None, :]).min()))
    if n >= 2:
        iu, ju = np.triu_indices(n, 1)
        dij = np.linalg.norm(P[:, iu] - P[:, ju], axis=2)
        worst = min(worst, float((dij - (sc.pursuers.radii[iu] + sc.pursuers.radii[ju])).min()))
    return worst


def test_the_baselines_are_registered():
    assert {"oa-ecbvc", "oavc", "sh", "am", "greedy", "blockade"} <= set(strategy_names("pursuer"))
    for name in ("sh", "am", "greedy"):
        assert STRATEGIES[name].params_type().safe is True


@pytest.mark.parametrize("scenario", sorted(BUILTIN_SCENARIOS))
def test_every_pursuer_strategy_runs_every_builtin_scenario_safely(scenario):
    for name in strategy_names("pursuer"):
        result = encircle.simulate(scenario, name, seed=1, max_time=8.0)
        assert result.metrics.collisions == 0, (name, scenario)
        assert _clearance(result.trajectory) >= -TOL, (name, scenario)
        assert result.trajectory.steps > 0


@pytest.mark.parametrize("name", ["oavc", "sh", "am", "greedy", "blockade"])
def test_baselines_stay_safe_in_near_contact_scenes_far_from_the_origin(name):
    for seed in range(18):
        rng = np.random.default_rng(500 + seed)
        origin = [(0.0, 0.0), (1e4, -1e4), (-3e3, 7e3)][seed % 3]
        sc = random_scene(rng, 3 + seed % 6, 4 * (seed % 8), origin=origin, side=10.0, max_time=3.0)
        result = encircle.simulate(sc, name, "flee-nearest" if seed % 2 else "voronoi-centroid", seed=seed)
        assert result.metrics.collisions == 0, seed
        assert _clearance(result.trajectory) >= -TOL, seed


def _wall_scene():
    # The evader hides behind a wall; the pursuers start on the far side of it.
    wall = np.array([[4.0, -3.0], [5.0, -3.0], [5.0, 3.0], [4.0, 3.0]])
    return Scenario(
        name="wall",
        dt=0.1,
        max_time=6.0,
        capture_radius=0.5,
        world=Box(-10.0, -10.0, 20.0, 10.0),
        pursuers=Team(np.array([[2.0, -0.5], [2.0, 0.5]]), np.full(2, 0.15), 1.0),
        evader=Team(np.array([[8.0, 0.0]]), np.array([0.15]), 0.1),
        obstacles=(wall,),
    )


@pytest.mark.parametrize("name", ["greedy", "sh", "am"])
def test_raw_laws_collide_and_the_metrics_say_so(name):
    sc = _wall_scene()
    raw = encircle.simulate(sc, name, "static", pursuer_params={"safe": False})
    assert raw.metrics.obstacle_collisions > 0
    assert _clearance(raw.trajectory) < 0
    safe = encircle.simulate(sc, name, "static")
    assert safe.metrics.collisions == 0
    assert _clearance(safe.trajectory) >= -TOL
