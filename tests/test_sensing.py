"""Limited sensing and communication (issue 15, docs/sensing.md): the ``sensing`` key and
its checks, what each robot knows, the safety guarantee over random scenes (checked from
the recorded trajectory with shapely), the unlimited run reproduced bit for bit by a range
wider than the arena, and search and re-acquisition."""

from __future__ import annotations

import dataclasses
import json
import re

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scenes import random_scene
from test_safety import assert_trajectory_safe
from test_several_evaders import assert_evaders_safe

import encircle
from encircle.cli import cli
from encircle.errors import InputError
from encircle.sim.loop import World
from encircle.world import load_scenario
from encircle.world.parsing import scenario_from_dict
from encircle.world.sensing_range import SensingRange, minimum_sensing_range


def _with(sc, range_, communication="none"):
    return dataclasses.replace(sc, sensing=SensingRange(range_, communication))


def _arrays(traj):
    keys = ["pursuers", "evader", "phase", "box", "encirclement_distance", "t"]
    if traj.evaders is not None:
        keys += ["evaders", "evader_status", "assignment", "group_phase", "group_box"]
    return {k: getattr(traj, k) for k in keys}


# -- the key and its checks -----------------------------------------------------------------

STRIP = {
    "dt": 0.1,
    "max_time": 30.0,
    "capture_radius": 1.0,
    "world": {"xmin": 0, "ymin": 0, "xmax": 20, "ymax": 20},
    "pursuers": {"radius": 0.15, "max_speed": 1.0, "positions": [[2, 2], [3, 2], [2, 3], [3, 3]]},
    "evader": {"radius": 0.15, "max_speed": 0.9, "position": [17, 17], "strategy": "static"},
}


@pytest.mark.parametrize(
    "sensing, message",
    [
        ({"range": -1}, "sensing.range: must be positive"),
        ({"range": "far"}, "sensing.range: expected a number"),
        ({"rnage": 4}, "sensing.rnage: unknown key; did you mean 'range'"),
        ({"range": 4, "communication": "all"}, "sensing.communication: expected 'none' or 'neighbours' or"),
        ({"range": 0.45}, "sensing.range: 0.45 m is below the safe minimum 0.5 m (two pursuers: 2·v_p·dt"),
    ],
)
def test_bad_sensing_is_named(sensing, message):
    with pytest.raises(InputError, match="^" + re.escape(message)):
        scenario_from_dict(STRIP | {"sensing": sensing})


def test_the_minimum_range_is_the_closest_pair_a_step_can_close():
    sc = scenario_from_dict(STRIP | {"sensing": {"range": 0.5}})  # exactly the minimum: accepted
    low, why = minimum_sensing_range(sc)
    assert low == pytest.approx(2 * 1.0 * 0.1 + 0.15 + 0.15) and "two pursuers" in why
    fast = dict(STRIP, evader=dict(STRIP["evader"], max_speed=3.0))
    low, why = minimum_sensing_range(scenario_from_dict(fast))
    assert low == pytest.approx((1.0 + 3.0) * 0.1 + 0.3) and "a pursuer and an evader" in why


def test_sensing_refuses_below_its_model_minimum():
    # the triple integrator and uncertainty run (tests/test_models_compose.py), above their minimum
    scenario_from_dict(STRIP | {"sensing": {"range": 4}, "dynamics": "triple"})
    scenario_from_dict(STRIP | {"sensing": {"range": 4}, "uncertainty": {"delay": 1}})
    with pytest.raises(InputError, match="^sensing.range: 0.5 m is below the safe minimum 2.3 m"):
        scenario_from_dict(STRIP | {"sensing": {"range": 0.5}, "dynamics": "triple"})


def test_every_strategy_plans_from_its_own_view():
    """Every pursuer and evader strategy plays under limited sensing; with a range wider
    than the arena each plans exactly as with global information."""
    from encircle.strategies.base import strategy_names

    evaders = [e for e in strategy_names("evader") if e not in ("policy", "waypoints")]
    for seed, (pursuers, evader) in enumerate(zip(strategy_names("pursuer"), evaders * 2)):
        sc = load_scenario("fig5", seed=seed, sensing_range=3)
        result = encircle.simulate(sc, pursuers, evader, seed=seed, max_time=4.0)
        assert result.metrics.collisions == 0, (pursuers, evader)
        assert_trajectory_safe(result.trajectory)
        wide = load_scenario("fig5", seed=seed, sensing_range=1000)
        limited = encircle.simulate(wide, pursuers, evader, seed=seed, max_time=4.0).trajectory
        unlimited = encircle.simulate(load_scenario("fig5", seed=seed), pursuers, evader, seed=seed, max_time=4.0)
        unlimited = unlimited.trajectory
        assert np.array_equal(limited.pursuers, unlimited.pursuers), (pursuers, evader)
        assert np.array_equal(limited.evader, unlimited.evader), (pursuers, evader)


