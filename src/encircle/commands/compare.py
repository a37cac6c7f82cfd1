"""``encircle compare``: pursuer strategies on the same seeds, a paired table."""

from __future__ import annotations

import math

import click

from ..errors import InputError
from ..names import DEFAULT_PURSUERS
from ..text import output_json
from .shell import complete_evader, complete_pursuer_list, complete_scenario, examples
from .trial import EVADER_HELP, TRUST_HELP, param_owners, scenario_source, strategy_name, trusted

__all__ = ["command", "route_params", "summary_table"]


def route_params(pairs, scenario_names, strategies, evader: str):
    """Route ``--param KEY=VALUE`` items to the scenario, the pursuer strategies or the evader.

    ``STRATEGY.KEY`` targets one strategy; ``pursuers.KEY`` (or an unprefixed pursuer
    key) every listed strategy that has ``KEY``; ``scenario.`` and ``evader.`` as in
    ``encircle run`` (:func:`encircle.settings.route_params`). Returns (scenario,
    {strategy: params}, evader) dicts.
    """
    from .. import settings

    routed = settings.route_params(pairs, param_owners(scenario_names, strategies, evader))
    return routed["scenario"]["scenario"], routed["pursuers"], routed["evader"][evader]


def _num(x, fmt: str = ".2f", unit: str = "") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "—"
    return f"{x:{fmt}}{unit}"


def _title(c) -> str:
    return (
        f"{c.scenario}: {len(c.seeds)} seeds, evader {c.evader}, dynamics {c.dynamics or 'scenario default'}"
        + (", UNSAFE (raw laws)" if c.unsafe else "")
    )


def summary_table(comparison):
    """A rich Table: one row per metric, one column per strategy."""
    from rich.table import Table

    from ..text import markup as escape

    c = comparison
    table = Table(title=escape(_title(c)), header_style="bold")
    table.add_column("metric")
    for s in c.summary:
        table.add_column(escape(s["strategy"]), justify="right")
    ref = c.summary[0]["strategy"]

    def row(label, fn):
        table.add_row(escape(label), *(escape(fn(s)) for s in c.summary))

    row("captured", lambda s: f"{s['captured']}/{s['trials']}")
    row(
        "capture rate [Wilson 95%]",
        lambda s: f"{100 * s['capture_rate']:.0f}% [{100 * s['capture_ci'][0]:.0f}–{100 * s['capture_ci'][1]:.0f}]",
    )
    row("t_c mean [s]", lambda s: _num(s["tc_mean"]))
    row("t_c median [s]", lambda s: _num(s["tc_median"]))
    row("t_c median, all trials [s] (Kaplan–Meier)", lambda s: _num(s["tc_km_median"]))

    def ratio(s):
        r = s["tc_ratio"]
        if r["ratio"] is None:
            return "—"
        return f"{r['ratio']:.3f} [{r['lo']:.3f}–{r['hi']:.3f}] n={r['n']}"

    row(f"t_c ratio vs {ref} [bootstrap 95%]", ratio)
    row("encircled", lambda s: f"{s['encircled']}/{s['trials']} ({100 * s['encirclement_rate']:.0f}%)")
    row("t_e mean [s]", lambda s: _num(s["te_mean"]))
    row("escapes", lambda s: str(s["escapes"]))
    row("timeouts", lambda s: str(s["timeouts"]))
    row("collisions (trials)", lambda s: f"{s['collisions']} ({s['trials_with_collisions']})")
    row("d_mo min / mean [m]", lambda s: f"{_num(s['d_mo_min'], '.3f')} / {_num(s['d_mo_mean'], '.3f')}")
    row("d_mp min / mean [m]", lambda s: f"{_num(s['d_mp_min'], '.3f')} / {_num(s['d_mp_mean'], '.3f')}")
    row("planner [ms/step]", lambda s: _num(s["planner_ms"], ".3f"))
    return table


