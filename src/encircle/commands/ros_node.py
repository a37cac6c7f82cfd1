"""``encircle ros node``: one robot's planner over DDS, and the parsing of its options.

The robot's pose topics and their types (``--pose-type``), and where its odometry frame
lies (``--odom-origin``); run it alone against a real robot's topics.
"""

from __future__ import annotations

import click

from ..errors import InputError
from .ros_options import _domain, _need_cyclonedds, _robots
from .shell import examples

__all__ = ["POSE_CHOICES", "node"]

#: The pose types a node reads (``encircle.ros.robot_io.POSE_TYPES``; cyclonedds is imported lazily).
POSE_CHOICES = ("pose", "odometry")


@click.command(
    epilog=examples(
        "encircle ros node forest --robot pursuer_0",
        "encircle ros node forest --robot evader_0 --loopback",
    )
)
@click.argument("scenario", metavar="SCENARIO|FILE")
@click.option(
    "--robot", required=True, help="which robot this node plans for: pursuer_<i> or evader_<k> (or its name in --names)"
)
@click.option("--seed", default=0, show_default=True, type=int, help="seeds the side's strategy as in `encircle run`")
@click.option("--pursuers", default=None, help="pursuer strategy (for a pursuer node)")
@click.option("--evader", default=None, help="evader strategy (for an evader's node)")
@click.option("--param", "params", multiple=True, metavar="KEY=VALUE", help="a parameter of this robot's strategy")
@click.option("--domain", default=None, type=int, help="DDS domain id 0..232 (default: ROS_DOMAIN_ID, else 0)")
@click.option("--names", default=None, help="comma-separated ROS names of the robots, pursuers then the evaders")
@click.option(
    "--clock",
    type=click.Choice(["world", "wall"]),
    default="world",
    show_default=True,
    help="world: lock-step on the localisation stamps; wall: plan every dt of wall time (real robots)",
)
@click.option(
    "--localisation", default=None, help="ROS topic of this robot's own pose (default /mocap/{robot}/pose; a template)"
)
@click.option(
    "--localisation-type",
    type=click.Choice(list(POSE_CHOICES)),
    default="pose",
    show_default=True,
    help="the own pose's type: PoseStamped or nav_msgs/Odometry",
)
@click.option(
    "--pose-topic",
    default="/{robot}/pose",
    show_default=True,
    help="template of every robot's pose topic, as the teammates read it",
)
@click.option(
    "--pose-type",
    "pose_types",
    multiple=True,
    metavar="[ROBOT=]pose|odometry",
    help="type of the robots' pose topics (ROBOT=TYPE for one robot; default pose)",
)
@click.option("--cmd-topic", default="/{robot}/cmd_vel", show_default=True, help="template of the command topic")
@click.option(
    "--cmd-type",
    type=click.Choice(["twist", "twist-stamped"]),
    default="twist",
    show_default=True,
    help="geometry_msgs/Twist or TwistStamped",
)
@click.option(
    "--cmd-frame",
    type=click.Choice(["world", "body"]),
    default=None,
    help="command frame (default: world for the single integrator, body for the unicycle)",
)
@click.option("--world-frame", default="world", show_default=True, help="the frame every robot plans in")
@click.option(
    "--odom-origin",
    "odom_origins",
    multiple=True,
    metavar="[ROBOT=]X,Y,YAW|start",
    help="where ROBOT's odom frame lies in the world frame [m, m, rad]: its odometry is then accepted; "
    "'start' (alone: every robot) is its scenario start position facing +x",
)
@click.option(
    "--odom-frame", default="odom", show_default=True, help="frame_id of a robot's odometry ({robot}: its name)"
)
@click.option("--base-frame", default="base_link", show_default=True, help="frame_id of body-frame TwistStamped")
@click.option(
    "--max-pose-age",
    default=None,
    type=float,
    help="[s] command zero while the own pose is older than this (default 3 dt)",
)
@click.option(
    "--keep-inside/--no-keep-inside",
    default=True,
    show_default=True,
    help="keep a pursuer inside the world box (its four half-planes added to the safe set)",
)
@click.option("--markers", is_flag=True, help="publish the safe polygon and goal on /<robot>/markers (MarkerArray)")
@click.option(
    "--pose-timeout",
    default=0.1,
    show_default=True,
    type=float,
    help="[s] wait for teammates' poses of the current step; inf = exact lock-step",
)
@click.option(
    "--delay-steps", default=0, show_default=True, type=int, help="fault injection: publish the own pose N steps late"
)
@click.option(
    "--drop",
    default=0.0,
    show_default=True,
    type=float,
    help="fault injection: drop own-pose messages with this probability",
)
@click.option("--fault-seed", default=0, type=int, hidden=True)
@click.option(
    "--idle-timeout",
    default=30.0,
    show_default=True,
    type=float,
    help="[s] stop after this long without localisation (inf: never)",
)
@click.option("--loopback", is_flag=True, help="use a loopback-only DDS configuration")
def node(
    scenario,
    robot,
    seed,
    pursuers,
    evader,
    params,
    domain,
    names,
    clock,
    localisation,
    localisation_type,
    pose_topic,
    pose_types,
    cmd_topic,
    cmd_type,
    cmd_frame,
    world_frame,
    odom_origins,
    odom_frame,
    base_frame,
    max_pose_age,
    keep_inside,
    markers,
    pose_timeout,
    delay_steps,
    drop,
    fault_seed,
    idle_timeout,
    loopback,
):
    """One robot's planner: read every robot's pose, publish this robot's plan or command.

    With --clock wall every way out (a status message, Ctrl-C, SIGTERM, the idle
    timeout, an error) sends a zero command, and a stale own pose commands zero until
    fresh poses return.
    """
    _need_cyclonedds()

    from ..ros.node import NodeOptions, PlannerNode
    from ..ros.planner import RobotPlanner
    from ..ros.robot_io import expand
    from ..settings import parse_items
    from ..sim.planning import team_strategy

    domain = _domain(domain)
    sc, ros_names = _robots(scenario, seed, names, loopback)
    if robot not in ros_names:
        raise InputError(f"--robot {robot}: no such robot; robots are {', '.join(ros_names)}")
    if not 0 <= drop <= 1 or delay_steps < 0 or not pose_timeout >= 0:
        raise InputError("--drop must be in [0, 1], --delay-steps and --pose-timeout non-negative")
    if not idle_timeout > 0:
        raise InputError(f"--idle-timeout: must be positive, got {idle_timeout}")
    if max_pose_age is not None and not max_pose_age > 0:
        raise InputError(f"--max-pose-age: must be positive, got {max_pose_age}")
    index = ros_names.index(robot)
    side = "evader" if index >= sc.pursuers.size else "pursuer"
    team = sc.evader if side == "evader" else sc.pursuers
    strategy = team_strategy(evader if side == "evader" else pursuers, team, side, parse_items(params, "--param"))
    options = NodeOptions(
        clock=clock,
        pose_timeout=pose_timeout,
        localisation=expand(localisation, robot) if localisation else None,
        localisation_type=localisation_type,
        pose_topic=pose_topic,
        pose_types=_pose_types(pose_types, ros_names),
        cmd_topic=cmd_topic,
        cmd_type=cmd_type,
        cmd_frame=cmd_frame,
        world_frame=world_frame,
        odom_frame=odom_frame,
        odom_origins=_odom_origins(odom_origins, ros_names, sc),
        base_frame=base_frame,
        max_pose_age=max_pose_age,
        markers=markers,
        delay_steps=delay_steps,
        drop=drop,
        idle_timeout=idle_timeout,
        fault_seed=fault_seed,
    )
    try:
        planner = RobotPlanner(sc, index, strategy, seed, keep_inside=keep_inside)
        ros_node = PlannerNode(
            planner, ros_names, domain, options, log=lambda line: click.echo(f"{robot}: {line}", err=True)
        )
    except InputError:
        raise
    except ValueError as e:  # a scenario the planner refuses
        raise InputError(f"ros node: {e}") from None
    ros_node.run()


