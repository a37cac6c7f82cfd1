"""Every robot model with several evaders, limited sensing and uncertainty (issue 22,
item 4): the triple integrator and the unicycle under one to three evaders, a sensing
range from its model's minimum up, and bounded noise with a declared error bound; no
overlap beyond 1e-9 m on any recorded sample (shapely, test_safety), and no pursuer
inside a disc an evader holds once it left the game (the disc the world gave it)."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scenes import random_scene
from test_safety import assert_trajectory_safe
from test_several_evaders import assert_evaders_safe

from encircle.errors import ErrorBoundWarning, InputError
from encircle.metrics import compute_metrics
from encircle.sim.loop import World
from encircle.sim.planning import check_capable, team_strategy
from encircle.sim.sensing import Sensing
from encircle.world import load_scenario
from encircle.world.planner import MPCSettings
from encircle.world.parsing import scenario_from_dict
from encircle.world.sensing_range import SensingRange, minimum_sensing_range
from encircle.world.uncertainty import Uncertainty, needed_error_bound


def run_world(sc, seed: int, dynamics: str, uncertainty=None):
    """``simulate``'s loop (oa-ecbvc against the default evader), keeping the World for
    the discs it gave the evaders that left the game."""
    strategies = tuple(
        check_capable(team_strategy(name, team, side), sc)
        for name, team, side in (("oa-ecbvc", sc.pursuers, "pursuer"), (None, sc.evader, "evader"))
    )
    with warnings.catch_warnings():
        warnings.simplefilter("error", ErrorBoundWarning)  # the declared bound covers the error
        world = World(sc, seed=seed, dynamics=dynamics, uncertainty=uncertainty)
    for strategy, rng in zip(strategies, (world.rngs.pursuer, world.rngs.evader)):
        strategy.reset(world.scene, rng)
    while world.outcome == "running":
        obs = world.observe()
        world.advance(strategies[0].plan(obs), strategies[1].plan(obs))
    return world


#: Bounded sensing noise with a step of delay, and bounded actuation noise (the
#: unicycle has no bound under actuation noise, docs/dynamics.md: it gets none).
NOISE = {"position_noise": 0.01, "noise_bound": 0.02, "delay": 1, "actuation_noise": 0.002, "actuation_bound": 0.004}

COMBINED = st.tuples(
    st.integers(0, 2**31 - 1),
    st.sampled_from([3, 5]),  # pursuers
    st.sampled_from([1, 2, 3]),  # evaders
    st.sampled_from([0, 10]),  # obstacles
    st.sampled_from(["triple", "unicycle"]),
    st.sampled_from([None, 1.0, 1.5]),  # R_s as a multiple of the model's minimum (None: unlimited)
    st.booleans(),  # noise with its declared bound
)


@settings(max_examples=14, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(COMBINED)
def test_every_model_with_several_evaders_sensing_and_noise_never_collides(scene):
    seed, n, m, obstacles, dynamics, factor, noisy = scene
    unc = None
    clearance = 0.0
    if noisy:
        noise = NOISE | ({"actuation_noise": 0.0} if dynamics == "unicycle" else {})
        needed, _ = needed_error_bound(Uncertainty(**noise), dynamics, 0.1, 1.5)  # random_scene's fastest team
        unc = noise | {"error_bound": needed}
        clearance = needed if noise["actuation_noise"] else 0.0  # the argument's premise: starts clear by β
    rng = np.random.default_rng(seed)
    side = 8.0 + 0.6 * obstacles**0.5
    # Under actuation noise the argument needs starts clear by β: near-contact starts
    # only without it (random_scene widens the pursuers' buffers by ``clearance`` alone).
    sc = random_scene(rng, n, obstacles, side=side, max_time=4.0, evaders=m, clearance=clearance,
                      near_contact=clearance == 0.0)
    if clearance:
        E, r = sc.evader.positions, sc.evader.radii
        gaps = np.linalg.norm(E[:, None] - E[None], axis=2) - (r[:, None] + r[None]) + 3 * np.eye(m)
        to_obstacles = [shapely.distance(shapely.Polygon(o), shapely.points(E)) - r for o in sc.obstacles]
        assume(gaps.min() >= 2 * clearance and min((d.min() for d in to_obstacles), default=1.0) >= clearance)
    sc = dataclasses.replace(
        sc, dynamics=dynamics, uncertainty=None if unc is None else Uncertainty(**unc), mpc=None
    )
    if factor is not None:
        sc = dataclasses.replace(sc, sensing=SensingRange(minimum_sensing_range(sc)[0] * factor, "neighbours"))
    world = run_world(sc, seed, dynamics)
    traj = world.trajectory()
    assert_trajectory_safe(traj)
    if m > 1:
        assert_evaders_safe(traj, held=world.evader_radii)
    metrics = compute_metrics(traj, world.scene.obstacles)
    assert metrics.collisions == 0 and not metrics.evader_collisions


def test_a_captured_triple_integrator_evader_stops_and_is_kept_clear_of():
    """multi-fig5 as triple integrators, through captures: every evader that leaves the
    game stands still from then on, and its disc (shrunk to the pursuers' committed
    plans) is never entered."""
    sc = load_scenario("multi-fig5", seed=1)
    sc = dataclasses.replace(sc, obstacles=sc.obstacles[:6], max_time=14.0)
    world = run_world(sc, 1, "triple")
    traj = world.trajectory()
    assert (traj.evader_status[-1] != 0).any(), "the run should see a capture"
    assert_trajectory_safe(traj)
    assert_evaders_safe(traj, held=world.evader_radii)
    assert (world.evader_radii <= sc.evader.radii).all()


def test_held_discs_cut_the_triple_integrator_like_obstacles():
    """A pursuer flying straight at a held disc brakes before it (the disc's line), and a
    plan it does not know of is not cut (the known mask)."""
    from encircle.control.triple import TripleIntegratorMover
    from encircle.core import Plan

    mover = TripleIntegratorMover(np.array([[0.0, 0.0], [0.0, 3.0]]), 1.0, 0.1, radii=np.full(2, 0.15))
    big = np.array([[-50.0, 50.0, 50.0, -50.0], [-50.0, -50.0, 50.0, 50.0]])
    plan = Plan(np.array([[4.0, 0.0], [0.0, 3.0]]), np.stack([big, big]), np.array([4, 4]))
    disc = np.array([[2.0, 0.0, 0.3]])
    xs = []
    for _ in range(60):
        mover.move(plan, held=disc)
        xs.append(mover.positions[0, 0])
    assert max(xs) <= 2.0 - 0.3 - 0.15 + 1e-9 and max(xs) > 1.4  # up to the disc's buffer, not into it

    # Two robots heading for the same point: with each other's plans they stop apart,
    # without (known all False) they do not (that is what the minimum range rules out).
    for known, apart in ((None, True), (np.zeros((2, 2), dtype=bool), False)):
        mover = TripleIntegratorMover(np.array([[0.0, 0.0], [2.0, 0.0]]), 1.0, 0.1, radii=np.full(2, 0.15))
        goals = np.array([[1.0, 0.0], [1.0, 0.0]])
        for _ in range(40):
            mover.move(Plan(goals, np.stack([big, big]), np.array([4, 4])), known=known)
        gap = np.linalg.norm(mover.positions[0] - mover.positions[1])
        assert (gap >= 0.3 - 1e-9) == apart


def test_the_minimum_range_of_the_triple_integrator_covers_its_horizon():
    strip = {
        "dt": 0.1, "max_time": 5.0, "capture_radius": 1.0,
        "world": {"xmin": 0, "ymin": 0, "xmax": 20, "ymax": 20},
        "pursuers": {"radius": 0.15, "max_speed": 1.0, "positions": [[2, 2], [3, 2], [2, 3]]},
        "evaders": {"radius": 0.15, "max_speed": 0.9, "positions": [[15, 15], [17, 17]]},
        "dynamics": "triple",
    }
    low, why = minimum_sensing_range(scenario_from_dict(strip))
    N = MPCSettings().horizon_steps
    assert low == pytest.approx(2 * 1.0 * N * 0.1 + 0.3) and "two pursuers' plans" in why
    low20, _ = minimum_sensing_range(scenario_from_dict(strip | {"mpc": {"horizon_steps": 20}}))
    assert low20 == pytest.approx(2 * 1.0 * 20 * 0.1 + 0.3)
    # a declared error bound inflates every radius: 2β more
    unc = {"actuation_noise": 0.01, "actuation_bound": 0.02, "error_bound": 0.02}
    low_u, why_u = minimum_sensing_range(scenario_from_dict(strip | {"uncertainty": unc}))
    assert low_u == pytest.approx(low + 0.04) and "error_bound 0.02" in why_u
    single = minimum_sensing_range(scenario_from_dict(strip | {"dynamics": "single", "uncertainty": unc}))[0]
    assert single == pytest.approx(2 * 0.1 + 0.3 + 0.04)
    with pytest.raises(InputError, match=r"^sensing.range: 2 m is below the safe minimum 2.3 m \(two pursuers' plans"):
        scenario_from_dict(strip | {"sensing": {"range": 2.0}})
    scenario_from_dict(strip | {"sensing": {"range": 2.3}})  # exactly the minimum: accepted


def test_one_evader_sensing_draws_are_unchanged():
    """The (m, 2) sensing model draws one evader's noise exactly as the one-evader one."""
    u = Uncertainty(position_noise=0.05, noise_bound=0.08, delay=1)
    P = np.array([[0.0, 0.0], [1.0, 2.0], [3.0, -1.0]])
    e = np.array([5.0, 5.0])
    one, several = Sensing(u, np.random.default_rng(3)), Sensing(u, np.random.default_rng(3))
    for k in range(4):
        a = one.sense(P + k, e - k)
        b = several.sense(P + k, (e - k)[None, :])
        assert a[1].shape == (2,) and b[1].shape == (1, 2)
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1][0])
    draws = Sensing(u, np.random.default_rng(3)).sense(P, np.array([e, e + 1.0]))
    assert draws[1].shape == (2, 2) and not np.array_equal(draws[1][0], draws[1][1])


