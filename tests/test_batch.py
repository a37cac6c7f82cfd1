"""The batched engine runs the same pursuits as ``simulate``, trial for trial.

For every covered pursuer × evader pair, hundreds of seeds of scenes with obstacles
(``fig5`` with 16, ``forest-random``) and free space (``open``): the same outcome,
capture step and metrics, and the same positions, phases and boxes at every sample —
bit for bit, which is stronger than the 1e-12 m asked of it. ``max_time`` is cut to
15 s so the comparison stays short; at that length the pairs still end in all three
ways (capture, escape, timeout).
"""

from __future__ import annotations

import dataclasses
import math
from functools import cache

import numpy as np
import pytest

from encircle import simulate
from encircle.batch import BatchTrial, coverage, pack, run_batch
from encircle.batch import kernels as K
from encircle.errors import InputError, NonFiniteStateError
from encircle.geometry.exact import numpy_sum, python_hypot
from encircle.world import load_scenario

PURSUERS = ["oa-ecbvc", "greedy", "oavc", "sh", "am"]
EVADERS = ["voronoi-centroid", "flee-nearest", "random-walk", "static", "gap-seeking", "predictive", "waypoints"]
#: Parameters the evaders need (waypoints: the points, inside every family's world).
EVADER_PARAMS = {"waypoints": {"points": [[4.0, 4.0], [-4.0, 3.0], [0.0, -5.0]], "loop": True, "tolerance": 0.3}}
MAX_TIME = 15.0
#: (family, parameters, seeds): 200 seeds per pair, most of them with obstacles.
FAMILIES = [("fig5", {"obstacles": 16}, range(120)), ("forest-random", {}, range(40)), ("open", {}, range(40))]


@cache
def scene(family: str, seed: int, params: tuple = ()):
    return load_scenario(family, seed=seed, **dict(params))


def _trials(pursuers, evader, pursuer_params=None, families=FAMILIES, max_time=MAX_TIME, evader_params=None):
    return [
        BatchTrial(
            scene(f, s, tuple(sorted(p.items()))), s, pursuers, evader, dict(pursuer_params or {}),
            dict(evader_params or {}), max_time,
        )
        for f, p, seeds in families
        for s in seeds
    ]


def _timeless(metrics) -> dict:
    d = metrics.to_dict()
    d.pop("planner_ms_per_step")
    return d


def _assert_same(trials, result):
    outcomes = set()
    for trial, metrics, traj in zip(trials, result.metrics, result.trajectories):
        ref = simulate(
            trial.scenario, trial.pursuers, trial.evader, seed=trial.seed,
            pursuer_params=trial.pursuer_params, evader_params=trial.evader_params, max_time=trial.max_time,
        )
        where = f"{trial.scenario.name} seed {trial.seed}"
        assert _timeless(metrics) == _timeless(ref.metrics), where
        r = ref.trajectory
        assert np.array_equal(traj.t, r.t), where
        assert np.array_equal(traj.pursuers, r.pursuers), where
        assert np.array_equal(traj.evader, r.evader), where
        assert np.array_equal(traj.encirclement_distance, r.encirclement_distance), where
        assert np.array_equal(traj.phase, r.phase), where
        assert np.array_equal(traj.box, r.box, equal_nan=True), where
        outcomes.add(ref.metrics.outcome)
    return outcomes


@pytest.mark.parametrize("evader", EVADERS)
@pytest.mark.parametrize("pursuers", PURSUERS)
def test_batch_equals_simulate(pursuers, evader):
    trials = _trials(pursuers, evader, evader_params=EVADER_PARAMS.get(evader))
    result = run_batch(trials, record=True)
    outcomes = _assert_same(trials, result)
    assert len(trials) >= 200
    assert "captured" in outcomes or "escaped" in outcomes  # not only timeouts


