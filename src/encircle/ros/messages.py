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
geometry_msgs/Twist      ``geometry_msgs::msg::dds_::Twist_``                ``rt/<robot>/cmd_vel``
std_msgs/String          ``std_msgs::msg::dds_::String_``                    ``rt/encircle/status``
=======================  ==================================================  =========================

Units are ROS's (REP 103): metres, seconds, m/s, the ``world`` frame (x, y in the
plane, z = 0). In the simulated runtime a pose's ``header.stamp`` is the simulated time
k·Δt of step k.
"""

# No `from __future__ import annotations`: cyclonedds resolves the field types at run time.
import math
from dataclasses import dataclass, field

import cyclonedds.idl.annotations as annotate
from cyclonedds.core import Policy, Qos
from cyclonedds.idl import IdlStruct, types
from cyclonedds.util import duration

__all__ = [
    "STATUS_TOPIC",
    "Header",
    "Point",
    "Pose",
    "PoseStamped",
    "Quaternion",
    "String",
    "Time",
    "Twist",
    "Vector3",
    "cmd_topic",
    "lockstep_qos",
    "loopback_config",
    "mocap_topic",
    "pose_stamped",
    "pose_topic",
    "ros_topic",
    "sensor_qos",
    "stamp_seconds",
    "twist",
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
class String(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    data: str = ""


def pose_stamped(x: float, y: float, t: float, frame_id: str = "world") -> PoseStamped:
    """A planar pose at (x, y) [m], stamped ``t`` [s]."""
    sec = math.floor(t)
    nanosec = min(round((t - sec) * 1e9), 999_999_999)
    return PoseStamped(Header(Time(sec, nanosec), frame_id), Pose(Point(float(x), float(y), 0.0)))


def stamp_seconds(msg: PoseStamped) -> float:
    """The header stamp of a pose in seconds."""
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def twist(vx: float, vy: float) -> Twist:
    """A planar velocity command (vx, vy) [m/s] in the world frame."""
    return Twist(Vector3(float(vx), float(vy), 0.0), Vector3())


def ros_topic(name: str) -> str:
    """The DDS topic of a ROS 2 topic name: ``/a/b`` → ``rt/a/b`` (``rt/...`` is kept)."""
    if name.startswith("rt/"):
        return name
    return "rt/" + name.lstrip("/")


def pose_topic(robot: str) -> str:
    return f"rt/{robot}/pose"


def cmd_topic(robot: str) -> str:
    return f"rt/{robot}/cmd_vel"


def mocap_topic(robot: str) -> str:
    return f"rt/mocap/{robot}/pose"


STATUS_TOPIC = "rt/encircle/status"


def lockstep_qos(depth: int = 64) -> Qos:
    """Reliable, transient-local, keep-last ``depth``: nothing is lost, and a reader that
    matches late still gets the recent samples (the simulated runtime's lock-step)."""
    return Qos(
        Policy.Reliability.Reliable(duration(seconds=1)),
        Policy.Durability.TransientLocal,
        Policy.History.KeepLast(depth),
    )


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
