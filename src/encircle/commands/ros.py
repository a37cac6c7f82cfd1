"""``encircle ros``: the decentralised ROS 2 runtime over DDS (extra ``encircle[ros]``).

``run`` starts everything on loopback; ``node`` is one robot's planner (run it alone
against a real robot's topics); ``world`` is the simulated world process.
"""

from __future__ import annotations

import math
import time

import click

from ..errors import InputError
from ..names import DYNAMICS
from .shell import examples
from .trial import EVADER_HELP, PURSUERS_HELP

__all__ = ["command"]

#: The pose types a node reads (``encircle.ros.robot_io.POSE_TYPES``; cyclonedds is imported lazily).
POSE_CHOICES = ("pose", "odometry")


def _need_cyclonedds() -> None:
    try:
        import cyclonedds  # noqa: F401
    except ImportError:
        raise InputError("the ROS 2 runtime needs cyclonedds (the ros extra): pip install cyclonedds") from None


def _scenario(spec: str, seed: int, scenario_params: dict):
    from ..world import load_scenario

    return load_scenario(spec, seed=seed, **scenario_params)


def _robots(scenario: str, seed: int, names: str | None, loopback: bool):
    """The scenario and its robots' ROS names, for a node or the world process; with
    ``loopback`` this process's DDS is confined to the loopback interface."""
    import os

    from ..ros.fleet import robot_ros_names
    from ..ros.messages import loopback_config

    if loopback:
        os.environ["CYCLONEDDS_URI"] = loopback_config()
    sc = _scenario(scenario, seed, {})
    try:
        return sc, robot_ros_names(sc, _names(names))
    except ValueError as e:
        raise InputError(f"--names: {e}") from None


def _domain(domain: int | None) -> int:
    """``--domain``, else ``ROS_DOMAIN_ID``, else 0; checked to lie in 0..232."""
    import os

    where = "--domain"
    if domain is None:
        text = os.environ.get("ROS_DOMAIN_ID", "").strip()
        if not text:
            return 0
        where = "ROS_DOMAIN_ID"
        try:
            domain = int(text)
        except ValueError:
            raise InputError(f"ROS_DOMAIN_ID: expected an integer 0..232, got {text!r}") from None
    if not 0 <= domain <= 232:
        raise InputError(f"{where}: expected 0..232, got {domain}")
    return domain


def _parse_pairs(pairs, what: str, form: str, **rules) -> dict:
    """``{ROBOT: value}`` of the ``--what ROBOT=VALUE`` items, each value checked by
    :func:`encircle.settings.number` with ``rules``."""
    from ..settings import number, parse_items

    items = parse_items(pairs, f"--{what}", form)
    return {robot: number(v, f"--{what} {robot}", **rules) for robot, v in items.items()}


@click.group(name="ros", epilog=examples("encircle ros run forest", "encircle ros world forest --loopback"))
def command() -> None:
    """Decentralised runtime: one process per robot, positions exchanged over ROS 2 (DDS)."""


