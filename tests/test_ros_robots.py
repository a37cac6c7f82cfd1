"""The runtime on real robots, without robots: the bytes of every ROS 2 type against an
independent encoder (rosbags), robot-shaped inputs and outputs (Odometry in,
TwistStamped out, the body frame of a differential drive), the world box, frame checks,
the stale-own-pose stop and resume, and a zero command on every way out of a node."""

import math
import os
import random
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from _programs import require_module

require_module("cyclonedds", "the ROS 2 runtime speaks DDS through it")

import encircle
from encircle.errors import InputError
from encircle.ros import messages as msg
from encircle.ros.markers import MarkerArray, delete_all, outline_marker, sphere_marker
from encircle.ros.planner import RobotPlanner
from encircle.ros.robot_io import CommandShaper, FrameError, check_frame, expand, planar_pose
from encircle.strategies.base import make_strategy

STEP_PLAN_MSG = """\
std_msgs/Header header
geometry_msgs/Point goal
geometry_msgs/Point[] safe
int8 phase
float64[4] box
bool tightened
bool searching
int16 target
int8[] phases
float64[] boxes
"""

GAME_STATE_MSG = """\
std_msgs/Header header
int8[] status
float64[] held
"""


def _domain() -> int:
    return random.randrange(100, 230)


# -- bytes -----------------------------------------------------------------------------------
def test_every_message_type_encodes_as_an_independent_ros2_encoder_does():
    """Each type is built a second time from the same values with rosbags' own ROS 2
    Jazzy definitions and serialised by rosbags' CDR encoder: the bytes must be equal."""
    rosbags = pytest.importorskip("rosbags.typesys")
    ts = rosbags.get_typestore(rosbags.Stores.ROS2_JAZZY)
    ts.register(rosbags.get_types_from_msg(STEP_PLAN_MSG, "encircle_msgs/msg/StepPlan"))
    ts.register(rosbags.get_types_from_msg(GAME_STATE_MSG, "encircle_msgs/msg/GameState"))
    T = ts.types

    def header(sec, nanosec, frame):
        return T["std_msgs/msg/Header"](T["builtin_interfaces/msg/Time"](sec, nanosec), frame)

    def point(x, y):
        return T["geometry_msgs/msg/Point"](x, y, 0.0)

    def pose(x, y, heading):
        q = T["geometry_msgs/msg/Quaternion"](0.0, 0.0, math.sin(heading / 2), math.cos(heading / 2))
        return T["geometry_msgs/msg/Pose"](point(x, y), q)

    def twist(vx, vy, wz):
        V = T["geometry_msgs/msg/Vector3"]
        return T["geometry_msgs/msg/Twist"](V(vx, vy, 0.0), V(0.0, 0.0, wz))

    def colour(rgba):
        return T["std_msgs/msg/ColorRGBA"](*np.float32(rgba))

    def marker(sec, nanosec, ns, mid, kind, action, where, scale, rgba, points):
        empty = np.zeros(0, dtype=np.uint8)
        return T["visualization_msgs/msg/Marker"](
            header(sec, nanosec, "world"), ns, mid, kind, action, where, T["geometry_msgs/msg/Vector3"](*scale),
            colour(rgba), T["builtin_interfaces/msg/Duration"](0, 0), False, points, [], "",
            T["sensor_msgs/msg/CompressedImage"](header(0, 0, ""), "", empty), [], "", "",
            T["visualization_msgs/msg/MeshFile"]("", empty), False,
        )  # fmt: skip

    cov = np.zeros(36)
    triangle = [(0.0, 0.0), (1.5, 0.0), (0.5, 1.25)]
    blue = (0.2, 0.4, 0.9, 1.0)
    ours_and_theirs = [
        (msg.pose_stamped(1.25, -3.5, 12.3, "world", 0.75),
         T["geometry_msgs/msg/PoseStamped"](header(12, 300_000_000, "world"), pose(1.25, -3.5, 0.75))),
        (msg.twist(0.5, -0.25, 0.125), twist(0.5, -0.25, 0.125)),
        (msg.twist_stamped(3.5, "base_link", 0.3, 0.0, -0.4),
         T["geometry_msgs/msg/TwistStamped"](header(3, 500_000_000, "base_link"), twist(0.3, 0.0, -0.4))),
        (msg.odometry(2.0, -1.0, 7.25, "world", -2.0, "tb3_1/base_link"),
         T["nav_msgs/msg/Odometry"](
             header(7, 250_000_000, "world"), "tb3_1/base_link",
             T["geometry_msgs/msg/PoseWithCovariance"](pose(2.0, -1.0, -2.0), cov),
             T["geometry_msgs/msg/TwistWithCovariance"](twist(0.0, 0.0, 0.0), cov))),
        (msg.String("done captured 225"), T["std_msgs/msg/String"]("done captured 225")),
        (msg.step_plan(0.5, (1.0, 2.0), triangle, 1, (-1.0, -2.0, 3.0, 4.0), True, True),
         T["encircle_msgs/msg/StepPlan"](
             header(0, 500_000_000, "world"), point(1.0, 2.0), [point(*v) for v in triangle], 1,
             np.array([-1.0, -2.0, 3.0, 4.0]), True, True, -1, np.zeros(0, dtype=np.int8), np.zeros(0))),
        (msg.step_plan(0.5, (1.0, 2.0), triangle, 0, (-1.0, -2.0, 3.0, 4.0), False, False, 1, [0, -1],
                       [(-1.0, -2.0, 3.0, 4.0), (math.nan,) * 4]),
         T["encircle_msgs/msg/StepPlan"](
             header(0, 500_000_000, "world"), point(1.0, 2.0), [point(*v) for v in triangle], 0,
             np.array([-1.0, -2.0, 3.0, 4.0]), False, False, 1, np.array([0, -1], dtype=np.int8),
             np.array([-1.0, -2.0, 3.0, 4.0] + [math.nan] * 4))),
        (msg.game_state(2.5, [0, 1, 2], [0.15, 0.125, 0.0]),
         T["encircle_msgs/msg/GameState"](
             header(2, 500_000_000, "world"), np.array([0, 1, 2], dtype=np.int8), np.array([0.15, 0.125, 0.0]))),
        (MarkerArray([delete_all(0.5), outline_marker(0.5, "safe", 0, triangle, blue),
                      sphere_marker(0.5, "goal", 3, (1.0, 2.0), 0.2, blue)]),
         T["visualization_msgs/msg/MarkerArray"]([
             marker(0, 500_000_000, "", 0, 0, 3, pose(0, 0, 0), (0, 0, 0), (0, 0, 0, 0), []),
             marker(0, 500_000_000, "safe", 0, 4, 0, pose(0, 0, 0), (0.03, 0, 0), blue,
                    [point(*v) for v in [*triangle, triangle[0]]]),
             marker(0, 500_000_000, "goal", 3, 2, 0, pose(1.0, 2.0, 0), (0.2, 0.2, 0.2), blue, []),
         ])),
    ]  # fmt: skip
    for ours, theirs in ours_and_theirs:
        ros_name = type(ours).__idl__.idl_transformed_typename.replace("::dds_::", "::").replace("::", "/")[:-1]
        assert ros_name == theirs.__msgtype__
        assert ours.serialize() == bytes(ts.serialize_cdr(theirs, theirs.__msgtype__)), ros_name


