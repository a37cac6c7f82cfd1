"""Games of several evaders (issue 15): scenario keys, the assignment, the game's rules,
the safety guarantee checked from the recorded trajectory with shapely, and the outputs.

A captured evader stops and keeps a disc (its radius, shrunk to the gap the nearest
pursuer left at capture) that no pursuer enters afterwards; the guarantee is checked
against that disc, recomputed here from the positions alone.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scenes import random_scene
from test_safety import TOL, assert_trajectory_safe

import encircle
from encircle.errors import InputError
from encircle.strategies.assignment import Assigner, balanced_assignment, chased_evaders
from encircle.world import load_scenario
from encircle.world.builtin import builtin_scenario
from encircle.world.parsing import scenario_from_dict


def assert_evaders_safe(traj, held=None) -> None:
    """Evaders clear of obstacles (shapely) and of each other; after an evader leaves the
    game, every pursuer stays clear of the disc it held then: ``held`` (m,) [m] the discs
    the world gave them (``World.evader_radii``), else recomputed from the positions."""
    sc = traj.scenario
    E = traj.evaders  # (T, m, 2)
    T, m, _ = E.shape
    r = sc.evader.radii
    pts = shapely.points(E.reshape(-1, 2))
    for o, poly in enumerate(sc.obstacles):
        shape = shapely.Polygon(poly)
        assert not shapely.contains(shape, pts).any(), f"an evader entered obstacle {o}"
        worst = (shapely.distance(pts, shape).reshape(T, m) - r[None, :]).min()
        assert worst >= -TOL, f"obstacle {o}: an evader's clearance {worst:.3e} m below its radius"
    iu, ju = np.triu_indices(m, 1)
    gap = (np.linalg.norm(E[:, iu] - E[:, ju], axis=2) - (r[iu] + r[ju])).min()
    assert gap >= -TOL, f"evaders: clearance {gap:.3e} m below r_a + r_b"
    P, rp = traj.pursuers, sc.pursuers.radii
    status = traj.evader_status
    for k in range(m):
        out = np.flatnonzero(status[:, k] != 0)
        if not out.size:
            continue
        c = out[0]
        assert np.all(E[c:, k] == E[c, k]), f"evader {k} moved after leaving the game"
        d = np.linalg.norm(P[c:] - E[c, k], axis=2) - rp[None, :]  # (T - c, n) gaps
        disc = min(r[k], max(0.0, d[0].min())) if held is None else held[k]
        assert d.min() >= disc - TOL, f"a pursuer entered evader {k}'s held disc ({d.min():.3e} < {disc:.3e})"


SEVERAL = st.tuples(
    st.integers(0, 2**31 - 1),
    st.sampled_from([3, 5, 8]),  # pursuers
    st.sampled_from([2, 3]),  # evaders
    st.sampled_from([0, 10, 25]),  # obstacles
    st.sampled_from([(0.0, 0.0), (1e4, -1e4)]),
    st.sampled_from(["oa-ecbvc", "greedy", "am", "sh", "oavc", "blockade"]),
    st.sampled_from(["voronoi-centroid", "flee-nearest", "static", "gap-seeking", "random-walk", "predictive"]),
)


@settings(max_examples=120, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(SEVERAL)
def test_several_evaders_never_collide(scene):
    seed, n, m, obstacles, origin, pursuers, evader = scene
    rng = np.random.default_rng(seed)
    sc = random_scene(rng, n, obstacles, origin=origin, side=9.0 + 0.3 * obstacles**0.5 * 2, max_time=6.0, evaders=m)
    result = encircle.simulate(sc, pursuers, evader, seed=seed)
    traj = result.trajectory
    assert_trajectory_safe(traj)
    assert_evaders_safe(traj)
    assert result.metrics.collisions == 0 and result.metrics.evader_collisions == 0


def test_long_several_evader_runs_are_safe():
    """Through captures: held discs, regrouping and the capture phase."""
    for seed in range(6):
        rng = np.random.default_rng(500 + seed)
        sc = random_scene(rng, 8, 15, side=12.0, max_time=40.0, evaders=3)
        result = encircle.simulate(sc, seed=seed)
        assert_trajectory_safe(result.trajectory)
        assert_evaders_safe(result.trajectory)


# -- the assignment ---------------------------------------------------------------------


@settings(max_examples=200, deadline=None, derandomize=True)
@given(st.integers(0, 2**31 - 1), st.integers(1, 12), st.integers(1, 5), st.integers(1, 4))
def test_assignment_is_balanced_and_deterministic(seed, n, m, min_group):
    rng = np.random.default_rng(seed)
    P, E = rng.uniform(0, 20, (n, 2)), rng.uniform(0, 20, (m, 2))
    free = rng.uniform(size=m) < 0.7
    free[int(rng.integers(m))] = True
    chased = chased_evaders(P, E, free, min_group)
    a = balanced_assignment(P, E, chased)
    assert np.array_equal(a, balanced_assignment(P.copy(), E.copy(), chased.copy()))
    assert set(a.tolist()) <= set(np.flatnonzero(free).tolist())
    g = min(int(free.sum()), max(1, n // min_group))
    assert len(chased) == g
    counts = np.bincount(a, minlength=m)[chased]
    assert counts.min() >= n // g, "every chased evader has at least ⌊n/g⌋ pursuers"
    if n >= min_group:
        assert counts.min() >= min_group or n // g < min_group


def test_assignment_is_the_least_total_distance():
    """Against brute force over every balanced split (scipy's solver is the method's)."""
    from itertools import permutations

    rng = np.random.default_rng(3)
    for _ in range(20):
        P, E = rng.uniform(0, 10, (6, 2)), rng.uniform(0, 10, (2, 2))
        a = balanced_assignment(P, E, np.array([0, 1]))
        cost = np.linalg.norm(P - E[a], axis=1).sum()
        best = min(
            np.linalg.norm(P - E[np.array(perm)], axis=1).sum() for perm in set(permutations([0, 0, 0, 1, 1, 1]))
        )
        assert cost == pytest.approx(best)


def test_assigner_hysteresis_holds_until_an_evader_leaves():
    P = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [10.0, 0.0], [11.0, 0.0], [12.0, 0.0]])
    E = np.array([[1.0, 1.0], [11.0, 1.0]])
    free = np.array([True, True])
    sticky = Assigner(3, hysteresis=1.0)
    first = sticky(P, E, free).copy()
    assert first.tolist() == [0, 0, 0, 1, 1, 1]
    swapped = E[::-1].copy()
    assert sticky(P, swapped, free).tolist() == first.tolist(), "hysteresis 1: no switch while both are free"
    assert Assigner(3, hysteresis=0.0)(P, swapped, free).tolist() == [1, 1, 1, 0, 0, 0]
    assert sticky(P, swapped, np.array([True, False])).tolist() == [0] * 6, "re-solved when one leaves"


# -- the game ---------------------------------------------------------------------------


def test_multi_captures_both_evaders_by_default():
    result = encircle.simulate("multi")
    m = result.metrics
    assert m.outcome == "captured" and m.evaders == 2 and m.evaders_captured == 2
    assert m.capture_time == max(m.evader_capture_times)
    assert m.collisions == 0 and m.evader_collisions == 0
    assert result.trajectory.evader_status[-1].tolist() == [1, 1]


def test_a_captured_evader_leaves_the_game():
    result = encircle.simulate("multi", "greedy")
    traj = result.trajectory
    t1, t2 = sorted(result.metrics.evader_capture_times)
    assert t1 < t2
    first = int(np.argmin(result.metrics.evader_capture_times))
    c = round(t1 / traj.scenario.dt)
    assert traj.evader_status[c, first] == 1 and traj.evader_status[c - 1, first] == 0
    assert np.all(traj.evaders[c:, first] == traj.evaders[c, first]), "it stops"
    # No pursuer is assigned to it once it has left.
    assert not (traj.assignment[c:-1] == first).any()


def test_end_rules():
    """all-captured ends at the first escape; count plays on until no evader is left."""
    d = builtin_scenario("multi").to_dict()
    d["escape"] = {"xmin": 4.0, "ymin": 0.1, "xmax": 19.9, "ymax": 19.9}  # evader 0 starts 0.5 m inside
    d["evaders"] |= {"positions": [[4.5, 15.0], [10.2, 13.0]], "strategy": "flee-nearest"}
    first = encircle.simulate(scenario_from_dict(d), "greedy")
    count = encircle.simulate(scenario_from_dict(d | {"end": "count"}), "greedy")
    for result in (first, count):
        status = result.trajectory.evader_status
        assert status[-1, 0] == 2 and result.metrics.outcome == "escaped"
        assert not (status[-2] == 2).all(), "the trial ends at the sample that decides it"
    assert first.trajectory.evader_status[-1, 1] == 0, "all-captured: the first escape ends the trial"
    assert first.metrics.evaders_escaped == 1 and first.metrics.evaders_captured == 0
    assert count.trajectory.evader_status[-1, 1] == 1, "count: the other evader is still chased and caught"
    assert count.metrics.evaders_captured == 1 and count.metrics.evaders_escaped == 1
    assert count.metrics.evader_capture_times[0] is None and count.metrics.evader_capture_times[1] > 0


def test_one_evader_is_the_paper_game():
    """``evaders:`` with one entry is ``evader:``: the same scenario, the same trajectory."""
    d = builtin_scenario("fig5", seed=3).to_dict()
    e = d.pop("evader")
    d["evaders"] = [e]
    sc = scenario_from_dict(d)
    assert sc.to_dict() == builtin_scenario("fig5", seed=3).to_dict()
    a, b = encircle.simulate(sc, seed=3), encircle.simulate("fig5", seed=3)
    assert np.array_equal(a.trajectory.pursuers, b.trajectory.pursuers)
    assert a.trajectory.evaders is None and "evaders" not in a.metrics.to_dict()


# -- scenario files ---------------------------------------------------------------------


def test_evaders_key_forms(tmp_path):
    sc = builtin_scenario("multi")
    d = sc.to_dict()
    assert "evaders" in d and "evader" not in d
    again = scenario_from_dict(json.loads(json.dumps(d)))
    assert np.array_equal(again.evader.positions, sc.evader.positions)
    listed = dict(d)
    listed["evaders"] = [{"radius": 0.15, "max_speed": 0.9, "position": p} for p in d["evaders"]["positions"]]
    assert np.array_equal(scenario_from_dict(listed).evader.positions, sc.evader.positions)
    path = tmp_path / "two.yaml"
    path.write_text(json.dumps(d))
    assert load_scenario(str(path)).evader_count == 2


@pytest.mark.parametrize(
    "change, message",
    [
        ({"evader": {"radius": 0.15, "max_speed": 0.9, "position": [1, 1]}}, "exactly one of evader"),
        ({"evaders": []}, "evaders: needs at least one"),
        (
            {
                "evaders": [
                    {"radius": 0.15, "max_speed": 0.9, "position": [5, 15]},
                    {"radius": 0.15, "max_speed": 0.5, "position": [15, 5]},
                ]
            },
            "evaders[1].max_speed",
        ),
        (
            {"evaders": {"radius": 0.15, "max_speed": 0.9, "positions": [[5, 15], [5.1, 15]]}},
            "evaders[0] and [1]: overlap",
        ),
        (
            {"evaders": {"radius": 0.15, "max_speed": 0.9, "positions": [[5, 15], [30, 5]]}},
            "evaders[1]: [30.0, 5.0] is outside",
        ),
        ({"end": "some"}, "end: expected one of all-captured, count"),
    ],
)
def test_bad_evaders_are_named(change, message):
    d = builtin_scenario("multi").to_dict() | change
    with pytest.raises(InputError, match=message.replace("[", r"\[").replace("]", r"\]")):
        scenario_from_dict(d)


def test_every_strategy_plays_several_evaders():
    """Each pursuer chases the evader the assignment gives it, with its own law; each
    evader plans with its own state (its own random-walk heading, its own route)."""
    from encircle.strategies.base import strategy_names

    for pursuers in strategy_names("pursuer"):
        result = encircle.simulate("multi", pursuers, max_time=3.0)
        assignment = result.trajectory.assignment
        assert set(assignment[0].tolist()) == {0, 1}, f"{pursuers}: both evaders chased ({assignment[0]})"
        assert result.metrics.collisions == 0 and result.metrics.evader_collisions == 0
    walk = encircle.simulate("multi", "greedy", "random-walk", max_time=2.0).trajectory
    steps = np.diff(walk.evaders[:3], axis=0)  # (2, m, 2)
    headings = np.arctan2(steps[..., 1], steps[..., 0])
    assert not np.allclose(headings[:, 0], headings[:, 1]), "each evader walks its own heading"
    route = {"points": [[5.0, 5.0], [15.0, 15.0]]}
    way = encircle.simulate("multi", "greedy", "waypoints", evader_params=route, max_time=2.0)
    assert way.metrics.evader_collisions == 0


def test_a_trained_policy_plays_several_evaders_each_on_its_own_observation():
    """Each evader's mind gives the network the observation it was trained on (every
    pursuer and itself, its own last velocity); the other evaders cut its cell."""
    pytest.importorskip("torch")
    pytest.importorskip("stable_baselines3")
    sc = encircle.load_scenario("multi-fig5", seed=3, pursuers=4, evaders=2, obstacles=8)  # the model's team size
    result = encircle.simulate(sc, "greedy", "policy", evader_params={"path": "models/evader-open"}, seed=3)
    assert result.metrics.collisions == 0 and result.metrics.evader_collisions == 0
    assert_evaders_safe(result.trajectory)
    moved = np.abs(np.diff(result.trajectory.evaders[:5], axis=0)).sum(axis=(0, 2))
    assert (moved > 0).all(), "both evaders follow the policy"


def test_several_evaders_run_with_every_model_and_uncertainty():
    for dynamics in ("triple", "unicycle"):
        assert encircle.simulate("multi", dynamics=dynamics, max_time=0.5).trajectory.evaders.shape[1] == 2
    noisy = encircle.simulate("multi", uncertainty={"position_noise": 0.01}, max_time=0.5)
    assert noisy.trajectory.evaders.shape[1] == 2


def test_save_and_load_keep_every_evader(tmp_path):
    from encircle.sim.trajectory import load_trajectory

    result = encircle.simulate("multi", "greedy")
    path = tmp_path / "multi.npz"
    result.trajectory.save(path)
    back = load_trajectory(path)
    for k in ("evaders", "evader_status", "assignment", "group_phase", "group_box"):
        assert np.array_equal(getattr(back, k), getattr(result.trajectory, k), equal_nan=k == "group_box"), k
    assert encircle.compute_metrics(back).to_dict() | {"planner_ms_per_step": 0} == result.metrics.to_dict() | {
        "planner_ms_per_step": 0
    }


def test_figures_animation_and_replay_show_every_evader(tmp_path):
    from encircle.viz.animate import FrameRenderer
    from encircle.viz.frames import frame_cells
    from encircle.viz.replay import replay_data
    from encircle.viz.static import plot_trajectory, save_figure

    result = encircle.simulate("multi", "greedy", max_time=12.0)
    traj = result.trajectory
    n, m = traj.pursuers.shape[1], traj.evaders.shape[1]
    fc = frame_cells(traj)
    assert fc.counts.shape == (traj.t.shape[0], n + m) and (fc.counts[:, n:] >= 3).all()
    data = replay_data(traj, result.metrics)
    assert np.asarray(data["evaders"]).shape == traj.evaders.shape and len(data["cells"][0]) == n + m
    assert "evaders" not in replay_data(encircle.simulate("open", max_time=1.0).trajectory)
    ax = plot_trajectory(traj, result.metrics)
    assert len([line for line in ax.lines if line.get_gid() == "evader"]) == m
    save_figure(ax, tmp_path / "multi.png", dpi=50)
    frame = FrameRenderer(traj, result.metrics, size=3.0, dpi=50).render(traj.steps)
    assert frame.ndim == 3 and frame.shape[2] == 3


def test_the_store_keeps_every_evader(tmp_path):
    from encircle.experiments.store import ResultStore
    from encircle.experiments.trials import TrialSpec, run_trial

    several = TrialSpec.make("multi-fig5", 2, "greedy", scenario_params={"obstacles": 4})
    one = TrialSpec.make("fig5", 2, "greedy", scenario_params={"obstacles": 4})
    with ResultStore(tmp_path / "r.sqlite") as store:
        for spec in (several, one):
            store.record(spec, run_trial(spec) | {"status": "ok"}, None, None)
        rows = {r["scenario"]: r for r in store.rows()}
    expected = run_trial(several)
    assert rows["multi-fig5"]["evader_capture_times"] == list(expected["evader_capture_times"])
    assert rows["multi-fig5"]["evaders_captured"] == expected["evaders_captured"]
    assert rows["fig5"]["evaders"] is None and rows["fig5"]["evader_capture_times"] is None
