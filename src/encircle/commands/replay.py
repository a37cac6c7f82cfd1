"""``encircle replay TRAJECTORY.npz --html OUT.html``: the interactive replay of a saved run."""

from __future__ import annotations

import click

from .shell import examples

__all__ = ["command"]


@click.command(
    "replay", epilog=examples("encircle run forest --save run.npz && encircle replay run.npz --html run.html")
)
@click.argument("trajectory", type=click.Path(dir_okay=False))
@click.option(
    "--html", "html", required=True, type=click.Path(dir_okay=False), help="write the replay page to FILE.html"
)
def command(trajectory, html):
    """Write one self-contained HTML page replaying a saved trajectory (`encircle run --save`).

    The page needs no network: play / pause, speed, a timeline, arrow keys, toggles
    for cells, hull, box and trails, hover a robot for its speed and distances.
    """
    from ..viz.frames import load_with_extras
    from ..viz.replay import check_replay_path, write_replay

    check_replay_path(html)  # before reading: a bad output path costs nothing
    path = write_replay(load_with_extras(trajectory), html)
    click.echo(f"replay written to {path}")