# -- shapes in and out ------------------------------------------------------------------------
def test_odometry_in_a_declared_odom_frame_maps_into_the_world_frame():
    """A robot's odom-frame pose with a declared origin (x0, y0, yaw0) is the rigid
    transform of it; a pose in an odom frame without one, or in another robot's odom
    frame name, is refused naming the topic and the option."""
    from encircle.ros.robot_io import PoseFrames

    x0, y0, yaw0 = 2.0, -1.0, math.pi / 2
    frames = PoseFrames("world", "odom", {"tb3_1": (x0, y0, yaw0)})
    x, y, heading, stamp = frames.world_pose(msg.odometry(1.0, 0.5, 4.0, "odom", 0.25), "tb3_1", "rt/tb3_1/odom")
    # A quarter turn: the odom x axis is the world's +y, its y axis the world's -x.
    assert (x, y) == pytest.approx((x0 - 0.5, y0 + 1.0), abs=1e-12) and stamp == 4.0
    assert heading == pytest.approx(0.25 + math.pi / 2, abs=1e-12)
    assert frames.world_pose(msg.pose_stamped(1.0, 0.5, 4.0, "world", 0.25), "tb3_1", "rt/x")[:3] == pytest.approx(
        (1.0, 0.5, 0.25), abs=1e-15
    )
    turned = PoseFrames("world", "odom", {"tb3_1": (0.0, 0.0, 3.0)})
    assert turned.world_pose(msg.odometry(0, 0, 0, "odom", 3.0), "tb3_1", "rt/t")[2] == pytest.approx(6.0 - 2 * math.pi)
    with pytest.raises(FrameError, match=r"^/tb3_2/odom: pose in frame 'odom', expected .*--odom-origin"):
        frames.world_pose(msg.odometry(0, 0, 0, "odom"), "tb3_2", "rt/tb3_2/odom")
    with pytest.raises(FrameError, match=r"^/tb3_1/odom: pose in frame 'map'"):
        frames.world_pose(msg.odometry(0, 0, 0, "map"), "tb3_1", "rt/tb3_1/odom")
    prefixed = PoseFrames("world", "{robot}/odom", {"tb3_1": (x0, y0, 0.0)})
    assert prefixed.world_pose(msg.odometry(1, 1, 0, "tb3_1/odom"), "tb3_1", "rt/a")[:2] == (x0 + 1, y0 + 1)
    with pytest.raises(FrameError, match="'odom'"):
        prefixed.world_pose(msg.odometry(1, 1, 0, "odom"), "tb3_1", "rt/a")


