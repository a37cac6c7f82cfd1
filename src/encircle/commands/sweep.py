"""``encircle sweep EXPERIMENT.yaml --db results.sqlite --jobs N [--scheduler tls://HOST:PORT]``."""

from __future__ import annotations

import click

from .shell import examples
from .trial import TRUST_HELP

__all__ = ["command"]


def _progress_bar(console):
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, ProgressColumn, TextColumn, TimeRemainingColumn
    from rich.text import Text

    class Rate(ProgressColumn):
        def render(self, task):
            speed = task.finished_speed or task.speed
            return Text(f"{speed:.1f} trials/s" if speed else "– trials/s", style="progress.data.speed")

    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        Rate(),
        TextColumn("ETA"),
        TimeRemainingColumn(),
        TextColumn("[red]{task.fields[failed]} failed"),
        console=console,
        speed_estimate_period=60.0,
    )


@click.command(
    "sweep",
    epilog=examples(
        "encircle sweep paper/fig5 --db results.sqlite --jobs 2",
        "encircle sweep paper/fig6 --db results.sqlite --scheduler tls://HOST:8786 "
        "--tls-ca-file ca.pem --tls-cert client.pem --tls-key client-key.pem",
    ),
)
@click.argument("experiment", type=click.Path(dir_okay=False))
@click.option("--db", required=True, type=click.Path(dir_okay=False), help="SQLite results database (created if new)")
@click.option("--jobs", "-j", default=1, show_default=True, type=int, help="local worker processes (at most 1024)")
@click.option(
    "--scheduler",
    default=None,
    metavar="tls://HOST:PORT",
    help="run on this Dask distributed scheduler (tcp:// only on this machine, unless --insecure)",
)
@click.option("--tls-ca-file", type=click.Path(exists=True, dir_okay=False), help="TLS: CA certificate(s), PEM")
@click.option("--tls-cert", type=click.Path(exists=True, dir_okay=False), help="TLS: this client's certificate, PEM")
@click.option("--tls-key", type=click.Path(exists=True, dir_okay=False), help="TLS: this client's private key, PEM")
@click.option(
    "--insecure", is_flag=True, help="allow tcp:// to another machine (unauthenticated: only on a network you trust)"
)
@click.option(
    "--connect-timeout", default=10.0, show_default=True, type=float,
    help="seconds to wait for the scheduler (at most 3600)"
)
@click.option("--retry-failed", is_flag=True, help="also rerun trials stored as failed")
@click.option("--trust-model", is_flag=True, help=TRUST_HELP)
@click.option(
    "--engine",
    type=click.Choice(["auto", "batch", "simulate"]),
    default="auto",
    show_default=True,
    help="auto: trials the batched engine covers run there (--jobs threads), the rest through simulate; "
    "batch: every trial must be covered; simulate: none batched",
)
@click.option("--quiet", "-q", is_flag=True, help="no progress bar, only the closing line")
def command(experiment, db, jobs, scheduler, tls_ca_file, tls_cert, tls_key, insecure, connect_timeout, retry_failed,
            trust_model, engine, quiet):
    """Run every trial of EXPERIMENT (a YAML file, or a shipped recipe's name such as
    paper/fig5: see `encircle recipes`) not yet in the database.

    Before anything runs or the database is created, every trial is set up once (the
    checks of a single `encircle run`: parameters, files, capabilities); the first bad
    one is named and nothing is written.

    Each finished trial is committed on its own, so after a crash the same command
    finishes the rest without redoing, losing or duplicating a trial. A trial that
    raises is stored as failed with its error, and the sweep goes on. Several sweeps
    may share one database: each trial is claimed before it runs, so none runs twice
    (a killed sweep's claims are taken over). Trials the batched engine covers (single
    integrator, perfect sensing; oa-ecbvc, greedy, oavc against voronoi-centroid,
    flee-nearest, random-walk, static) run there, with the same rows.
    """
    from rich.console import Console

    from ..errors import InputError
    from ..experiments.spec import load_experiment, trust_models
    from ..experiments.sweep import TLSFiles, check_connect_timeout, check_scheduler, run_sweep
    from ..text import markup, printable

    tls = None
    if tls_ca_file or tls_cert or tls_key:
        if not (scheduler and tls_ca_file and tls_cert):
            raise InputError("--tls-ca-file and --tls-cert (with --tls-key) go together, with --scheduler tls://...")
        tls = TLSFiles(tls_ca_file, tls_cert, tls_key)
    connect_timeout = check_connect_timeout(connect_timeout, "--connect-timeout")
    if scheduler is not None:  # '' too: refused by name, not run here
        check_scheduler(scheduler, insecure, tls)  # before the experiment is read or the database made
    exp = load_experiment(experiment)
    if trust_model:
        exp = trust_models(exp)
    name = markup(exp.name)
    console = Console(stderr=True)
    bar = None if quiet else _progress_bar(console)
    task = None
    failed = 0

    def on_start(total, todo):
        nonlocal task
        where = scheduler or (f"{jobs} local processes" if jobs > 1 else "this process")
        console.print(
            f"{name}: {total} trials, {total - todo} already in {markup(db)}, {todo} to run on {markup(where)}"
        )
        if bar is not None:
            bar.start()
            task = bar.add_task(name, total=total, completed=total - todo, failed=0)

    errors: dict[str, int] = {}

    def on_result(spec, outcome):
        nonlocal failed
        if outcome["status"] != "ok":
            failed += 1
            errors[outcome["error"]] = errors.get(outcome["error"], 0) + 1
        if bar is not None:
            bar.update(task, advance=1, failed=failed)

    try:
        summary = run_sweep(
            exp, db, jobs, scheduler, retry_failed, on_start, on_result, connect_timeout, insecure=insecure, tls=tls,
            engine=engine,
        )
    finally:
        if bar is not None:
            bar.stop()
    elsewhere = f", left {summary.elsewhere} to another sweep on the database" if summary.elsewhere else ""
    console.print(
        f"{name}: ran {summary.ran} trials in {summary.wall_time_s:.1f} s "
        f"({summary.failed} failed), skipped {summary.skipped} already stored{elsewhere}"
    )
    for error, count in sorted(errors.items(), key=lambda kv: -kv[1])[:3]:
        console.print(f"  {count} failed with: {printable(error)}", markup=False, highlight=False)