def _odom_origins(items, names: list[str], scenario) -> dict[str, tuple[float, float, float]]:
    """``{robot: (x [m], y [m], yaw [rad])}`` from ``--odom-origin`` items: ``start`` (every
    robot at its scenario start, facing +x), ``ROBOT=start`` or ``ROBOT=X,Y,YAW``."""
    import numpy as np

    from ..settings import number

    starts = np.vstack([scenario.pursuers.positions, scenario.evader.positions])
    out: dict[str, tuple[float, float, float]] = {}
    for item in items:
        robot, sep, value = item.partition("=")
        if not sep:
            robot, value = "", item
        robot, value = robot.strip(), value.strip()
        if robot and robot not in names:
            raise InputError(f"--odom-origin {item}: no such robot; robots are {', '.join(names)}")
        if not robot and value != "start":
            raise InputError(f"--odom-origin {item}: expected ROBOT=X,Y,YAW, ROBOT=start or start")
        for name in [robot] if robot else names:
            if value == "start":
                x, y = starts[names.index(name)]
                out[name] = (float(x), float(y), 0.0)
                continue
            parts = value.split(",")
            if len(parts) != 3:
                raise InputError(f"--odom-origin {item}: expected ROBOT=X,Y,YAW (metres, metres, radians)")
            x, y, yaw = (number(p.strip(), f"--odom-origin {item}", text=True) for p in parts)
            out[name] = (x, y, yaw)
    return out


def _pose_types(items, names: list[str]) -> dict[str, str]:
    """``{robot: type}`` from ``--pose-type TYPE`` (every robot) and ``ROBOT=TYPE`` items."""
    out: dict[str, str] = {}
    for item in items:
        robot, sep, kind = item.partition("=")
        if not sep:
            robot, kind = "", item
        if kind not in POSE_CHOICES:
            raise InputError(f"--pose-type {item}: expected pose or odometry (optionally ROBOT=TYPE)")
        if robot and robot not in names:
            raise InputError(f"--pose-type {item}: no such robot; robots are {', '.join(names)}")
        for name in [robot] if robot else names:
            out[name] = kind
    return out
