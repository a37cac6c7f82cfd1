"""Per-sample cells and distances that the figures, animations and replay draw.

Oracles: the planner itself, re-run on the recorded observations (its plans are what
the frames must reproduce); the public ``oa_ecbvc_cells`` wrapper for Eq. (8);
shapely for centre-to-obstacle distances; ``compute_metrics`` for d_mo / d_mp.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import shapely

import encircle
from encircle.core import observe
from encircle.metrics import compute_metrics
from encircle.strategies import make_strategy
from encircle.viz import frames as F
from encircle.world.scene import Scene


@pytest.fixture(scope="module")
def forest():
    return encircle.simulate("forest", max_time=14.0)


def _same_polygon(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and np.allclose(a, b, atol=1e-12)


def test_cells_are_the_planners_own_at_every_sample(forest):
    traj = forest.trajectory
    assert {0, 1} <= set(np.unique(traj.phase).tolist()), "the run should reach the capture phase"
    fc = F.frame_cells(traj)
    scene = Scene.from_scenario(traj.scenario)
    rngs = [np.random.default_rng(s) for s in np.random.SeedSequence(0).spawn(2)]
    pursuers = make_strategy("oa-ecbvc", "pursuer", {})
    evader = make_strategy("voronoi-centroid", "evader", {})
    pursuers.reset(scene, rngs[0])
    evader.reset(scene, rngs[1])
    n = traj.pursuers.shape[1]
    for k in range(traj.steps):
        obs = observe(traj.t[k], k, traj.pursuers[k], traj.evader[k])
        p_plan, e_plan = pursuers.plan(obs), evader.plan(obs)
        assert np.allclose(fc.boxes[k], p_plan.info["box"], atol=0, rtol=0)
        for i in range(n):
            assert _same_polygon(fc.polygon(k, i), p_plan.cell_polygon(i)), (k, i)
        assert _same_polygon(fc.polygon(k, n), e_plan.cell_polygon(0)), k
    assert not fc.from_eq8.any()
    # The last sample has no plan: it keeps the box of the sample before.
    assert np.array_equal(fc.boxes[-1], fc.boxes[-2])


def test_without_a_recorded_box_the_cells_follow_eq8(forest):
    traj = dataclasses.replace(forest.trajectory, box=np.full_like(forest.trajectory.box, np.nan))
    fc = F.frame_cells(traj)
    assert fc.from_eq8.all()
    sc = traj.scenario
    for k in (0, traj.steps // 2, traj.steps):
        cells, _ = encircle.oa_ecbvc_cells(
            traj.pursuers[k],
            traj.evader[k],
            sc.obstacles,
            pursuer_radius=sc.pursuers.radii,
            evader_radius=sc.evader.radii[0],
            box_half=None,
            world=sc.world.as_array(),
        )
        for i, cell in enumerate(cells):
            assert np.allclose(fc.polygon(k, i), cell, atol=1e-12), (k, i)
        # Eq. (8) by hand: the box just reaches the farthest pursuer on each axis.
        d = np.abs(traj.pursuers[k] - traj.evader[k]).max(axis=0)
        assert np.allclose(fc.boxes[k], np.r_[traj.evader[k] - d, traj.evader[k] + d])


def test_clearances_match_shapely_and_the_metrics(forest):
    traj = forest.trajectory
    c = F.clearances(traj)
    m = forest.metrics
    assert c.d_mo.min() == pytest.approx(m.min_obstacle_distance, abs=1e-12)
    assert c.d_mp.min() == pytest.approx(m.min_pursuer_distance, abs=1e-12)
    polys = [shapely.Polygon(o) for o in traj.scenario.obstacles]
    n = traj.pursuers.shape[1]
    for k in (0, 37, traj.steps):
        robots = np.vstack([traj.pursuers[k], traj.evader[k]])
        for i, p in enumerate(robots):
            want = min(shapely.Point(p).distance(o) for o in polys)
            assert c.obstacle[k, i] == pytest.approx(want, abs=1e-9)
            others = np.delete(traj.pursuers[k], i, axis=0) if i < n else traj.pursuers[k]
            assert c.pursuer[k, i] == pytest.approx(np.hypot(*(others - p).T).min(), abs=1e-12)
        assert np.allclose(c.evader[k], np.hypot(*(traj.pursuers[k] - traj.evader[k]).T))


def test_speeds_are_step_lengths_and_respect_the_limits(forest):
    traj = forest.trajectory
    v = F.speeds(traj)
    sc = traj.scenario
    k = 10
    assert v[k, 2] == pytest.approx(np.hypot(*(traj.pursuers[k + 1, 2] - traj.pursuers[k, 2])) / sc.dt)
    assert v[k, -1] == pytest.approx(np.hypot(*(traj.evader[k + 1] - traj.evader[k])) / sc.dt)
    assert v[:, :-1].max() <= sc.pursuers.max_speed + 1e-9
    assert v[:, -1].max() <= sc.evader.max_speed + 1e-9
    # Recorded velocities take precedence when a trajectory carries them.
    vel = np.zeros_like(traj.pursuers)
    vel[..., 0] = 0.3
    vel[..., 1] = 0.4
    with_v = dataclasses.replace(traj, meta=dict(traj.meta) | {"pursuer_velocities": vel})
    assert np.allclose(F.speeds(with_v)[:, :-1], 0.5)


def test_phase_labels_and_capture_index():
    result = encircle.simulate("forest")
    traj, m = result.trajectory, result.metrics
    assert m.captured
    k = F.capture_index(traj, m)
    assert traj.t[k] == pytest.approx(m.capture_time)
    d_c = np.hypot(*(traj.pursuers[k] - traj.evader[k]).T).min()
    assert d_c <= traj.scenario.capture_radius < np.hypot(*(traj.pursuers[k - 1] - traj.evader[k - 1]).T).min()
    labels = F.phase_labels(traj, k)
    assert labels[0] == "encircling" and labels[k] == "captured" and labels[k - 1] == "capturing"
    first_capturing = labels.index("capturing")
    assert traj.phase[first_capturing] == 1 and np.all(traj.phase[:first_capturing] == 0)
    assert F.capture_index(traj, dataclasses.replace(m, captured=False, capture_time=None)) is None
    assert F.capture_index(traj) == k  # computes the metrics itself


def test_extra_arrays_of_a_saved_run_are_read(tmp_path, forest):
    traj = forest.trajectory
    path = tmp_path / "run.npz"
    traj.save(path)
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    headings = np.linspace(0, 1, traj.pursuers.shape[0] * traj.pursuers.shape[1]).reshape(traj.pursuers.shape[:2])
    np.savez(path, **arrays, pursuer_headings=headings)
    loaded = F.load_with_extras(path)
    assert np.array_equal(F.optional_array(loaded, "pursuer_headings"), headings)
    assert F.optional_array(loaded, "velocities") is None
    assert compute_metrics(loaded).outcome == compute_metrics(traj).outcome