def test_the_key_round_trips_and_reaches_the_command_line(tmp_path):
    sc = scenario_from_dict(STRIP | {"sensing": {"range": 4, "communication": "multi-hop"}})
    assert scenario_from_dict(sc.to_dict()).sensing == sc.sensing
    assert "sensing" not in scenario_from_dict(STRIP).to_dict()
    runner = CliRunner()
    out = runner.invoke(cli, ["run", "fig5", "--sensing", "range=4", "--sensing", "communication=neighbours", "--json"])
    assert out.exit_code == 0, out.output
    assert json.loads(out.stdout)["collisions"] == 0
    by_param = runner.invoke(cli, ["run", "fig5", "--param", "sensing_range=4", "--param", "communication=neighbours",
                                   "--json"])
    assert by_param.exit_code == 0, by_param.output
    assert json.loads(by_param.stdout) | {"planner_ms_per_step": 0} == json.loads(out.stdout) | {
        "planner_ms_per_step": 0
    }
    bad = runner.invoke(cli, ["run", "fig5", "--sensing", "range=0.2"])
    assert bad.exit_code == 2 and "sensing.range: 0.2 m is below the safe minimum" in bad.output
    bad = runner.invoke(cli, ["run", "fig5", "--sensing", "mode=x"])
    assert bad.exit_code == 2 and "sensing.mode: unknown key" in bad.output
    listed = json.loads(runner.invoke(cli, ["scenarios", "--json"]).stdout)
    assert all({"sensing_range", "communication"} <= set(r["params"]) for r in listed)


# -- what each robot knows -----------------------------------------------------------------


def _chain(communication):
    """Four pursuers 3 m apart on a line, R_s = 4 m: each senses its neighbours only; the
    evader is within range of the last alone."""
    d = STRIP | {
        "pursuers": {"radius": 0.15, "max_speed": 1.0, "positions": [[2, 10], [5, 10], [8, 10], [11, 10]]},
        "evader": {"radius": 0.15, "max_speed": 0.9, "position": [13, 12]},
        "obstacles": [[[1, 13], [3, 13], [2, 14.5]]],
        "sensing": {"range": 4, "communication": communication},
    }
    return World(scenario_from_dict(d)).observe()


@pytest.mark.parametrize(
    "communication, knows_evader, knows_pursuer_3",
    [
        ("none", [False, False, False, True], [False, False, True, True]),
        ("neighbours", [False, False, True, True], [False, True, True, True]),
        ("multi-hop", [True, True, True, True], [True, True, True, True]),
    ],
)
def test_communication_spreads_what_is_sensed(communication, knows_evader, knows_pursuer_3):
    obs = _chain(communication)
    assert [v.obs is not None for v in obs.views] == knows_evader
    assert [3 in v.members for v in obs.views] == knows_pursuer_3
    for v in obs.views:
        assert np.array_equal(v.pursuers, obs.pursuers[v.members])
        if v.obs is not None:
            assert np.array_equal(v.obs.evader, obs.evader)  # sensed now: the true position
    # The obstacle is within 4 m of pursuer 0 alone: known to the others only through it.
    counts = [int(v.obstacles[0]) for v in obs.views]
    assert counts[0] == 1 and counts[3] == (1 if communication == "multi-hop" else 0)
    # The evader senses pursuer 3 alone (2.83 m away), whatever the pursuers share.
    (ev,) = obs.evader_views
    assert ev.members.tolist() == [3]


def test_a_short_sighted_evader_stays_put_until_it_senses_a_pursuer():
    sc = scenario_from_dict(dict(STRIP, evader=dict(STRIP["evader"], strategy="voronoi-centroid"))
                            | {"sensing": {"range": 4}})
    result = encircle.simulate(sc, max_time=1.0)
    assert np.all(result.trajectory.evader == sc.evader.positions[0])
    moving = encircle.simulate(dataclasses.replace(sc, sensing=None), max_time=1.0)
    assert not np.all(moving.trajectory.evader == sc.evader.positions[0])


# -- safety ---------------------------------------------------------------------------------

LIMITED = st.tuples(
    st.integers(0, 2**31 - 1),
    st.sampled_from([3, 5, 8]),  # pursuers
    st.sampled_from([1, 1, 2, 3]),  # evaders
    st.sampled_from([0, 10, 25]),  # obstacles
    st.sampled_from([(0.0, 0.0), (1e4, -1e4)]),
    st.sampled_from([1.0, 1.05, 2.0, 4.0]),  # R_s as a multiple of the minimum
    st.sampled_from(["none", "neighbours", "multi-hop"]),
    st.sampled_from(["oa-ecbvc", "greedy", "am", "sh", "oavc", "blockade"]),
    st.sampled_from(["voronoi-centroid", "flee-nearest", "static", "gap-seeking", "random-walk", "predictive"]),
)


