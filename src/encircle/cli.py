"""The ``encircle`` command line.

Bad input of any kind prints one line, ``error: ...`` naming the offending item, and
exits with status 2 (no traceback).
"""

from __future__ import annotations

import json
import sys
from typing import Any

import click

from .errors import InputError, suggest

__all__ = ["cli", "main", "resolve_trial", "split_params"]


class _Group(click.Group):
    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except InputError as e:
            click.echo(f"error: {e}", err=True)
            sys.exit(2)


@click.group(cls=_Group, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="encircle")
def cli() -> None:
    """encircle: pursuers encircle and capture an evader among obstacles, collision-free.

    Start with `encircle run` (the forest scenario), then `encircle scenarios` and
    `encircle strategies` to see what else there is.
    """


def _parse_value(text: str) -> Any:
    import yaml

    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def split_params(pairs: tuple[str, ...], scenario_params: dict, pursuer_params: type, evader_params: type):
    """Route ``KEY=VALUE`` pairs to the scenario, the pursuers' or the evader's strategy.

    A key may be prefixed ``scenario.``, ``pursuers.`` or ``evader.``; an unprefixed key
    goes to the only one of the three that has it (ambiguity and unknown keys are errors).
    Returns three dicts.
    """
    import dataclasses

    owners = {
        "scenario": set(scenario_params),
        "pursuers": {f.name for f in dataclasses.fields(pursuer_params)},
        "evader": {f.name for f in dataclasses.fields(evader_params)},
    }
    out: dict[str, dict[str, Any]] = {k: {} for k in owners}
    for pair in pairs:
        if "=" not in pair:
            raise InputError(f"--param {pair!r}: expected KEY=VALUE")
        key, text = pair.split("=", 1)
        key = key.strip()
        if "." in key and key.split(".", 1)[0] in owners:
            owner, name = key.split(".", 1)
            if name not in owners[owner]:
                raise InputError(f"--param {key}: {owner} have no parameter {name!r}{suggest(name, owners[owner])}")
        else:
            having = [o for o, names in owners.items() if key in names]
            if not having:
                every = set().union(*owners.values())
                raise InputError(f"--param {key}: unknown parameter{suggest(key, every)}")
            if len(having) > 1:
                raise InputError(f"--param {key}: ambiguous, prefix it with {' or '.join(h + '.' for h in having)}")
            owner, name = having[0], key
        out[owner][name] = _parse_value(text)
    return out["scenario"], out["pursuers"], out["evader"]


def resolve_trial(scenario: str, pursuers: str | None, evader: str | None, seed: int, params: tuple[str, ...]):
    """The scenario, strategy names and strategy parameters a command line asks for.

    Strategy names default to the scenario file's own, else oa-ecbvc and
    voronoi-centroid; ``params`` are ``KEY=VALUE`` pairs routed by :func:`split_params`.
    Returns ``(scenario, pursuer_name, evader_name, pursuer_params, evader_params)``.
    """
    from .strategies.base import STRATEGIES, strategy_names
    from .world import BUILTIN_SCENARIOS, load_scenario

    builtin = BUILTIN_SCENARIOS.get(scenario)
    sc_params = {k: v[0] for k, v in builtin.params.items()} if builtin else {}
    # Strategy names may also come from a scenario file; resolve after loading it.
    sc_file = None if builtin else load_scenario(scenario)
    p_name = pursuers or (sc_file and sc_file.pursuers.strategy) or "oa-ecbvc"
    e_name = evader or (sc_file and sc_file.evader.strategy) or "voronoi-centroid"
    for name, side in ((p_name, "pursuer"), (e_name, "evader")):
        if name not in strategy_names(side):
            raise InputError(f"unknown {side} strategy {name!r}{suggest(name, strategy_names(side))}")
    s_kw, p_kw, e_kw = split_params(params, sc_params, STRATEGIES[p_name].params_type, STRATEGIES[e_name].params_type)
    sc = sc_file if sc_file is not None else load_scenario(scenario, seed=seed, **s_kw)
    return sc, p_name, e_name, p_kw, e_kw


