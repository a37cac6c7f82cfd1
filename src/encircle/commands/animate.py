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
@click.option("--every", default=1, show_default=True, type=int, help="draw every N-th sample")
@click.option("--fps", default=None, type=float, help="frames per second (default: real time, at most 30)")
@click.option("--dpi", default=100, show_default=True, type=int, help="pixels per inch of the 6.4 in tall frame")
@click.option("--trail", default=4.0, show_default=True, type=float, help="fading trail length [s]")
def command(trajectory, out, every, fps, dpi, trail):
    """Render a saved trajectory (`encircle run --save`) to an MP4 (ffmpeg) or GIF.

    Each frame redraws the cells the planner used, the box E, the hull, fading
    trails and the time and phase; the capture is marked.
    """
    from ..errors import InputError
    from ..viz.animate import animate, check_animation_path
    from ..viz.frames import load_with_extras

    check_animation_path(out)
    if every < 1:
        raise InputError(f"--every: must be a positive integer, got {every}")
    if fps is not None and not fps > 0:
        raise InputError(f"--fps: must be positive, got {fps}")
    if dpi < 10:
        raise InputError(f"--dpi: must be at least 10, got {dpi}")
    if not trail >= 0:
        raise InputError(f"--trail: must be non-negative, got {trail}")
    traj = load_with_extras(trajectory)
    path = animate(traj, out, fps=fps, every=every, dpi=dpi, trail=trail, progress=True)
    click.echo(f"animation written to {path}")
