"""The environments with several evaders and under a sensing key: PettingZoo's and
Gymnasium's own checks, the replay of simulate, observations from each robot's own view
(checked against distances computed here from the true positions), per-evader rewards
and the vector environments' fallback to the games."""

import dataclasses
import re

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env
from gymnasium.vector import SyncVectorEnv
from pettingzoo.test import parallel_api_test, parallel_seed_test

import encircle
from encircle.envs import (
    BatchedParallelEnv,
    EnvConfig,
    EvaderEnv,
    EvaderVectorEnv,
    PursuitEnv,
    PursuitGame,
    evasion_v0,
    parallel_env,
    pursuit_evasion_v0,
)
from encircle.envs.vector import GameBatch
from encircle.errors import InputError
from encircle.world.sensing_range import SensingRange

SHORT = EnvConfig(max_time=4.0)


def _sensing(name="fig5", seed=1, range=4.0, communication="none", max_time=None):
    sc = encircle.load_scenario(name, seed=seed)
    return dataclasses.replace(
        sc, sensing=SensingRange(range, communication=communication), max_time=max_time or sc.max_time
    )


def test_conformance_with_several_evaders_and_under_sensing():
    parallel_api_test(pursuit_evasion_v0.parallel_env("multi-fig5", None, SHORT), num_cycles=50)
    env = evasion_v0.parallel_env("multi", SHORT)
    assert env.possible_agents == ["evader_0", "evader_1"] and env.metadata["name"] == "evasion_v0"
    parallel_api_test(env, num_cycles=50)
    parallel_api_test(parallel_env(_sensing(), ["pursuer_0", "pursuer_2", "evader_0"], SHORT), num_cycles=50)
    parallel_api_test(parallel_env(_sensing("multi-fig5"), ["pursuer_1", "evader_1"], SHORT), num_cycles=50)
    parallel_seed_test(lambda: parallel_env(_sensing("multi-fig5"), ["pursuer_1", "evader_1"], SHORT), num_cycles=30)
    for scenario in ("multi", _sensing()):
        check_env(EvaderEnv(scenario, SHORT), skip_render_check=True)
        check_env(PursuitEnv(scenario, SHORT), skip_render_check=True)


@pytest.mark.parametrize(
    "scenario, seed, learners",
    [
        ("multi-fig5", 0, ["pursuer_0", "pursuer_3", "evader_1"]),
        ("sensing", 0, ["pursuer_0", "pursuer_2", "evader_0"]),
        ("multi-sensing", 1, ["pursuer_1", "evader_0", "evader_1"]),
    ],
)
def test_expert_actions_replay_simulate(scenario, seed, learners):
    """Learners commanding their own strategies' velocities, everyone else planning from
    their own views: the episode is simulate's trial."""
    if scenario == "multi-fig5":
        sc = dataclasses.replace(encircle.load_scenario(scenario, seed=seed), max_time=8.0)
    elif scenario == "sensing":
        sc = _sensing(seed=seed, communication="neighbours", max_time=10.0)
    else:
        sc = _sensing("multi-fig5", seed=seed, range=5.0, max_time=8.0)
    ref = encircle.simulate(sc, seed=seed).trajectory
    env = parallel_env(sc, learners)
    env.reset(seed=seed)
    while env.agents:
        env.step({a: env.game.default_velocity(a) for a in env.agents})
    got = env.game.trajectory()
    assert got.steps == ref.steps
    np.testing.assert_allclose(got.pursuers, ref.pursuers, rtol=0, atol=1e-9)
    want = ref.evaders if ref.evaders is not None else ref.evader[:, None, :]
    have = got.evaders if got.evaders is not None else got.evader[:, None, :]
    np.testing.assert_allclose(have, want, rtol=0, atol=1e-9)
    assert env.game.outcome == encircle.compute_metrics(ref).outcome


def test_a_game_without_learners_is_simulate_in_every_combination():
    """Triple integrators, sensing noise, two evaders and a 6 m range with multi-hop
    communication at once: with nobody learning the episode is simulate's, bit for bit."""
    from encircle.world.uncertainty import uncertainty_from_dict

    u = uncertainty_from_dict({"position_noise": 0.02, "noise_bound": 0.04, "error_bound": 0.04})
    sc = _sensing("multi-fig5", seed=2, range=6.0, communication="multi-hop", max_time=3.0)
    sc = dataclasses.replace(sc, dynamics="triple", uncertainty=u)
    ref = encircle.simulate(sc, seed=2).trajectory
    game = PursuitGame(sc, learners=())
    game.reset(2)
    while not game.done:
        game.step({})
    got = game.trajectory()
    assert got.steps == ref.steps
    np.testing.assert_array_equal(got.pursuers, ref.pursuers)
    np.testing.assert_array_equal(got.evaders, ref.evaders)


