"""The vector environments are their single environments side by side: Gymnasium's own
SyncVectorEnv of the single env (and a list of PettingZoo ParallelEnvs) gives the same
observations, rewards, terminations, truncations and infos for the same seeds, through
autoresets, in both autoreset modes, raw and normalised — on both backends: the list of
games and the compiled batch (``safe_actions=True`` configurations), bit for bit."""

import re

import numpy as np
import pytest

pytest.importorskip("pettingzoo")
pytest.importorskip("gymnasium")

import gymnasium
from gymnasium.vector import AutoresetMode, SyncVectorEnv

import encircle.envs  # noqa: F401  (registers the ids)
from encircle.envs import (
    BatchedParallelEnv,
    EnvConfig,
    EvaderEnv,
    EvaderVectorEnv,
    PursuitEnv,
    PursuitVectorEnv,
    parallel_env,
)
from encircle.envs.batched import BatchBackend
from encircle.envs.game import Rewards
from encircle.envs.vector import GameBatch
from encircle.errors import InputError

# fig5 with 4 obstacles: a new layout per episode seed; 3 s episodes: random evaders are
# caught in 1.4–3.9 s on these seeds, so both terminations and truncations occur.
SHORT = EnvConfig(max_time=3.0, scenario_params={"obstacles": 4})
B = 4
# What the compiled backend covers: learners' moves projected into their safe sets; with
# the progress shaping on, so the rewards depend on d_c and d_e step by step.
SHAPED = Rewards(capture_progress=1.0, encircle_progress=0.5)
SAFE = EnvConfig(max_time=3.0, scenario_params={"obstacles": 4}, safe_actions=True, rewards=SHAPED)


def _assert_infos_equal(got, want):
    assert set(got) == set(want)
    for key, value in want.items():
        if isinstance(value, dict):
            _assert_infos_equal(got[key], value)
        elif value.dtype == object:
            assert len(got[key]) == len(value)
            for g, w in zip(got[key], value):
                if isinstance(w, np.ndarray):
                    np.testing.assert_array_equal(g, w)
                else:
                    assert g == w
        else:
            np.testing.assert_array_equal(got[key], value)
            assert got[key].dtype == value.dtype


def _compare(vector, reference, steps, seed, states=False):
    """Step both with the same sampled actions; with ``states``, also compare the vector
    env's ``state()`` with each single env's."""
    obs_v, info_v = vector.reset(seed=seed)
    obs_r, info_r = reference.reset(seed=seed)
    np.testing.assert_array_equal(obs_v, obs_r)
    assert obs_v.dtype == obs_r.dtype and info_v == info_r == {}
    assert vector.single_observation_space == reference.single_observation_space
    assert vector.single_action_space == reference.single_action_space
    assert vector.metadata["autoreset_mode"] == reference.metadata["autoreset_mode"]
    space = vector.action_space
    space.seed(seed)
    seen = {"terminated": 0, "truncated": 0}
    for _ in range(steps):
        actions = space.sample()
        got = vector.step(actions)
        want = reference.step(actions)
        for g, w in zip(got[:4], want[:4]):
            np.testing.assert_array_equal(g, w)
            assert g.dtype == w.dtype and g.shape == w.shape
        _assert_infos_equal(got[4], want[4])
        assert vector.observation_space.contains(got[0])
        if states:
            np.testing.assert_array_equal(vector.state(), np.stack([e.unwrapped.state() for e in reference.envs]))
        seen["terminated"] += int(got[2].sum())
        seen["truncated"] += int(got[3].sum())
    return seen


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("normalize", [False, True])
def test_evader_vector_env_is_sync_vector_env(mode, normalize):
    config = EnvConfig(max_time=3.0, scenario_params={"obstacles": 4}, normalize=normalize)
    vector = EvaderVectorEnv(B, "fig5", config, autoreset_mode=mode)
    reference = SyncVectorEnv([lambda: EvaderEnv("fig5", config)] * B, autoreset_mode=mode)
    seen = _compare(vector, reference, steps=70, seed=5)
    assert seen["terminated"] > 0 and seen["truncated"] > 0  # both ends, and autoresets after them


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_pursuit_vector_env_is_sync_vector_env(mode):
    vector = PursuitVectorEnv(3, "forest", EnvConfig(max_time=2.0, normalize=True), autoreset_mode=mode)
    reference = SyncVectorEnv(
        [lambda: PursuitEnv("forest", EnvConfig(max_time=2.0, normalize=True))] * 3, autoreset_mode=mode
    )
    seen = _compare(vector, reference, steps=45, seed=11)
    assert seen["truncated"] > 0


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("normalize", [False, True])
def test_evader_vector_env_on_the_batch_is_sync_vector_env(mode, normalize):
    config = EnvConfig(
        max_time=3.0, scenario_params={"obstacles": 4}, safe_actions=True, rewards=SHAPED, normalize=normalize
    )
    vector = EvaderVectorEnv(B, "fig5", config, autoreset_mode=mode)
    assert isinstance(vector.vector.backend, BatchBackend)  # "auto" picks the compiled backend
    reference = SyncVectorEnv([lambda: EvaderEnv("fig5", config)] * B, autoreset_mode=mode)
    seen = _compare(vector, reference, steps=70, seed=5, states=True)
    assert seen["terminated"] > 0 and seen["truncated"] > 0


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
@pytest.mark.parametrize("normalize", [False, True])
def test_pursuit_vector_env_on_the_batch_is_sync_vector_env(mode, normalize):
    config = EnvConfig(
        max_time=2.0, scenario_params={"obstacles": 4}, safe_actions=True, rewards=SHAPED, normalize=normalize
    )
    vector = PursuitVectorEnv(3, "fig5", config, autoreset_mode=mode)
    assert isinstance(vector.vector.backend, BatchBackend)
    reference = SyncVectorEnv([lambda: PursuitEnv("fig5", config)] * 3, autoreset_mode=mode)
    seen = _compare(vector, reference, steps=45, seed=11, states=True)
    assert seen["truncated"] > 0


