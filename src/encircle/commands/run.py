"""``encircle run [SCENARIO|FILE]``: simulate one trial, print its metrics, write its files."""

from __future__ import annotations

import click

from ..names import DYNAMICS
from ..text import output_json
from .shell import complete_evader, complete_pursuer, complete_scenario, examples
from .trial import EVADER_HELP, PURSUERS_HELP, TRUST_HELP

__all__ = ["command", "metrics_table"]

#: Units of the metrics in the table.
UNITS = {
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


def metrics_table(metrics, title: str):
    """A rich Table of ``metrics`` (a :class:`~encircle.metrics.Metrics`), one row each;
    ``title`` is rich markup (pass user text through :func:`encircle.text.markup`)."""
    from rich.table import Table

    table = Table(title=title, show_header=True, header_style="bold")
    table.add_column("metric")
    table.add_column("value", justify="right")
    for k, v in metrics.to_dict().items():
        if isinstance(v, float):
            text = f"{v:.4g}"
        elif v is None:
            text = "—"
        else:
            text = str(v)
        table.add_row(k + (f" [{UNITS[k]}]" if k in UNITS else ""), text)
    return table


@click.command(
    "run",
    epilog=examples(
        "encircle run forest --plot forest.png",
        "encircle run fig5 --seed 3 --param obstacles=32 --evader flee-nearest --json",
    ),
)
@click.argument("scenario", default="forest", metavar="[SCENARIO|FILE]", shell_complete=complete_scenario)
@click.option("--pursuers", "pursuers", default=None, help=PURSUERS_HELP, shell_complete=complete_pursuer)
@click.option("--evader", default=None, help=EVADER_HELP, shell_complete=complete_evader)
@click.option("--seed", default=0, show_default=True, type=int, help="seeds random layouts and strategies")
@click.option(
    "--param",
    "params",
    multiple=True,
    metavar="KEY=VALUE",
    help="a scenario or strategy parameter, e.g. obstacles=32 or shrink_gain=1.5; "
    "prefix scenario./pursuers./evader. to disambiguate",
)
@click.option("--trust-model", is_flag=True, help=TRUST_HELP)
@click.option("--max-time", type=float, default=None, help="override the scenario's max_time [s]")
@click.option("--json", "as_json", is_flag=True, help="print one JSON object instead of a table")
@click.option("--save", type=click.Path(dir_okay=False), default=None, help="write the trajectory to FILE.npz")
@click.option(
    "--plot",
    type=click.Path(dir_okay=False),
    default=None,
    help="draw the paper-style figure to FILE.png (.svg, .pdf or .eps: vector)",
)
@click.option(
    "--animate",
    "animation",
    type=click.Path(dir_okay=False),
    default=None,
    help="render the run to FILE.mp4 or FILE.gif",
)
@click.option(
    "--html", "html", type=click.Path(dir_okay=False), default=None, help="write the interactive replay to FILE.html"
)
@click.option(
    "--dynamics", type=click.Choice(DYNAMICS), default=None, help="robot model (default: the scenario's, else single)"
)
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
@click.option(
    "--sensing",
    "sensing",
    multiple=True,
    metavar="KEY=VALUE",
    help="limited sensing, e.g. range=4 communication=neighbours (none, neighbours, multi-hop; "
    "see docs/sensing.md)",
)
def command(scenario, pursuers, evader, seed, params, trust_model, max_time, as_json, save, plot, animation, html,
            dynamics, uncertainty, mpc, sensing):
    """Simulate one trial and print its metrics.

    SCENARIO is a built-in name (see `encircle scenarios`), a YAML/JSON/TOML file, or a
    scenario the package ships (`scenarios/arena`, see `encircle recipes`).
    """
    import dataclasses

    from ..settings import number
    from ..sim import simulate
    from .trial import check_outputs, resolve_trial, trial_settings, trusted

    check_outputs(save, plot, animation, html)  # before any work: the run may be long
    if max_time is not None:
        max_time = number(max_time, "--max-time", positive=True)
    sc, p_name, e_name, p_kw, e_kw = resolve_trial(scenario, pursuers, evader, seed, params)
    e_kw = trusted(e_name, e_kw, trust_model)
    if max_time is not None:
        sc = dataclasses.replace(sc, max_time=max_time)
    sc = trial_settings(sc, dynamics, uncertainty, mpc, sensing)
    result = simulate(sc, p_name, e_name, seed=seed, pursuer_params=p_kw, evader_params=e_kw)
    m = result.metrics
    if save:
        result.trajectory.save(save)
    if plot:
        from ..viz.static import plot_trajectory, save_figure

        save_figure(plot_trajectory(result.trajectory, m), plot)
    if animation:
        from ..viz.animate import animate

        animate(result.trajectory, animation, metrics=m, progress=not as_json)
    if html:
        from ..viz.replay import write_replay

        write_replay(result.trajectory, html, m)
    if as_json:
        out = m.to_dict() | {"scenario": sc.name, "pursuers": p_name, "evader": e_name, "seed": seed}
        out["dynamics"] = result.trajectory.scenario.dynamics
        click.echo(output_json(out))
        return
    from rich.console import Console

    from ..text import markup

    console = Console()
    console.print(metrics_table(m, markup(f"{sc.name}: {p_name} vs {e_name}, seed {seed}")))
    for path, what in ((save, "trajectory"), (plot, "figure"), (animation, "animation"), (html, "replay")):
        if path:
            console.print(f"{what} written to {markup(path)}")
