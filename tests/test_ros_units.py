"""The runtime's parts without processes: message types, velocity round trips, the
per-robot planner, the stale-teammate tightening, and one DDS round trip."""

import os

import numpy as np
import pytest

from _programs import require_module

require_module("cyclonedds", "the ROS 2 runtime speaks DDS through it")

import encircle
from encircle.dynamics.single import landing_velocity, saturate
from encircle.dynamics.single import step as integrate
from encircle.errors import InputError
from encircle.ros import messages as msg
from encircle.ros.planner import RobotPlanner
from encircle.strategies.base import make_strategy


def test_ros2_type_names():
    names = {
        msg.PoseStamped: "geometry_msgs::msg::dds_::PoseStamped_",
        msg.Twist: "geometry_msgs::msg::dds_::Twist_",
        msg.Header: "std_msgs::msg::dds_::Header_",
        msg.Time: "builtin_interfaces::msg::dds_::Time_",
        msg.String: "std_msgs::msg::dds_::String_",
    }
    for cls, name in names.items():
        assert cls.__idl__.idl_transformed_typename == name
    # Field layout of geometry_msgs/PoseStamped and Twist (rosidl order).
    p = msg.pose_stamped(1.25, -3.5, 12.3)
    assert (p.header.stamp.sec, p.header.stamp.nanosec, p.header.frame_id) == (12, 300_000_000, "world")
    assert (p.pose.position.x, p.pose.position.y, p.pose.position.z) == (1.25, -3.5, 0.0)
    assert p.pose.orientation.w == 1.0
    assert msg.stamp_seconds(p) == pytest.approx(12.3, abs=1e-9)
    # Serialisation round trip keeps float64 positions bit for bit.
    q = msg.PoseStamped.deserialize(msg.pose_stamped(0.1 + 0.2, 1 / 3, 0.0).serialize())
    assert q.pose.position.x == 0.1 + 0.2 and q.pose.position.y == 1 / 3
    assert msg.ros_topic("/robot/pose") == "rt/robot/pose" and msg.ros_topic("rt/x") == "rt/x"


def test_wire_format_is_classic_cdr_as_rmw_cyclonedds_reads_it():
    """Hand-computed XCDR1 (little-endian CDR) layouts of PoseStamped and Twist."""
    import struct

    b = msg.pose_stamped(1.0, 2.0, 3.5).serialize()
    assert b[:4] == b"\x00\x01\x00\x00"  # encapsulation CDR_LE
    # stamp.sec, stamp.nanosec, frame_id (length with NUL, bytes), padding to 8, 7 doubles.
    assert struct.unpack("<iiI6s", b[4:22]) == (3, 500_000_000, 6, b"world\x00")
    assert struct.unpack("<7d", b[28:84]) == (1.0, 2.0, 0.0, 0.0, 0.0, 0.0, 1.0) and len(b) == 84
    t = msg.twist(0.5, -0.25).serialize()
    assert t[:4] == b"\x00\x01\x00\x00" and struct.unpack("<6d", t[4:]) == (0.5, -0.25, 0.0, 0.0, 0.0, 0.0)


def test_landing_velocity_lands_exactly():
    rng = np.random.default_rng(0)
    misses = 0
    for _ in range(2000):
        p = rng.uniform(-20, 20, 2)
        target = p + rng.uniform(-0.1, 0.1, 2)
        v = landing_velocity(p, target, 0.1)
        misses += not np.array_equal(integrate(p, v, 0.1), target)
        assert np.abs(v * 0.1 - (target - p)).max() < 1e-12
    assert misses == 0
    v = np.array([3.0, 4.0])
    np.testing.assert_allclose(saturate(v, 1.0), [0.6, 0.8])
    assert saturate(v * (1 + 1e-14) / 5, 1.0) is not None


@pytest.mark.parametrize("scenario", ["forest", "tunnel"])
def test_one_planner_per_robot_replays_simulate(scenario):
    """Every robot plans alone on the shared poses; integrating their velocity commands
    reproduces the centralised loop bit for bit (the tunnel amplifies round-off)."""
    sc = encircle.load_scenario(scenario)
    ref = encircle.simulate(sc, seed=0).trajectory
    n = sc.pursuers.size
    planners = [RobotPlanner(sc, i, make_strategy("oa-ecbvc", "pursuer"), 0) for i in range(n)]
    planners.append(RobotPlanner(sc, n, make_strategy("voronoi-centroid", "evader"), 0))
    X = np.vstack([sc.pursuers.positions, sc.evader.positions])
    for k in range(ref.steps):
        v = np.array([pl.command(k, X).velocity for pl in planners])
        speed = [sc.pursuers.max_speed] * n + [sc.evader.max_speed]
        X = np.array([integrate(X[r], saturate(v[r], speed[r]), sc.dt) for r in range(n + 1)])
    np.testing.assert_array_equal(X[:n], ref.pursuers[-1])
    np.testing.assert_array_equal(X[n], ref.evader[-1])


