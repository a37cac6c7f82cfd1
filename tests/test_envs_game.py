"""The game behind the environments: it replays simulate, is deterministic per seed,
and its observations, rewards and safe actions mean what the docs say."""

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("gymnasium")

import encircle
from encircle.envs import EnvConfig, EvaderEnv, PursuitGame, parallel_env
from encircle.errors import InputError


def _expert_episode(scenario, learners, seed, config=None):
    env = parallel_env(scenario, learners, config)
    env.reset(seed=seed)
    rewards = []
    while env.agents:
        _, r, *_ = env.step({a: env.game.default_velocity(a) for a in env.agents})
        rewards.append(r)
    return env.game, rewards


@pytest.mark.parametrize(
    "scenario, seed, learners",
    [
        ("forest", 0, ["pursuer_0", "evader_0"]),
        ("fig5", 3, ["pursuer_1", "pursuer_2"]),
        ("tunnel", 0, ["pursuer_0", "pursuer_1", "pursuer_2", "pursuer_3", "evader_0"]),
    ],
)
def test_expert_actions_replay_simulate(scenario, seed, learners):
    ref = encircle.simulate(scenario, seed=seed).trajectory
    game, rewards = _expert_episode(scenario, learners, seed)
    traj = game.trajectory()
    assert traj.steps == ref.steps
    np.testing.assert_allclose(traj.pursuers, ref.pursuers, rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj.evader, ref.evader, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(traj.phase[:-1], ref.phase[:-1])
    m, m_ref = encircle.compute_metrics(traj), encircle.compute_metrics(ref)
    assert (m.outcome, m.capture_time) == (m_ref.outcome, m_ref.capture_time)
    # Rewards: the time cost each step, then the capture bonus (defaults 0.01 and 10).
    if m.captured:
        last = rewards[-1]
        for a in learners:
            expected = -10.0 + 0.01 if a == "evader_0" else 10.0 - 0.01
            assert last[a] == pytest.approx(expected)
        assert rewards[0][learners[0]] == pytest.approx(0.01 if learners[0] == "evader_0" else -0.01)


def _random_rollout(seed, steps=60, scenario="fig5"):
    env = parallel_env(scenario, ["pursuer_0", "evader_0"], EnvConfig(max_time=20.0))
    obs, _ = env.reset(seed=seed)
    for i, a in enumerate(env.agents):
        env.action_space(a).seed(seed + i)
    out = [np.concatenate([obs[a] for a in sorted(obs)])]
    for _ in range(steps):
        if not env.agents:
            break
        obs, *_ = env.step({a: env.action_space(a).sample() for a in env.agents})
        out.append(np.concatenate([obs[a] for a in sorted(obs)]) if obs else np.zeros(0))
    return out


def test_same_seed_same_episode_other_seed_other_episode():
    a, b, c = _random_rollout(5), _random_rollout(5), _random_rollout(6)
    assert len(a) == len(b) and all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not np.array_equal(a[0], c[0])  # fig5 draws its layout from the seed


def test_reset_without_seed_follows_the_last_seed():
    env = parallel_env("fig5", ["evader_0"])
    env.reset(seed=11)
    first = env.reset()[0]["evader_0"]
    env.reset(seed=11)
    again = env.reset()[0]["evader_0"]
    np.testing.assert_array_equal(first, again)


def test_observation_layout_by_hand():
    game = PursuitGame("forest", ["pursuer_2"], EnvConfig(obstacle_slots=3))
    game.reset(0)
    shapely = pytest.importorskip("shapely")
    sc = game.scenario
    n = sc.pursuers.size
    obs = game.observation("pursuer_2").astype(np.float64)
    p = sc.pursuers.positions[2]
    np.testing.assert_allclose(obs[0:2], p, atol=1e-5)
    np.testing.assert_array_equal(obs[2:4], 0.0)  # nothing has moved yet
    others = np.vstack([np.delete(sc.pursuers.positions, 2, axis=0), sc.evader.positions]) - p
    np.testing.assert_allclose(obs[4 : 4 + 2 * n].reshape(-1, 2), others, atol=1e-5)
    slots = obs[4 + 2 * n : 4 + 2 * n + 9].reshape(3, 3)
    dist = sorted(shapely.Polygon(o).distance(shapely.Point(p)) for o in sc.obstacles)
    np.testing.assert_allclose(np.hypot(slots[:, 0], slots[:, 1]), dist[:3], atol=1e-5)
    np.testing.assert_array_equal(slots[:, 2], 1.0)
    w = sc.world
    walls = obs[4 + 2 * n + 9 : 4 + 2 * n + 13]
    np.testing.assert_allclose(walls, [p[0] - w.xmin, w.xmax - p[0], p[1] - w.ymin, w.ymax - p[1]], atol=1e-5)
    d_e = encircle.geometry.encirclement_distance(sc.pursuers.positions, sc.evader.positions[0])
    assert obs[-2] == pytest.approx(d_e, abs=1e-5)
    assert obs[-1] == 1.0
    # After one step: the velocity entry is the step taken over Δt.
    game.step({"pursuer_2": np.array([0.5, -0.25])})
    obs = game.observation("pursuer_2")
    np.testing.assert_allclose(obs[2:4], [0.5, -0.25], atol=1e-5)
    np.testing.assert_allclose(obs[0:2], p + np.array([0.5, -0.25]) * sc.dt, atol=1e-5)


def test_actions_are_clipped_to_top_speed():
    game = PursuitGame("open", ["evader_0"])
    game.reset(0)
    e0 = game.evader.copy()
    game.step({"evader_0": np.array([30.0, 40.0])})
    step = game.evader - e0
    np.testing.assert_allclose(step, np.array([0.6, 0.8]) * game.scenario.evader.max_speed * game.scenario.dt)


def _random_pursuers(safe, seed=0, steps=150):
    learners = ["pursuer_0", "pursuer_1", "pursuer_2", "pursuer_3"]
    env = parallel_env(
        "fig5", learners, EnvConfig(safe_actions=safe, max_time=steps * 0.1, scenario_params={"obstacles": 32})
    )
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    rejected = 0
    while env.agents:
        _, _, _, _, infos = env.step({a: rng.uniform(-1, 1, 2) for a in env.agents})
        rejected += sum(i["collision"] for i in infos.values())
    return encircle.compute_metrics(env.game.trajectory()), rejected


def test_safe_actions_keep_random_learners_collision_free():
    m, rejected = _random_pursuers(safe=True)
    assert m.collisions == 0 and rejected == 0
    # Unsafe learners are stopped before overlapping anything, and penalised for it.
    m, rejected = _random_pursuers(safe=False, seed=1, steps=400)
    assert m.collisions == 0


def test_rejected_move_is_penalised():
    game = PursuitGame("forest", ["pursuer_0"])
    game.reset(0)
    p = game.pursuers[0].copy()
    # Drive straight at the nearest obstacle until a move is rejected.
    slots = game.observation("pursuer_0")[4 + 2 * 7 : 4 + 2 * 7 + 3]
    heading = slots[:2] / np.hypot(*slots[:2])
    for _ in range(200):
        reward = game.step({"pursuer_0": heading})["pursuer_0"]
        if game.rejected["pursuer_0"]:
            break
    assert game.rejected["pursuer_0"]
    assert reward == pytest.approx(-0.01 - 1.0)
    assert not np.array_equal(game.pursuers[0], p)


def test_bad_input_is_named():
    with pytest.raises(InputError, match="pursuer_9"):
        parallel_env("forest", ["pursuer_9"])
    with pytest.raises(InputError, match="obstacle_slots"):
        EnvConfig(obstacle_slots=-1)
    env = EvaderEnv("forest")
    env.reset(seed=0)
    with pytest.raises(InputError, match="evader_0"):
        env.step(np.array([np.nan, 0.0]))


@pytest.mark.parametrize("dynamics", ["unicycle", "triple"])
def test_other_dynamics_keep_random_learners_safe(dynamics):
    from encircle.control import MOVERS

    if dynamics not in MOVERS:
        pytest.fail(f"mover {dynamics!r} is not registered")
    env = parallel_env("forest", ["pursuer_0", "pursuer_1", "evader_0"], EnvConfig(dynamics=dynamics, max_time=6.0))
    obs, _ = env.reset(seed=2)
    rng = np.random.default_rng(2)
    while env.agents:
        obs, *_ = env.step({a: rng.uniform(-1, 1, 2) for a in env.agents})
        for a, o in obs.items():
            assert env.observation_space(a).contains(o)
    m = encircle.compute_metrics(env.game.trajectory())
    assert m.collisions == 0 and env.game.k == 60


@pytest.mark.parametrize(
    "dynamics, uncertainty",
    [
        ("single", None),
        ("triple", None),
        ("single", {"position_noise": 0.05, "noise_bound": 0.1, "error_bound": 0.15, "actuation_noise": 0.01,
                    "actuation_bound": 0.05, "delay": 1, "drop_probability": 0.2}),
        ("unicycle", {"position_noise": 0.02, "noise_bound": 0.04, "error_bound": 0.04}),
    ],
)
def test_a_game_without_learners_is_simulate(dynamics, uncertainty):
    """The game steps the same World as simulate: with nobody learning, the episode is the
    simulated trial bit for bit, for every model and under a scenario's uncertainty."""
    import dataclasses

    from encircle.world.uncertainty import uncertainty_from_dict

    sc = dataclasses.replace(encircle.load_scenario("fig5", seed=4), dynamics=dynamics, max_time=8.0)
    if uncertainty:
        sc = dataclasses.replace(sc, uncertainty=uncertainty_from_dict(uncertainty))
    ref = encircle.simulate(sc, seed=4).trajectory
    game = PursuitGame(sc, learners=())
    game.reset(4)
    while not game.done:
        game.step({})
    got = game.trajectory()
    assert got.steps == ref.steps and game.outcome == encircle.compute_metrics(ref).outcome
    np.testing.assert_array_equal(got.pursuers, ref.pursuers)
    np.testing.assert_array_equal(got.evader, ref.evader)
    np.testing.assert_array_equal(got.encirclement_distance, ref.encirclement_distance)
    np.testing.assert_array_equal(got.phase, ref.phase)
    np.testing.assert_array_equal(got.box, ref.box)


def test_learners_under_uncertainty_stay_safe_and_deterministic():
    import dataclasses

    from encircle.world.uncertainty import uncertainty_from_dict

    u = uncertainty_from_dict({"position_noise": 0.03, "noise_bound": 0.06, "error_bound": 0.06})
    sc = dataclasses.replace(encircle.load_scenario("forest"), uncertainty=u)
    runs = []
    for _ in range(2):
        env = parallel_env(sc, ["pursuer_0", "evader_0"], EnvConfig(max_time=8.0, safe_actions=True))
        env.reset(seed=3)
        rng = np.random.default_rng(3)
        while env.agents:
            env.step({a: rng.uniform(-1, 1, 2) for a in env.agents})
        runs.append(env.game.trajectory())
    assert np.array_equal(runs[0].pursuers, runs[1].pursuers)
    assert encircle.compute_metrics(runs[0]).collisions == 0
