"""Animations of a trajectory: MP4 through ffmpeg, or a GIF streamed frame by frame.

MP4 frames are piped to ffmpeg (H.264): Debian's ``ffmpeg`` when it is on PATH, else
the binary that the ``imageio-ffmpeg`` wheel ships (a dependency, so ``pip install``
alone can write MP4); :func:`ffmpeg_executable` picks it.

Each frame redraws the OA-ECBVC cells, the box E and the hull of that sample
(recomputed from the positions, :mod:`encircle.viz.frames`), fading trails, a time and phase
label (encircling / capturing / captured) and, from the capture on, the capture
circle r_c around the evader; with several evaders each has its colour and marker
(:mod:`encircle.viz.style`) and a thin line joins every pursuer to the evader it
chases; with a ``sensing`` key every robot's sensing disc R_s is shaded lightly. The
static scene (world box, escape window, obstacles, axes, scale bar) is drawn once and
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
from .canvas import SceneCanvas, scene_title
from .frames import capture_index, frame_cells, optional_array, phase_labels
from .static import _emptiest_corner, trajectory_limits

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
        limits = trajectory_limits(traj)
        crowd = [traj.pursuers.reshape(-1, 2), traj.evader_positions.reshape(-1, 2), *traj.scenario.obstacles]
        corner = _emptiest_corner(np.concatenate(crowd), limits, avoid=("upper left",))  # the label's corner
        self.scene = SceneCanvas(traj.scenario, limits, title, size=size, dpi=dpi, scale_loc=corner)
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
        several = traj.evaders is not None
        status = np.asarray(traj.evader_status)[k] if several else None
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
            captured=status == 1 if several else captured,
            headings=None if self.headings is None else self.headings[k],
            group_boxes=None if self.cells.group_boxes is None else self.cells.group_boxes[k],
            assignment=None if self.cells.assignment is None else self.cells.assignment[k],
            in_game=status == 0 if several else None,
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
