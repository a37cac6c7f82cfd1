"""``encircle animate TRAJECTORY.npz OUT.mp4|OUT.gif``: render a saved run."""

from __future__ import annotations

import click

from .shell import examples

__all__ = ["command"]


@click.command(
    "animate",
    epilog=examples(
        "encircle run forest --save run.npz && encircle animate run.npz run.mp4",
        "encircle animate run.npz run.gif --every 2 --dpi 72",
    ),
)
@click.argument("trajectory", type=click.Path(dir_okay=False))
@click.argument("out", type=click.Path(dir_okay=False))
@click.option("--every", default=1, show_default=True, type=int, help="draw every N-th sample (at most 100000)")
@click.option("--fps", default=None, type=float, help="frames per second, 0.1 to 240 (default: real time, at most 30)")
@click.option(
    "--dpi", default=100, show_default=True, type=int, help="pixels per inch of the 6.4 in tall frame, 10 to 600"
)
@click.option("--trail", default=4.0, show_default=True, type=float, help="fading trail length [s], at most 86400")
def command(trajectory, out, every, fps, dpi, trail):
    """Render a saved trajectory (`encircle run --save`) to an MP4 (ffmpeg) or GIF.

    Each frame redraws the cells the planner used, the box E, the hull, fading
    trails and the time and phase; the capture is marked.
    """
    from ..viz.animate import animate, animation_options, check_animation_path
    from ..viz.frames import load_with_extras

    check_animation_path(out)
    every, fps, dpi, trail = animation_options(every, fps, dpi, trail)  # before the trajectory is read
    traj = load_with_extras(trajectory)
    path = animate(traj, out, fps=fps, every=every, dpi=dpi, trail=trail, progress=True)
    click.echo(f"animation written to {path}")