@pytest.mark.parametrize(
    "pursuers, evader", [("greedy", "flee-nearest"), ("oavc", "random-walk"), ("sh", "gap-seeking"), ("am", "predictive")]
)
def test_batch_backend_other_strategies_are_sync_vector_env(pursuers, evader):
    config = EnvConfig(pursuers=pursuers, evader=evader, max_time=2.0, scenario_params={"obstacles": 4},
                       safe_actions=True, rewards=SHAPED)  # fmt: skip
    for vector_cls, single_cls in ((EvaderVectorEnv, EvaderEnv), (PursuitVectorEnv, PursuitEnv)):
        vector = vector_cls(3, "fig5", config, backend="batch")
        reference = SyncVectorEnv([lambda cls=single_cls: cls("fig5", config)] * 3)
        _compare(vector, reference, steps=30, seed=21, states=True)


def test_the_backends_agree_without_a_reference_wrapper():
    """The same vector environment on both backends, through many autoresets (1 s episodes)."""
    config = EnvConfig(max_time=1.0, scenario_params={"obstacles": 4}, safe_actions=True, rewards=SHAPED)
    fast = EvaderVectorEnv(6, "fig5", config, backend="batch", autoreset_mode="SameStep")
    slow = EvaderVectorEnv(6, "fig5", config, backend="games", autoreset_mode="SameStep")
    assert isinstance(slow.vector.backend, GameBatch)
    np.testing.assert_array_equal(fast.reset(seed=[3, 1, 4, 1, 5, 9])[0], slow.reset(seed=[3, 1, 4, 1, 5, 9])[0])
    rng = np.random.default_rng(2)
    for _ in range(60):
        a = rng.uniform(-1.5, 1.5, (6, 2)).astype(np.float32)
        got, want = fast.step(a), slow.step(a)
        for g, w in zip(got[:4], want[:4]):
            np.testing.assert_array_equal(g, w)
        _assert_infos_equal(got[4], want[4])
        np.testing.assert_array_equal(fast.state(), slow.state())
        np.testing.assert_array_equal(fast.vector.backend.positions, slow.vector.backend.positions)


@pytest.mark.parametrize("safe", [False, True])
@pytest.mark.parametrize(
    "scenario, params",
    [("fig5", {"obstacles": 12}), ("forest-random", {"obstacles": 12}), ("large-world", {"obstacles": 6}),
     ("open", {}), ("forest", {})],
)  # fmt: skip
def test_every_family_on_the_batch_is_the_games_through_partial_resets(scenario, params, safe):
    """Each family, both safe_actions, evader and pursuer team learning, random commands
    of up to 1.5× full speed (colliding moves the game rejects), 1 s episodes (a partial
    reset of some sub-environments every few steps)."""
    config = EnvConfig(max_time=1.0, scenario_params=params, safe_actions=safe, rewards=SHAPED)
    rejected = 0
    for cls in (EvaderVectorEnv, PursuitVectorEnv):
        fast = cls(5, scenario, config, backend="batch", autoreset_mode="SameStep")
        slow = cls(5, scenario, config, backend="games", autoreset_mode="SameStep")
        seeds = [7, 2, 8, 2, 11]
        np.testing.assert_array_equal(fast.reset(seed=seeds)[0], slow.reset(seed=seeds)[0])
        rng = np.random.default_rng(4)
        for _ in range(24):
            a = rng.uniform(-1.5, 1.5, fast.action_space.shape).astype(np.float32)
            got, want = fast.step(a), slow.step(a)
            for g, w in zip(got[:4], want[:4]):
                np.testing.assert_array_equal(g, w)
            _assert_infos_equal(got[4], want[4])
            np.testing.assert_array_equal(fast.state(), slow.state())
            rejected += int(slow.vector.backend.rejected.sum())
    if not safe and scenario == "fig5":
        assert rejected > 0  # the put-back path ran (pursuers start 0.4 m apart)


