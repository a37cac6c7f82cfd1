"""What a robot's topics carry: poses in, velocity commands out, in ROS 2's shapes.

Poses. A robot's pose arrives as ``geometry_msgs/PoseStamped`` (motion capture) or
``nav_msgs/Odometry`` (a base's odometry, or a localisation filter's), chosen per robot
(:data:`POSE_TYPES`). :func:`planar_pose` reads (x, y) [m], the heading θ [rad] (the
rotation about +z of the orientation) and the stamp [s]; :func:`check_frame` rejects a
pose whose ``header.frame_id`` is not the configured world frame, naming the topic.

Odometry frames (:class:`PoseFrames`). Every robot plans in the one world frame. A
base's own odometry (a stock TurtleBot's ``/odom``: ``nav_msgs/Odometry`` in frame
``odom``) is in a frame of its own, fixed where the base started. A robot whose odom
frame's pose in the world frame is declared, (x₀, y₀, θ₀) [m, m, rad] (``--odom-origin
ROBOT=X,Y,YAW``, or ``start``: its scenario start position, facing the world's +x), has
its odom-frame poses mapped into the world frame, p_world = (x₀, y₀) + R(θ₀) p_odom and
θ_world = θ₀ + θ_odom (a static world → odom transform, as ``tf2``'s
``static_transform_publisher`` declares one); a pose in an odom frame with no declared
origin, or in any other frame, is refused naming the topic.

Commands (``--clock wall``, :class:`CommandShaper`): ``geometry_msgs/Twist`` or
``TwistStamped`` (:data:`COMMAND_TYPES`), in one of two frames:

- ``world``: the single integrator's velocity (vx, vy) in the world frame, for a
  holonomic base driven in world coordinates;
- ``body``: the robot's body frame (REP 105's ``base_link``, x forward, what
  ``diff_drive_controller`` takes). With the single integrator the world velocity is
  rotated by −θ (a holonomic base); with the unicycle, (v, ω) come from a one-robot
  :class:`~encircle.control.unicycle.UnicycleMover` at the robot's measured pose and
  heading (``linear.x`` = v, ``angular.z`` = ω): the arc it drives for Δt lies in the
  safe polygon S_i, as in the simulated runtime.

The triple integrator is refused on real robots: its MPC plans each robot's jerk inside
a planning set built from every teammate's committed plan (:mod:`encircle.control.triple`),
which the nodes do not exchange, and it needs a base that tracks acceleration profiles;
it runs in the simulated runtime (``--clock world``).

Topic templates (:func:`expand`): ``/{robot}/odom`` becomes ``rt/tb3_1/odom`` for robot
``tb3_1``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from ..core import Plan
from ..errors import InputError
from .messages import Odometry, PoseStamped, Twist, TwistStamped, ros_topic, stamp_seconds, twist, twist_stamped, yaw

__all__ = [
    "COMMAND_FRAMES",
    "COMMAND_TYPES",
    "POSE_TYPES",
    "CommandShaper",
    "FrameError",
    "PoseFrames",
    "check_frame",
    "expand",
    "planar_pose",
]

#: Pose message types by their option name (``--pose-type``, ``--localisation-type``).
POSE_TYPES: dict[str, type] = {"pose": PoseStamped, "odometry": Odometry}
#: Command message types by their option name (``--cmd-type``).
COMMAND_TYPES: dict[str, type] = {"twist": Twist, "twist-stamped": TwistStamped}
#: The frames a command can be given in (``--cmd-frame``).
COMMAND_FRAMES = ("world", "body")


class FrameError(InputError):
    """A pose arrived in another frame than the world frame the node plans in."""


def expand(template: str, robot: str) -> str:
    """The DDS topic of ROS topic ``template`` for ``robot`` (``{robot}`` is replaced)."""
    try:
        name = template.format(robot=robot)
    except (KeyError, IndexError, ValueError):
        raise InputError(f"topic template {template!r}: only {{robot}} may appear in braces") from None
    return ros_topic(name)


def planar_pose(msg: PoseStamped | Odometry) -> tuple[float, float, float, float]:
    """(x [m], y [m], θ [rad], stamp [s]) of a PoseStamped or an Odometry."""
    pose = msg.pose.pose if isinstance(msg, Odometry) else msg.pose
    p = pose.position
    return float(p.x), float(p.y), yaw(pose.orientation), stamp_seconds(msg)


def check_frame(msg: PoseStamped | Odometry, world_frame: str, topic: str) -> None:
    """Raise :class:`FrameError` naming ``topic`` unless ``msg`` is in ``world_frame``."""
    if msg.header.frame_id != world_frame:
        raise _frame_error(msg.header.frame_id, world_frame, topic)


def _frame_error(got: str, world_frame: str, topic: str) -> FrameError:
    ros = "/" + topic.removeprefix("rt/")
    return FrameError(
        f"{ros}: pose in frame {got!r}, expected the world frame {world_frame!r} "
        f"(set --world-frame, declare the robot's odometry origin with --odom-origin, "
        f"or publish the poses in one shared frame)"
    )


@dataclass(frozen=True)
class PoseFrames:
    """Which frames a node takes poses in (see the module docstring).

    world_frame : the frame every robot plans in; odom_frame : the ``frame_id`` of a
    robot's odometry, ``{robot}`` standing for its name (``odom``, or ``{robot}/odom``
    with tf prefixes); odom_origins : {robot name: (x₀ [m], y₀ [m], θ₀ [rad])}, the pose
    of that robot's odom frame in the world frame.
    """

    world_frame: str = "world"
    odom_frame: str = "odom"
    odom_origins: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)

    def world_pose(self, msg: PoseStamped | Odometry, robot: str, topic: str) -> tuple[float, float, float, float]:
        """(x [m], y [m], θ [rad], stamp [s]) of ``robot``'s pose ``msg`` (read on DDS
        topic ``topic``) in the world frame; :class:`FrameError` naming the topic for a
        frame it cannot map."""
        x, y, heading, stamp = planar_pose(msg)
        got = msg.header.frame_id
        if got == self.world_frame:
            return x, y, heading, stamp
        origin = self.odom_origins.get(robot)
        if origin is None or got != self.odom_frame.replace("{robot}", robot):
            raise _frame_error(got, self.world_frame, topic)
        x0, y0, theta0 = origin
        c, s = math.cos(theta0), math.sin(theta0)
        return x0 + c * x - s * y, y0 + s * x + c * y, math.remainder(heading + theta0, math.tau), stamp


@dataclass(frozen=True)
class CommandShaper:
    """Turns one robot's plan into the message its base takes (see the module docstring).

    dynamics : the scenario's model (``single`` or ``unicycle``); kind : a key of
    :data:`COMMAND_TYPES`; frame : ``world`` or ``body`` (None: ``world`` for the single
    integrator, ``body`` for the unicycle); base_frame : the ``frame_id`` of a
    body-frame TwistStamped; max_speed [m/s], max_turn_rate [rad/s] (None: the mover's
    default), dt [s]: the robot's limits and the step.
    """

    dynamics: str
    kind: str = "twist"
    frame: str | None = None
    world_frame: str = "world"
    base_frame: str = "base_link"
    max_speed: float = 1.0
    max_turn_rate: float | None = None
    dt: float = 0.1

    def __post_init__(self) -> None:
        if self.dynamics == "triple":
            raise InputError(
                "--clock wall: the triple integrator cannot drive a real robot here: its MPC plans inside "
                "sets built from every teammate's committed plan, which the nodes do not exchange; "
                "use single or unicycle, or the simulated runtime (--clock world)"
            )
        if self.dynamics not in ("single", "unicycle"):
            raise InputError(f"--clock wall: unknown dynamics {self.dynamics!r}")
        if self.kind not in COMMAND_TYPES:
            raise InputError(f"--cmd-type {self.kind}: expected one of {', '.join(COMMAND_TYPES)}")
        if self.frame is not None and self.frame not in COMMAND_FRAMES:
            raise InputError(f"--cmd-frame {self.frame}: expected one of {', '.join(COMMAND_FRAMES)}")
        if self.dynamics == "unicycle" and self.frame == "world":
            raise InputError("--cmd-frame world: a unicycle (differential drive) is commanded in its body frame")

    @property
    def message_type(self) -> type:
        return COMMAND_TYPES[self.kind]

    @property
    def body(self) -> bool:
        return self.frame == "body" or (self.frame is None and self.dynamics == "unicycle")

    def velocity(
        self, position: np.ndarray, heading: float, velocity: np.ndarray, goal: np.ndarray, safe: np.ndarray
    ) -> tuple[float, float, float]:
        """(linear.x, linear.y, angular.z) for a robot at ``position`` (2,) [m] facing
        ``heading`` [rad]: ``velocity`` (2,) [m/s] is the single integrator's world-frame
        command; ``goal`` (2,) and ``safe`` (k, 2) [m] the plan row the unicycle drives."""
        if self.dynamics == "unicycle":
            return self._unicycle(position, heading, goal, safe)
        vx, vy = float(velocity[0]), float(velocity[1])
        if not self.body:
            return vx, vy, 0.0
        c, s = math.cos(heading), math.sin(heading)
        return c * vx + s * vy, -s * vx + c * vy, 0.0

    def _unicycle(self, position, heading, goal, safe) -> tuple[float, float, float]:
        from ..control.unicycle import UnicycleMover

        mover = UnicycleMover(
            np.asarray(position, dtype=np.float64)[None, :],
            self.max_speed,
            self.dt,
            max_turn_rate=self.max_turn_rate,
            headings=heading,
        )
        polygon = np.asarray(safe, dtype=np.float64).reshape(-1, 2)
        k = polygon.shape[0]
        plan = Plan(
            np.asarray(goal, dtype=np.float64).reshape(1, 2),
            np.ascontiguousarray(polygon.T.reshape(1, 2, k)),
            np.array([k], dtype=np.int64),
        )
        mover.move(plan)
        return float(mover.speeds[0]), 0.0, float(mover.turn_rates[0])

    def message(self, t: float, linear_x: float, linear_y: float, angular_z: float) -> Twist | TwistStamped:
        """The command message stamped ``t`` [s] (TwistStamped) in the command's frame."""
        if self.kind == "twist":
            return twist(linear_x, linear_y, angular_z)
        frame = self.base_frame if self.body else self.world_frame
        return twist_stamped(t, frame, linear_x, linear_y, angular_z)

    def zero(self, t: float) -> Twist | TwistStamped:
        """The stop command, stamped ``t`` [s]."""
        return self.message(t, 0.0, 0.0, 0.0)
