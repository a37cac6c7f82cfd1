"""The environments against PettingZoo's and Gymnasium's own conformance checks."""

import warnings

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("gymnasium")

import gymnasium
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test, seed_test, state_test
from pettingzoo.utils.conversions import parallel_to_aec

from encircle.envs import EnvConfig, EvaderEnv, PursuitEnv, parallel_env, pursuit_v0

SHORT = EnvConfig(max_time=8.0)  # 80 steps: the checks walk whole episodes
LEARNERS = ["pursuer_0", "pursuer_3", "evader_0"]


def test_parallel_api():
    parallel_api_test(parallel_env("forest", LEARNERS, SHORT), num_cycles=200)


def test_parallel_api_safe_actions_and_fig5():
    config = EnvConfig(max_time=8.0, safe_actions=True, scenario_params={"obstacles": 16})
    parallel_api_test(
        parallel_env("fig5", ["pursuer_0", "pursuer_1", "pursuer_2", "pursuer_3"], config), num_cycles=200
    )


def test_parallel_seed():
    parallel_seed_test(lambda: parallel_env("fig5", LEARNERS, SHORT), num_cycles=100)


def test_aec_api_and_seed():
    api_test(parallel_to_aec(parallel_env("forest", LEARNERS, SHORT)), num_cycles=100)
    seed_test(lambda: parallel_to_aec(parallel_env("fig5", LEARNERS, SHORT)), num_cycles=100)


def test_gymnasium_check_env():
    import encircle.envs  # noqa: F401  (registers encircle/Evader-v0)

    env = gymnasium.make("encircle/Evader-v0", scenario="forest", config=SHORT, render_mode="rgb_array")
    assert isinstance(env.unwrapped, EvaderEnv)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # check_env reports problems as warnings
        check_env(env.unwrapped, skip_render_check=False)


def test_gymnasium_registered():
    import encircle.envs  # noqa: F401

    env = gymnasium.make("encircle/Evader-v0", scenario="fig5", config=SHORT)
    obs, _ = env.reset(seed=1)
    assert env.observation_space.contains(obs)
    env.close()


def test_render_rgb_array():
    env = parallel_env("forest", ["evader_0"], SHORT, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    # Something is drawn: obstacles grey, pursuers blue, the evader red, on white.
    assert len(np.unique(frame.reshape(-1, 3), axis=0)) > 10
    env.close()
    assert parallel_env("forest", ["evader_0"], SHORT).render() is None


def test_render_frames_follow_the_game():
    """Every frame has the canvas's shape; frames change as the robots move, and a new
    layout (fig5 draws its obstacles from the seed) is drawn on a new canvas."""
    config = EnvConfig(max_time=8.0, scenario_params={"obstacles": 8})
    env = gymnasium.make("encircle/Evader-v0", scenario="fig5", config=config, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    canvas = env.unwrapped._renderer.canvas
    assert first.shape == (canvas.height, canvas.width, 3) and first.dtype == np.uint8
    frames = [first]
    for _ in range(5):
        env.step(np.array([0.6, 0.3], dtype=np.float32))
        frames.append(env.render())
    assert all(f.shape == first.shape for f in frames)
    assert all(not np.array_equal(a, b) for a, b in zip(frames, frames[1:]))
    env.reset(seed=1)
    other = env.render()
    assert other.shape[2] == 3 and env.unwrapped._renderer.canvas is not canvas
    env.reset(seed=0)
    assert np.array_equal(env.render(), first)  # the same episode start, the same picture
    env.close()


def test_pursuit_v0_check_env():
    env = gymnasium.make("encircle/Pursuit-v0", scenario="forest", config=SHORT, render_mode="rgb_array")
    assert isinstance(env.unwrapped, PursuitEnv)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=False)
    obs, _ = env.reset(seed=0)
    n = env.unwrapped.game.scenario.pursuers.size
    assert obs.shape == (n, env.unwrapped.game.observation_bounds()[0].shape[0])
    assert env.action_space.shape == (n, 2)


def test_normalised_single_envs_check_env():
    config = EnvConfig(max_time=8.0, normalize=True)
    for env_id in ("encircle/Evader-v0", "encircle/Pursuit-v0"):
        env = gymnasium.make(env_id, scenario="fig5", config=config).unwrapped
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(env)
        assert np.all(env.observation_space.high == 1.0) and np.all(env.action_space.low == -1.0)


def test_module_convention_api():
    """pursuit_v0: env(), raw_env() (AEC) and parallel_env() pass PettingZoo's tests."""
    parallel_api_test(pursuit_v0.parallel_env("forest", LEARNERS, SHORT), num_cycles=100)
    api_test(pursuit_v0.env("forest", LEARNERS, SHORT), num_cycles=100)
    api_test(pursuit_v0.raw_env("fig5", LEARNERS, SHORT), num_cycles=100)
    seed_test(lambda: pursuit_v0.env("fig5", LEARNERS, SHORT), num_cycles=50)


def test_state_api():
    """PettingZoo's state test on the AEC and parallel forms; the Gymnasium envs' state
    lies in their state_space."""
    state_test(pursuit_v0.env("fig5", LEARNERS, SHORT), pursuit_v0.parallel_env("fig5", LEARNERS, SHORT))
    for env in (EvaderEnv("fig5", SHORT), PursuitEnv("fig5", EnvConfig(max_time=8.0, normalize=True))):
        env.reset(seed=0)
        for _ in range(5):
            env.step(env.action_space.sample())
            assert env.state_space.contains(env.state())