def test_observations_come_from_each_robots_own_view():
    """No communication: robot a knows robot b now exactly when ‖p_a − p_b‖ ≤ R_s; a robot
    it knew is remembered where it last was, one it never knew is (0, 0) with flag −1."""
    R = 4.0
    game = PursuitGame(_sensing(range=R, max_time=6.0), ["pursuer_0"], EnvConfig(obstacle_slots=2))
    game.reset(1)
    n, names = game.n, game.names
    others = 2 * n  # one evader: R − 1 = n others
    base = 4 + others + 3 * 2 + 6
    last: dict[tuple[int, int], tuple[np.ndarray, int]] = {}
    seen = {"now": 0, "remembered": 0, "never": 0}
    for k in range(game.max_steps):
        P = np.vstack([game.pursuers, game.evaders])
        for a, name in enumerate(names):
            obs = game.observation(name).astype(np.float64)
            assert obs.shape == game.observation_bounds()[0].shape == (base + others + 2,)
            rel = obs[4 : 4 + others].reshape(-1, 2)
            flags = obs[base : base + others].reshape(-1, 2)
            for j, b in enumerate(c for c in range(len(names)) if c != a):
                if np.hypot(*(P[a] - P[b])) <= R:
                    last[a, b] = (P[b].copy(), k)
                    np.testing.assert_allclose(rel[j], P[b] - P[a], atol=1e-4)
                    assert tuple(flags[j]) == (1.0, 0.0)
                    seen["now"] += 1
                elif (a, b) in last:
                    where, when = last[a, b]
                    np.testing.assert_allclose(rel[j], where - P[a], atol=1e-4)
                    assert flags[j, 0] == 0.0 and flags[j, 1] == pytest.approx((k - when) * game.scenario.dt)
                    seen["remembered"] += 1
                else:
                    assert tuple(rel[j]) == (0.0, 0.0) and tuple(flags[j]) == (-1.0, 0.0)
                    seen["never"] += 1
        if game.done:
            break
        game.step({"pursuer_0": game.default_velocity("pursuer_0")})
    assert min(seen.values()) > 0, seen


def test_obstacles_out_of_range_are_remembered_not_told():
    shapely = pytest.importorskip("shapely")
    R = 3.0
    game = PursuitGame(_sensing(range=R, max_time=5.0), ["evader_0"], EnvConfig(obstacle_slots=3))
    game.reset(1)
    n = game.n
    start = 4 + 2 * n
    known: set[int] = set()
    rng = np.random.default_rng(0)
    while not game.done:
        e = game.evader
        polygons = [shapely.Polygon(o) for o in game.scenario.obstacles]
        now = {o for o, poly in enumerate(polygons) if poly.distance(shapely.Point(e)) <= R}
        known |= now
        obs = game.observation("evader_0").astype(np.float64)
        slots = obs[start : start + 9].reshape(3, 3)
        nearest = sorted(known, key=lambda o: polygons[o].distance(shapely.Point(e)))[:3]
        want = [polygons[o].distance(shapely.Point(e)) for o in nearest]
        np.testing.assert_allclose(np.hypot(slots[: len(want), 0], slots[: len(want), 1]), want, atol=1e-4)
        np.testing.assert_array_equal(slots[:, 2], [1.0] * len(want) + [0.0] * (3 - len(want)))
        np.testing.assert_array_equal(obs[-3:], [float(o in now) for o in nearest] + [0.0] * (3 - len(want)))
        game.step({"evader_0": rng.uniform(-1, 1, 2)})
    assert known


def test_each_evader_is_rewarded_for_its_own_capture():
    """end: count: evader k's capture pays −capture to k (which leaves the agents) and
    +capture to each pursuer, an escape +escape to k and −escape to each pursuer; the
    others play on (default rewards: capture = escape = 10, step = 0.01)."""
    sc = dataclasses.replace(encircle.load_scenario("multi-fig5", seed=0), end="count", max_time=30.0)
    env = pursuit_evasion_v0.parallel_env(sc)
    env.reset(seed=0)
    left = 0
    while env.agents:
        before = env.game.in_game.copy()
        _, rewards, terminations, _, _ = env.step({a: env.game.default_velocity(a) for a in env.agents})
        status = env.game.world.status
        captured = before & (status == 1)
        escaped = before & (status == 2)
        for k in np.flatnonzero(before):
            name = f"evader_{k}"
            assert rewards[name] == pytest.approx(0.01 - 10.0 * captured[k] + 10.0 * escaped[k])
            assert terminations[name] == bool(captured[k] or escaped[k] or env.game.done)
            assert (name in env.agents) == (not terminations[name])
        assert rewards["pursuer_0"] == pytest.approx(-0.01 + 10.0 * captured.sum() - 10.0 * escaped.sum())
        left += int(captured.sum() + escaped.sum())
    assert left == 2 and env.game.outcome in ("captured", "escaped")