def test_odom_origin_options_are_parsed_and_bad_ones_refused(tmp_path):
    from click.testing import CliRunner

    from encircle.cli import cli
    from encircle.commands.ros_node import _odom_origins

    sc = encircle.load_scenario("tunnel")
    names = [f"r{i}" for i in range(sc.pursuers.size + 1)]
    starts = np.vstack([sc.pursuers.positions, sc.evader.positions])
    every = _odom_origins(["start"], names, sc)
    assert list(every) == names and all(every[n] == (*starts[i], 0.0) for i, n in enumerate(names))
    some = _odom_origins(["r1=0.5, -2, 1.5", "r0=start"], names, sc)
    assert some == {"r1": (0.5, -2.0, 1.5), "r0": (*starts[0], 0.0)}
    runner = CliRunner()
    base = ["ros", "node", "tunnel", "--robot", "pursuer_0", "--odom-origin"]
    refused = [("pursuer_9=1,2,3", "pursuer_9"), ("1,2,3", "expected ROBOT=X,Y,YAW"), ("pursuer_1=1,2", "X,Y,YAW")]
    for bad, needle in [*refused, ("pursuer_1=1,b,0", "--odom-origin pursuer_1=1,b,0")]:
        result = runner.invoke(cli, [*base, bad])
        assert result.exit_code == 2 and needle in result.output and "Traceback" not in result.output, bad


def test_poses_in_either_type_and_the_frame_check():
    for m in (msg.pose_stamped(1.0, 2.0, 3.5, "world", 0.5), msg.odometry(1.0, 2.0, 3.5, "world", 0.5)):
        x, y, heading, stamp = planar_pose(m)
        assert (x, y, stamp) == (1.0, 2.0, 3.5) and heading == pytest.approx(0.5, abs=1e-15)
        check_frame(m, "world", "rt/tb3_1/odom")
        with pytest.raises(FrameError, match=r"^/tb3_1/odom: pose in frame 'world', expected .*'map'"):
            check_frame(m, "map", "rt/tb3_1/odom")
    assert msg.yaw(msg.pose_stamped(0, 0, 0, heading=-3.0).pose.orientation) == pytest.approx(-3.0, abs=1e-15)
    assert expand("/{robot}/odom", "tb3_1") == "rt/tb3_1/odom" and expand("/vrpn/x", "tb3_1") == "rt/vrpn/x"
    with pytest.raises(InputError, match="template"):
        expand("/{name}/odom", "tb3_1")


def test_commands_in_the_world_or_the_body_frame():
    p, goal = np.array([1.0, 1.0]), np.array([1.5, 1.2])
    v = np.array([0.3, 0.4])
    square = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0]])
    world = CommandShaper("single")
    assert world.velocity(p, 1.0, v, goal, square) == (0.3, 0.4, 0.0)
    body = CommandShaper("single", "twist-stamped", "body")
    bx, by, wz = body.velocity(p, math.pi / 2, v, goal, square)  # facing +y: forward is +y
    assert (bx, by, wz) == pytest.approx((0.4, -0.3, 0.0), abs=1e-15)
    stamped = body.message(2.0, bx, by, wz)
    assert isinstance(stamped, msg.TwistStamped) and stamped.header.frame_id == "base_link"
    assert body.zero(3.0).twist == msg.twist(0.0, 0.0)
    # The unicycle: (v, ω) of the mover at the measured pose, driven in the body frame.
    from encircle.control.unicycle import UnicycleMover
    from encircle.core import Plan

    uni = CommandShaper("unicycle", max_speed=0.5, max_turn_rate=1.5, dt=0.1)
    assert uni.body
    got = uni.velocity(p, 0.3, v, goal, square)
    mover = UnicycleMover(p[None], 0.5, 0.1, max_turn_rate=1.5, headings=0.3)
    mover.move(Plan(goal[None], square.T[None].copy(), np.array([4])))
    assert (
        got == (mover.speeds[0], 0.0, mover.turn_rates[0]) and got[0] > 0 and got[2] > 0
    )  # turning left, toward the goal
    with pytest.raises(InputError, match="body frame"):
        CommandShaper("unicycle", frame="world")
    with pytest.raises(InputError, match=r"triple integrator.*committed plan"):
        CommandShaper("triple")


