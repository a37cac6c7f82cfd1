"""``encircle export results.sqlite --parquet DIR``."""

from __future__ import annotations

import click

from .shell import examples

__all__ = ["command"]


@click.command("export", epilog=examples("encircle export results.sqlite --parquet parquet"))
@click.argument("db", type=click.Path(dir_okay=False))
@click.option("--parquet", "out_dir", required=True, type=click.Path(file_okay=False), help="directory to write into")
def command(db, out_dir):
    """Write a results database as Parquet (trials.parquet, experiments.parquet) into DIR,
    for pandas, DuckDB or polars."""
    from ..experiments.export import export_parquet

    for path in export_parquet(db, out_dir):
        click.echo(f"written {path}")