@pytest.mark.parametrize(
    "learners, config, why",
    [
        (["pursuer_1", "evader_0"], SAFE, "learners pursuer_1, evader_0"),
        (["pursuer_0"], SAFE, "learners pursuer_0"),
        (["evader_0"], EnvConfig(safe_actions=True, dynamics="unicycle"), "dynamics 'unicycle'"),
        (["evader_0"], EnvConfig(safe_actions=True, pursuers="blockade"), "pursuers 'blockade'"),
        (
            ["pursuer_0", "pursuer_1", "pursuer_2", "pursuer_3"],
            EnvConfig(safe_actions=True, pursuers="greedy", pursuer_params={"safe": False}),
            "pursuers 'greedy' with safe: false learning",
        ),
        (
            ["pursuer_0", "pursuer_1", "pursuer_2", "pursuer_3"],
            EnvConfig(safe_actions=True, pursuers="am", pursuer_params={"safe": False}),
            "pursuers 'am' with safe: false learning",
        ),
    ],
)
def test_uncovered_configurations_fall_back_or_are_refused_by_name(learners, config, why):
    auto = BatchedParallelEnv(2, "fig5", learners, config)
    assert isinstance(auto.vector.backend, GameBatch)
    with pytest.raises(InputError, match=re.escape(f"backend 'batch': not covered: {why}")):
        BatchedParallelEnv(2, "fig5", learners, config, backend="batch")


def test_uncertainty_falls_back_to_the_games():
    import dataclasses

    from encircle.world import load_scenario
    from encircle.world.uncertainty import uncertainty_from_dict

    sc = load_scenario("forest")
    noisy = dataclasses.replace(sc, uncertainty=uncertainty_from_dict({"position_noise": 0.05}))
    config = EnvConfig(safe_actions=True)
    assert isinstance(EvaderVectorEnv(2, sc, config).vector.backend, BatchBackend)
    assert isinstance(EvaderVectorEnv(2, noisy, config).vector.backend, GameBatch)
    with pytest.raises(InputError, match="not covered: uncertainty"):
        EvaderVectorEnv(2, noisy, config, backend="batch")


def test_reset_seed_rules():
    """An int gives s + i; a list one seed each; None continues each generator."""
    vector = EvaderVectorEnv(3, "fig5", SHORT)
    single = EvaderEnv("fig5", SHORT)
    obs, _ = vector.reset(seed=[9, 2, 4])
    for i, s in enumerate([9, 2, 4]):
        np.testing.assert_array_equal(obs[i], single.reset(seed=s)[0])
    again, _ = vector.reset()
    for i, s in enumerate([9, 2, 4]):
        single.reset(seed=s)
        np.testing.assert_array_equal(again[i], single.reset()[0])
    with pytest.raises(InputError, match="3 seeds"):
        vector.reset(seed=[1, 2])


def test_make_vec_uses_the_vector_entry_point():
    env = gymnasium.make_vec("encircle/Evader-v0", num_envs=5, scenario="fig5", config=SHORT)
    assert isinstance(env.unwrapped, EvaderVectorEnv) and env.num_envs == 5
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    obs, _ = env.reset(seed=0)
    assert obs.shape == (5, *env.single_observation_space.shape)
    team = gymnasium.make_vec("encircle/Pursuit-v0", num_envs=2, scenario="fig5", config=SHORT)
    obs, _ = team.reset(seed=0)
    assert isinstance(team.unwrapped, PursuitVectorEnv) and obs.shape == (2, 4, obs.shape[-1])
    assert team.unwrapped.state().shape == (2, *team.unwrapped.single_state_space.shape)