@pytest.mark.parametrize(
    ("pursuers", "params"),
    [
        ("oa-ecbvc", {"shrink": "displacement", "shrink_gain": 0.7}),
        ("oa-ecbvc", {"encircle_min_half": None, "loss_hysteresis": 0.0}),
        ("oa-ecbvc", {"min_box_half": 0.4, "encircle_min_half": 1.5}),
        ("greedy", {"safe": False}),
        ("greedy", {"lookahead": 0.5}),
        ("oavc", {"sigma": 0.7}),
        ("sh", {"safe": False}),
        ("sh", {"lookahead": 0.5, "deviation": 1.0, "gain": 3.0}),
        ("am", {"safe": False}),
        ("am", {"lookahead": 0.3}),
    ],
)
def test_batch_equals_simulate_with_parameters(pursuers, params):
    families = [("fig5", {"obstacles": 16}, range(200, 230)), ("open", {}, range(200, 210))]
    trials = _trials(pursuers, "voronoi-centroid", params, families, max_time=30.0)
    _assert_same(trials, run_batch(trials, record=True))


@pytest.mark.parametrize(
    ("evader", "params"),
    [
        ("gap-seeking", {"overshoot": 0.5, "distance_weight": 0.3}),
        ("predictive", {"horizon": 0.3}),
        ("waypoints", {"points": [[6.0, -2.0], [1.0, 1.0]], "tolerance": 0.05}),
    ],
)
def test_batch_equals_simulate_with_evader_parameters(evader, params):
    families = [("fig5", {"obstacles": 16}, range(200, 230)), ("open", {}, range(200, 210))]
    trials = _trials("oa-ecbvc", evader, families=families, max_time=30.0, evader_params=params)
    _assert_same(trials, run_batch(trials, record=True))


def test_long_trials_and_phases():
    """Full-length trials (120 s): the capture phase, its losses and every outcome."""
    trials = _trials("oa-ecbvc", "voronoi-centroid", families=[("fig5", {"obstacles": 8}, range(16))], max_time=None)
    trials += _trials("oa-ecbvc", "flee-nearest", families=[("open", {}, range(8))], max_time=None)
    result = run_batch(trials, record=True)
    _assert_same(trials, result)
    assert any(m.encirclement_losses > 0 for m in result.metrics) or any(
        (t.phase == 1).any() for t in result.trajectories
    )


def test_threads_do_not_change_results():
    trials = _trials("oa-ecbvc", "random-walk", families=[("fig5", {"obstacles": 16}, range(300, 340))])
    one = run_batch(trials, threads=1)
    two = run_batch(trials, threads=2)
    assert np.array_equal(one.codes, two.codes) and np.array_equal(one.steps, two.steps)
    assert [_timeless(m) for m in one.metrics] == [_timeless(m) for m in two.metrics]


def test_no_step_and_non_finite_trials():
    sc = scene("open", 0)
    # A trial allowed no step is refused by both, with the same message.
    with pytest.raises(InputError, match="a trial of no step") as refused:
        simulate(sc, seed=0, max_time=1e-12)
    with pytest.raises(InputError, match="a trial of no step") as refused_too:
        run_batch([BatchTrial(sc, 0, max_time=1e-12)])
    assert str(refused.value) == str(refused_too.value)
    # A non-finite position stops the trial where simulate raises, with no metrics.
    P = sc.pursuers.positions.copy()
    P[2, 0] = math.nan
    broken = dataclasses.replace(sc, pursuers=dataclasses.replace(sc.pursuers, positions=P))
    with pytest.raises(NonFiniteStateError) as raised:
        simulate(broken, seed=0)
    r = run_batch([BatchTrial(broken, 0), BatchTrial(sc, 0, max_time=2.0)])
    assert r.codes[0] == 4 and r.outcomes[0] == "failed" and r.metrics[0] is None
    assert r.steps[0] == raised.value.step
    assert r.outcomes[1] == "timeout" and r.metrics[1] is not None


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"dynamics": "triple"}, "dynamics"),
        ({"dynamics": "unicycle"}, "dynamics"),
        ({"uncertainty": {"position_noise": 0.01}}, "uncertainty"),
        ({"pursuers": "blockade"}, "pursuers 'blockade'"),
        ({"scenario": load_scenario("multi", seed=0)}, "evaders"),
        ({"scenario": load_scenario("fig5", seed=0, sensing_range=4.0)}, "sensing"),
    ],
)
def test_uncovered_trials_are_reported(change, words):
    trial = dataclasses.replace(BatchTrial(scene("open", 0), 0), **change)
    why = coverage(trial)
    assert why is not None and words in why
    with pytest.raises(InputError, match="not covered by the batch"):
        run_batch([trial])


