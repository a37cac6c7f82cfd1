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

import encircle
from encircle.envs import EnvConfig, EvaderEnv, PursuitEnv, evasion_v0, parallel_env, pursuit_evasion_v0, pursuit_v0
from encircle.errors import InputError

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


TASKS = {"evasion_v0": evasion_v0, "pursuit_v0": pursuit_v0, "pursuit_evasion_v0": pursuit_evasion_v0}


@pytest.mark.parametrize("name", TASKS)
def test_each_task_module_passes_pettingzoo_conformance(name):
    """env(), raw_env() (AEC) and parallel_env() of every task module pass PettingZoo's
    parallel_api_test, api_test, parallel_seed_test and seed_test."""
    task = TASKS[name]
    parallel_api_test(task.parallel_env("forest", config=SHORT), num_cycles=60)
    parallel_seed_test(lambda: task.parallel_env("fig5", config=SHORT), num_cycles=40)
    api_test(task.env("forest", config=SHORT), num_cycles=60)
    api_test(task.raw_env("fig5", config=SHORT), num_cycles=40)
    seed_test(lambda: task.env("fig5", config=SHORT), num_cycles=40)


def test_mixed_learners_pass_pettingzoo_conformance():
    parallel_api_test(pursuit_evasion_v0.parallel_env("forest", LEARNERS, SHORT), num_cycles=100)
    api_test(pursuit_evasion_v0.env("fig5", LEARNERS, SHORT), num_cycles=60)


@pytest.mark.parametrize("scenario", ["forest", "fig5"])
def test_task_modules_are_named_and_populated_as_their_names_promise(scenario):
    """metadata["name"] is the module's name in the parallel and both AEC forms, and the
    agents are the robots the task names: every pursuer, the evader, or all."""
    n = encircle.load_scenario(scenario).pursuers.size
    pursuers = [f"pursuer_{i}" for i in range(n)]
    agents = {"evasion_v0": ["evader_0"], "pursuit_v0": pursuers, "pursuit_evasion_v0": [*pursuers, "evader_0"]}
    for name, task in TASKS.items():
        assert task.__name__ == f"encircle.envs.{name}"
        for build in (task.parallel_env, task.raw_env, task.env):
            env = build(scenario, config=SHORT)
            assert env.metadata["name"] == name, (name, build.__name__)
            assert env.possible_agents == agents[name], (name, build.__name__)
    # The general factory names the task its learners make.
    assert parallel_env(scenario, ["evader_0"]).metadata["name"] == "evasion_v0"
    assert parallel_env(scenario, pursuers[::-1]).metadata["name"] == "pursuit_v0"
    assert parallel_env(scenario, pursuers[:1]).metadata["name"] == "pursuit_evasion_v0"
    assert pursuit_evasion_v0.parallel_env(scenario, pursuers).metadata["name"] == "pursuit_v0"


def test_task_factories_show_their_real_parameters():
    import inspect

    for name, task in TASKS.items():
        expected = ["scenario", "config", "render_mode"]
        if name == "pursuit_evasion_v0":
            expected.insert(1, "learners")
        for build in (task.parallel_env, task.raw_env, task.env):
            params = inspect.signature(build).parameters
            assert list(params) == expected, (name, build.__name__)
            assert all(p.kind is p.POSITIONAL_OR_KEYWORD for p in params.values())
            assert params["scenario"].default == "forest" and build.__doc__
    # A learners list where the config goes (the old pursuit_v0 call) is refused by name.
    with pytest.raises(InputError, match=r"^config: expected an EnvConfig"):
        pursuit_v0.parallel_env("forest", ["pursuer_0"])


def test_render_titles_name_who_drives_each_side():
    config = EnvConfig(max_time=2.0)
    cases = [
        (PursuitEnv("forest", config, render_mode="rgb_array"), "forest: learned pursuers vs voronoi-centroid"),
        (EvaderEnv("forest", config, render_mode="rgb_array"), "forest: oa-ecbvc vs learned evader"),
        (
            parallel_env("forest", ["pursuer_1", "pursuer_3"], config, "rgb_array"),
            "forest: oa-ecbvc + learned pursuer_1, pursuer_3 vs voronoi-centroid",
        ),
        (
            pursuit_evasion_v0.parallel_env("forest", None, config, "rgb_array"),
            "forest: learned pursuers vs learned evader",
        ),
    ]
    for env, title in cases:
        env.reset(seed=0)
        env.render()
        assert env._renderer.canvas.ax.get_title() == title
        env.close()


def test_gymnasium_ids_resolve_in_a_fresh_interpreter():
    """Gymnasium 1.x loads no plug-ins, so the id names its module: in a fresh interpreter
    that has imported nothing of encircle, gymnasium.make imports and registers it."""
    import subprocess
    import sys

    program = (
        "import sys, gymnasium\n"
        "assert not [m for m in sys.modules if m.startswith('encircle')]\n"
        "env = gymnasium.make('encircle.envs:encircle/Pursuit-v0', scenario='open')\n"
        "obs, _ = env.reset(seed=0)\n"
        "vec = gymnasium.make_vec('encircle.envs:encircle/Evader-v0', num_envs=2, scenario='open')\n"
        "print(type(env.unwrapped).__name__, obs.shape, type(vec).__name__)\n"
    )
    out = subprocess.run([sys.executable, "-c", program], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    n = encircle.load_scenario("open").pursuers.size
    assert out.stdout.split("(")[0].strip() == "PursuitEnv" and f"({n}, " in out.stdout
    assert out.stdout.strip().endswith("EvaderVectorEnv")


def test_state_api():
    """PettingZoo's state test on the AEC and parallel forms; the Gymnasium envs' state
    lies in their state_space."""
    state_test(
        pursuit_evasion_v0.env("fig5", LEARNERS, SHORT), pursuit_evasion_v0.parallel_env("fig5", LEARNERS, SHORT)
    )
    state_test(pursuit_v0.env("fig5", config=SHORT), pursuit_v0.parallel_env("fig5", config=SHORT))
    for env in (EvaderEnv("fig5", SHORT), PursuitEnv("fig5", EnvConfig(max_time=8.0, normalize=True))):
        env.reset(seed=0)
        for _ in range(5):
            env.step(env.action_space.sample())
            assert env.state_space.contains(env.state())
