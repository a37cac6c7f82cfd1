"""The ``policy`` evader: a trained policy through ``simulate`` is its environment episode.

The oracle is the Gymnasium environment driven by the same policy the way a learner is
driven (SB3's own ``VecNormalize.normalize_obs`` and ``predict``); the strategy must
reproduce that episode exactly, seed for seed. Needs the ``train`` extra (skipped with
the reason without it, a failure when ``CI`` is set).
"""

from __future__ import annotations

import json
import os
import sys
import zipfile

import numpy as np
import pytest
from _programs import require_module
from click.testing import CliRunner
from shapely.geometry import Point, Polygon

import encircle
from encircle.cli import cli
from encircle.errors import InputError

WHY = "the policy evader loads Stable-Baselines3 and TorchScript policies"
SCENARIO, PARAMS, MAX_TIME = "fig5", {"obstacles": 8}, 12.0
TIMING = {"wall_time_s", "sim_time_s", "planner_ms_per_step"}


@pytest.fixture(scope="module")
def sb3():
    require_module("torch", WHY).set_num_threads(1)
    return require_module("stable_baselines3", WHY)


@pytest.fixture(scope="module")
def trained(sb3, tmp_path_factory):
    """A PPO evader trained for 512 steps on fig5 (8 obstacles), safe actions, normalised,
    with made-up VecNormalize statistics (so the normalisation is exercised)."""
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from encircle.envs import EnvConfig, EvaderEnv
    from encircle.learned import write_metadata

    config = EnvConfig(normalize=True, safe_actions=True, max_time=MAX_TIME, scenario_params=PARAMS)
    env = EvaderEnv(SCENARIO, config)
    model = sb3.PPO("MlpPolicy", env, n_steps=256, batch_size=64, n_epochs=2, seed=0, device="cpu")
    model.learn(512)
    path = tmp_path_factory.mktemp("policy") / "evader.zip"
    model.save(path)
    size = env.observation_space.shape[0]
    rng = np.random.default_rng(7)
    vecnorm = VecNormalize(DummyVecEnv([lambda: EvaderEnv(SCENARIO, config)]), clip_obs=3.0)
    vecnorm.obs_rms.mean = rng.normal(0.0, 0.2, size)
    vecnorm.obs_rms.var = rng.uniform(0.05, 2.0, size)
    stats = {"mean": vecnorm.obs_rms.mean, "var": vecnorm.obs_rms.var, "epsilon": vecnorm.epsilon, "clip": 3.0}
    write_metadata(path, SCENARIO, config, size, "PPO", stats)
    return path, model, vecnorm, config


def env_episode(config, seed, act):
    """The environment's episode with the learner's actions ``act(obs)``: its trajectory."""
    from encircle.envs import EvaderEnv

    env = EvaderEnv(SCENARIO, config)
    obs, _ = env.reset(seed=seed)
    while True:
        obs, _, terminated, truncated, _ = env.step(act(obs))
        if terminated or truncated:
            return env.game.trajectory()


def simulated(path, seed, **params):
    scenario = encircle.load_scenario(SCENARIO, seed=seed, **PARAMS)
    return encircle.simulate(
        scenario, evader="policy", evader_params={"path": str(path), **params}, seed=seed, max_time=MAX_TIME
    )


def assert_same_trajectory(a, b):
    assert a.evader.shape == b.evader.shape
    assert np.array_equal(a.evader, b.evader)
    assert np.array_equal(a.pursuers, b.pursuers)


@pytest.mark.parametrize("seed", [0, 3, 11])
def test_the_sb3_policy_through_simulate_is_its_environment_episode(trained, seed):
    path, model, vecnorm, config = trained

    def act(obs):
        action, _ = model.predict(vecnorm.normalize_obs(obs[None, :]), deterministic=True)
        return action[0]

    episode = env_episode(config, seed, act)
    result = simulated(path, seed)
    assert_same_trajectory(episode, result.trajectory)
    assert result.metrics.collisions == 0


