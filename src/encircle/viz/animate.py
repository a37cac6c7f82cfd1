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
from typing import Any

import numpy as np

from ..errors import InputError
from ..outputs import atomic_write, check_output
from ..settings import number
from .frames import capture_index, frame_cells, optional_array, phase_labels
from .static import BOX_COLOUR, EVADER_COLOUR, OBSTACLE_COLOUR, PURSUER_COLOUR, trajectory_limits

__all__ = [
    "FORMATS",
    "FrameRenderer",
    "SceneCanvas",
    "animate",
    "animation_options",
    "check_animation_path",
    "default_fps",
    "ffmpeg_executable",
    "scene_title",
]

FORMATS = (".mp4", ".gif")
#: Bounds of :func:`animate`'s options (``encircle animate``, ``run --animate``): the
#: pixels per inch (600: a 3840-pixel-tall frame), the frames per second (a GIF frame
#: lasts at most 655 s), every N-th sample, and the trail [s].
MAX_DPI = 600
MIN_DPI = 10
MIN_FPS, MAX_FPS = 0.1, 240.0
MAX_EVERY = 100_000
MAX_TRAIL = 86_400.0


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
    """Real time (1 / (Δt · every)), capped at 30 frames per second and at least :data:`MIN_FPS`."""
    return float(max(MIN_FPS, min(30.0, 1.0 / (traj.scenario.dt * every))))


class SceneCanvas:
    """A figure of one scenario whose static part is drawn once and blitted.

    The obstacles, the world box, the axes and the title are drawn once; :meth:`draw`
    restores that background and draws the moving artists of one frame: cells, box E
    (one per evader's group when there are several evaders), hull, fading trails, robots
    (and headings), the evaders, the capture ring and a label.

    limits : (x_lo, y_lo, x_hi, y_hi) [m] of the view; size : frame height [in], the
    width follows the view's aspect ratio; dpi : pixels per inch (both pixel sizes are
    rounded to even numbers, as H.264 needs). ``width``, ``height`` : the frame's pixel size.
    """

    def __init__(self, scenario, limits, title: str, *, size: float = 6.4, dpi: int = 100):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection
        from matplotlib.colors import to_rgb
        from matplotlib.figure import Figure
        from matplotlib.patches import Circle, Polygon, Rectangle

        sc = self.scenario = scenario
        n, m = sc.pursuers.size, sc.evader.size  # several evaders: a cell, a box E and a trail each
        x0, y0, x1, y1 = limits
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
            for c in [PURSUER_COLOUR] * n + [EVADER_COLOUR] * m
        ]
        self.box = live(ax.add_patch(Rectangle((0, 0), 1, 1, fill=False, ec=BOX_COLOUR, ls="--", lw=0.8, zorder=3)))
        self.group_boxes = [
            live(ax.add_patch(Rectangle((0, 0), 1, 1, fill=False, ec=BOX_COLOUR, ls="--", lw=0.8, zorder=3)))
            for _ in range(m if m > 1 else 0)
        ]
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
        self._trail_rgb = np.array([to_rgb(PURSUER_COLOUR)] * n + [to_rgb(EVADER_COLOUR)] * m)

    def draw(
        self, P, e, cells, box, trail, text: str, captured: bool = False, headings=None, group_boxes=None
    ) -> np.ndarray:
        """One frame as an RGB array (H, W, 3) uint8.

        P : (n, 2) positions [m]; e : (2,) the evader, or (m, 2) every evader (the capture
        ring is drawn around the first); cells : n + m polygons (k, 2) (pursuers, then the
        evaders; fewer than 3 vertices hides one); box : (4,) E, or None to hide it (hidden
        with several evaders, whose groups' boxes are ``group_boxes`` (m, 4), a non-finite
        row hiding one); trail : (L, n + m, 2) the last L positions of every robot, oldest
        first; captured : draw the capture ring; headings : (n,) [rad] or None.
        """
        from ..geometry.polygon import convex_hull

        n = P.shape[0]
        E = np.atleast_2d(e)
        several = bool(self.group_boxes)
        for patch, poly in zip(self.cell_patches, cells):
            patch.set_visible(len(poly) >= 3)
            if len(poly) >= 3:
                patch.set_xy(poly)
        self.box.set_visible(box is not None and not several)
        if box is not None and not several:
            self.box.set_bounds(box[0], box[1], box[2] - box[0], box[3] - box[1])
        for g, patch in enumerate(self.group_boxes):
            gb = None if group_boxes is None else group_boxes[g]
            patch.set_visible(gb is not None and bool(np.all(np.isfinite(gb))))
            if patch.get_visible():
                patch.set_bounds(gb[0], gb[1], gb[2] - gb[0], gb[3] - gb[1])
        self.hull.set_visible(not several)
        if n >= 3 and not several:
            h = convex_hull(P)
            loop = np.vstack([P[h], P[h[:1]]])
            self.hull.set_data(loop[:, 0], loop[:, 1])
        if trail.shape[0] >= 2:
            segs = np.stack([trail[:-1], trail[1:]], axis=2)  # (L-1, n+m, 2, 2)
            L = segs.shape[0]
            alpha = np.linspace(0.05, 0.9, L)
            colours = np.empty((L, trail.shape[1], 4))
            colours[..., :3] = self._trail_rgb[None, :, :]
            colours[..., 3] = alpha[:, None]
            self.trails.set_segments(segs.reshape(-1, 2, 2))
            self.trails.set_color(colours.reshape(-1, 4))
        else:
            self.trails.set_segments([])
        for patch, p in zip(self.robots, P):
            patch.set_center(p)
        if headings is not None:
            radii = np.asarray(self.scenario.pursuers.radii)
            tips = P + 2.5 * radii[:, None] * np.c_[np.cos(headings), np.sin(headings)]
            self.heading_lines.set_segments(np.stack([P, tips], axis=1))
        self.evader.set_data(E[:, 0], E[:, 1])
        self.capture_ring.set_visible(captured)
        self.capture_ring.set_center(E[0])
        self.label.set_text(text)
        self.canvas.restore_region(self.background)
        for artist in (*self.cell_patches, self.box, *self.group_boxes, self.hull, self.trails, *self.robots,
                       self.heading_lines, self.evader, self.capture_ring, self.label):  # fmt: skip
            self.ax.draw_artist(artist)
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()


