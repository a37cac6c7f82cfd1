"""Animations: frame count and size (ffprobe or the bundled ffmpeg for MP4, Pillow for
GIF), the streamed GIF decodes to the rendered frames, which ffmpeg writes MP4, and the
CLI paths (``encircle animate``, ``run --animate``)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
from fractions import Fraction

import imageio_ffmpeg
import numpy as np
import pytest
from _programs import require_program
from click.testing import CliRunner
from PIL import Image

import encircle
import encircle.control
from encircle.cli import cli
from encircle.errors import InputError
from encircle.viz.animate import FrameRenderer, animate, default_fps, ffmpeg_executable
from encircle.viz.gif import GifStream


@pytest.fixture(scope="module")
def short():
    return encircle.simulate("forest", max_time=2.0)  # 21 samples


def _ffprobe(path) -> dict:
    out = subprocess.run(
        ["ffprobe", "-v", "error", "-count_frames", "-select_streams", "v:0", "-show_entries",
         "stream=codec_name,width,height,nb_read_frames,avg_frame_rate", "-of", "json", str(path)],
        capture_output=True, text=True, check=True,
    )  # fmt: skip
    s = json.loads(out.stdout)["streams"][0]
    return {"codec": s["codec_name"], "size": (s["width"], s["height"]), "frames": int(s["nb_read_frames"]),
            "fps": Fraction(s["avg_frame_rate"])}  # fmt: skip


def _bundled_probe(path) -> dict:
    """The same facts from the ffmpeg of the imageio-ffmpeg wheel: no system program."""
    reader = imageio_ffmpeg.read_frames(str(path))
    meta = next(reader)
    reader.close()
    frames, _ = imageio_ffmpeg.count_frames_and_secs(str(path))
    return {"codec": meta["codec"].split()[0], "size": tuple(meta["size"]), "frames": frames,
            "fps": Fraction(meta["fps"]).limit_denominator(1001)}  # fmt: skip


def _probe(path) -> dict:
    """Codec, (width, height), decoded frame count and frame rate of an MP4: ffprobe when
    it is on PATH, else the bundled ffmpeg."""
    return _ffprobe(path) if shutil.which("ffprobe") else _bundled_probe(path)


def test_mp4_has_one_frame_per_sample_and_the_renderer_size(short, tmp_path):
    traj, m = short.trajectory, short.metrics
    path = animate(traj, tmp_path / "a.mp4", metrics=m, dpi=40)
    info = _probe(path)
    renderer = FrameRenderer(traj, m, dpi=40)
    assert info["codec"] == "h264"
    assert info["frames"] == traj.t.shape[0] == 21
    assert info["size"] == (renderer.width, renderer.height)
    assert renderer.width % 2 == 0 and renderer.height % 2 == 0
    assert info["fps"] == 10  # real time at Δt = 0.1 s


def test_every_and_fps_set_the_frame_count_and_rate(short, tmp_path):
    traj = short.trajectory
    info = _probe(animate(traj, tmp_path / "b.mp4", every=3, fps=5, dpi=30))
    # Samples 0, 3, ..., 18 and the last one (20).
    assert info["frames"] == 8
    assert info["fps"] == 5
    assert default_fps(traj, 1) == 10.0 and default_fps(traj, 3) == pytest.approx(10 / 3)


def test_mp4_through_debian_ffmpeg_when_it_is_on_path(short, tmp_path):
    ffmpeg = require_program("ffmpeg", "this test writes MP4 through Debian's ffmpeg (the others use the bundled one)")
    require_program("ffprobe", "this test counts the frames with ffprobe")
    assert ffmpeg_executable() == ffmpeg
    info = _ffprobe(animate(short.trajectory, tmp_path / "d.mp4", every=2, dpi=30))
    assert (info["codec"], info["frames"], info["fps"]) == ("h264", 11, 5)
    # The bundled ffmpeg reads the same file the same way.
    assert _bundled_probe(tmp_path / "d.mp4") == info


def test_mp4_without_ffmpeg_on_path_uses_the_bundled_binary(short, tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    assert shutil.which("ffmpeg") is None and shutil.which("ffprobe") is None
    assert ffmpeg_executable() == imageio_ffmpeg.get_ffmpeg_exe()
    info = _probe(animate(short.trajectory, tmp_path / "b.mp4", every=4, dpi=30))
    assert (info["codec"], info["frames"], info["fps"]) == ("h264", 6, Fraction(5, 2))  # 0, 4, ..., 20


def test_mp4_without_any_ffmpeg_is_a_one_line_error(short, tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # not installed
    assert ffmpeg_executable() is None
    message = (
        "x.mp4: writing MP4 needs ffmpeg: pip install imageio-ffmpeg, or install Debian's ffmpeg (or write a .gif)"
    )
    with pytest.raises(InputError, match="writing MP4 needs ffmpeg") as err:
        animate(short.trajectory, tmp_path / "x.mp4")
    assert str(err.value).endswith(message)
    assert not (tmp_path / "x.mp4").exists()
    res = CliRunner().invoke(cli, ["run", "open", "--max-time", "0.5", "--animate", str(tmp_path / "x.mp4")])
    assert res.exit_code == 2 and message in res.output and "Traceback" not in res.output


def test_gif_streams_frames_that_decode_to_the_rendered_ones(short, tmp_path):
    traj, m = short.trajectory, short.metrics
    path = animate(traj, tmp_path / "a.gif", metrics=m, every=2, dpi=40)
    renderer = FrameRenderer(traj, m, dpi=40)
    with Image.open(path) as gif:
        assert gif.n_frames == 11  # samples 0, 2, ..., 20
        assert gif.size == (renderer.width, renderer.height)
        assert gif.info["loop"] == 0 and gif.info["duration"] == 200  # ms: 5 frames per second
        for frame_no, sample in ((0, 0), (5, 10), (10, 20)):
            gif.seek(frame_no)
            decoded = np.asarray(gif.convert("RGB"), dtype=np.int16)
            rendered = renderer.render(sample).astype(np.int16)
            # Quantised to a fixed palette: nearly every pixel within a small colour error.
            close = (np.abs(decoded - rendered).max(axis=2) <= 24).mean()
            assert close > 0.99, (frame_no, close)
    # Consecutive frames differ (the robots move), and the time label changes.
    a, b = renderer.render(0), renderer.render(20)
    assert (np.abs(a.astype(int) - b).max(axis=2) > 0).mean() > 0.001


def test_gif_stream_crops_to_the_change_and_keeps_the_rest(tmp_path):
    frames = [np.zeros((20, 30, 3), np.uint8) for _ in range(3)]
    frames[1][5:8, 10:12] = (255, 0, 0)
    frames[2][:] = frames[1]
    frames[2][15, 25] = (0, 0, 255)
    path = tmp_path / "tiny.gif"
    with GifStream(path, fps=10, palette_frames=frames) as gif:
        for f in frames:
            gif.append(f)
    data = path.read_bytes()
    with Image.open(path) as im:
        assert im.n_frames == 3
        for i, f in enumerate(frames):
            im.seek(i)
            assert np.array_equal(np.asarray(im.convert("RGB")), f), i
    # The second frame's image block covers only the changed 2 x 3 pixels.
    blocks = [j for j in range(len(data) - 10) if data[j] == 0x2C and data[j - 8 : j - 5] == b"!\xf9\x04"]
    assert len(blocks) == 3
    left, top, width, height = np.frombuffer(data[blocks[1] + 1 : blocks[1] + 9], "<u2")
    assert (left, top, width, height) == (10, 5, 2, 3)


def test_encircle_animate_renders_a_saved_run(short, tmp_path):
    npz = tmp_path / "run.npz"
    short.trajectory.save(npz)
    out = tmp_path / "run.gif"
    res = CliRunner().invoke(cli, ["animate", str(npz), str(out), "--every", "4", "--dpi", "30"])
    assert res.exit_code == 0, res.output
    with Image.open(out) as gif:
        assert gif.n_frames == 6  # 0, 4, ..., 20


def test_run_animate_and_bad_input(tmp_path):
    runner = CliRunner()
    out = tmp_path / "r.mp4"
    res = runner.invoke(cli, ["run", "open", "--max-time", "0.5", "--animate", str(out), "--json"])
    assert res.exit_code == 0, res.output
    assert _probe(out)["frames"] == 6
    missing = ["animate", str(tmp_path / "missing.npz"), str(tmp_path / "x.gif")]
    for args, message in (
        (["run", "open", "--animate", str(tmp_path / "x.avi")], "x.avi: animation format must be one of .mp4, .gif"),
        ([*missing], "missing.npz: cannot read the trajectory file"),
        ([*missing, "--every", "0"], "--every: expected an integer from 1 to 100000, got 0"),
        ([*missing, "--every", "1000000"], "--every: expected an integer from 1 to 100000, got 1000000"),
        ([*missing, "--fps", "-2"], "--fps: must be at least 0.1"),
        ([*missing, "--trail", "1e308"], "--trail: must be at most 86400"),
        ([*missing, "--dpi", "100000"], "--dpi: expected an integer from 10 to 600"),
    ):
        res = runner.invoke(cli, args)
        assert res.exit_code == 2, (args, res.output)
        assert message in res.output and "Traceback" not in res.output


@pytest.mark.parametrize("dynamics", sorted(encircle.control.MOVERS))
def test_frames_and_replay_data_for_every_dynamics(dynamics):
    from encircle.viz.frames import speeds
    from encircle.viz.replay import replay_data

    result = encircle.simulate("forest", max_time=1.0, dynamics=dynamics)
    traj = result.trajectory
    renderer = FrameRenderer(traj, result.metrics, dpi=30)
    first, last = renderer.render(0), renderer.render(traj.steps)
    assert first.shape == (renderer.height, renderer.width, 3) and not np.array_equal(first, last)
    data = replay_data(traj, result.metrics)
    headings = getattr(traj, "pursuer_headings", None)
    if headings is not None:  # models with a heading draw it
        assert renderer.headings is not None and data["headings"] is not None
        assert np.allclose(data["headings"], np.round(headings, 3))
    velocities = getattr(traj, "pursuer_velocities", None)
    if velocities is not None:  # recorded velocities are the speeds shown
        assert np.allclose(speeds(traj)[:, :-1], np.hypot(velocities[..., 0], velocities[..., 1]))


def test_frames_of_several_evaders_give_each_its_colour_and_marker_and_draw_the_assignment():
    from matplotlib.colors import to_hex

    from encircle.viz.style import evader_colour, evader_marker

    traj = encircle.simulate("multi", max_time=5.0).trajectory
    r = FrameRenderer(traj, dpi=30)
    m = traj.evaders.shape[1]
    scene = r.scene
    assert [line.get_marker() for line in scene.evaders] == [evader_marker(j) for j in range(m)]
    assert [line.get_color() for line in scene.evaders] == [evader_colour(j) for j in range(m)]
    assert [to_hex(b.get_edgecolor()) for b in scene.group_boxes] == [evader_colour(j).lower() for j in range(m)]
    k = 30
    r.render(k)
    for line, e in zip(scene.evaders, traj.evaders[k]):
        assert np.allclose(np.c_[line.get_xdata(), line.get_ydata()], [e])
    in_game = traj.evader_status[k] == 0
    pairs = [(i, j) for i, j in enumerate(r.cells.assignment[k]) if in_game[j]]
    segments = scene.assignment_lines.get_segments()
    assert len(pairs) >= 2 and len(segments) == len(pairs)
    for (i, j), seg in zip(pairs, segments):
        assert np.allclose(seg, [traj.pursuers[k, i], traj.evaders[k, j]])
    assert max(p.get_alpha() for p in scene.cell_patches) <= 0.1  # lighter cells with several evaders


def test_frames_shade_each_robots_sensing_disc_and_draw_the_escape_window():
    import dataclasses

    from matplotlib.patches import Rectangle

    from encircle.world import BUILTIN_SCENARIOS
    from encircle.world.sensing_range import SensingRange

    sc = dataclasses.replace(BUILTIN_SCENARIOS["fig5"](), sensing=SensingRange(4.0))
    traj = encircle.simulate(sc, max_time=1.0).trajectory
    r = FrameRenderer(traj, dpi=30)
    r.render(5)
    discs = r.scene.sensing_discs
    robots = np.vstack([traj.pursuers[5], traj.evader[5:6]])
    assert np.allclose([d.center for d in discs], robots) and all(d.radius == 4.0 for d in discs)
    assert all(d.get_visible() and d.get_alpha() <= 0.1 for d in discs)
    e = sc.escape
    windows = [p for p in r.scene.ax.patches if isinstance(p, Rectangle) and p.get_linestyle() == "-."]
    assert [(*w.get_xy(), w.get_width(), w.get_height()) for w in windows] == [
        pytest.approx((e.xmin, e.ymin, e.xmax - e.xmin, e.ymax - e.ymin))
    ]
    assert [a.get_gid() for a in r.scene.ax.artists] == ["scale-bar"]
    # No sensing key, no discs.
    assert FrameRenderer(encircle.simulate("fig5", max_time=0.3).trajectory, dpi=30).scene.sensing_discs == []