def test_normalised_spaces_are_unit_boxes():
    vector = EvaderVectorEnv(2, "forest", EnvConfig(normalize=True), backend="games")
    for space in (vector.single_observation_space, vector.single_action_space, vector.single_state_space):
        assert np.all(space.low == -1.0) and np.all(space.high == 1.0)
    obs, _ = vector.reset(seed=0)
    assert np.all(np.abs(obs) <= 1.0)
    # An action of 1 is full speed along the axis: the evader moves v_max·Δt.
    game = vector.vector.backend.games[0]
    e0 = game.evader.copy()
    vector.step(np.array([[1.0, 0.0], [0.0, 1.0]], dtype=np.float32))
    sc = game.scenario
    np.testing.assert_allclose(game.evader - e0, [sc.evader.max_speed * sc.dt, 0.0], atol=1e-12)


def _parallel_reference(seeds, learners, steps, rng, config=SHORT):
    """Independent ParallelEnvs with next-step autoreset done by hand."""
    envs = [parallel_env("fig5", learners, config) for _ in seeds]
    obs = [e.reset(seed=s)[0] for e, s in zip(envs, seeds)]
    pending = [False] * len(envs)
    yield obs, None
    for _ in range(steps):
        actions = {a: rng.uniform(-1.5, 1.5, (len(envs), 2)).astype(np.float32) for a in learners}
        out = []
        for i, e in enumerate(envs):
            if pending[i]:
                o, _ = e.reset()
                zero = dict.fromkeys(learners, 0.0)
                out.append((o, zero, dict.fromkeys(learners, False), dict.fromkeys(learners, False), None))
                pending[i] = False
            else:
                o, r, te, tr, info = e.step({a: actions[a][i] for a in learners})
                pending[i] = any(te.values()) or any(tr.values())
                out.append((o, r, te, tr, info))
        yield out, actions


@pytest.mark.parametrize(
    "learners, config, backend",
    [
        (["pursuer_1", "evader_0"], SHORT, GameBatch),
        (["evader_0"], SHORT, BatchBackend),
        (["pursuer_0", "pursuer_1", "pursuer_2", "pursuer_3"], SHORT, BatchBackend),
        (["evader_0"], SAFE, BatchBackend),
        (["pursuer_0", "pursuer_1", "pursuer_2", "pursuer_3"], SAFE, BatchBackend),
    ],
)
def test_batched_parallel_env_is_parallel_envs(learners, config, backend):
    seeds = [3, 4, 5]
    batched = BatchedParallelEnv(3, "fig5", learners, config)
    assert isinstance(batched.vector.backend, backend)
    assert batched.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    reference = _parallel_reference(seeds, learners, 70, np.random.default_rng(0), config)
    obs0, _ = next(reference)
    obs, infos = batched.reset(seed=3)
    for a in learners:
        np.testing.assert_array_equal(obs[a], np.stack([o[a] for o in obs0]))
    ends = 0
    for out, actions in reference:
        obs, rewards, terms, truncs, infos = batched.step(actions)
        for a in learners:
            assert obs[a].shape == (3, *batched.observation_space(a).shape)
            np.testing.assert_array_equal(obs[a], np.stack([o[0][a] for o in out]))
            np.testing.assert_array_equal(rewards[a], [o[1][a] for o in out])
            np.testing.assert_array_equal(terms[a], [o[2][a] for o in out])
            np.testing.assert_array_equal(truncs[a], [o[3][a] for o in out])
            for i, o in enumerate(out):
                if o[4] is None:  # reset this step: no info
                    assert not infos[a].get("_outcome", np.zeros(3, dtype=bool))[i]
                else:
                    assert infos[a]["outcome"][i] == o[4][a]["outcome"]
                    assert infos[a]["collision"][i] == o[4][a]["collision"]
        ends += int(terms[learners[0]].sum() + truncs[learners[0]].sum())
        assert batched.agents == learners  # never shrinks
    assert ends > 3
    assert batched.state().shape == (3, *batched.state_space.shape)


def test_bad_vector_input_is_named():
    with pytest.raises(InputError, match="num_envs"):
        EvaderVectorEnv(0, "forest")
    with pytest.raises(InputError, match="autoreset_mode"):
        EvaderVectorEnv(2, "forest", autoreset_mode="sometimes")
    env = EvaderVectorEnv(2, "forest")
    env.reset(seed=0)
    with pytest.raises(InputError, match="shape"):
        env.step(np.zeros((3, 2)))
    with pytest.raises(InputError, match=r"actions\[1\] \(evader_0\)"):
        env.step(np.array([[0.0, 0.0], [np.nan, 0.0]]))
    team = PursuitEnv("forest")
    team.reset(seed=0)
    with pytest.raises(InputError, match=r"shape \(7, 2\)"):
        team.step(np.zeros((3, 2)))
    batched = BatchedParallelEnv(2, "forest", ["evader_0"])
    batched.reset(seed=0)
    with pytest.raises(InputError, match="pursuer_0"):
        batched.step({"pursuer_0": np.zeros((2, 2))})