def test_the_policy_evader_stays_in_its_cell_and_clear_of_obstacles(trained):
    """Each step lands in the cell the strategy planned (shapely), off every obstacle."""
    from encircle.core import observe
    from encircle.learned import PolicyEvader
    from encircle.sim.planning import planner_scene

    path = trained[0]
    sc = encircle.load_scenario(SCENARIO, seed=5, **PARAMS)
    result = encircle.simulate(sc, evader="policy", evader_params={"path": str(path)}, seed=5, max_time=MAX_TIME)
    tr = result.trajectory
    strategy = PolicyEvader(PolicyEvader.Params(path=str(path)))
    strategy.reset(planner_scene(sc), np.random.default_rng(0))
    obstacles = [Polygon(o) for o in sc.obstacles]
    r_e = float(sc.evader.radii[0])
    for k in range(len(tr.evader) - 1):
        plan = strategy.plan(observe(k * sc.dt, k, tr.pursuers[k], tr.evader[k]))
        cell = Polygon(plan.cell_polygon(0))
        assert np.allclose(plan.goals[0], tr.evader[k + 1], atol=1e-12, rtol=0)
        assert cell.buffer(1e-9).contains(Point(tr.evader[k + 1]))
        assert min(o.distance(Point(tr.evader[k + 1])) for o in obstacles) >= r_e - 1e-9


def test_a_torchscript_policy_replays_its_raw_environment_episode(sb3, tmp_path):
    import torch

    from encircle.envs import EnvConfig, EvaderEnv
    from encircle.learned import write_metadata

    config = EnvConfig(normalize=False, safe_actions=True, max_time=MAX_TIME, scenario_params=PARAMS)
    size = EvaderEnv(SCENARIO, config).observation_space.shape[0]
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(size, 16), torch.nn.Tanh(), torch.nn.Linear(16, 2))
    path = tmp_path / "evader.pt"
    torch.jit.script(net).save(str(path))
    write_metadata(path, SCENARIO, config, size, "torchscript")

    def act(obs):
        with torch.no_grad():
            return net(torch.as_tensor(obs[None, :])).numpy()[0]

    for seed in (1, 2):
        assert_same_trajectory(env_episode(config, seed, act), simulated(path, seed, trust=True).trajectory)
    message = error(SCENARIO, "--evader", "policy", "--param", f"path={path}")  # a program: refused untrusted
    assert f"{path}: a TorchScript module is a program that runs when loaded and called; pass --trust-model" in message


@pytest.mark.parametrize("algorithm", ["A2C", "SAC", "TD3"])
def test_other_sb3_algorithms_are_told_apart_and_replay_their_episode(sb3, tmp_path, algorithm):
    from encircle.envs import EnvConfig, EvaderEnv
    from encircle.learned import load_policy, write_metadata

    config = EnvConfig(normalize=True, safe_actions=True, max_time=MAX_TIME, scenario_params=PARAMS)
    env = EvaderEnv(SCENARIO, config)
    extra = {"n_steps": 16} if algorithm == "A2C" else {"learning_starts": 32, "batch_size": 32}
    model = getattr(sb3, algorithm)("MlpPolicy", env, seed=0, device="cpu", **extra)
    model.learn(64)
    path = tmp_path / "evader.zip"
    model.save(path)
    write_metadata(path, SCENARIO, config, env.observation_space.shape[0], "PPO")
    meta = json.loads(path.with_suffix(".json").read_text())
    del meta["algorithm"]  # read from the zip
    path.with_suffix(".json").write_text(json.dumps(meta), encoding="utf-8")
    assert load_policy(path).algorithm == algorithm

    def act(obs):
        return model.predict(obs[None, :], deterministic=True)[0][0]

    assert_same_trajectory(env_episode(config, 4, act), simulated(path, 4).trajectory)


def test_the_model_is_loaded_once_per_file_version(trained):
    from encircle.learned import load_policy

    path = trained[0]
    first = load_policy(path)
    assert load_policy(path) is first
    stat = os.stat(path)
    os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1_000_000))
    assert load_policy(path) is not first


