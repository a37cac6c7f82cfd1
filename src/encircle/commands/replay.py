"""``encircle replay TRAJECTORY.npz --html OUT.html``: the interactive replay of a saved run."""

from __future__ import annotations

import click

__all__ = ["command"]


@click.command("replay")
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
    from ..viz.replay import write_replay

    path = write_replay(load_with_extras(trajectory), html)
    click.echo(f"replay written to {path}")