@settings(max_examples=150, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(LIMITED)
def test_limited_sensing_never_collides(scene):
    """From the minimum range up, with one or several evaders: no pursuer, evader or
    obstacle overlap beyond round-off (shapely, from the recorded trajectory)."""
    seed, n, m, obstacles, origin, factor, communication, pursuers, evader = scene
    rng = np.random.default_rng(seed)
    sc = random_scene(rng, n, obstacles, origin=origin, side=9.0 + 0.6 * obstacles**0.5, max_time=6.0, evaders=m)
    low, _ = minimum_sensing_range(sc)
    sc = _with(sc, low * factor, communication)
    result = encircle.simulate(sc, pursuers, evader, seed=seed)
    assert_trajectory_safe(result.trajectory)
    if m > 1:
        assert_evaders_safe(result.trajectory)
    assert result.metrics.collisions == 0 and not result.metrics.evader_collisions


def test_long_limited_runs_through_search_and_capture_are_safe():
    for seed in range(4):
        rng = np.random.default_rng(700 + seed)
        sc = random_scene(rng, 6, 15, side=14.0, max_time=40.0, evaders=1 + seed % 2)
        sc = _with(sc, minimum_sensing_range(sc)[0] * 3, ("none", "neighbours", "multi-hop", "none")[seed])
        result = encircle.simulate(sc, seed=seed)
        assert_trajectory_safe(result.trajectory)
        if sc.evader.size > 1:
            assert_evaders_safe(result.trajectory)


# -- a range wider than the arena is global information ------------------------------------


@pytest.mark.parametrize("name, seed", [("fig5", 0), ("fig5", 3), ("forest", 0), ("multi", 0), ("multi-fig5", 2)])
@pytest.mark.parametrize("communication", ["none", "multi-hop"])
def test_a_range_wider_than_the_arena_reproduces_the_unlimited_run(name, seed, communication):
    sc = load_scenario(name, seed=seed)
    wide = _with(sc, 100.0, communication)
    assert World(wide).observe().views is not None  # the limited-sensing path runs
    a = encircle.simulate(sc, seed=seed).trajectory
    b = encircle.simulate(wide, seed=seed).trajectory
    for key, value in _arrays(a).items():
        assert np.array_equal(value, _arrays(b)[key], equal_nan=True), key
    unlimited = encircle.simulate(_with(sc, None, communication), seed=seed).trajectory
    assert np.array_equal(unlimited.pursuers, a.pursuers)


# -- search and re-acquisition -------------------------------------------------------------


def test_pursuers_search_and_capture_an_evader_none_senses():
    sc = scenario_from_dict(STRIP | {"sensing": {"range": 3}})
    world = World(sc)
    assert all(v.obs is None for v in world.observe().views)  # 17 m away: nobody knows
    result = encircle.simulate(sc, max_time=120.0)
    assert result.metrics.captured
    # They spread out first: the team's spread grows beyond its start before the capture.
    P = result.trajectory.pursuers
    spread = np.hypot(*(P - P.mean(axis=1, keepdims=True)).transpose(2, 0, 1)).max(axis=1)
    assert spread.max() > 3 * spread[0]


def test_a_lost_evader_is_sought_where_it_was_last_known():
    sc = scenario_from_dict(STRIP | {"sensing": {"range": 3}})
    world = World(sc)
    knowledge = world.knowledge
    assert knowledge is not None
    knowledge.estimates[0, 0] = (6.0, 2.0)  # pursuer 0 remembers the evader 4 m east
    knowledge.remembered[0, 0] = True
    views = world.observe().views
    assert views[0].obs is not None and views[0].obs.evader.tolist() == [6.0, 2.0]
    assert not views[0].current[0] and all(v.obs is None for v in views[1:])


def test_the_evaders_range_is_set_apart_and_checked():
    sc = scenario_from_dict(STRIP | {"sensing": {"range": 8, "evader_range": 2}})
    assert scenario_from_dict(sc.to_dict()).sensing == sc.sensing
    assert sc.sensing.evaders == 2 and SensingRange(4).evaders == 4
    with pytest.raises(InputError, match=r"^sensing\.evader_range: 0\.3 m is below the safe minimum"):
        scenario_from_dict(STRIP | {"sensing": {"range": 8, "evader_range": 0.3}})
    near = STRIP | {"evader": dict(STRIP["evader"], position=[6.0, 6.0])}  # 3–4.2 m from the pursuers
    world = World(scenario_from_dict(near | {"sensing": {"range": 8, "evader_range": 2}}))
    obs = world.observe()
    assert len(obs.evader_views[0].members) == 0, "the evader senses within its own 2 m only"
    assert all(v.obs is not None for v in obs.views), "the pursuers sense it within their 8 m"
    both = World(scenario_from_dict(near | {"sensing": {"range": 8}})).observe()
    assert len(both.evader_views[0].members) == 4
    built = load_scenario("fig5", seed=0, sensing_range=5, evader_range=3)
    assert (built.sensing.range, built.sensing.evader_range) == (5, 3)