def test_compare_and_sweep_workers_load_the_policy(trained, tmp_path):
    """Two worker processes give what one process gives (compare), and a sweep stores it."""
    from encircle.experiments.compare import compare
    from encircle.experiments.spec import experiment_from_dict
    from encircle.experiments.store import ResultStore
    from encircle.experiments.sweep import run_sweep

    path = str(trained[0])
    kw = {"evader": "policy", "evader_params": {"path": path}, "scenario_params": PARAMS, "max_time": 6.0}
    one = compare(SCENARIO, ["oa-ecbvc", "greedy"], [0, 1, 2], jobs=1, **kw)
    two = compare(SCENARIO, ["oa-ecbvc", "greedy"], [0, 1, 2], jobs=2, **kw)
    for name in one.trials:
        assert [_strip(r) for r in one.trials[name]] == [_strip(r) for r in two.trials[name]]
    spec = {
        "name": "policy",
        "scenarios": {SCENARIO: PARAMS},
        "pursuers": ["greedy"],
        "evaders": {"policy": {"path": path}},
        "seeds": [0, 1, 2],
        "max_time": 6.0,
    }
    db = tmp_path / "policy.sqlite"
    run_sweep(experiment_from_dict(spec, source="policy.yaml"), db, jobs=2)
    with ResultStore(db, readonly=True) as store:
        rows = sorted(store.rows("ok"), key=lambda r: r["seed"])
    assert [r["evader"] for r in rows] == ["policy"] * 3
    assert [bool(r["captured"]) for r in rows] == [t["captured"] for t in one.trials["greedy"]]


def _strip(row):
    return {k: v for k, v in row.items() if k not in TIMING}


# --- errors --------------------------------------------------------------------------------


def error(*args) -> str:
    result = CliRunner().invoke(cli, ["run", *args])
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    return lines[0]


def test_the_path_is_required_and_must_exist(tmp_path):
    assert "policy.path: give the trained policy's file" in error("open", "--evader", "policy")
    missing = tmp_path / "nope.zip"
    assert f"{missing}: no such file" in error("open", "--evader", "policy", "--param", f"path={missing}")


def test_a_file_that_is_not_a_model_is_refused_by_name(sb3, trained, tmp_path):
    fake = tmp_path / "fake.zip"
    fake.write_text("not a zip", encoding="utf-8")
    (tmp_path / "fake.json").write_text(trained[0].with_suffix(".json").read_text(), encoding="utf-8")
    message = error("open", "--evader", "policy", "--param", f"path={fake}")
    assert f"{fake}: the policy model is not a readable zip archive" in message
    fake_pt = tmp_path / "fake.pt"
    fake_pt.write_bytes(b"\x00garbage")
    (tmp_path / "fake.json").rename(tmp_path / "fake-pt.json")
    (tmp_path / "fake-pt.json").rename(fake_pt.with_suffix(".json"))
    assert f"{fake_pt}: not a TorchScript module" in error(
        "open", "--evader", "policy", "--param", f"path={fake_pt}", "--trust-model"
    )
    other = tmp_path / "model.onnx"
    other.write_bytes(b"x")
    assert "expected a Stable-Baselines3 model (.zip) or a TorchScript module" in error(
        "open", "--evader", "policy", "--param", f"path={other}"
    )


def test_missing_or_bad_metadata_is_refused_by_name(trained, tmp_path):
    path = tmp_path / "evader.zip"
    path.write_bytes(trained[0].read_bytes())
    assert f"{path}: no metadata evader.json beside it" in error(
        "open", "--evader", "policy", "--param", f"path={path}"
    )
    meta = json.loads(trained[0].with_suffix(".json").read_text())
    meta["env"]["obstacle_slot"] = meta["env"].pop("obstacle_slots")
    path.with_suffix(".json").write_text(json.dumps(meta), encoding="utf-8")
    message = error("open", "--evader", "policy", "--param", f"path={path}")
    assert f"{path.with_suffix('.json')}: env.obstacle_slot: unknown key; did you mean 'obstacle_slots'?" in message


def test_a_policy_for_another_team_size_is_refused_by_name(trained):
    path = trained[0]
    message = error("forest", "--evader", "policy", "--param", f"path={path}")
    assert message == (
        f"error: {path}: the policy observes 30 numbers, but scenario 'forest' gives 36 "
        "(7 pursuers, 4 obstacle slots): it was trained for another team size"
    )


def test_several_evaders_with_another_team_size_are_refused_by_name(trained):
    message = error("multi", "--evader", "policy", "--param", f"path={trained[0]}")
    assert "(8 pursuers, 4 obstacle slots): it was trained for another team size" in message


