"""The robots of a run and how one node runs: the robots' ROS names and :class:`NodeOptions`.

Robots are named ``pursuer_0`` … ``pursuer_{n-1}``, then ``evader_0`` … ``evader_{m-1}``
(or the names given with ``--names``, in the same order): index r of a name is the
robot's index in the world's poses, pursuers then evaders, as
:class:`~encircle.ros.planner.RobotPlanner` takes it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from ..world.scenario import Scenario

__all__ = ["NodeOptions", "robot_ros_names"]


def robot_ros_names(scenario: Scenario, names: list[str] | None = None) -> list[str]:
    """ROS names of the robots, pursuers then the evaders (``pursuer_0`` … ``evader_0`` …)."""
    n, m = scenario.pursuers.size, scenario.evader.size
    default = [f"pursuer_{i}" for i in range(n)] + [f"evader_{k}" for k in range(m)]
    if names is None:
        return default
    if len(names) != len(default):
        evaders = "the evader" if m == 1 else f"the {m} evaders"
        raise ValueError(f"expected {len(default)} names ({n} pursuers, then {evaders}), got {len(names)}")
    if len(set(names)) < len(names):
        raise ValueError(f"each robot needs a name of its own, got {', '.join(names)}")
    return list(names)


@dataclass(frozen=True)
class NodeOptions:
    """How a node runs (:mod:`encircle.ros.node`). Topic templates are ROS names in
    which ``{robot}`` stands for a robot's name."""

    clock: str = "world"  # "world" (lock-step on localisation stamps) or "wall"
    pose_timeout: float = 0.1  # [s] wait for teammates' current poses; inf = exact lock-step
    localisation: str | None = None  # DDS topic of the robot's own pose; None: rt/mocap/<robot>/pose
    localisation_type: str = "pose"  # "pose" (PoseStamped) or "odometry"
    pose_topic: str = "/{robot}/pose"  # every robot's pose, as the teammates read it
    pose_types: Mapping[str, str] = field(default_factory=dict)  # per robot name; default "pose"
    cmd_topic: str = "/{robot}/cmd_vel"
    cmd_type: str = "twist"  # "twist" or "twist-stamped"
    cmd_frame: str | None = None  # "world" or "body"; None: world (single), body (unicycle)
    world_frame: str = "world"  # the frame every robot plans in
    odom_frame: str = "odom"  # the frame_id of a robot's odometry ({robot}: its name)
    odom_origins: Mapping[str, tuple[float, float, float]] = field(default_factory=dict)  # robot: (x, y, yaw)
    base_frame: str = "base_link"  # the frame_id of a body-frame TwistStamped
    max_pose_age: float | None = None  # [s] own pose older than this: command zero; None: 3·Δt
    markers: bool = False  # publish the safe polygon and goal on rt/<robot>/markers
    delay_steps: int = 0  # publish the own pose this many steps late
    drop: float = 0.0  # probability of dropping each own-pose message
    idle_timeout: float = 30.0  # [s] stop after this long without localisation
    fault_seed: int = 0
