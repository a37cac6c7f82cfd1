"""``encircle ros``: the decentralised ROS 2 runtime over DDS (extra ``encircle[ros]``).

``run`` starts everything on loopback; ``node`` is one robot's planner (run it alone
against a real robot's topics, :mod:`.ros_node`); ``world`` is the simulated world
process. What they check alike is in :mod:`.ros_options`.
"""

from __future__ import annotations

import math
import time

import click

from ..errors import InputError
from ..names import DYNAMICS
from .ros_node import node
from .ros_options import _domain, _need_cyclonedds, _parse_pairs, _robots
from .shell import examples
from .trial import EVADER_HELP, PURSUERS_HELP

__all__ = ["command"]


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


command.add_command(node)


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