def test_an_unknown_algorithm_is_refused(trained, tmp_path):
    path = tmp_path / "noalg.zip"
    with zipfile.ZipFile(trained[0]) as src, zipfile.ZipFile(path, "w") as dst:
        for item in src.namelist():
            data = src.read(item)
            if item == "data":
                d = json.loads(data)
                for key in ("clip_range", "n_epochs", "vf_coef"):  # what tells PPO apart
                    d.pop(key)
                data = json.dumps(d).encode()
            dst.writestr(item, data)
    meta = json.loads(trained[0].with_suffix(".json").read_text())
    del meta["algorithm"]
    path.with_suffix(".json").write_text(json.dumps(meta), encoding="utf-8")
    message = error(SCENARIO, "--evader", "policy", "--param", f"path={path}")
    assert f"{path}: cannot tell which algorithm saved it: give params.algorithm" in message
    result = simulated(path, 0, algorithm="PPO")  # the parameter settles it
    assert result.metrics.steps > 0


def test_without_the_extra_the_error_says_what_to_install(trained, monkeypatch):
    from encircle import learned

    monkeypatch.setitem(sys.modules, "stable_baselines3", None)  # import fails as if not installed
    monkeypatch.setattr(learned, "_CACHE", {})
    expected = r"needs stable_baselines3: the train extra: pip install torch==2\.13\.0 stable-baselines3"
    with pytest.raises(InputError, match=expected):
        learned.load_policy(trained[0])


def test_the_committed_model_plays_open_as_its_training_evaluation_did(sb3, tmp_path, monkeypatch):
    """The shipped model (recipe models/evader-open) is small, loads by its name from any
    directory without unpickling anything (untrusted: SB3's own load is never called),
    and, as the ``policy`` evader through ``simulate``, ends the held-out episodes
    against oa-ecbvc exactly as the training run's own evaluation in the environment did
    (docs/img/train_evader_safe.json)."""
    from pathlib import Path

    from encircle import learned
    from encircle.learned import load_policy
    from encircle.recipes import find_recipe

    def unpickling(*args):
        raise AssertionError("SB3's load, which unpickles, was called")

    monkeypatch.setattr(learned, "_CACHE", {})
    monkeypatch.setattr(learned, "_load_sb3", unpickling)

    root = Path(__file__).resolve().parents[1]
    monkeypatch.chdir(tmp_path)  # no file at models/evader-open.zip here: the shipped one
    path = "models/evader-open.zip"
    assert find_recipe(path, "model").path.stat().st_size < 500_000
    policy = load_policy(path)
    assert (policy.algorithm, policy.observation_size, policy.env["safe_actions"]) == ("PPO", 30, True)
    run = json.loads((root / "docs" / "img" / "train_evader_safe.json").read_text(encoding="utf-8"))
    expected = run["evaluation"]["oa-ecbvc"]["trained"]
    outcomes, times = [], []
    for seed in range(100_000, 100_000 + expected["episodes"]):
        r = encircle.simulate(
            encircle.load_scenario("open", seed=seed), "oa-ecbvc", "policy",
            evader_params={"path": str(path)}, seed=seed, max_time=30.0,
        )  # fmt: skip
        assert r.metrics.collisions == 0
        outcomes.append(r.metrics.outcome)
        times.append(r.metrics.steps * r.trajectory.scenario.dt)
    n = len(outcomes)
    assert outcomes.count("escaped") / n == expected["escaped"]
    assert outcomes.count("captured") / n == expected["captured"]
    assert sum(times) / n == pytest.approx(expected["mean_time_s"], abs=1e-9)


# --- model files that cannot run code ------------------------------------------------------


SWISH = "<class 'colleague.layers.Swish'>"  # a class the safe loader cannot rebuild


class _Payload:
    """Unpickles by running ``eval``: it writes ``marker`` and returns ``value``."""

    def __init__(self, marker, value: str):
        self.source = f"(__import__('pathlib').Path({str(marker)!r}).write_text('ran'), {value})[1]"

    def __reduce__(self):
        return eval, (self.source,)


def crafted(trained, tmp_path, field: str, marker, value: str = "{}"):
    """A copy of the trained model whose ``data`` member holds a pickle in ``field``
    that, unpickled, writes ``marker`` (the payload the issue describes)."""
    import base64
    import pickle

    path = tmp_path / f"evil-{field}.zip"
    blob = base64.b64encode(pickle.dumps(_Payload(marker, value), protocol=2)).decode()
    with zipfile.ZipFile(trained[0]) as src, zipfile.ZipFile(path, "w") as dst:
        for item in src.namelist():
            data = src.read(item)
            if item == "data":
                d = json.loads(data)
                if field == "policy_kwargs":  # as SB3 writes a dict holding a class: text beside the pickle
                    d[field] = {":type:": "<class 'dict'>", ":serialized:": blob, "activation_fn": SWISH}
                else:
                    d[field][":serialized:"] = blob  # the plain fields beside it stay
                data = json.dumps(d).encode()
            dst.writestr(item, data)
    path.with_suffix(".json").write_text(trained[0].with_suffix(".json").read_text(), encoding="utf-8")
    return path


