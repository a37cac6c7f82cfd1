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

PURSUERS = ["oa-ecbvc", "greedy", "oavc"]
EVADERS = ["voronoi-centroid", "flee-nearest", "random-walk", "static"]
MAX_TIME = 15.0
#: (family, parameters, seeds): 200 seeds per pair, most of them with obstacles.
FAMILIES = [("fig5", {"obstacles": 16}, range(120)), ("forest-random", {}, range(40)), ("open", {}, range(40))]


@cache
def scene(family: str, seed: int, params: tuple = ()):
    return load_scenario(family, seed=seed, **dict(params))


def _trials(pursuers, evader, pursuer_params=None, families=FAMILIES, max_time=MAX_TIME):
    return [
        BatchTrial(scene(f, s, tuple(sorted(p.items()))), s, pursuers, evader, dict(pursuer_params or {}), {}, max_time)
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
            pursuer_params=trial.pursuer_params, max_time=trial.max_time,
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
    trials = _trials(pursuers, evader)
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
    ],
)
def test_batch_equals_simulate_with_parameters(pursuers, params):
    families = [("fig5", {"obstacles": 16}, range(200, 230)), ("open", {}, range(200, 210))]
    trials = _trials(pursuers, "voronoi-centroid", params, families, max_time=30.0)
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


def test_no_step_and_non_finite_events():
    sc = scene("open", 0)
    # A trial allowed no step ends at sample 0 with a timeout, as in simulate.
    tiny = BatchTrial(sc, 0, max_time=1e-12)
    r = run_batch([tiny])
    assert r.outcomes == ["timeout"] and r.steps[0] == 0
    assert _timeless(r.metrics[0]) == _timeless(simulate(sc, seed=0, max_time=1e-12).metrics)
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
        ({"pursuers": "sh"}, "pursuers 'sh'"),
        ({"evader": "waypoints", "evader_params": {"points": [[1.0, 1.0]]}}, "evader 'waypoints'"),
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