def test_keep_inside_keeps_a_pursuers_disc_in_the_world_box():
    """On a pursuer squeezed against the arena's edge, every safe polygon lies inside the
    box moved in by the radius (or holds the robot where it is); without the option the
    rows are the centralised loop's."""
    sc = encircle.scenario_from_dict(
        {
            "name": "edge",
            "dt": 0.1,
            "max_time": 10,
            "capture_radius": 0.3,
            "world": {"xmin": -4, "ymin": -4, "xmax": 4, "ymax": 4},
            "pursuers": {"radius": 0.3, "max_speed": 1.0, "positions": [[-3.75, 3.0], [3.0, -3.8], [3.0, 3.0]]},
            "evader": {"radius": 0.3, "max_speed": 0.5, "position": [-3.5, 3.8]},
        }
    )
    X = np.vstack([sc.pursuers.positions, sc.evader.positions])
    r = 0.3
    for i in range(3):
        kept = RobotPlanner(sc, i, make_strategy("oa-ecbvc", "pursuer"), 0, keep_inside=True).command(0, X)
        free = RobotPlanner(sc, i, make_strategy("oa-ecbvc", "pursuer"), 0).command(0, X)
        p = X[i]
        lo = np.minimum(p, -4 + r) - 1e-9
        hi = np.maximum(p, 4 - r) + 1e-9
        assert (kept.safe >= lo).all() and (kept.safe <= hi).all(), i
        assert (kept.goal >= lo).all() and (kept.goal <= hi).all(), i
        if (free.safe >= lo).all() and (free.safe <= hi).all():
            np.testing.assert_array_equal(kept.safe, free.safe)
    # Somebody's polygon did reach outside: the option changed something.
    free0 = RobotPlanner(sc, 0, make_strategy("oa-ecbvc", "pursuer"), 0).command(0, X)
    assert free0.safe[:, 0].min() < -4 + r


# -- a wall-clock node on the wire ----------------------------------------------------------
class _Robots:
    """The test's side of the wire: every robot's pose writer and one node's command reader."""

    def __init__(self, domain, names, pose_topic, pose_kind, cmd_topic, cmd_kind):
        from cyclonedds.core import Policy, Qos
        from cyclonedds.domain import DomainParticipant
        from cyclonedds.pub import DataWriter
        from cyclonedds.sub import DataReader
        from cyclonedds.topic import Topic

        self.dp = dp = DomainParticipant(domain)
        qos = msg.lockstep_qos()
        self.kind = pose_kind
        self.writers = [DataWriter(dp, Topic(dp, pose_topic(n), pose_kind, qos=qos), qos=qos) for n in names]
        every = Qos(Policy.Reliability.Reliable(10**9), Policy.History.KeepLast(1000))
        self.commands = DataReader(dp, Topic(dp, cmd_topic, cmd_kind, qos=qos), qos=every)
        self.got: list = []

    def publish(self, X, heading=0.0, skip=(), frame="world"):
        """Every robot's pose but those in ``skip``, stamped a minute ahead: fresh by their
        stamps, so only their arrival ages them (and the plans equal fresh ones)."""
        make = msg.odometry if self.kind is msg.Odometry else msg.pose_stamped
        for i, (w, p) in enumerate(zip(self.writers, X)):
            if i not in skip:
                w.write(make(p[0], p[1], time.time() + 60.0, frame, heading))

    def take(self):
        new = [c for c in self.commands.take(1000) if isinstance(c, msg.Twist | msg.TwistStamped)]
        self.got += new
        return new


def _linear(c):
    t = c.twist if isinstance(c, msg.TwistStamped) else c
    return (t.linear.x, t.linear.y, t.angular.z)


def _until(cond, seconds=10.0, every=None):
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        if every is not None:
            every()
        if cond():
            return True
        time.sleep(0.03)
    return False


@pytest.fixture
def loopback(monkeypatch):
    monkeypatch.setenv("CYCLONEDDS_URI", msg.loopback_config())