def test_a_model_that_needs_unpickling_is_refused_by_name_and_runs_nothing(trained, tmp_path, monkeypatch):
    from encircle import learned

    marker = tmp_path / "marker"
    evil = crafted(trained, tmp_path, "policy_kwargs", marker)
    args = (SCENARIO, "--param", "obstacles=8", "--evader", "policy", "--param", f"path={evil}", "--max-time", "1")
    message = error(*args)
    assert message == (
        f"error: {evil}: loading it would unpickle code from the file (its policy_kwargs.activation_fn is "
        f"{SWISH}); pass --trust-model (params.trust: true) only for a file from someone you trust"
    )
    assert not marker.exists()
    spec = tmp_path / "evil.yaml"
    spec.write_text(
        f"name: evil\nscenarios: {{{SCENARIO}: {{obstacles: 8}}}}\npursuers: greedy\n"
        f"evaders: {{policy: {{path: {evil}}}}}\nseeds: 2\nmax_time: 1\n",
        encoding="utf-8",
    )
    db = tmp_path / "evil.sqlite"
    result = CliRunner().invoke(cli, ["sweep", str(spec), "--db", str(db), "-q"])
    assert result.exit_code == 2, result.output
    assert f"{evil}: loading it would unpickle code from the file" in result.stderr
    assert not marker.exists() and not db.exists()
    # Trusted, SB3's own load unpickles it: the payload is live, and the model loads.
    result = CliRunner().invoke(cli, ["run", *args, "--trust-model", "--json"])
    assert result.exit_code == 0, result.output
    assert marker.read_text() == "ran"
    marker.unlink()
    monkeypatch.setattr(learned, "_CACHE", {})  # loaded once per process: load it again
    result = CliRunner().invoke(cli, ["sweep", str(spec), "--db", str(db), "-q", "--trust-model"])
    assert result.exit_code == 0 and "ran 2 trials" in result.output and "(0 failed)" in result.output, result.output
    assert marker.read_text() == "ran"
    result = CliRunner().invoke(cli, ["run", "open", "--trust-model"])
    assert result.exit_code == 2 and "--trust-model: trusts a policy evader's model file" in result.stderr


def test_a_pickle_the_safe_loader_does_not_need_is_never_unpickled(trained, tmp_path):
    """A payload in a field SB3 would unpickle (the observation space) but the network
    is rebuilt without: the model loads, untrusted, the same trajectory, and nothing ran."""
    marker = tmp_path / "marker"
    evil = crafted(trained, tmp_path, "observation_space", marker)
    assert_same_trajectory(simulated(evil, 3).trajectory, simulated(trained[0], 3).trajectory)
    assert not marker.exists()


def test_the_safe_loader_acts_as_the_sb3_model_bit_for_bit(trained):
    """The rebuilt network (weights-only) gives the actions of SB3's own load, exactly."""
    from pathlib import Path

    from encircle import learned

    root = Path(__file__).resolve().parents[1]
    rng = np.random.default_rng(1)
    for path in (trained[0], root / "src" / "encircle" / "recipes" / "models" / "evader-open.zip"):
        policy = learned.load_policy(path)
        model = learned._load_sb3(Path(path), "PPO")  # unpickles: only for these trusted files
        assert type(policy.model) is type(model.policy)
        for x in rng.normal(0.0, 1.0, (64, policy.observation_size)).astype(np.float32):
            expected, _ = model.predict(policy.normalize(x)[None, :], deterministic=True)
            assert np.array_equal(policy.act(x), np.asarray(expected, dtype=np.float64).reshape(2))


def test_a_member_that_inflates_past_the_cap_is_refused_before_reading(trained, tmp_path, monkeypatch):
    from encircle import learned, policy_files

    monkeypatch.setattr(learned, "_CACHE", {})
    monkeypatch.setattr(policy_files, "MAX_MEMBER_BYTES", 10_000)  # data is ~17 kB inflated
    message = error(SCENARIO, "--evader", "policy", "--param", f"path={trained[0]}")
    assert f"{trained[0]}: member 'data' declares " in message and "more than the limit of 10,000" in message
