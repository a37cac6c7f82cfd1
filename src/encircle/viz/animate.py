"""Animations of a trajectory: MP4 through ffmpeg, or a GIF streamed frame by frame.

MP4 frames are piped to ffmpeg (H.264): Debian's ``ffmpeg`` when it is on PATH, else
the binary that the ``imageio-ffmpeg`` wheel ships (a dependency, so ``pip install``
alone can write MP4); :func:`ffmpeg_executable` picks it.

Each frame redraws the OA-ECBVC cells, the box E and the hull of that sample
(recomputed from the positions, :mod:`encircle.viz.frames`), fading trails, a time and phase
label (encircling / capturing / captured) and, from the capture on, the capture
circle r_c around the evader. The static scene (obstacles, axes) is drawn once and
blitted. Frame count = samples / ``every``.
"""

from __future__ import annotations

import contextlib
import shutil
import subprocess
from pathlib import Path

import numpy as np

from ..errors import InputError
from ..outputs import atomic_write, check_output
from ..settings import number
from .frames import capture_index, frame_cells, optional_array, phase_labels
from .static import BOX_COLOUR, EVADER_COLOUR, OBSTACLE_COLOUR, PURSUER_COLOUR, trajectory_limits

__all__ = ["FORMATS", "FrameRenderer", "animate", "check_animation_path", "default_fps", "ffmpeg_executable"]

FORMATS = (".mp4", ".gif")


def ffmpeg_executable() -> str | None:
    """The ffmpeg that writes MP4: ``ffmpeg`` on PATH (Debian's package) if there is
    one, else the binary shipped in the imageio-ffmpeg wheel; None if neither is there."""
    path = shutil.which("ffmpeg")
    if path is not None:
        return path
    try:
        import imageio_ffmpeg

        return imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError):
        return None


def _no_ffmpeg(path) -> InputError:
    return InputError(
        f"{path}: writing MP4 needs ffmpeg: pip install imageio-ffmpeg, or install Debian's ffmpeg (or write a .gif)"
    )


def check_animation_path(path: str | Path) -> str:
    """The lower-case suffix of ``path`` if it is an animation format this module
    writes (and an ffmpeg is available for ``.mp4``) and the file can be written there
    (:func:`encircle.outputs.check_output`); otherwise an InputError naming it."""
    suffix = check_output(path, FORMATS, "animation").suffix.lower()
    if suffix == ".mp4" and ffmpeg_executable() is None:
        raise _no_ffmpeg(path)
    return suffix


def default_fps(traj, every: int = 1) -> float:
    """Real time (1 / (Δt · every)), capped at 30 frames per second."""
    return float(min(30.0, 1.0 / (traj.scenario.dt * every)))