def _metrics_table(metrics, title: str):
    from rich.table import Table

    table = Table(title=title, show_header=True, header_style="bold")
    table.add_column("metric")
    table.add_column("value", justify="right")
    units = {
        "capture_time": "s",
        "encirclement_time": "s",
        "min_obstacle_distance": "m",
        "min_pursuer_distance": "m",
        "evader_min_obstacle_distance": "m",
        "final_capture_distance": "m",
        "mean_path_length": "m",
        "evader_path_length": "m",
        "planner_ms_per_step": "ms",
    }
    for k, v in metrics.to_dict().items():
        if isinstance(v, float):
            text = f"{v:.4g}"
        elif v is None:
            text = "—"
        else:
            text = str(v)
        table.add_row(k + (f" [{units[k]}]" if k in units else ""), text)
    return table


@cli.command()
@click.argument("scenario", default="forest", metavar="[SCENARIO|FILE]")
@click.option("--pursuers", "pursuers", default=None, help="pursuer strategy (default: the scenario's, else oa-ecbvc)")
@click.option("--evader", default=None, help="evader strategy (default: the scenario's, else voronoi-centroid)")
@click.option("--seed", default=0, show_default=True, type=int, help="seeds random layouts and strategies")
@click.option(
    "--param",
    "params",
    multiple=True,
    metavar="KEY=VALUE",
    help="a scenario or strategy parameter, e.g. obstacles=32 or shrink_gain=1.5; "
    "prefix scenario./pursuers./evader. to disambiguate",
)
@click.option("--max-time", type=float, default=None, help="override the scenario's max_time [s]")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object instead of a table")
@click.option("--save", type=click.Path(dir_okay=False), default=None, help="write the trajectory to FILE.npz")
@click.option("--plot", type=click.Path(dir_okay=False), default=None, help="draw the paper-style figure to FILE.png")
@click.option("--animate", "animation", type=click.Path(dir_okay=False), default=None, help="render the run to FILE.mp4 or FILE.gif")
@click.option("--html", "html", type=click.Path(dir_okay=False), default=None, help="write the interactive replay to FILE.html")
@click.option("--dynamics", type=click.Choice(["single", "triple", "unicycle"]), default=None, help="robot model (default: the scenario's, else single)")
@click.option(
    "--uncertainty",
    "uncertainty",
    multiple=True,
    metavar="KEY=VALUE",
    help="sensing/actuation uncertainty, e.g. position_noise=0.05 noise_bound=0.1 error_bound=0.1 "
    "delay=2 drop_probability=0.1 actuation_noise=0.01",
)
@click.option(
    "--mpc",
    "mpc",
    multiple=True,
    metavar="KEY=VALUE",
    help="triple-integrator planner settings, e.g. horizon_steps=20 solver=osqp (see docs/dynamics.md)",
)
def run(scenario, pursuers, evader, seed, params, max_time, as_json, save, plot, animation=None, html=None, dynamics=None,
        uncertainty=(), mpc=()):
    """Simulate one trial and print its metrics.

    SCENARIO is a built-in name (see `encircle scenarios`) or a YAML/JSON/TOML file.
    """
    from .sim import simulate

    if max_time is not None and not max_time > 0:
        raise InputError(f"--max-time: must be positive, got {max_time}")
    if animation:
        from .viz.animate import check_animation_path

        check_animation_path(animation)
    sc, p_name, e_name, p_kw, e_kw = resolve_trial(scenario, pursuers, evader, seed, params)
    if max_time is not None:
        import dataclasses

        sc = dataclasses.replace(sc, max_time=max_time)
    sc = trial_settings(sc, dynamics, uncertainty, mpc)
    result = simulate(sc, p_name, e_name, seed=seed, pursuer_params=p_kw, evader_params=e_kw)
    m = result.metrics
    if save:
        result.trajectory.save(save)
    if plot:
        from .viz.static import plot_trajectory, save_figure

        save_figure(plot_trajectory(result.trajectory, m), plot)
    if animation:
        from .viz.animate import animate

        animate(result.trajectory, animation, metrics=m, progress=not as_json)
    if html:
        from .viz.replay import write_replay

        write_replay(result.trajectory, html, m)
    if as_json:
        out = m.to_dict() | {"scenario": sc.name, "pursuers": p_name, "evader": e_name, "seed": seed}
        out["dynamics"] = result.trajectory.scenario.dynamics
        click.echo(json.dumps(out))
        return
    from rich.console import Console

    console = Console()
    console.print(_metrics_table(m, f"{sc.name}: {p_name} vs {e_name}, seed {seed}"))
    for path, what in ((save, "trajectory"), (plot, "figure"), (animation, "animation"), (html, "replay")):
        if path:
            console.print(f"{what} written to {path}")