@click.command(
    "compare",
    epilog=examples(
        "encircle compare fig5 --param obstacles=16 --strategies oa-ecbvc,oavc,greedy --seeds 0:100",
        "encircle compare open --strategies oa-ecbvc,sh --seeds 0:40 --format md > table.md",
    ),
)
@click.argument("scenario", metavar="SCENARIO|FILE", shell_complete=complete_scenario)
@click.option(
    "--strategies",
    default=f"{DEFAULT_PURSUERS},oavc,sh",
    show_default=True,
    help="comma-separated pursuer strategies; the first is the reference of the t_c ratio",
    shell_complete=complete_pursuer_list,
)
@click.option("--seeds", default="0:100", show_default=True, help="START:STOP[:STEP] or a comma list")
@click.option("--evader", default=None, help=EVADER_HELP, shell_complete=complete_evader)
@click.option("--dynamics", default=None, help="robot model of both sides (default: the scenario's)")
@click.option(
    "--param",
    "params",
    multiple=True,
    metavar="KEY=VALUE",
    help="scenario or strategy parameter; prefix scenario., evader., pursuers. or a strategy name "
    f"({DEFAULT_PURSUERS}.shrink_gain=1.5)",
)
@click.option("--trust-model", is_flag=True, help=TRUST_HELP)
@click.option("--max-time", type=float, default=None, help="override the scenario's max_time [s]")
@click.option("--jobs", type=int, default=None, help="worker processes, at most 1024 [default: every core]")
@click.option("--unsafe", is_flag=True, help="run sh, am, greedy raw (no projection into S_i); collisions are counted")
@click.option(
    "--engine",
    type=click.Choice(["auto", "batch", "simulate"]),
    default="auto",
    show_default=True,
    help="auto: trials the batched engine covers run there, the rest through simulate; "
    "batch: every trial must be covered; simulate: none batched",
)
@click.option("--json", "as_json", is_flag=True, help="print the summary and every trial as one JSON object")
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["table", "md", "csv", "latex"]),
    default="table",
    show_default=True,
    help="the summary as the terminal table, or one row per strategy as Markdown, CSV or LaTeX "
    "(Markdown and LaTeX rounded per column, CSV exact)",
)
def command(scenario, strategies, seeds, evader, dynamics, params, trust_model, max_time, jobs, unsafe, engine, as_json,
            fmt):
    """Run pursuer strategies on exactly the same seeds and print a paired table.

    Every strategy meets the same scenario, evader, dynamics and metrics; the t_c ratio
    is Σ t_c / Σ t_c of the first strategy over the seeds both captured (> 1: slower).
    """
    import sys

    from .. import settings
    from ..experiments.compare import compare, parse_seeds
    from ..experiments.spec import MAX_JOBS
    from ..world.scenario import check_dynamics

    names = [strategy_name("pursuer", s.strip(), "--strategies") for s in strategies.split(",") if s.strip()]
    seed_list = parse_seeds(seeds, "--seeds")
    if dynamics is not None:
        check_dynamics(dynamics, "--dynamics")
    if jobs is not None:
        jobs = settings.number(jobs, "--jobs", integer=True, positive=True, at_most=MAX_JOBS)
    if max_time is not None:
        max_time = settings.number(max_time, "--max-time", positive=True)
    builtin, sc_file = scenario_source(scenario)
    e_name = strategy_name("evader", evader, "--evader", sc_file, scenario)
    s_kw, p_kw, e_kw = route_params(params, builtin.params if builtin else {}, names, e_name)
    e_kw = trusted(e_name, e_kw, trust_model)
    progress = None
    if as_json and fmt != "table":
        raise InputError(f"--format {fmt}: choose either it or --json")
    if not as_json and sys.stderr.isatty():
        from rich.progress import Progress

        bar = Progress(transient=True)
        task = bar.add_task("trials", total=len(seed_list) * len(names))
        bar.start()

        def progress(done, total):
            bar.update(task, completed=done)

    try:
        result = compare(
            scenario,
            names,
            seed_list,
            evader=e_name,
            scenario_params=s_kw,
            pursuer_params=p_kw,
            evader_params=e_kw,
            dynamics=dynamics,
            max_time=max_time,
            unsafe=unsafe,
            jobs=jobs,
            progress=progress,
            engine=engine,
        )
    finally:
        if progress is not None:
            bar.stop()
    if as_json:
        click.echo(output_json(result.to_dict()))
        return
    if fmt != "table":
        from ..experiments.tables import format_summary

        click.echo(format_summary(result.summary, fmt, caption=_title(result)), nl=False)
        return
    from rich.console import Console

    Console().print(summary_table(result))