def test_shaping_with_several_evaders_sums_each_evaders_progress():
    """Only the d_c shaping on: over 3 s (nobody caught yet) each evader's return is minus
    its own progress in d_c and each pursuer's the sum of every evader's, with d_c
    recomputed here from the recorded positions."""
    from encircle.envs import Rewards

    rewards = Rewards(capture=0.0, escape=0.0, collision=0.0, step=0.0, capture_progress=1.0)
    env = parallel_env("multi-fig5", ["pursuer_0", "evader_0", "evader_1"], EnvConfig(max_time=3.0, rewards=rewards))
    env.reset(seed=0)
    total = dict.fromkeys(env.agents, 0.0)
    while env.agents:
        _, r, *_ = env.step({a: env.game.default_velocity(a) for a in env.agents})
        for a, value in r.items():
            total[a] += value
    traj = env.game.trajectory()
    assert (traj.evader_status == 0).all()
    d_c = np.hypot(*(traj.pursuers[:, None, :, :] - traj.evaders[:, :, None, :]).transpose(3, 0, 1, 2)).min(axis=2)
    progress = d_c[0] - d_c[-1]  # (m,)
    assert total["pursuer_0"] == pytest.approx(progress.sum())
    assert [total["evader_0"], total["evader_1"]] == pytest.approx(list(-progress))


def test_the_evader_env_ends_when_evader_0_leaves_the_game():
    """Evader-v0 with several evaders: evader_0 learns; its episode ends when it is
    captured while the game goes on (end: count; seed 1: simulate catches evader_0 at
    step 86, evader_1 at step 221), with the capture's reward."""
    sc = dataclasses.replace(encircle.load_scenario("multi-fig5", seed=1), end="count", max_time=30.0)
    ref = encircle.simulate(sc, seed=1).trajectory
    first = int(np.argmax(ref.evader_status[:, 0] != 0))
    env = EvaderEnv(sc)
    env.reset(seed=1)
    terminated = truncated = False
    while not (terminated or truncated):
        _, reward, terminated, truncated, info = env.step(env.game.default_velocity("evader_0"))
    assert terminated and env.game.k == first < ref.steps - 1
    assert list(env.game.world.status) == [1, 0] and env.game.world.outcome == "running"
    assert info["outcome"] == "captured" and reward == pytest.approx(0.01 - 10.0)


def test_vector_envs_fall_back_to_the_games_for_several_evaders_and_sensing():
    for scenario, why in (("multi-fig5", "evaders: 2 evaders"), (_sensing(), "sensing: the batch runs global")):
        config = EnvConfig(max_time=2.0, safe_actions=True)
        vector = EvaderVectorEnv(2, scenario, config)
        assert isinstance(vector.vector.backend, GameBatch)
        with pytest.raises(InputError, match=re.escape(f"not covered: {why}")):
            EvaderVectorEnv(2, scenario, config, backend="batch")
        reference = SyncVectorEnv([lambda s=scenario, c=config: EvaderEnv(s, c) for _ in range(2)])
        obs_v, _ = vector.reset(seed=5)
        obs_r, _ = reference.reset(seed=5)
        np.testing.assert_array_equal(obs_v, obs_r)
        vector.action_space.seed(5)
        for _ in range(25):
            actions = vector.action_space.sample()
            got, want = vector.step(actions), reference.step(actions)
            for g, w in zip(got[:4], want[:4]):
                np.testing.assert_array_equal(g, w)
    batched = BatchedParallelEnv(2, "multi", ["pursuer_0", "evader_1"], EnvConfig(max_time=2.0))
    obs, _ = batched.reset(seed=0)
    assert obs["evader_1"].shape == (2, batched.observation_space("evader_1").shape[0])
    assert batched.state().shape == (2, batched.state_space.shape[0])


def test_bad_learner_names_are_named():
    with pytest.raises(InputError, match="evader_5"):
        parallel_env("multi", ["evader_5"])
    with pytest.raises(InputError, match="evader_1"):
        parallel_env("forest", ["evader_1"])