@command.command(epilog=examples("encircle ros run forest", "encircle ros run fig5 --param obstacles=8 --json"))
@click.argument("scenario", default="forest", metavar="[SCENARIO|FILE]")
@click.option("--seed", default=0, show_default=True, type=int)
@click.option("--pursuers", default=None, help=PURSUERS_HELP)
@click.option("--evader", default=None, help=EVADER_HELP)
@click.option(
    "--param", "params", multiple=True, metavar="KEY=VALUE", help="scenario or strategy parameter, as in `encircle run`"
)
@click.option("--domain", default=None, type=int, help="DDS domain id 0..232 (default: ROS_DOMAIN_ID, else 0)")
@click.option(
    "--pose-timeout",
    default=None,
    type=float,
    help="[s] how long a planner waits for teammates' current poses "
    "(default: inf, exact lock-step; 0.1 with --delay or --drop)",
)
@click.option(
    "--delay", "delays", multiple=True, metavar="ROBOT=STEPS", help="publish ROBOT's own pose STEPS steps late"
)
@click.option(
    "--drop", "drops", multiple=True, metavar="ROBOT=P", help="drop each of ROBOT's pose messages with probability P"
)
@click.option("--max-time", type=float, default=None, help="override the scenario's max_time [s]")
@click.option(
    "--dynamics",
    type=click.Choice(list(DYNAMICS)),
    default=None,
    help="robot model the world process executes (default: the scenario's, else single)",
)
@click.option(
    "--uncertainty",
    "uncertainty",
    multiple=True,
    metavar="KEY=VALUE",
    help="sensing/actuation uncertainty, as in `encircle run` (the world process senses and actuates)",
)
@click.option(
    "--mpc", "mpc", multiple=True, metavar="KEY=VALUE", help="triple-integrator planner settings, as in `encircle run`"
)
@click.option(
    "--sensing",
    "sensing",
    multiple=True,
    metavar="KEY=VALUE",
    help="limited sensing, as in `encircle run` (each node plans from what its robot senses and hears)",
)
@click.option("--progress-every", default=50, show_default=True, type=int, help="print a status line every N steps")
@click.option("--save", type=click.Path(dir_okay=False), default=None, help="write the trajectory to FILE.npz")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object at the end")
@click.option("--timeout", default=600.0, show_default=True, type=float, help="[s] wall-clock limit of the whole run")
@click.option(
    "--network",
    is_flag=True,
    help="use the environment's DDS configuration (CYCLONEDDS_URI, else cyclonedds's default) instead of loopback",
)
@click.option("--keep-inside", is_flag=True, help="keep the pursuers inside the world box (changes the run)")
def run(
    scenario,
    seed,
    pursuers,
    evader,
    params,
    domain,
    pose_timeout,
    delays,
    drops,
    max_time,
    dynamics,
    uncertainty,
    mpc,
    sensing,
    progress_every,
    save,
    as_json,
    timeout,
    network,
    keep_inside,
):
    """Run SCENARIO with one process per robot and a world process, on loopback.

    Every robot model, several evaders (one process each), the scenario's uncertainty
    and limited sensing work as in `encircle run`; in lock-step (the default) the run
    reproduces `encircle run` with the same options.
    --json prints the metrics of `encircle run` (planner_ms_per_step null: the planning
    runs in the nodes) and cycle_ms_per_step, the world's wall time per lock-step step.
    """
    _need_cyclonedds()
    from ..ros.launch import run_runtime
    from .trial import check_outputs, resolve_trial, trial_settings

    if pose_timeout is not None and not pose_timeout >= 0:
        raise InputError(f"--pose-timeout: must be non-negative, got {pose_timeout}")
    if max_time is not None and not max_time > 0:
        raise InputError(f"--max-time: must be positive, got {max_time}")
    if progress_every < 1:
        raise InputError(f"--progress-every: must be at least 1, got {progress_every}")
    check_outputs(save)
    domain = _domain(domain)
    sc, p_name, e_name, p_kw, e_kw = resolve_trial(scenario, pursuers, evader, seed, params)
    sc = trial_settings(sc, dynamics, uncertainty, mpc, sensing)
    delay_steps = _parse_pairs(delays, "delay", "ROBOT=STEPS", integer=True, non_negative=True)
    drop = _parse_pairs(drops, "drop", "ROBOT=P", non_negative=True, at_most=1)
    if pose_timeout is None:
        pose_timeout = 0.1 if delay_steps or drop else math.inf
    from ..text import output_json, printable
    from .compare import _num  # "—" for a metric without a value (d_mo with no obstacle)

    echo = (lambda line: click.echo(line, err=True)) if as_json else click.echo
    n, m = sc.pursuers.size, sc.evader.size
    evaders = "1 evader process" if m == 1 else f"{m} evader processes"
    sensing = "" if sc.sensing is None else ", each node planning from what its robot senses"
    echo(
        f"{printable(sc.name)}: {n} pursuer processes ({p_name}), {evaders} ({e_name}), 1 world process "
        f"({sc.dynamics} dynamics{sensing}); DDS domain {domain} {'on the network' if network else 'on loopback'}"
    )
    try:
        result = run_runtime(
            sc,
            seed=seed,
            pursuers=p_name,
            evader=e_name,
            pursuer_params=p_kw,
            evader_params=e_kw,
            domain=domain,
            pose_timeout=pose_timeout,
            delay_steps=delay_steps,
            drop=drop,
            max_time=max_time,
            timeout=timeout,
            progress=echo,
            progress_every=progress_every,
            save=save,
            loopback=not network,
            keep_inside=keep_inside,
        )
    except KeyboardInterrupt:
        echo("stopped; all processes ended")
        raise SystemExit(130) from None
    except (RuntimeError, TimeoutError) as e:
        raise InputError(f"ros run: {e}") from None
    lat = result.latency
    if as_json:
        click.echo(
            output_json(
                result.metrics
                | {
                    "outcome": result.outcome,
                    "latency": lat,
                    "wall_time": result.wall_time,
                    "cycle_ms_per_step": result.cycle_ms_per_step,
                    "startup_time": result.startup_time,
                }
            )
        )
        return
    m = result.metrics
    echo(
        f"{result.outcome} after {result.steps} steps "
        f"({result.steps * sc.dt:.1f} s simulated, {result.wall_time:.1f} s wall)"
    )
    echo(
        f"collisions {m['collisions']}, d_mp {_num(m['min_pursuer_distance'], '.3f', ' m')}, "
        f"d_mo {_num(m['min_obstacle_distance'], '.3f', ' m')}"
    )
    echo(
        f"pose -> command latency: median {lat['median_ms']:.2f} ms, p95 {lat['p95_ms']:.2f} ms "
        f"over {lat['samples']} commands; lock-step cycle {result.cycle_ms_per_step:.2f} ms a step"
    )
    echo(f"start-up: {result.startup_time:.1f} s from the command to the first step")
    if save:
        echo(f"trajectory written to {save}")