def scene_title(scenario, pursuers: str, evader: str, dynamics: str = "single") -> str:
    """The title of a frame: scenario, strategies and (when not single) the dynamics."""
    title = f"{scenario.name}: {pursuers} vs {evader}"
    return title + (f" ({dynamics})" if dynamics != "single" else "")


class FrameRenderer:
    """Draws sample k of a trajectory to an RGB array (H, W, 3) uint8 (on a :class:`SceneCanvas`).

    size : frame height [in], the width follows the view's aspect ratio; dpi : pixels
    per inch (both pixel sizes are rounded to even numbers, as H.264 needs); trail :
    seconds of fading trail. ``width``, ``height`` : the frame's pixel size.
    """

    def __init__(self, traj, metrics=None, *, size: float = 6.4, dpi: int = 100, trail: float = 4.0):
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
        title = scene_title(
            traj.scenario,
            traj.meta.get("pursuers", "pursuers"),
            traj.meta.get("evader", "evader"),
            traj.meta.get("dynamics", "single"),
        )
        self.scene = SceneCanvas(traj.scenario, trajectory_limits(traj), title, size=size, dpi=dpi)
        self.width, self.height = self.scene.width, self.scene.height

    @property
    def samples(self) -> int:
        return int(self.traj.t.shape[0])

    def render(self, k: int) -> np.ndarray:
        """Sample k as an RGB array (H, W, 3) uint8."""
        traj, k = self.traj, int(k)
        lo = max(0, k - self.trail_samples)
        trail = np.concatenate([traj.pursuers[lo : k + 1], traj.evader_positions[lo : k + 1]], axis=1)  # (L, n+m, 2)
        captured = self.capture_k is not None and k >= self.capture_k
        phase = self.labels[k]
        text = f"t = {traj.t[k]:5.1f} s" + (f"   {phase}" if phase else "")
        if captured:
            text += f" at {traj.t[self.capture_k]:.1f} s"
        return self.scene.draw(
            traj.pursuers[k],
            traj.evader_positions[k],
            self.cells.polygons(k),
            self.cells.boxes[k],
            trail,
            text,
            captured=captured,
            headings=None if self.headings is None else self.headings[k],
            group_boxes=None if self.cells.group_boxes is None else self.cells.group_boxes[k],
        )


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


def animation_options(every: Any, fps: Any, dpi: Any, trail: Any) -> tuple[int, float | None, int, float]:
    """:func:`animate`'s ``every``, ``fps`` (None: the default), ``dpi`` and ``trail``
    checked against their bounds (``MAX_DPI``, ...); an InputError naming the first bad one."""
    return (
        number(every, "--every", integer=True, positive=True, at_most=MAX_EVERY),
        None if fps is None else number(fps, "--fps", at_least=MIN_FPS, at_most=MAX_FPS),
        number(dpi, "--dpi", integer=True, at_least=MIN_DPI, at_most=MAX_DPI),
        number(trail, "--trail", non_negative=True, at_most=MAX_TRAIL),
    )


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
    every, fps, dpi, trail = animation_options(every, fps, dpi, trail)
    fps = default_fps(traj, every) if fps is None else fps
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
