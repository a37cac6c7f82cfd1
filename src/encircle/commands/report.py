"""``encircle report results.sqlite --out DIR``."""

from __future__ import annotations

import click

from .shell import examples

__all__ = ["command"]


@click.command(
    "report",
    epilog=examples(
        "encircle report results.sqlite --out report",
        "encircle report strongest.sqlite --out report --reference blockade --format pdf",
    ),
)
@click.argument("db", type=click.Path(dir_okay=False))
@click.option(
    "--out", "out_dir", required=True, type=click.Path(file_okay=False), help="directory for the figures and report.md"
)
@click.option(
    "--format",
    "fmt",
    type=click.Choice(["png", "pdf", "svg"]),
    default="png",
    show_default=True,
    help="file format of the figures",
)
@click.option(
    "--reference",
    default="oa-ecbvc",
    show_default=True,
    metavar="STRATEGY",
    help="pursuer strategy every other is paired with (Fig. 6 and the matrix's t_c ratios)",
)
def command(db, out_dir, fmt, reference):
    """Draw the paper's figures from a results database (Fig. 4b, Fig. 5, Fig. 6-style
    paired capture times, and the pursuer × evader matrix where several evaders ran) as
    PNG, PDF or SVG, with report.md holding the tables behind them."""
    from ..experiments.report import write_report

    for path in write_report(db, out_dir, fmt, reference):
        click.echo(f"written {path}")