@pytest.mark.parametrize(
    "dynamics, uncertainty",
    [
        ("triple", None),
        ("unicycle", None),
        ("single", {"position_noise": 0.05, "noise_bound": 0.1, "error_bound": 0.1, "delay": 1, "drop_probability": 0.2}),
        ("unicycle", {"position_noise": 0.02, "actuation_noise": 0.01, "actuation_bound": 0.02, "error_bound": 0.06}),
    ],
)
def test_plan_rows_over_the_wire_replay_simulate(dynamics, uncertainty):
    """What the world process does, without processes: each robot plans alone on the
    sensed poses, its row crosses the wire as a StepPlan, the rows are put together and
    the World executes them with the model — the centralised run, bit for bit."""
    import dataclasses

    from encircle.ros.world import side_plan
    from encircle.sim.loop import World
    from encircle.world.uncertainty import uncertainty_from_dict

    sc = encircle.load_scenario("fig5", seed=2)
    sc = dataclasses.replace(sc, dynamics=dynamics, max_time=6.0)
    if uncertainty:
        sc = dataclasses.replace(sc, uncertainty=uncertainty_from_dict(uncertainty))
    ref = encircle.simulate(sc, seed=2).trajectory
    n = sc.pursuers.size
    planners = [RobotPlanner(sc, i, make_strategy("oa-ecbvc", "pursuer"), 2) for i in range(n)]
    planners.append(RobotPlanner(sc, n, make_strategy("voronoi-centroid", "evader"), 2))
    world = World(sc, seed=2)
    while world.outcome == "running":
        seen = world.observe()
        X = np.vstack([seen.pursuers, seen.evader])
        rows = []
        for planner in planners:
            c = planner.command(world.step, X)
            wire = msg.step_plan(world.time, c.goal, c.safe, c.phase, c.box, c.tightened).serialize()
            rows.append(msg.StepPlan.deserialize(wire))
        world.advance(side_plan(rows[:n], world.scene.max_vertices), side_plan(rows[n:], world.scene.max_vertices))
    got = world.trajectory()
    assert got.steps == ref.steps
    np.testing.assert_array_equal(got.pursuers, ref.pursuers)
    np.testing.assert_array_equal(got.evader, ref.evader)
    np.testing.assert_array_equal(got.phase, ref.phase)
    np.testing.assert_array_equal(got.box, ref.box)


def test_stale_teammate_tightens_the_step():
    """Two pursuers heading at each other: with j's pose 5 steps old, i keeps the
    distance j can have closed since, while with fresh poses it does not."""
    sc = encircle.scenario_from_dict(
        {
            "name": "pair",
            "dt": 0.1,
            "max_time": 10,
            "capture_radius": 0.5,
            "world": {"xmin": -10, "ymin": -10, "xmax": 10, "ymax": 10},
            "pursuers": {"radius": 0.3, "max_speed": 1.0, "positions": [[-0.5, -3.0], [0.5, -3.0], [0.0, 4.0]]},
            "evader": {"radius": 0.3, "max_speed": 0.5, "position": [0.0, -1.0]},
        }
    )
    X = np.vstack([sc.pursuers.positions, sc.evader.positions])
    fresh = RobotPlanner(sc, 0, make_strategy("oa-ecbvc", "pursuer"), 0).command(0, X)
    ages = np.array([0.0, 0.5, 0.0, 0.0])
    stale = RobotPlanner(sc, 0, make_strategy("oa-ecbvc", "pursuer"), 0).command(0, X, ages)
    assert not fresh.tightened and stale.tightened
    a = (X[1] - X[0]) / np.linalg.norm(X[1] - X[0])
    offset = max(0.5 * (1.0 - 0.6 - 0.5 * 1.0), 0.0)  # j grown by δ = 0.5 m
    assert a @ (stale.goal - X[0]) <= offset + 1e-12
    assert offset + 0.1 < a @ (fresh.goal - X[0]) <= 0.5 * (1.0 - 0.6) + 1e-12  # fresh: up to Eq. (10)


