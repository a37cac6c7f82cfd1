"""The global state holds what its layout says, and the shaped rewards are the progress
in d_c and d_e that the docs define, recomputed from the recorded trajectory."""

import numpy as np
import pytest

pytest.importorskip("gymnasium")

import encircle
from encircle.envs import EnvConfig, PursuitGame, Rewards
from encircle.errors import InputError


def _random_steps(game, steps, seed):
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        if game.done:
            break
        game.step({name: rng.uniform(-1.0, 1.0, 2) for name in game.learners})


def test_state_layout_by_hand():
    shapely = pytest.importorskip("shapely")
    config = EnvConfig(scenario_params={"obstacles": 5}, state_obstacles=7)
    game = PursuitGame("fig5", ["pursuer_0", "evader_0"], config)
    game.reset(3)
    _random_steps(game, 4, 3)
    sc, n = game.scenario, game.scenario.pursuers.size
    R, K = n + 1, game.state_vertices
    traj = game.trajectory()
    state = game.state().astype(np.float64)
    assert state.shape == (4 * R + 2 + 7 * (1 + 2 * K),)
    positions = np.vstack([traj.pursuers[-1], traj.evader[-1]])
    np.testing.assert_allclose(state[: 2 * R].reshape(R, 2), positions, atol=1e-5)
    before = np.vstack([traj.pursuers[-2], traj.evader[-2]])
    np.testing.assert_allclose(state[2 * R : 4 * R].reshape(R, 2), (positions - before) / sc.dt, atol=1e-4)
    d_e = encircle.geometry.encirclement_distance(traj.pursuers[-1], traj.evader[-1])
    assert state[4 * R] == pytest.approx(d_e, abs=1e-5)
    assert state[4 * R + 1] == pytest.approx(1.0 - 4 / game.max_steps)
    slots = state[4 * R + 2 :].reshape(7, 1 + 2 * K)
    np.testing.assert_array_equal(slots[:5, 0], 1.0)
    np.testing.assert_array_equal(slots[5:], 0.0)  # empty slots
    for slot, polygon in zip(slots, sc.obstacles):
        vertices = slot[1:].reshape(K, 2)
        # Padding repeats a vertex: the same polygon (to float32 round-off of the coordinates).
        got, want = shapely.Polygon(vertices), shapely.Polygon(polygon)
        assert got.symmetric_difference(want).area <= 1e-5 * want.area
        np.testing.assert_allclose(vertices[: len(polygon)], polygon, atol=1e-5)


def test_state_bounds_hold_and_size_is_fixed_across_layouts():
    game = PursuitGame("fig5", ["evader_0"], EnvConfig(scenario_params={"obstacles": 6}))
    low, high = game.state_bounds()
    for seed in range(5):
        game.reset(seed)
        _random_steps(game, 10, seed)
        s = game.state()
        assert s.shape == low.shape and np.all(low <= s) and np.all(s <= high)


def test_state_too_small_is_named():
    game = PursuitGame("fig5", ["evader_0"], EnvConfig(scenario_params={"obstacles": 6}, state_obstacles=2))
    with pytest.raises(InputError, match="state_obstacles"):
        game.reset(0)
    game = PursuitGame("fig5", ["evader_0"], EnvConfig(scenario_params={"obstacles": 6}, state_vertices=2))
    with pytest.raises(InputError, match="state_vertices"):
        game.reset(0)
    with pytest.raises(InputError, match="state_obstacles"):
        EnvConfig(state_obstacles=-1)
    with pytest.raises(InputError, match=r"rewards\.capture_progress"):
        Rewards(capture_progress=float("nan"))


def _episode(rewards, learners, seed=2):
    game = PursuitGame("fig5", learners, EnvConfig(rewards=rewards, scenario_params={"obstacles": 4}, max_time=12.0))
    game.reset(seed)
    rng = np.random.default_rng(seed)
    out = []
    while not game.done:
        out.append(game.step({name: rng.uniform(-1.0, 1.0, 2) for name in learners}))
    return game, out


def test_shaped_rewards_are_the_progress_in_d_c_and_d_e():
    learners = ["pursuer_0", "pursuer_2", "evader_0"]
    w_c, w_e = 0.5, 0.25
    plain_game, plain = _episode(Rewards(), learners)
    shaped_game, shaped = _episode(Rewards(capture_progress=w_c, encircle_progress=w_e), learners)
    traj = shaped_game.trajectory()
    np.testing.assert_array_equal(traj.pursuers, plain_game.trajectory().pursuers)  # shaping moves nothing
    # The oracle: d_c and d_e of every recorded sample, recomputed.
    d_c = np.hypot(*(traj.pursuers - traj.evader[:, None, :]).transpose(2, 0, 1)).min(axis=1)
    d_e = np.array([encircle.geometry.encirclement_distance(P, e) for P, e in zip(traj.pursuers, traj.evader)])
    progress = w_c * (d_c[:-1] - d_c[1:]) + w_e * (d_e[:-1] - d_e[1:])
    assert len(shaped) == len(progress) > 10
    for k, (r, r0) in enumerate(zip(shaped, plain)):
        for name in learners:
            sign = -1.0 if name == "evader_0" else 1.0
            assert r[name] - r0[name] == pytest.approx(sign * progress[k], abs=1e-9)
    # Potential-based: over the episode it adds Φ(end) − Φ(start), Φ = −w_c·d_c − w_e·d_e.
    total = sum(r["pursuer_0"] - r0["pursuer_0"] for r, r0 in zip(shaped, plain))
    assert total == pytest.approx(w_c * (d_c[0] - d_c[-1]) + w_e * (d_e[0] - d_e[-1]), abs=1e-9)


def test_default_rewards_are_the_unshaped_ones():
    """No shaping by default: the time cost each step and the end bonus, exactly."""
    assert not Rewards().shaped
    game, rewards = _episode(Rewards(), ["evader_0"], seed=1)
    assert game.outcome == "captured"
    assert all(r["evader_0"] == 0.01 for r in rewards[:-1])
    assert rewards[-1]["evader_0"] == 0.01 - 10.0
