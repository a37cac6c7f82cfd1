"""The safety guarantee, property-based: no pursuer ever comes closer than r_i − 1e-9 m to
an obstacle or r_i + r_j − 1e-9 m to another pursuer.

Distances are recomputed here from the recorded trajectory with shapely (an independent
geometry library), not with the planner's kernels or the metrics module.
"""

from __future__ import annotations

import numpy as np
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scenes import random_scene

import encircle

TOL = 1e-9


def assert_trajectory_safe(traj) -> None:
    sc = traj.scenario
    P = traj.pursuers  # (T, n, 2)
    T, n, _ = P.shape
    radii = sc.pursuers.radii
    pts = shapely.points(P.reshape(-1, 2))
    for o, poly in enumerate(sc.obstacles):
        d = shapely.distance(pts, shapely.Polygon(poly)).reshape(T, n)
        inside = shapely.contains(shapely.Polygon(poly), pts).reshape(T, n)
        assert not inside.any(), f"a pursuer entered obstacle {o}"
        worst = (d - radii[None, :]).min()
        assert worst >= -TOL, f"obstacle {o}: clearance {worst:.3e} m below the radius"
    if n >= 2:
        iu, ju = np.triu_indices(n, 1)
        dij = np.linalg.norm(P[:, iu] - P[:, ju], axis=2)
        worst = (dij - (radii[iu] + radii[ju])).min()
        assert worst >= -TOL, f"pursuers: clearance {worst:.3e} m below r_i + r_j"


LAYOUT = (
    st.integers(0, 2**31 - 1),  # generator seed
    st.sampled_from([2, 3, 4, 7, 10]),  # team size
    st.sampled_from([0, 5, 15, 30, 45]),  # obstacles (up to a crowded forest)
    st.sampled_from([(0.0, 0.0), (1e4, -1e4), (-3e3, 7e3)]),  # far from the origin too
)
SCENE = st.tuples(*LAYOUT, st.sampled_from(["voronoi-centroid", "flee-nearest", "random-walk", "static"]))
#: The same scenes against the smarter evaders too (issue 11).
SMART_SCENE = st.tuples(*LAYOUT, st.sampled_from(["voronoi-centroid", "flee-nearest", "gap-seeking", "predictive"]))


@settings(max_examples=520, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(SCENE)
def test_oa_ecbvc_never_collides(scene):
    seed, n, m, origin, evader = scene
    rng = np.random.default_rng(seed)
    sc = random_scene(rng, n, m, origin=origin, side=8.0 + 0.6 * m**0.5 * 2, max_time=3.0)
    result = encircle.simulate(sc, "oa-ecbvc", evader, seed=seed)
    assert_trajectory_safe(result.trajectory)
    assert result.metrics.collisions == 0


@settings(max_examples=120, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(SMART_SCENE, st.sampled_from(["oa-ecbvc", "blockade"]))
def test_new_strategy_and_smarter_evaders_never_collide(scene, pursuers):
    seed, n, m, origin, evader = scene
    rng = np.random.default_rng(seed)
    sc = random_scene(rng, n, m, origin=origin, side=8.0 + 0.6 * m**0.5 * 2, max_time=3.0)
    result = encircle.simulate(sc, pursuers, evader, seed=seed)
    assert_trajectory_safe(result.trajectory)
    assert result.metrics.collisions == 0


def test_capture_phase_near_contact_is_safe():
    """Long runs through the capture phase (E shrinking, empty cells) stay safe."""
    for seed in range(12):
        rng = np.random.default_rng(1000 + seed)
        sc = random_scene(rng, 6, 20, origin=(1e4, -1e4), side=10.0, max_time=40.0)
        result = encircle.simulate(sc, seed=seed)
        assert_trajectory_safe(result.trajectory)


def test_checker_catches_a_collision():
    """The checker itself fails on a trajectory that does collide."""
    rng = np.random.default_rng(5)
    sc = random_scene(rng, 3, 5, max_time=1.0)
    traj = encircle.simulate(sc).trajectory
    bad = traj.pursuers.copy()
    bad[-1, 1] = bad[-1, 0] + 0.5 * (sc.pursuers.radii[0] + sc.pursuers.radii[1]) * np.array([1.0, 0.0])
    import dataclasses

    try:
        assert_trajectory_safe(dataclasses.replace(traj, pursuers=bad))
    except AssertionError:
        return
    raise AssertionError("the checker missed an overlap")