def test_a_short_error_bound_still_warns_under_several_evaders_and_sensing():
    sc = load_scenario("multi", seed=0)
    sc = dataclasses.replace(sc, sensing=SensingRange(6.0))
    with pytest.warns(ErrorBoundWarning, match=r"error_bound: 0.14 or more"):
        World(sc, uncertainty={"position_noise": 0.02, "noise_bound": 0.04, "error_bound": 0.04, "delay": 1})
    assert math.isfinite(minimum_sensing_range(sc)[0])


def test_hull_distances_match_shapely_and_shrink_the_held_disc():
    from encircle.control.tails import hull_distances
    from encircle.sim.outcomes import held_radius

    rng = np.random.default_rng(5)
    tails = rng.normal(size=(20, 31, 2)) * rng.uniform(0.01, 2.0, size=(20, 1, 1))
    for x, y in rng.normal(scale=1.5, size=(10, 2)):
        got = hull_distances(tails, x, y)
        want = [shapely.distance(shapely.MultiPoint(t).convex_hull, shapely.Point(x, y)) for t in tails]
        assert np.allclose(got, want, atol=1e-12, rtol=0)
    # A pursuer at (0, 0) whose committed plan runs to (1, 0), an evader captured at (1.5, 0):
    # the disc is the gap to the plan (0.5 − r), not to the position (1.5 − r).
    plan = np.zeros((1, 31, 2))
    plan[0, :, 0] = np.linspace(0.0, 1.0, 31)
    radii = np.array([0.15])
    at = np.array([1.5, 0.0])
    assert held_radius(plan[:, 0], radii, at, 2.0) == pytest.approx(1.5 - 0.15)
    assert held_radius(plan[:, 0], radii, at, 2.0, plan) == pytest.approx(0.5 - 0.15)
    assert held_radius(plan[:, 0], radii, at, 2.0, plan[:, :1]) == pytest.approx(1.5 - 0.15)