def test_bad_input_is_an_input_error():
    with pytest.raises(InputError, match="shrink"):
        coverage(BatchTrial(scene("open", 0), 0, "oa-ecbvc", pursuer_params={"shrink": "fast"}))
    with pytest.raises(InputError, match="at least one"):
        pack([])


def test_random_walk_draws_ahead_equal_draws_per_step():
    """pack() takes a random walk's turns in one call; the strategy draws one per plan."""
    a, b = np.random.default_rng(5), np.random.default_rng(5)
    ahead = a.normal(0.0, 0.3, size=500)
    assert np.array_equal(ahead, [float(b.normal(0.0, 0.3)) for _ in range(500)])


def test_packed_obstacles_differ_per_trial():
    trials = [BatchTrial(scene("fig5", s, (("obstacles", n),)), s) for s, n in [(0, 0), (1, 16), (2, 5)]]
    p = pack(trials)
    counts = [int(p.packed[p.obstacle_start[b]]) for b in range(3)]
    assert counts == [0, 16, 5]
    assert p.floats.shape == (3, K.N_FLOATS)


def test_numpy_sum_is_numpys_order():
    rng = np.random.default_rng(1)
    for n in [*range(300), 1000, 1201, 4097, 12345]:
        a = rng.standard_normal(n) * 10.0 ** rng.uniform(-3, 16, n)
        assert numpy_sum(a, n) == a.sum(), n


def test_python_hypot_is_math_hypot():
    rng = np.random.default_rng(2)
    x = rng.standard_normal(20_000) * 10.0 ** rng.uniform(-300, 300, 20_000)
    y = rng.standard_normal(20_000) * 10.0 ** rng.uniform(-300, 300, 20_000)
    x[:10_000] = rng.standard_normal(10_000)  # comparable magnitudes, where the two libraries differ most
    y[:10_000] = rng.standard_normal(10_000)
    for u, v in zip(x.tolist(), y.tolist()):
        assert python_hypot(u, v) == math.hypot(u, v), (u, v)
    for u, v in [(0.0, 0.0), (-0.0, 3.0), (math.inf, math.nan), (math.nan, 1.0), (-math.inf, 2.0)]:
        got, want = python_hypot(u, v), math.hypot(u, v)
        assert got == want or (math.isnan(got) and math.isnan(want))


# --- the step-wise API ----------------------------------------------------------------


def test_batch_world_without_learners_steps_the_same_trials():
    from encircle.batch import BatchWorld

    seeds = list(range(400, 424))
    world = BatchWorld("fig5", scenario_params={"obstacles": 16}, max_time=MAX_TIME, evader="random-walk")
    world.reset(seeds)
    trials = [BatchTrial(world.scenario(b), s, None, "random-walk", {}, {}, MAX_TIME) for b, s in enumerate(seeds)]
    ref = run_batch(trials, record=True)
    k = 0
    while True:
        for b, traj in enumerate(ref.trajectories):
            if k <= traj.steps:
                assert np.array_equal(world.pursuers[b], traj.pursuers[k]), (b, k)
                assert np.array_equal(world.evader[b], traj.evader[k]), (b, k)
                assert world.encirclement_distance[b] == traj.encirclement_distance[k]
        codes, done = world.step()
        k += 1
        if done.all():
            break
    assert np.array_equal(world.codes, ref.codes) and np.array_equal(world.steps, ref.steps)
    _, done = world.step()  # finished trials stay as they ended
    assert np.array_equal(world.steps, ref.steps)


