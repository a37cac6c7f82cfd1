"""ROS 2 message types as cyclonedds IDL structs, topic names, QoS and a loopback config.

The structs mirror the ROS 2 IDL field for field and carry the DDS type names that
``rmw_cyclonedds`` uses (``geometry_msgs::msg::dds_::PoseStamped_``), so a ROS 2 node on
the same domain sees and reads them. A ROS 2 topic ``/robot/pose`` is the DDS topic
``rt/robot/pose``.

=======================  ==================================================  =========================
ROS 2 type               DDS type name                                       used on
=======================  ==================================================  =========================
geometry_msgs/PoseStamped ``geometry_msgs::msg::dds_::PoseStamped_``          ``rt/<robot>/pose``,
                                                                             ``rt/mocap/<robot>/pose``
nav_msgs/Odometry        ``nav_msgs::msg::dds_::Odometry_``                  a robot's pose (``--pose-type``)
geometry_msgs/Twist      ``geometry_msgs::msg::dds_::Twist_``                ``rt/<robot>/cmd_vel``
geometry_msgs/TwistStamped ``geometry_msgs::msg::dds_::TwistStamped_``       ``rt/<robot>/cmd_vel`` (``--cmd-type``)
encircle_msgs/StepPlan   ``encircle_msgs::msg::dds_::StepPlan_``             ``rt/<robot>/plan``
encircle_msgs/GameState  ``encircle_msgs::msg::dds_::GameState_``            ``rt/encircle/game`` (several evaders)
std_msgs/String          ``std_msgs::msg::dds_::String_``                    ``rt/encircle/status``
=======================  ==================================================  =========================

``encircle_msgs/msg/StepPlan`` is encircle's own: one robot's row of its side's
:class:`~encircle.core.Plan` for one step, in float64 (``Point32`` of
``geometry_msgs/Polygon`` would round the polygon to float32). As a ROS 2 ``.msg``::

    std_msgs/Header header        # stamp: the step's time k·Δt (simulated runtime)
    geometry_msgs/Point goal      # [m]
    geometry_msgs/Point[] safe    # the convex safe polygon, counter-clockwise [m]
    int8 phase                    # -1 none, 0 encircling, 1 capturing (pursuers)
    float64[4] box                # E as x_lo, y_lo, x_hi, y_hi [m]; NaN when none
    bool tightened                # shrunk for stale teammates' poses
    bool searching                # knows of no evader (limited sensing): the search rule planned it
    int16 target                  # several evaders: the evader this pursuer chases (-1: none)
    int8[] phases                 # several evaders: each evader's group phase (empty: none planned)
    float64[] boxes               # several evaders: each group's E, 4 numbers per evader (NaN: none)

``encircle_msgs/msg/GameState`` is the referee's word in a game of several evaders: which
evaders are still in the game and the disc each is kept clear by, at step k::

    std_msgs/Header header        # stamp: the step's time k·Δt
    int8[] status                 # per evader: 0 in the game, 1 captured, 2 escaped
    float64[] held                # per evader: the disc it is kept clear by [m] (its planning
                                  # radius in the game; sim.outcomes.held_radius once out of it)

Units are ROS's (REP 103): metres, seconds, m/s, the ``world`` frame (x, y in the
plane, z = 0). In the simulated runtime a pose's ``header.stamp`` is the simulated time
k·Δt of step k.

QoS (ROS 2 names): :func:`lockstep_qos` (reliable, transient local, keep last 64) on
every topic of the simulated runtime; on a real robot (``--clock wall``) the readers
take :func:`sensor_qos` (best effort, volatile, keep last 1, which any publisher
matches) and the poses, commands and markers are written with :func:`live_qos`
(reliable, transient local, keep last 1, which any reader matches).
"""

# No `from __future__ import annotations`: cyclonedds resolves the field types at run time.
import math
from dataclasses import dataclass, field

import cyclonedds.idl.annotations as annotate
from cyclonedds.core import Policy, Qos
from cyclonedds.idl import IdlStruct, types
from cyclonedds.util import duration

__all__ = [
    "GAME_TOPIC",
    "STATUS_TOPIC",
    "GameState",
    "Header",
    "Odometry",
    "Point",
    "Pose",
    "PoseStamped",
    "PoseWithCovariance",
    "Quaternion",
    "StepPlan",
    "String",
    "Time",
    "Twist",
    "TwistStamped",
    "TwistWithCovariance",
    "Vector3",
    "cmd_topic",
    "game_of",
    "game_state",
    "header",
    "live_qos",
    "lockstep_qos",
    "loopback_config",
    "mocap_topic",
    "plan_topic",
    "pose_stamped",
    "pose_topic",
    "ros_topic",
    "sensor_qos",
    "stamp_seconds",
    "status_qos",
    "step_plan",
    "twist",
    "twist_stamped",
    "yaw",
]