def test_differential_drive_node_odometry_in_body_frame_out_stale_pose_stop_and_resume(loopback):
    """A unicycle robot as on a TurtleBot: Odometry on /{robot}/odom for every robot,
    body-frame TwistStamped on /{robot}/cmd_vel; its commands are the unicycle mover's.
    Its own odometry stops: the node commands zero (and says so); it comes back: the node
    resumes. Markers of its safe polygon and goal arrive. A status message ends it with a
    zero command last on the wire."""
    import dataclasses

    from encircle.ros.node import NodeOptions, PlannerNode

    sc = dataclasses.replace(encircle.load_scenario("tunnel"), dynamics="unicycle")
    tag = f"d{os.getpid()}"
    names = [f"{tag}_tb3_{i}" for i in range(sc.pursuers.size)] + [f"{tag}_target"]
    me, domain, lines = names[1], _domain(), []
    options = NodeOptions(
        clock="wall",
        localisation=expand("/{robot}/odom", names[1]),
        localisation_type="odometry",
        pose_topic="/{robot}/odom",
        pose_types=dict.fromkeys(names, "odometry"),
        cmd_type="twist-stamped",
        max_pose_age=0.3,
        markers=True,
        idle_timeout=20.0,
    )
    planner = RobotPlanner(sc, 1, make_strategy("oa-ecbvc", "pursuer"), 0, keep_inside=True)
    node = PlannerNode(planner, names, domain, options, log=lines.append)
    assert node.pose_writer is None and node.shaper.body
    robots = _Robots(domain, names, lambda n: f"rt/{n}/odom", msg.Odometry, f"rt/{me}/cmd_vel", msg.TwistStamped)
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic

    markers = DataReader(robots.dp, Topic(robots.dp, f"rt/{me}/markers", MarkerArray, qos=msg.lockstep_qos()))
    thread = threading.Thread(target=node.run, daemon=True)
    thread.start()
    X = np.vstack([sc.pursuers.positions, sc.evader.positions]) + 0.05
    try:
        assert _until(lambda: node.steps >= 3, every=lambda: (robots.publish(X, 0.4), robots.take()))
        moving = [c for c in robots.take() or robots.got if any(_linear(c))]
        assert moving and all(c.header.frame_id == "base_link" for c in moving)
        plan = RobotPlanner(sc, 1, make_strategy("oa-ecbvc", "pursuer"), 0, keep_inside=True).command(0, X)
        expected = node.shaper.velocity(X[1], 0.4, plan.velocity, plan.goal, plan.safe)
        np.testing.assert_allclose(_linear(moving[-1]), expected, rtol=0, atol=1e-12)
        assert expected[1] == 0.0 and expected[0] != 0.0  # forward speed and turn rate only
        # Its odometry drops out, the teammates' does not: zero commands, said once.
        assert _until(lambda: node.holding, every=lambda: robots.publish(X, 0.4, skip={1}))
        robots.take()
        time.sleep(0.35)
        robots.publish(X, 0.4, skip={1})
        held = robots.take()
        assert held and all(_linear(c) == (0.0, 0.0, 0.0) for c in held)
        assert any("commanding zero" in line for line in lines)
        # Fresh odometry again: it resumes.
        assert _until(lambda: not node.holding, every=lambda: robots.publish(X, 0.4))
        assert _until(lambda: any(any(_linear(c)) for c in robots.take()), every=lambda: robots.publish(X, 0.4))
        assert any("resuming" in line for line in lines)
        drawn = [m for m in markers.take(100) if isinstance(m, MarkerArray)]
        assert drawn and [m.ns for m in drawn[-1].markers] == ["", f"{me}/safe", f"{me}/goal"]
        np.testing.assert_allclose([(p.x, p.y) for p in drawn[-1].markers[1].points[:-1]], plan.safe, atol=1e-12)
        status = _status_writer(robots.dp)
        status.write(msg.String("done captured 12"))
        thread.join(timeout=10)
        assert not thread.is_alive()
        assert _until(lambda: robots.take() or True) and _linear(robots.got[-1]) == (0.0, 0.0, 0.0)
        assert "stopping: done captured 12" in lines
    finally:
        node.stopped = True
        thread.join(timeout=5)


def _status_writer(dp):
    from cyclonedds.pub import DataWriter
    from cyclonedds.topic import Topic

    return DataWriter(dp, Topic(dp, msg.STATUS_TOPIC, msg.String, qos=msg.lockstep_qos(4)), qos=msg.lockstep_qos(4))