def _names(value: str | None):
    return [s.strip() for s in value.split(",")] if value else None


@command.command(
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


@command.command(
    epilog=examples("encircle ros world forest", "encircle ros world forest --save run.npz --result run.json")
)
@click.argument("scenario", metavar="SCENARIO|FILE")
@click.option(
    "--seed", default=0, show_default=True, type=int, help="seeds the uncertainty models (and a built-in's layout)"
)
@click.option("--domain", default=None, type=int, help="DDS domain id 0..232 (default: ROS_DOMAIN_ID, else 0)")
@click.option("--names", default=None, help="comma-separated ROS names of the robots, pursuers then the evaders")
@click.option("--max-time", type=float, default=None, help="override the scenario's max_time [s]")
@click.option("--progress-every", default=50, show_default=True, type=int)
@click.option("--save", type=click.Path(dir_okay=False), default=None, help="write the trajectory to FILE.npz")
@click.option(
    "--result", type=click.Path(dir_okay=False), default=None, help="write outcome, metrics and latencies to FILE.json"
)
@click.option(
    "--startup-timeout", default=60.0, show_default=True, type=float, help="[s] wait this long for every node"
)
@click.option("--loopback", is_flag=True, help="use a loopback-only DDS configuration")
@click.option(
    "--markers",
    is_flag=True,
    help="publish box E, the pursuers' hull, the obstacles and the evaders on /encircle/markers",
)
def world(scenario, seed, domain, names, max_time, progress_every, save, result, startup_timeout, loopback, markers):
    """The simulated world: publish the sensed poses on /mocap/<robot>/pose and execute
    each robot's /<robot>/plan, obeyed only from the node that announced itself as that
    robot (others are logged and ignored)."""
    _need_cyclonedds()

    from ..ros.world import WorldProcess
    from ..text import output_json
    from .trial import check_outputs

    check_outputs(save, result=result)
    domain = _domain(domain)
    sc, ros_names = _robots(scenario, seed, names, loopback)
    proc = WorldProcess(sc, ros_names, domain, max_time, seed, markers=markers)
    try:
        proc.wait_for_robots(startup_timeout, progress=click.echo)
    except TimeoutError as e:
        raise InputError(f"ros world: {e}") from None
    click.echo(f"all {len(ros_names)} robots up; running")
    started_at = time.time()
    try:
        out = proc.run(progress=click.echo, progress_every=progress_every)
    except TimeoutError as e:
        raise InputError(f"ros world: {e}") from None
    if save:
        out.trajectory.save(save)
    if result:  # strict JSON (no NaN, Infinity): the launcher reads it back with input_json
        from ..outputs import write_text

        write_text(result, output_json(out.report(started_at)))
    click.echo(f"{out.outcome} at step {out.trajectory.steps}")
