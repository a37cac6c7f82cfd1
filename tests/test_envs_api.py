"""The environments against PettingZoo's and Gymnasium's own conformance checks."""

import warnings

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("gymnasium")

import gymnasium
from gymnasium.utils.env_checker import check_env
from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test, seed_test
from pettingzoo.utils.conversions import parallel_to_aec

from encircle.envs import EnvConfig, EvaderEnv, parallel_env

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