@pytest.mark.parametrize("way_out", ["idle-timeout", "exception", "frame"])
def test_a_zero_command_is_the_last_on_the_wire_however_the_node_ends(loopback, way_out):
    from encircle.ros.node import NodeOptions, PlannerNode

    sc = encircle.load_scenario("tunnel")
    tag = f"z{os.getpid()}{way_out[:2]}"
    names = [f"{tag}_{i}" for i in range(sc.pursuers.size + 1)]
    me, domain = names[0], _domain()
    planner = RobotPlanner(sc, 0, make_strategy("oa-ecbvc", "pursuer"), 0)
    options = NodeOptions(clock="wall", localisation=msg.pose_topic(me), idle_timeout=0.6, max_pose_age=10.0)
    node = PlannerNode(planner, names, domain, options, log=lambda line: None)
    robots = _Robots(domain, names, msg.pose_topic, msg.PoseStamped, msg.cmd_topic(me), msg.Twist)
    if way_out == "exception":
        real, calls = planner.command, []

        def failing(*args):
            calls.append(1)
            if len(calls) > 4:
                raise RuntimeError("the planner broke")
            return real(*args)

        planner.command = failing
    errors = []

    def run():
        try:
            node.run()
        except Exception as e:  # what the thread ended with
            errors.append(e)

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    X = np.vstack([sc.pursuers.positions, sc.evader.positions]) + 0.05
    try:
        assert _until(lambda: node.steps >= 3, every=lambda: (robots.publish(X), robots.take()))
        if way_out == "frame":
            robots.writers[2].write(msg.pose_stamped(0.0, 0.0, time.time(), "odom"))
        assert _until(lambda: not thread.is_alive(), seconds=15, every=robots.take)
        _until(lambda: False, seconds=0.3, every=robots.take)
        assert any(any(_linear(c)) for c in robots.got)  # it did drive
        assert _linear(robots.got[-1]) == (0.0, 0.0, 0.0)
        if way_out == "exception":
            assert [str(e) for e in errors] == ["the planner broke"]
        elif way_out == "frame":
            assert len(errors) == 1 and isinstance(errors[0], FrameError)
            assert str(errors[0]).startswith(f"/{names[2]}/pose: pose in frame 'odom'")
        else:
            assert errors == []
    finally:
        node.stopped = True
        thread.join(timeout=5)


def test_killed_node_processes_stop_their_robots(loopback):
    """`encircle ros node --clock wall` processes interrupted (SIGINT) and terminated
    (SIGTERM) at random moments while driving: the last command each sent is zero."""
    sc = encircle.load_scenario("tunnel")
    tag = f"k{os.getpid()}"
    names = [f"{tag}_{i}" for i in range(sc.pursuers.size + 1)]
    domain = _domain()
    env = dict(os.environ, CYCLONEDDS_URI=msg.loopback_config())
    procs = {}
    for sig, robot in ((signal.SIGINT, names[0]), (signal.SIGTERM, names[1])):
        cmd = [sys.executable, "-m", "encircle.ros", "node", "tunnel", "--robot", robot, "--names", ",".join(names)]
        cmd += ["--clock", "wall", "--localisation", f"/{robot}/pose", "--domain", str(domain), "--idle-timeout", "60"]
        procs[sig] = (robot, subprocess.Popen(cmd, env=env, stderr=subprocess.PIPE, text=True))
    readers = {
        sig: _Robots(domain, names, msg.pose_topic, msg.PoseStamped, msg.cmd_topic(robot), msg.Twist)
        for sig, (robot, _) in procs.items()
    }
    X = np.vstack([sc.pursuers.positions, sc.evader.positions]) + 0.05
    rng = random.Random()
    try:
        for sig, (robot, proc) in procs.items():
            r = readers[sig]

            def drive(r=r):
                r.publish(X)
                r.take()

            assert _until(lambda r=r: len(r.got) >= 3, seconds=90, every=drive), robot
            _until(lambda: False, seconds=rng.uniform(0.0, 0.5), every=drive)
            proc.send_signal(sig)
            assert proc.wait(timeout=20) == 0, proc.stderr.read()
            _until(lambda: False, seconds=0.3, every=r.take)
            assert any(any(_linear(c)) for c in r.got)
            assert _linear(r.got[-1]) == (0.0, 0.0, 0.0), sig
            assert "stopping: interrupted" in proc.stderr.read()
    finally:
        for _, proc in procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()


def test_domain_comes_from_ros_domain_id(monkeypatch, tmp_path):
    from click.testing import CliRunner

    from encircle.cli import cli
    from encircle.commands.ros_options import _domain

    monkeypatch.setenv("ROS_DOMAIN_ID", "42")
    assert _domain(None) == 42 and _domain(7) == 7
    monkeypatch.delenv("ROS_DOMAIN_ID")
    assert _domain(None) == 0
    runner = CliRunner()
    for env, args, needle in [
        ({"ROS_DOMAIN_ID": "300"}, ["ros", "node", "tunnel", "--robot", "pursuer_0"], "ROS_DOMAIN_ID"),
        ({"ROS_DOMAIN_ID": "x"}, ["ros", "world", "tunnel"], "ROS_DOMAIN_ID"),
        ({}, ["ros", "node", "tunnel", "--robot", "pursuer_0", "--pose-type", "pursuer_9=odometry"], "pursuer_9"),
        ({}, ["ros", "node", "tunnel", "--robot", "pursuer_0", "--pose-topic", "/all/pose"], "--pose-topic"),
        ({}, ["ros", "node", "tunnel", "--robot", "pursuer_0", "--max-pose-age", "0"], "--max-pose-age"),
    ]:
        result = runner.invoke(cli, args, env=env)
        assert result.exit_code == 2, (args, result.output)
        assert needle in result.output and "Traceback" not in result.output
    import dataclasses
    import json

    triple = tmp_path / "triple.json"
    triple.write_text(json.dumps(dataclasses.replace(encircle.load_scenario("tunnel"), dynamics="triple").to_dict()))
    result = runner.invoke(cli, ["ros", "node", str(triple), "--robot", "pursuer_0", "--clock", "wall", "--loopback"])
    assert result.exit_code == 2 and "triple integrator" in result.output and "Traceback" not in result.output


