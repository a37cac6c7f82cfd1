"""BatchWorld's fixed-size rows: a compiled restart of a built-in family equals packing
the builder's scenario in Python, and a partial restart leaves the other trials alone."""

import numpy as np

from encircle.batch import BatchWorld
from encircle.geometry.obstacles import unpack
from encircle.world import load_scenario
from encircle.world.builtin import layout_recipe

FIELDS = ("floats", "ints", "radii", "evader_radii", "window", "world", "pursuers", "evader", "fstate", "istate")


def _assert_same(fast: BatchWorld, slow: BatchWorld) -> None:
    a, b = fast.packed, slow.packed
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    for i in range(a.size):
        mine = unpack(a.packed[a.obstacle_start[i] : a.obstacle_start[i + 1]])
        theirs = unpack(b.packed[b.obstacle_start[i] : b.obstacle_start[i + 1]])
        for x, y in zip(mine, theirs):
            np.testing.assert_array_equal(x, y)


def test_compiled_restarts_are_the_builders_scenarios_through_partial_resets():
    params = {"obstacles": 10}
    fast = BatchWorld("forest-random", learners="evader", scenario_params=params)
    slow = BatchWorld(lambda s: load_scenario("forest-random", seed=s, **params), learners="evader")
    fast.reset(range(6))
    slow.reset(range(6))
    assert fast._layout is not None and slow._layout is None  # the compiled path, and the Python one
    _assert_same(fast, slow)
    rng = np.random.default_rng(1)
    restarted = 0
    for k in range(40):
        actions = rng.uniform(-1.0, 1.0, (6, 1, 2))
        fast.step(actions)
        slow.step(actions)
        which = np.flatnonzero((fast.codes != 0) | (rng.random(6) < 0.1))
        seeds = [100 + 6 * k + int(i) for i in which]
        if which.size:
            before = fast.pursuers.copy()
            fast.reset(seeds, which=which)
            slow.reset(seeds, which=which)
            others = np.setdiff1d(np.arange(6), which)
            np.testing.assert_array_equal(fast.pursuers[others], before[others])
            restarted += which.size
        _assert_same(fast, slow)
    assert restarted > 5
    built = load_scenario("forest-random", seed=fast.seeds[0], **params)
    assert np.array_equal(fast.scenario(0).obstacles[0], built.obstacles[0])


def test_a_larger_layout_grows_every_slot_and_keeps_the_others():
    world = BatchWorld("fig5", scenario_params={"obstacles": 0})
    world.reset([1, 2, 3])
    room = world._slots.room
    world._scenario_params = {"obstacles": 40}  # the next layouts need more room
    world._layout = layout_recipe("fig5", {"obstacles": 40}).arrays()
    world.reset([7], which=[1])
    assert world._slots.room > room
    p = world.packed
    assert unpack(p.packed[p.obstacle_start[1] : p.obstacle_start[2]]).offsets.shape[0] == 41
    assert unpack(p.packed[p.obstacle_start[0] : p.obstacle_start[1]]).offsets.shape[0] == 1


def test_seeds_beyond_int64_restart_through_pack():
    fast = BatchWorld("fig5", scenario_params={"obstacles": 5})
    slow = BatchWorld(lambda s: load_scenario("fig5", seed=s, obstacles=5))
    fast.reset([2**64 + 3, 4])
    slow.reset([2**64 + 3, 4])
    fast.reset([2**70], which=[1])
    slow.reset([2**70], which=[1])
    _assert_same(fast, slow)


def test_obstacles_beyond_the_state_slots_are_named_on_the_batch():
    import pytest

    from encircle.envs import EnvConfig, EvaderVectorEnv
    from encircle.errors import InputError

    config = EnvConfig(scenario_params={"obstacles": 4}, state_obstacles=2)
    with pytest.raises(InputError, match="state_obstacles: the scenario at seed 0 has 4 obstacles"):
        EvaderVectorEnv(2, "fig5", config, backend="batch").reset(seed=0)