def test_batch_world_evader_learner_moves_as_the_game_with_safe_actions():
    from encircle.batch import BatchWorld
    from encircle.envs import EnvConfig, PursuitGame

    seeds = [3, 4, 5, 6]
    world = BatchWorld("fig5", learners="evader", scenario_params={"obstacles": 16}, max_time=MAX_TIME)
    world.reset(seeds)
    rng = np.random.default_rng(0)
    games = []
    for s in seeds:
        game = PursuitGame("fig5", ("evader_0",), EnvConfig(scenario_params={"obstacles": 16}, safe_actions=True,
                                                          max_time=MAX_TIME))
        game.reset(s)
        games.append(game)
    for _ in range(60):
        actions = rng.uniform(-1.5, 1.5, (len(seeds), 1, 2))
        for b, game in enumerate(games):
            if not game.done:
                game.step({"evader_0": actions[b, 0]})
        world.step(actions)
        for b, game in enumerate(games):
            assert np.array_equal(world.evader[b], game.evader) and np.array_equal(world.pursuers[b], game.pursuers)
            assert (world.codes[b] != 0) == game.done


def test_batch_world_pursuer_learners_stay_safe_and_within_speed():
    from encircle.batch import BatchWorld
    from encircle.metrics import compute_metrics
    from encircle.sim.trajectory import Trajectory

    world = BatchWorld("fig5", learners="pursuers", scenario_params={"obstacles": 16}, max_time=MAX_TIME)
    world.reset(range(8))
    rng = np.random.default_rng(1)
    history = [world.pursuers.copy()]
    for _ in range(80):
        before = world.pursuers.copy()
        running = world.codes == 0
        world.step(rng.uniform(-3.0, 3.0, (8, 4, 2)))
        moved = np.hypot(*(world.pursuers - before).transpose(2, 0, 1))
        assert (moved[running] <= 1.0 * 0.1 * (1 + 1e-9)).all()
        history.append(world.pursuers.copy())
    H = np.stack(history, axis=1)  # (B, T, n, 2)
    for b in range(8):
        sc = world.scenario(b)
        T = H.shape[1]
        traj = Trajectory(sc, np.arange(T) * sc.dt, H[b], np.repeat(world.evader[b][None], T, 0), np.zeros(T),
                          np.zeros(T, dtype=np.int8), np.zeros((T, 4)))
        assert compute_metrics(traj).collisions == 0


def test_batch_world_partial_reset_and_bad_actions():
    from encircle.batch import BatchWorld

    world = BatchWorld("open", learners="evader")
    world.reset([0, 1, 2])
    for _ in range(5):
        world.step(np.zeros((3, 1, 2)))
    kept = world.pursuers[0].copy(), world.steps[0]
    world.reset([7], which=[1])
    fresh = BatchWorld("open", learners="evader")
    fresh.reset([7])
    assert np.array_equal(world.pursuers[1], fresh.pursuers[0]) and world.steps[1] == 0
    assert np.array_equal(world.pursuers[0], kept[0]) and world.steps[0] == kept[1]
    world.step(np.ones((3, 1, 2)))
    fresh.step(np.ones((1, 1, 2)))
    assert np.array_equal(world.evader[1], fresh.evader[0])
    with pytest.raises(InputError, match="expected shape"):
        world.step(np.zeros((3, 4, 2)))
    with pytest.raises(InputError, match="not finite"):
        world.step(np.full((3, 1, 2), np.nan))
    with pytest.raises(InputError, match="learners: expected one of"):
        BatchWorld("open", learners="everyone")
    with pytest.raises(InputError, match="no learners"):
        still = BatchWorld("open")
        still.reset([0])
        still.step(np.zeros((1, 1, 2)))


def test_waypoints_advance_cycle_or_stop():
    """The waypoint rule the strategy and the batch share, on its three branches."""
    from encircle.strategies.evaders import waypoint_wish

    points = np.array([0.0, 0.0, 3.0, 4.0])  # (0, 0), then (3, 4)
    assert waypoint_wish(points, 0, 1.0, 0.0, 0.5, False) == (0.0, 0.0, 0)  # not there yet
    assert waypoint_wish(points, 0, 0.3, 0.0, 0.5, False) == (3.0, 4.0, 1)  # there: the next one
    assert waypoint_wish(points, 1, 3.0, 4.0, 0.5, True) == (0.0, 0.0, 0)  # the last, looping
    assert waypoint_wish(points, 1, 3.0, 4.0, 0.5, False) == (3.0, 4.0, 1)  # the last, staying