def test_dds_round_trip_on_loopback(monkeypatch):
    monkeypatch.setenv("CYCLONEDDS_URI", msg.loopback_config())
    from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

    dp = DomainParticipant(231)  # outside the runtime tests' domains, and a topic of its own
    qos = msg.lockstep_qos()
    topic = Topic(dp, msg.cmd_topic(f"unit_test_{os.getpid()}"), msg.Twist, qos=qos)
    reader = DataReader(dp, topic, qos=qos)
    writer = DataWriter(dp, topic, qos=qos)
    ws = WaitSet(dp)
    ws.attach(ReadCondition(reader, SampleState.Any | ViewState.Any | InstanceState.Any))
    writer.write(msg.twist(0.25, -0.5))
    ws.wait(duration(seconds=5))
    got = reader.take(4)
    assert [(t.linear.x, t.linear.y, t.angular.z) for t in got] == [(0.25, -0.5, 0.0)]


def test_cli_rejects_bad_input():
    from click.testing import CliRunner

    from encircle.cli import cli

    runner = CliRunner()
    for args, needle in [
        (["ros", "run", "forest", "--delay", "pursuer_9=2"], "pursuer_9"),
        (["ros", "run", "forest", "--drop", "pursuer_1=2"], "--drop"),
        (["ros", "run", "forest", "--domain", "999"], "--domain"),
        (["ros", "node", "forest", "--robot", "robot_7"], "robot_7"),
        (["ros", "run", "nowhere"], "nowhere"),
    ]:
        result = runner.invoke(cli, args)
        assert result.exit_code == 2, (args, result.output)
        assert needle in result.output and "Traceback" not in result.output
    with pytest.raises(InputError):
        from encircle.ros.launch import run_runtime

        run_runtime(encircle.load_scenario("forest"), delay_steps={"nobody": 1}, progress=None)


def test_wall_clock_node_against_robot_topics(monkeypatch):
    """The node as it runs on a robot: custom ROS names, localisation on the robot's own
    pose topic (so no republishing), best-effort readers, planning every Δt of wall time.
    Poses stamped in the future count as fresh, so its command must equal the planner's."""
    import threading
    import time

    monkeypatch.setenv("CYCLONEDDS_URI", msg.loopback_config())
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic

    from encircle.ros.node import NodeOptions, PlannerNode

    sc = encircle.load_scenario("tunnel")
    tag = f"t{os.getpid()}"
    names = [f"{tag}_tb3_{i}" for i in range(sc.pursuers.size)] + [f"{tag}_target"]
    me = names[1]
    node = PlannerNode(
        RobotPlanner(sc, 1, make_strategy("oa-ecbvc", "pursuer"), 0),
        names,
        230,
        NodeOptions(clock="wall", localisation=msg.pose_topic(me), idle_timeout=20.0),
    )
    assert node.pose_writer is None  # the localisation is the robot's own pose topic
    thread = threading.Thread(target=node.run, daemon=True)
    thread.start()
    try:
        dp = DomainParticipant(230)
        qos = msg.lockstep_qos()
        writers = [DataWriter(dp, Topic(dp, msg.pose_topic(n), msg.PoseStamped, qos=qos), qos=qos) for n in names]
        cmd = DataReader(dp, Topic(dp, msg.cmd_topic(me), msg.Twist, qos=qos), qos=qos)
        X = np.vstack([sc.pursuers.positions, sc.evader.positions]) + 0.05
        got = []
        deadline = time.monotonic() + 15
        while len(got) < 3 and time.monotonic() < deadline:
            for w, p in zip(writers, X):
                w.write(msg.pose_stamped(p[0], p[1], time.time() + 60.0))
            time.sleep(0.05)
            got += [(t.linear.x, t.linear.y) for t in cmd.take(16)]
        assert len(got) >= 3
        expected = RobotPlanner(sc, 1, make_strategy("oa-ecbvc", "pursuer"), 0).command(0, X).velocity
        np.testing.assert_allclose(got[-1], expected, rtol=0, atol=1e-12)
        status = DataWriter(
            dp, Topic(dp, msg.STATUS_TOPIC, msg.String, qos=msg.lockstep_qos(4)), qos=msg.lockstep_qos(4)
        )
        status.write(msg.String("done stopped 0"))
        thread.join(timeout=10)
        assert not thread.is_alive()
    finally:
        node.stopped = True
        thread.join(timeout=5)