def trial_settings(sc: Any, dynamics: str | None, uncertainty: tuple[str, ...], mpc: tuple[str, ...]) -> Any:
    """The scenario with ``--dynamics``, ``--uncertainty KEY=VALUE…`` and ``--mpc KEY=VALUE…``
    applied (the last two merged over the scenario's own settings)."""
    import dataclasses

    from .control.mpc import mpc_from_dict
    from .world.uncertainty import uncertainty_from_dict

    changes: dict[str, Any] = {}
    if dynamics is not None:
        changes["dynamics"] = dynamics
    unc = _mapping_option("--uncertainty", uncertainty, sc.uncertainty, uncertainty_from_dict)
    if unc is not None:
        changes["uncertainty"] = unc
    if mpc:
        if (dynamics or sc.dynamics) != "triple":
            raise InputError(f"--mpc: sets the triple integrator's planner, but the dynamics are {dynamics or sc.dynamics!r} "
                             "(add --dynamics triple)")
        changes["mpc"] = _mapping_option("--mpc", mpc, sc.mpc, mpc_from_dict)
    return dataclasses.replace(sc, **changes) if changes else sc


def _mapping_option(flag: str, items: tuple[str, ...], current: Any, parse: Any) -> Any:
    """``flag KEY=VALUE`` items merged over the scenario's own settings ``current`` (an
    object with ``to_dict`` or None) and parsed by ``parse`` (whose errors name the key);
    None without items."""
    if not items:
        return None
    import yaml

    values = dict(current.to_dict()) if current is not None else {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise InputError(f"{flag}: expected KEY=VALUE, got {item!r}")
        try:
            values[key.strip()] = yaml.safe_load(text)
        except yaml.YAMLError:
            raise InputError(f"{flag} {key}: cannot read {text!r}") from None
    return parse(values)


@cli.command()
def scenarios():
    """List the built-in scenarios, one line each."""
    from .world import BUILTIN_SCENARIOS

    for name, spec in sorted(BUILTIN_SCENARIOS.items()):
        params = ", ".join(f"{k}={v[0]}" for k, v in spec.params.items())
        click.echo(f"{name:10s} {spec.summary}" + (f"  [params: {params}]" if params else ""))


@cli.command()
def strategies():
    """List the registered pursuer and evader strategies, one line each."""
    import dataclasses

    from .strategies.base import STRATEGIES, strategy_names

    for side in ("pursuer", "evader"):
        for name in strategy_names(side):
            info = STRATEGIES[name]
            params = ", ".join(f"{f.name}={f.default}" for f in dataclasses.fields(info.params_type))
            click.echo(f"{side:8s} {name:17s} {info.summary}" + (f"  [params: {params}]" if params else ""))


# Sub-commands that live in their own modules under encircle/commands/ (each module
# defines a click command named ``command``); one line each. Heavy imports stay inside
# the command functions so `encircle --help` stays fast.
COMMAND_MODULES: list[str] = [
    "encircle.commands.compare",
    "encircle.commands.animate",
    "encircle.commands.replay",
    "encircle.commands.sweep",
    "encircle.commands.export",
    "encircle.commands.report",
    "encircle.commands.ros",
]


def _add_commands() -> None:
    import importlib

    for name in COMMAND_MODULES:
        cli.add_command(importlib.import_module(name).command)


_add_commands()


def main() -> None:
    cli()


if __name__ == "__main__":  # pragma: no cover
    main()