@dataclass
@annotate.final
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: types.int32 = 0
    nanosec: types.uint32 = 0


@dataclass
@annotate.final
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
@annotate.final
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: types.float64 = 0.0
    y: types.float64 = 0.0
    z: types.float64 = 0.0


@dataclass
@annotate.final
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: types.float64 = 0.0
    y: types.float64 = 0.0
    z: types.float64 = 0.0
    w: types.float64 = 1.0


@dataclass
@annotate.final
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


@dataclass
@annotate.final
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header = field(default_factory=Header)
    pose: Pose = field(default_factory=Pose)


@dataclass
@annotate.final
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: types.float64 = 0.0
    y: types.float64 = 0.0
    z: types.float64 = 0.0


@dataclass
@annotate.final
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
@annotate.final
class TwistStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TwistStamped_"):
    header: Header = field(default_factory=Header)
    twist: Twist = field(default_factory=Twist)


@dataclass
@annotate.final
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose = field(default_factory=Pose)
    covariance: types.array[types.float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
@annotate.final
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist = field(default_factory=Twist)
    covariance: types.array[types.float64, 36] = field(default_factory=lambda: [0.0] * 36)


@dataclass
@annotate.final
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header = field(default_factory=Header)
    child_frame_id: str = ""
    pose: PoseWithCovariance = field(default_factory=PoseWithCovariance)
    twist: TwistWithCovariance = field(default_factory=TwistWithCovariance)


@dataclass
@annotate.final
class StepPlan(IdlStruct, typename="encircle_msgs::msg::dds_::StepPlan_"):
    header: Header = field(default_factory=Header)
    goal: Point = field(default_factory=Point)
    safe: types.sequence[Point] = field(default_factory=list)
    phase: types.int8 = -1
    box: types.array[types.float64, 4] = field(default_factory=lambda: [math.nan] * 4)
    tightened: bool = False
    searching: bool = False
    target: types.int16 = -1
    phases: types.sequence[types.int8] = field(default_factory=list)
    boxes: types.sequence[types.float64] = field(default_factory=list)


@dataclass
@annotate.final
class GameState(IdlStruct, typename="encircle_msgs::msg::dds_::GameState_"):
    header: Header = field(default_factory=Header)
    status: types.sequence[types.int8] = field(default_factory=list)
    held: types.sequence[types.float64] = field(default_factory=list)


@dataclass
@annotate.final
class String(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    data: str = ""


def pose_stamped(x: float, y: float, t: float, frame_id: str = "world", heading: float = 0.0) -> PoseStamped:
    """A planar pose at (x, y) [m] facing ``heading`` [rad] (about +z), stamped ``t`` [s]."""
    return PoseStamped(header(t, frame_id), Pose(Point(float(x), float(y), 0.0), _quaternion(heading)))


def _quaternion(heading: float) -> Quaternion:
    if heading == 0.0:
        return Quaternion()
    return Quaternion(0.0, 0.0, math.sin(0.5 * heading), math.cos(0.5 * heading))


def yaw(q: Quaternion) -> float:
    """The heading [rad] of orientation ``q``: its rotation about +z (ZYX yaw)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def header(t: float, frame_id: str = "world") -> Header:
    """A header stamped ``t`` [s] (whole seconds and nanoseconds, as ROS 2 keeps time)."""
    sec = math.floor(t)
    nanosec = min(round((t - sec) * 1e9), 999_999_999)
    return Header(Time(sec, nanosec), frame_id)


def step_plan(
    t: float,
    goal,
    safe,
    phase: int = -1,
    box=None,
    tightened: bool = False,
    searching: bool = False,
    target: int = -1,
    phases=None,
    boxes=None,
) -> StepPlan:
    """A StepPlan stamped ``t`` [s]: ``goal`` (2,), ``safe`` (k, 2) vertices [m]; with
    several evaders ``phases`` (m,) and ``boxes`` (m, 4) [m] (None: none planned)."""
    return StepPlan(
        header(t),
        Point(float(goal[0]), float(goal[1]), 0.0),
        [Point(float(x), float(y), 0.0) for x, y in safe],
        int(phase),
        [math.nan] * 4 if box is None else [float(b) for b in box],
        bool(tightened),
        bool(searching),
        int(target),
        [] if phases is None else [int(v) for v in phases],
        [] if boxes is None else [float(v) for box4 in boxes for v in box4],
    )


def game_state(t: float, status, held) -> GameState:
    """A GameState stamped ``t`` [s]: ``status`` (m,) (0 in the game, 1 captured, 2
    escaped) and ``held`` (m,) [m] (:class:`GameState`)."""
    return GameState(header(t), [int(s) for s in status], [float(h) for h in held])


def game_of(msg: GameState):
    """(status (m,) int8, held (m,) [m]) of a GameState, as :meth:`RobotPlanner.command` takes them."""
    import numpy as np

    return np.asarray(msg.status, dtype=np.int8), np.asarray(msg.held, dtype=np.float64)


def stamp_seconds(msg: PoseStamped | Odometry | StepPlan | TwistStamped | GameState) -> float:
    """The header stamp of a pose in seconds."""
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def twist(vx: float, vy: float, omega: float = 0.0) -> Twist:
    """A planar velocity command: linear (vx, vy) [m/s], angular.z ``omega`` [rad/s]."""
    return Twist(Vector3(float(vx), float(vy), 0.0), Vector3(0.0, 0.0, float(omega)))


def odometry(
    x: float, y: float, t: float, frame_id: str = "world", heading: float = 0.0, child_frame_id: str = "base_link"
) -> Odometry:
    """An Odometry at (x, y) [m] facing ``heading`` [rad], stamped ``t`` [s] (zero twist and covariances)."""
    pose = Pose(Point(float(x), float(y), 0.0), _quaternion(heading))
    return Odometry(header(t, frame_id), child_frame_id, PoseWithCovariance(pose))


def twist_stamped(t: float, frame_id: str, vx: float, vy: float = 0.0, omega: float = 0.0) -> TwistStamped:
    """A planar command stamped ``t`` [s] in ``frame_id``: linear (vx, vy) [m/s], angular.z
    ``omega`` [rad/s]."""
    return TwistStamped(header(t, frame_id), twist(vx, vy, omega))


def ros_topic(name: str) -> str:
    """The DDS topic of a ROS 2 topic name: ``/a/b`` → ``rt/a/b`` (``rt/...`` is kept)."""
    if name.startswith("rt/"):
        return name
    return "rt/" + name.lstrip("/")


def pose_topic(robot: str) -> str:
    return f"rt/{robot}/pose"


def cmd_topic(robot: str) -> str:
    return f"rt/{robot}/cmd_vel"


def plan_topic(robot: str) -> str:
    return f"rt/{robot}/plan"


def mocap_topic(robot: str) -> str:
    return f"rt/mocap/{robot}/pose"


STATUS_TOPIC = "rt/encircle/status"
#: Several evaders: the world's GameState of every step.
GAME_TOPIC = "rt/encircle/game"


def lockstep_qos(depth: int = 64) -> Qos:
    """Reliable, transient-local, keep-last ``depth``: nothing is lost, and a reader that
    matches late still gets the recent samples (the simulated runtime's lock-step)."""
    return Qos(
        Policy.Reliability.Reliable(duration(seconds=1)),
        Policy.Durability.TransientLocal,
        Policy.History.KeepLast(depth),
    )


def live_qos() -> Qos:
    """Reliable, transient-local, keep-last 1: what a real robot's node writes (its pose,
    its commands, markers). Every reader QoS matches it (best effort or reliable,
    volatile or transient local), and a late reader gets only the newest sample — none
    at all once the node has gone."""
    return Qos(
        Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.TransientLocal, Policy.History.KeepLast(1)
    )


def status_qos() -> Qos:
    """Reliable, volatile, keep-last 4: ROS 2's default profile; a node reads
    ``rt/encircle/status`` with it, so any writer's stop message is heard."""
    return Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.Durability.Volatile, Policy.History.KeepLast(4))


def sensor_qos() -> Qos:
    """Best-effort, volatile, keep-last 1: matches any ROS 2 publisher (reader side)."""
    return Qos(Policy.Reliability.BestEffort, Policy.Durability.Volatile, Policy.History.KeepLast(1))


def loopback_config(max_participants: int = 64) -> str:
    """A CYCLONEDDS_URI XML document: the loopback interface only, no multicast,
    unicast discovery on 127.0.0.1 for up to ``max_participants`` participants."""
    return (
        '<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any">'
        '<General><Interfaces><NetworkInterface name="lo" multicast="false"/></Interfaces>'
        "<AllowMulticast>false</AllowMulticast></General>"
        "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
        f"<MaxAutoParticipantIndex>{int(max_participants)}</MaxAutoParticipantIndex>"
        '<Peers><Peer address="127.0.0.1"/></Peers></Discovery>'
        "</Domain></CycloneDDS>"
    )
