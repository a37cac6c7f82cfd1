"""The decentralised runtime, with separate processes on loopback DDS: lock-step
reproduces the centralised run; a delayed or lossy robot keeps the team safe."""

import random

import numpy as np
import pytest

pytest.importorskip("cyclonedds")

import encircle
from encircle.ros.launch import run_runtime


def _domain() -> int:
    return random.randrange(100, 230)  # avoid clashing with other runs on the machine


@pytest.fixture(scope="module")
def forest():
    return encircle.load_scenario("forest")


def test_lockstep_reproduces_the_centralised_run(forest):
    ref = encircle.simulate(forest, seed=0)
    got = run_runtime(forest, seed=0, domain=_domain(), pose_timeout=float("inf"), timeout=170, progress=None)
    traj = got.trajectory
    assert got.outcome == ref.metrics.outcome == "captured"
    assert traj.steps == ref.trajectory.steps  # same capture step
    np.testing.assert_allclose(traj.pursuers, ref.trajectory.pursuers, rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj.evader, ref.trajectory.evader, rtol=0, atol=1e-9)
    assert got.metrics["capture_time"] == ref.metrics.capture_time
    lat = got.latency
    assert lat["samples"] == 8 * traj.steps and 0 < lat["median_ms"] <= lat["p95_ms"]


def test_a_late_and_lossy_robot_keeps_the_team_safe_and_capturing(forest):
    """pursuer_2's poses reach its teammates three steps late, and half of them never
    arrive (one run covers both faults: the process start-up dominates the cost)."""
    fault = {"delay_steps": {"pursuer_2": 3}, "drop": {"pursuer_2": 0.5}}
    got = run_runtime(forest, seed=0, domain=_domain(), pose_timeout=0.02, timeout=170, progress=None, **fault)
    m = encircle.compute_metrics(got.trajectory)  # recomputed from positions alone
    assert got.outcome == "captured" and m.captured
    assert m.collisions == 0 and m.obstacle_collisions == 0 and m.pursuer_collisions == 0
    sc = got.trajectory.scenario
    # The independent check: no two pursuers ever closer than their radii's sum.
    P = got.trajectory.pursuers
    iu, ju = np.triu_indices(P.shape[1], 1)
    gaps = np.hypot(*(P[:, iu] - P[:, ju]).transpose(2, 0, 1)) - (sc.pursuers.radii[iu] + sc.pursuers.radii[ju])
    assert gaps.min() >= -1e-9