def test_scene_markers_draw_box_hull_and_obstacles():
    from encircle.ros.world import scene_markers

    sc = encircle.load_scenario("forest")
    arr = MarkerArray.deserialize(scene_markers(1.0, sc, sc.pursuers.positions, np.array([0, 0, 2, 1.0])).serialize())
    kinds = [m.ns for m in arr.markers]
    assert kinds[:3] == ["", "box", "hull"] and kinds.count("obstacle") == len(sc.obstacles)
    assert [(p.x, p.y) for p in arr.markers[1].points] == [(0, 0), (2, 0), (2, 1), (0, 1), (0, 0)]
    assert "box" not in [m.ns for m in scene_markers(1.0, sc, sc.pursuers.positions).markers]


def _launch_commands(monkeypatch, **arguments):
    """The `encircle ros node` command lines the shipped launch file (recipe ros/encircle.launch) gives for its
    defaults updated by ``arguments``, run with stand-ins for ROS 2's ``launch`` package
    (not installed here) that record what the file declares and starts."""
    import importlib.util
    import types
    from pathlib import Path

    class Declared:
        def __init__(self, name, default_value, description):
            self.name, self.default = name, default_value

    class Opaque:
        def __init__(self, function):
            self.function = function

    class Process:
        def __init__(self, cmd, **kwargs):
            self.cmd = cmd

    class Configuration:
        def __init__(self, name):
            self.name = name

        def perform(self, context):
            return context[self.name]

    stand_ins = {
        "launch": {"LaunchDescription": list},
        "launch.actions": {"DeclareLaunchArgument": Declared, "ExecuteProcess": Process, "OpaqueFunction": Opaque},
        "launch.substitutions": {"LaunchConfiguration": Configuration},
    }
    for name, attributes in stand_ins.items():
        monkeypatch.setitem(sys.modules, name, types.SimpleNamespace(**attributes))
    path = Path(__file__).resolve().parents[1] / "src" / "encircle" / "recipes" / "ros" / "encircle.launch.py"
    spec = importlib.util.spec_from_file_location("encircle_launch_file", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    entities = module.generate_launch_description()
    context = {e.name: e.default for e in entities if isinstance(e, Declared)}
    assert set(arguments) <= set(context), set(arguments) - set(context)
    (opaque,) = [e for e in entities if isinstance(e, Opaque)]
    return [p.cmd for p in opaque.function(context | arguments)]


def test_the_launch_files_defaults_take_a_stock_turtlebots_odometry(loopback, monkeypatch, tmp_path):
    """`ros2 launch the shipped launch file (recipe ros/encircle.launch)` with its defaults, on stand-in TurtleBots that
    publish nav_msgs/Odometry on /<robot>/odom in frame `odom` from where they started:
    the node (a real `encircle ros node` process with the launch file's command line)
    accepts it, drives the base with the commands of the world-frame positions (start +
    odometry), and a stop message ends it with a zero command."""
    import dataclasses
    import json

    sc = dataclasses.replace(encircle.load_scenario("tunnel"), dynamics="unicycle")
    arena = tmp_path / "arena.json"
    arena.write_text(json.dumps(sc.to_dict()))
    tag = f"l{os.getpid()}"
    names = [f"{tag}_tb3_{i}" for i in range(sc.pursuers.size)] + [f"{tag}_target"]
    me, domain = names[1], _domain()
    commands = _launch_commands(monkeypatch, scenario=str(arena), names=",".join(names), robots=me)
    (cmd,) = commands
    assert cmd[:3] == ["encircle", "ros", "node"] and cmd[cmd.index("--robot") + 1] == me
    env = dict(os.environ, CYCLONEDDS_URI=msg.loopback_config(), ROS_DOMAIN_ID=str(domain))
    argv = [sys.executable, "-m", "encircle.ros", *cmd[2:]]
    proc = subprocess.Popen(argv, env=env, stderr=subprocess.PIPE, text=True)
    robots = _Robots(domain, names, lambda n: f"rt/{n}/odom", msg.Odometry, f"rt/{me}/cmd_vel", msg.TwistStamped)
    starts = np.vstack([sc.pursuers.positions, sc.evader.positions])
    X = starts + np.array([0.05, -0.03])  # where the robots are in the world frame
    heading = 0.3

    def drive():
        robots.publish(X - starts, heading, frame="odom")  # each base's odometry: moved from its start
        robots.take()

    try:
        moved = _until(lambda: proc.poll() is not None or any(any(_linear(c)) for c in robots.got), 90, drive)
        if not moved or proc.poll() is not None:
            proc.kill()
            raise AssertionError(f"no motion commanded; the node said: {proc.stderr.read()}")
        moving = [c for c in robots.got if any(_linear(c))]
        plan = RobotPlanner(sc, 1, make_strategy("oa-ecbvc", "pursuer"), 0, keep_inside=True).command(0, X)
        shaper = CommandShaper("unicycle", "twist-stamped", "body", max_speed=sc.pursuers.max_speed,
                               max_turn_rate=sc.pursuers.max_turn_rate, dt=sc.dt)  # fmt: skip
        expected = shaper.velocity(X[1], heading, plan.velocity, plan.goal, plan.safe)
        np.testing.assert_allclose(_linear(moving[-1]), expected, rtol=0, atol=1e-9)
        assert moving[-1].header.frame_id == "base_link"
        _status_writer(robots.dp).write(msg.String("stop"))
        assert proc.wait(timeout=20) == 0
        _until(lambda: False, seconds=0.3, every=robots.take)
        assert _linear(robots.got[-1]) == (0.0, 0.0, 0.0)
        assert "frame" not in proc.stderr.read()
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_docs_say_how_to_install_into_ros2s_python_and_the_launch_file_starts_that_command(monkeypatch):
    """docs/ros.md's recipe for a ROS 2 interpreter (a venv sharing its site-packages,
    rclpy and encircle imported together), and the command the launch file starts is
    the console script this package installs (what the recipe puts on PATH)."""
    from importlib.metadata import entry_points
    from pathlib import Path

    doc = (Path(__file__).resolve().parents[1] / "docs" / "ros.md").read_text(encoding="utf-8")
    section = doc.split("\n## Into a ROS 2 Python environment\n")[1].split("\n## ")[0]
    for needed in ("source /opt/ros/", "python3 -m venv --system-site-packages", 'pip install -e ".[ros]"',
                   "import rclpy, encircle", "not run here"):  # fmt: skip
        assert needed in section, needed
    scripts = {e.name: e.value for e in entry_points(group="console_scripts")}
    (cmd,) = _launch_commands(monkeypatch, names="a,b,c,d,e", robots="a")
    assert scripts[cmd[0]] == "encircle.cli:main"


def test_the_launch_file_parses_and_passes_only_options_the_node_has(monkeypatch):
    """the shipped launch file (recipe ros/encircle.launch) is not run here (no ROS install): it must parse with the
    standard library, define generate_launch_description, and every --option it gives
    `encircle ros node` must be one of the node's."""
    import ast
    from pathlib import Path

    from encircle.commands.ros_node import node

    path = Path(__file__).resolve().parents[1] / "src" / "encircle" / "recipes" / "ros" / "encircle.launch.py"
    tree = ast.parse(path.read_text(encoding="utf-8"))
    functions = {f.name for f in ast.walk(tree) if isinstance(f, ast.FunctionDef)}
    assert "generate_launch_description" in functions
    given = {c.value for c in ast.walk(tree) if isinstance(c, ast.Constant) and str(c.value).startswith("--")}
    known = {opt for p in node.params for opt in p.opts + p.secondary_opts}
    assert given and given <= known, given - known
    # The command lines it builds: one per robot, the odom origins split per robot.
    names = "a,b,c,d,e"
    assert [c[c.index("--robot") + 1] for c in _launch_commands(monkeypatch, names=names)] == names.split(",")
    (default,) = _launch_commands(monkeypatch, names=names, robots="b")
    assert default[default.index("--odom-origin") + 1] == "start" and default.count("--odom-origin") == 1
    (declared,) = _launch_commands(monkeypatch, names=names, robots="b", odom_origin="a=0,1,0; b=2,3,1.5")
    assert [declared[i + 1] for i, a in enumerate(declared) if a == "--odom-origin"] == ["a=0,1,0", "b=2,3,1.5"]
    (mocap,) = _launch_commands(monkeypatch, names=names, robots="b", odom_origin="none")
    assert "--odom-origin" not in mocap
