"""The decentralised runtime, with separate processes on loopback DDS: lock-step
reproduces the centralised run for every robot model and under the scenario's
uncertainty; a delayed or lossy robot keeps the team safe."""

import dataclasses
import random

import numpy as np
import pytest

from _programs import require_module

require_module("cyclonedds", "the ROS 2 runtime speaks DDS through it")

import encircle
from encircle.ros.launch import run_runtime
from encircle.world.uncertainty import uncertainty_from_dict


def _domain() -> int:
    return random.randrange(100, 230)  # avoid clashing with other runs on the machine


@pytest.fixture(scope="module")
def forest():
    return encircle.load_scenario("forest")


#: A scenario's uncertainty, every model of it on: bounded noise with its declared bound,
#: a one-step delay, dropped updates and actuation noise.
UNCERTAINTY = {
    "position_noise": 0.02,
    "noise_bound": 0.04,
    "delay": 1,
    "drop_probability": 0.1,
    "actuation_noise": 0.005,
    "actuation_bound": 0.01,
    "error_bound": 0.1,
}


@pytest.mark.parametrize(
    "dynamics, uncertainty",
    [("single", None), ("triple", None), ("unicycle", None), ("single", UNCERTAINTY)],
    ids=["single", "triple", "unicycle", "single-uncertainty"],
)
def test_lockstep_reproduces_the_centralised_run(forest, dynamics, uncertainty):
    changes = {"dynamics": dynamics} | ({"uncertainty": uncertainty_from_dict(uncertainty)} if uncertainty else {})
    sc = dataclasses.replace(forest, **changes)
    ref = encircle.simulate(sc, seed=0)
    got = run_runtime(sc, seed=0, domain=_domain(), pose_timeout=float("inf"), timeout=170, progress=None)
    traj = got.trajectory
    assert got.outcome == ref.metrics.outcome == "captured"
    assert traj.steps == ref.trajectory.steps  # same capture step
    np.testing.assert_allclose(traj.pursuers, ref.trajectory.pursuers, rtol=0, atol=1e-9)
    np.testing.assert_allclose(traj.evader, ref.trajectory.evader, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(traj.phase, ref.trajectory.phase)
    assert got.metrics["capture_time"] == ref.metrics.capture_time
    assert traj.scenario.dynamics == dynamics and traj.scenario.uncertainty == sc.uncertainty
    if dynamics != "single":  # the model's own state was recorded too
        np.testing.assert_allclose(traj.pursuer_velocities, ref.trajectory.pursuer_velocities, rtol=0, atol=1e-9)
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


def test_ros_run_takes_the_model_and_uncertainty_options_of_encircle_run():
    """The command line: `encircle ros run --dynamics … --uncertainty …` gives the metrics
    of `encircle run` with the same options; the timing figures keep their meanings."""
    import json

    from click.testing import CliRunner

    from encircle.cli import cli

    options = ["open", "--seed", "3", "--max-time", "4", "--dynamics", "unicycle"]
    options += ["--uncertainty", "position_noise=0.02", "--uncertainty", "noise_bound=0.04"]
    runner = CliRunner()
    ref = runner.invoke(cli, ["run", *options, "--json"])
    got = runner.invoke(cli, ["ros", "run", *options, "--domain", str(_domain()), "--json", "--timeout", "170"])
    assert ref.exit_code == 0 and got.exit_code == 0, (ref.output, got.output)
    a, b = json.loads(ref.output.splitlines()[-1]), json.loads(got.output.splitlines()[-1])
    for key in ("outcome", "steps", "capture_time", "min_pursuer_distance", "mean_path_length", "evader_path_length"):
        assert a[key] == b[key], key
    # Each timing figure keeps its meaning: the strategies' planning time per step is
    # measured by `run` and not by the world process (the nodes plan), which reports its
    # lock-step cycle under a name of its own.
    assert a["planner_ms_per_step"] > 0 and "cycle_ms_per_step" not in a
    assert b["planner_ms_per_step"] is None and b["non_finite"]["planner_ms_per_step"] == "nan"
    assert b["cycle_ms_per_step"] == pytest.approx(1e3 * b["wall_time"] / b["steps"], rel=1e-12)


def _strict(text):
    import json

    def refuse(constant):
        raise AssertionError(f"{constant} in the world's result")

    return json.loads(text, parse_constant=refuse)


def test_the_world_report_is_strict_json_even_without_latencies():
    """No latency sample (NaN median): the --result text is valid JSON, null named under
    non_finite, and reads back to NaN."""
    from encircle.ros.world import WorldResult
    from encircle.text import input_json, output_json

    r = encircle.simulate("open", max_time=0.5)
    out = WorldResult(r.trajectory, r.metrics, r.metrics.outcome, np.full((5, 5), np.nan), 0.1)
    text = output_json(out.report(started_at=0.0))
    data = _strict(text)
    assert data["latency"]["median_ms"] is None and data["non_finite"] == {
        "latency.median_ms": "nan", "latency.p95_ms": "nan"}
    back = input_json(text)
    assert np.isnan(back["latency"]["median_ms"]) and "non_finite" not in back
    assert back["metrics"] == r.metrics.to_dict()


def test_the_launcher_reads_the_worlds_result_file_as_strict_json(monkeypatch):
    import encircle.ros.launch as launch

    read = []
    original = launch.input_json
    monkeypatch.setattr(launch, "input_json", lambda text: (read.append(_strict(text)), original(text))[1])
    got = run_runtime(encircle.load_scenario("open"), seed=0, domain=_domain(), max_time=1.0, timeout=170,
                      progress=None)
    assert len(read) == 1 and read[0]["outcome"] == got.outcome and read[0]["latency"]["samples"] > 0


#: A careless or rogue process on the domain, up before the robots: at every step it
#: sends pursuer_0 a stock ROS 2 velocity command and a plan (a NaN goal) for that step,
#: as soon as the step's poses appear (it reads pursuer_1's), so before pursuer_0's node
#: has planned. It never announces itself as pursuer_0 (it reads no pose of it).
ROGUE = """
import sys, time
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from encircle.ros.messages import (PoseStamped, StepPlan, Twist, live_qos, lockstep_qos, stamp_seconds, step_plan,
                                   twist)
dp = DomainParticipant(int(sys.argv[1]))
q = lockstep_qos()
cmd = DataWriter(dp, Topic(dp, "rt/pursuer_0/cmd_vel", Twist), qos=live_qos())
plan = DataWriter(dp, Topic(dp, "rt/pursuer_0/plan", StepPlan, qos=q), qos=q)
poses = DataReader(dp, Topic(dp, "rt/mocap/pursuer_1/pose", PoseStamped, qos=q), qos=q)
print("up", flush=True)
while True:
    for s in poses.take(64):
        if isinstance(s, PoseStamped):
            plan.write(step_plan(stamp_seconds(s), (float("nan"), 1e6), [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0)]))
            cmd.write(twist(5.0, 0.0))
    time.sleep(0.0005)
"""


def test_a_foreign_publisher_is_logged_and_not_obeyed():
    import os
    import subprocess
    import sys

    from encircle.ros.messages import loopback_config
    from encircle.ros.node import robot_ros_names

    sc = encircle.load_scenario("open")
    ref = encircle.simulate(sc, seed=0, max_time=3.0)
    domain = _domain()
    env = dict(os.environ, CYCLONEDDS_URI=loopback_config(max_participants=len(robot_ros_names(sc)) + 8))
    rogue = subprocess.Popen([sys.executable, "-c", ROGUE, str(domain)], env=env,
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert rogue.stdout.readline().strip() == "up", rogue.stderr.read()
        got = run_runtime(sc, seed=0, domain=domain, max_time=3.0, pose_timeout=float("inf"), timeout=170,
                          progress=None)
    finally:
        rogue.kill()
        rogue.wait()
    # Not obeyed: the run is the centralised one, position for position.
    assert got.outcome == ref.metrics.outcome and got.trajectory.steps == ref.trajectory.steps
    np.testing.assert_allclose(got.trajectory.pursuers, ref.trajectory.pursuers, rtol=0, atol=1e-9)
    # Logged, once per publication.
    log = got.logs["world"]
    assert log.count("pursuer_0: ignoring plans from participant") == 1, log
    assert log.count("pursuer_0: ignoring a publisher of /pursuer_0/cmd_vel") == 1, log
    assert "pursuer_1: ignoring" not in log