class FrameRenderer:
    """Draws sample k of a trajectory to an RGB array (H, W, 3) uint8.

    size : frame height [in], the width follows the view's aspect ratio; dpi : pixels
    per inch (both pixel sizes are rounded to even numbers, as H.264 needs); trail :
    seconds of fading trail. ``width``, ``height`` : the frame's pixel size.
    """

    def __init__(self, traj, metrics=None, *, size: float = 6.4, dpi: int = 100, trail: float = 4.0):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection
        from matplotlib.figure import Figure
        from matplotlib.patches import Circle, Polygon, Rectangle

        if metrics is None:
            from ..metrics import compute_metrics

            metrics = compute_metrics(traj)
        self.traj = traj
        self.metrics = metrics
        self.cells = frame_cells(traj)
        self.capture_k = capture_index(traj, metrics)
        self.labels = phase_labels(traj, self.capture_k)
        headings = optional_array(traj, "pursuer_headings", "headings")
        self.headings = headings if headings is not None and headings.shape == traj.pursuers.shape[:2] else None
        self.trail_samples = max(1, round(trail / traj.scenario.dt))
        sc = traj.scenario
        n = traj.pursuers.shape[1]
        x0, y0, x1, y1 = trajectory_limits(traj)
        # The figure takes the view's aspect ratio (within 1:2 and 2:1); ``size`` is its height.
        ratio = float(np.clip((x1 - x0) / (y1 - y0), 0.5, 2.0))
        h_px = 2 * round(size * dpi / 2)
        w_px = 2 * round(size * dpi * (0.12 + 0.86 * ratio) / 2)
        self.fig = Figure(figsize=(w_px / dpi, h_px / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        left = 0.1 * h_px / w_px
        ax = self.fig.add_axes((left, 0.085, 1.0 - left - 0.02 * h_px / w_px, 0.85))
        self.ax = ax
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_aspect("equal", adjustable="box")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        dynamics = traj.meta.get("dynamics", "single")
        title = f"{sc.name}: {traj.meta.get('pursuers', 'pursuers')} vs {traj.meta.get('evader', 'evader')}"
        title += f" ({dynamics})" if dynamics != "single" else ""
        # Shrink the title to the frame's width (a character is about 0.55 em wide).
        ax.set_title(title, fontsize=min(12.0, 0.9 * w_px / (len(title) * 0.55 * dpi / 72)))
        for o in sc.obstacles:
            ax.add_patch(Polygon(o, closed=True, fc=OBSTACLE_COLOUR, ec="0.3", lw=0.6, zorder=2))
        w = sc.world
        ax.add_patch(Rectangle((w.xmin, w.ymin), w.xmax - w.xmin, w.ymax - w.ymin, fill=False, ec="0.75", lw=0.6))

        def live(artist):
            artist.set_animated(True)
            return artist

        self.cell_patches = [
            live(ax.add_patch(Polygon(np.zeros((3, 2)), closed=True, fc=c, ec=c, alpha=0.18, lw=0.8, zorder=1)))
            for c in [PURSUER_COLOUR] * n + [EVADER_COLOUR]
        ]
        self.box = live(ax.add_patch(Rectangle((0, 0), 1, 1, fill=False, ec=BOX_COLOUR, ls="--", lw=0.8, zorder=3)))
        (self.hull,) = ax.plot([], [], ls=":", color=PURSUER_COLOUR, lw=1.0, zorder=3, animated=True)
        self.trails = live(ax.add_collection(LineCollection([], lw=1.2, zorder=3)))
        self.robots = [
            live(ax.add_patch(Circle((0, 0), r, fc=PURSUER_COLOUR, ec="navy", lw=0.6, zorder=4)))
            for r in sc.pursuers.radii
        ]
        self.heading_lines = live(ax.add_collection(LineCollection([], color="navy", lw=1.0, zorder=4)))
        (self.evader,) = ax.plot(
            [], [], marker="^", ms=9, color=EVADER_COLOUR, mec="darkred", ls="none", zorder=5, animated=True
        )
        self.capture_ring = live(
            ax.add_patch(Circle((0, 0), sc.capture_radius, fill=False, ec="darkred", lw=1.2, ls="-", zorder=5))
        )
        self.label = ax.text(
            0.02, 0.98, "", transform=ax.transAxes, va="top", ha="left", fontsize=10, zorder=6, animated=True,
            bbox={"boxstyle": "round", "fc": "white", "ec": "0.6", "alpha": 0.85},
        )
        self.canvas.draw()
        self.background = self.canvas.copy_from_bbox(self.fig.bbox)
        self.width, self.height = self.canvas.get_width_height()
        from matplotlib.colors import to_rgb

        self._trail_rgb = np.array([to_rgb(PURSUER_COLOUR)] * n + [to_rgb(EVADER_COLOUR)])

    @property
    def samples(self) -> int:
        return int(self.traj.t.shape[0])

    def _update(self, k: int) -> list:
        from ..geometry.polygon import convex_hull

        traj = self.traj
        P, e = traj.pursuers[k], traj.evader[k]
        n = P.shape[0]
        for i, patch in enumerate(self.cell_patches):
            poly = self.cells.polygon(k, i)
            patch.set_visible(len(poly) >= 3)
            if len(poly) >= 3:
                patch.set_xy(poly)
        b = self.cells.boxes[k]
        self.box.set_bounds(b[0], b[1], b[2] - b[0], b[3] - b[1])
        if n >= 3:
            h = convex_hull(P)
            loop = np.vstack([P[h], P[h[:1]]])
            self.hull.set_data(loop[:, 0], loop[:, 1])
        lo = max(0, k - self.trail_samples)
        robots = np.concatenate([traj.pursuers[lo : k + 1], traj.evader[lo : k + 1, None, :]], axis=1)  # (L, n+1, 2)
        if robots.shape[0] >= 2:
            segs = np.stack([robots[:-1], robots[1:]], axis=2)  # (L-1, n+1, 2, 2)
            L = segs.shape[0]
            alpha = np.linspace(0.05, 0.9, L)
            colours = np.empty((L, n + 1, 4))
            colours[..., :3] = self._trail_rgb[None, :, :]
            colours[..., 3] = alpha[:, None]
            self.trails.set_segments(segs.reshape(-1, 2, 2))
            self.trails.set_color(colours.reshape(-1, 4))
        else:
            self.trails.set_segments([])
        for patch, p in zip(self.robots, P):
            patch.set_center(p)
        if self.headings is not None:
            radii = np.asarray(traj.scenario.pursuers.radii)
            th = self.headings[k]
            tips = P + 2.5 * radii[:, None] * np.c_[np.cos(th), np.sin(th)]
            self.heading_lines.set_segments(np.stack([P, tips], axis=1))
        self.evader.set_data([e[0]], [e[1]])
        captured = self.capture_k is not None and k >= self.capture_k
        self.capture_ring.set_visible(captured)
        self.capture_ring.set_center(e)
        phase = self.labels[k]
        text = f"t = {traj.t[k]:5.1f} s" + (f"   {phase}" if phase else "")
        if captured:
            text += f" at {traj.t[self.capture_k]:.1f} s"
        self.label.set_text(text)
        return [*self.cell_patches, self.box, self.hull, self.trails, *self.robots, self.heading_lines, self.evader,
                self.capture_ring, self.label]

    def render(self, k: int) -> np.ndarray:
        """Sample k as an RGB array (H, W, 3) uint8."""
        self.canvas.restore_region(self.background)
        for artist in self._update(int(k)):
            self.ax.draw_artist(artist)
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()


class _Mp4Sink:
    def __init__(self, path: Path, width: int, height: int, fps: float, name: Path):
        ffmpeg = ffmpeg_executable()
        if ffmpeg is None:
            raise _no_ffmpeg(name)
        cmd = [
            ffmpeg, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}",
            "-r", f"{fps:g}", "-i", "-", "-an", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-crf", "23",
            "-preset", "veryfast", "-movflags", "+faststart", str(path),
        ]  # fmt: skip
        self.proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
        self.name = name  # the final path, for messages

    def append(self, frame: np.ndarray) -> None:
        try:
            self.proc.stdin.write(frame.tobytes())
        except BrokenPipeError:
            self.close()

    def close(self) -> None:
        if self.proc.stdin and not self.proc.stdin.closed:
            with contextlib.suppress(BrokenPipeError):
                self.proc.stdin.close()
        err = self.proc.stderr.read().decode(errors="replace").strip() if self.proc.stderr else ""
        if self.proc.wait() != 0:
            raise InputError(f"{self.name}: ffmpeg failed: {err.splitlines()[-1] if err else 'unknown error'}")


def animate(
    traj,
    path: str | Path,
    *,
    metrics=None,
    fps: float | None = None,
    every: int = 1,
    size: float = 6.4,
    dpi: int = 100,
    trail: float = 4.0,
    progress: bool = False,
) -> Path:
    """Render the trajectory to ``path`` (``.mp4`` through :func:`ffmpeg_executable`, or ``.gif``).

    every : draw every N-th sample (the last sample is always drawn); fps : frames per
    second, default :func:`default_fps`; size : frame height [in] (× dpi pixels);
    trail : fading trail length [s]; progress : show a progress bar (rich, on stderr).
    Returns the path.
    """
    path = Path(path)
    suffix = check_animation_path(path)
    every = number(every, "every", integer=True, positive=True)
    fps = default_fps(traj, every) if fps is None else number(fps, "fps", positive=True)
    renderer = FrameRenderer(traj, metrics, size=size, dpi=dpi, trail=trail)
    samples = list(range(0, renderer.samples, every))
    if samples[-1] != renderer.samples - 1:
        samples.append(renderer.samples - 1)
    # Frames go to a temporary file of the same format beside ``path``, renamed into
    # place once complete: an interrupted rendering leaves no partial animation.
    with atomic_write(path) as tmp:
        if suffix == ".mp4":
            sink = _Mp4Sink(tmp, renderer.width, renderer.height, fps, path)
        else:
            from .gif import GifStream

            picks = sorted({samples[0], samples[len(samples) // 2], samples[-1]})
            sink = GifStream(tmp, fps, [renderer.render(k) for k in picks])
        try:
            if progress:
                from rich.console import Console
                from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

                columns = (
                    TextColumn("rendering {task.description}"), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn()
                )
                with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
                    task = bar.add_task(path.name, total=len(samples))
                    for k in samples:
                        sink.append(renderer.render(k))
                        bar.advance(task)
            else:
                for k in samples:
                    sink.append(renderer.render(k))
        finally:
            sink.close()
    return path
