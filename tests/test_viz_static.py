"""Paper-style figures: they render for every built-in scenario and dynamics, and draw
what the trajectory holds (checked on the artists, against the recorded arrays)."""

from __future__ import annotations

import dataclasses
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from _figures import cut_off
from hypothesis import given
from hypothesis import strategies as st
from matplotlib.patches import Circle, Polygon, Rectangle

import encircle
from encircle.control import MOVERS
from encircle.viz import frames as F
from encircle.viz.static import (
    LABELS,
    new_figure,
    plot_distances,
    plot_snapshots,
    plot_trajectory,
    save_figure,
    trajectory_limits,
)
from encircle.viz.style import (
    EVADER_COLOURS,
    OKABE_ITO,
    PURSUER_COLOUR,
    evader_colour,
    evader_marker,
    round_length,
)
from encircle.world import BUILTIN_SCENARIOS
from encircle.world.sensing_range import SensingRange


@pytest.fixture(scope="module")
def forest():
    return encircle.simulate("forest", max_time=8.0)


#: Every built-in with every model it runs with (several evaders refuse the triple
#: integrator by name, tested in tests/test_several_evaders.py).
CASES = [
    (name, dynamics)
    for name in sorted(BUILTIN_SCENARIOS)
    for dynamics in sorted(MOVERS)
    if not (dynamics == "triple" and BUILTIN_SCENARIOS[name]().evader_count > 1)
]


@pytest.mark.parametrize("name, dynamics", CASES)
def test_every_figure_renders_for_every_scenario_and_dynamics(name, dynamics, tmp_path):
    result = encircle.simulate(name, max_time=1.0, dynamics=dynamics)
    traj, m = result.trajectory, result.metrics
    for what, ax in (
        ("trajectory", plot_trajectory(traj, m)),
        ("snapshots", plot_snapshots(traj, [0.0, 0.5, 1.0], m)),
        ("distances", plot_distances(traj)),
    ):
        path = save_figure(ax, tmp_path / f"{what}.png", dpi=60)
        from PIL import Image

        with Image.open(path) as im:
            assert im.size[0] >= 280 and im.size[1] >= 280
            assert len(im.convert("RGB").getcolors(1 << 20)) > 10  # not a blank canvas


def test_trajectory_figure_draws_robots_obstacles_cells_and_box(forest):
    traj, m = forest.trajectory, forest.metrics
    ax = plot_trajectory(traj, m, k=40)
    patches = ax.patches
    n = traj.pursuers.shape[1]
    circles = [p for p in patches if isinstance(p, Circle) and p.get_gid() == "pursuer"]
    assert len(circles) == n
    assert np.allclose([c.center for c in circles], traj.pursuers[40])  # drawn in pursuer order
    assert np.allclose([c.radius for c in circles], traj.scenario.pursuers.radii)
    grey = [p for p in patches if isinstance(p, Polygon) and p.get_alpha() is None]
    assert len(grey) == len(traj.scenario.obstacles)
    shaded = [p for p in patches if isinstance(p, Polygon) and p.get_alpha() is not None]
    fc = F.frame_cells(traj)
    assert len(shaded) == sum(1 for c in fc.polygons(40) if len(c) >= 3)
    (box,) = [p for p in patches if isinstance(p, Rectangle) and p.get_label() == LABELS["box"]]
    b = fc.boxes[40]
    assert box.get_xy() == pytest.approx((b[0], b[1])) and box.get_width() == pytest.approx(b[2] - b[0])
    hull = [line for line in ax.lines if line.get_label() == LABELS["hull"]]
    assert len(hull) == 1 and hull[0].get_color() == PURSUER_COLOUR and hull[0].get_linestyle() == ":"
    assert ax.get_title().startswith("forest, t = 4.0 s")


def test_limits_hold_robots_that_leave_the_world_box(forest):
    traj = forest.trajectory
    P = traj.pursuers.copy()
    P[5:, 0] += np.linspace(0, 30.0, P.shape[0] - 5)[:, None]  # drift far beyond xmax = 20
    far = dataclasses.replace(traj, pursuers=P)
    ax = plot_trajectory(far)
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    assert x1 >= P[..., 0].max() and x0 <= P[..., 0].min()
    assert y1 >= P[..., 1].max() and y0 <= P[..., 1].min()
    assert x1 == pytest.approx(trajectory_limits(far)[2])


def test_snapshots_side_by_side_at_the_chosen_times(forest):
    traj = forest.trajectory
    axes = plot_snapshots(traj, [1.0, 4.0, 8.0])
    assert len(axes) == 3 and len({a.figure for a in axes}) == 1
    assert [a.get_title()[:17] for a in axes] == ["forest, t = 1.0 s", "forest, t = 4.0 s", "forest, t = 8.0 s"]
    # Given axes are used as they are; a mismatch is an error.
    fig, given = new_figure(2)
    assert plot_snapshots(traj, [0.0, 2.0], ax=given) == given
    with pytest.raises(ValueError, match="2 times but 3 axes"):
        plot_snapshots(traj, [0.0, 2.0], ax=axes)


def test_distance_plot_draws_d_mo_d_mp_and_the_safety_radii(forest):
    traj = forest.trajectory
    ax = plot_distances(traj)
    c = F.clearances(traj)
    lines = {line.get_label(): line for line in ax.lines}
    d_mo = lines["$d_{mo}$ (obstacles)"]
    d_mp = lines["$d_{mp}$ (pursuers)"]
    assert np.allclose(d_mo.get_ydata(), c.d_mo) and np.allclose(d_mo.get_xdata(), traj.t)
    assert np.allclose(d_mp.get_ydata(), c.d_mp)
    r = traj.scenario.pursuers.radii
    (r_line,) = [line for label, line in lines.items() if label.startswith("$r_i$ =")]
    (pair_line,) = [line for label, line in lines.items() if label.startswith("$r_i + r_j$")]
    assert np.allclose(r_line.get_ydata(), r.max()) and np.allclose(pair_line.get_ydata(), 2 * r.max())
    assert d_mo.get_ydata().min() >= r.max() - 1e-9  # collision-free run


def test_cli_plot_still_writes_the_figure(tmp_path):
    from click.testing import CliRunner

    from encircle.cli import cli

    out = tmp_path / "f.png"
    res = CliRunner().invoke(cli, ["run", "open", "--max-time", "1", "--plot", str(out)])
    assert res.exit_code == 0, res.output
    assert out.stat().st_size > 10_000


# --- what a reader of a paper needs: legend, markers, boxes, scale, palette, vector output


def _legend(ax) -> dict[str, object]:
    legend = ax.get_legend()
    assert legend is not None
    return {t.get_text(): h for t, h in zip(legend.get_texts(), legend.legend_handles)}


def _rectangles(ax, label):
    return [p for p in ax.patches if isinstance(p, Rectangle) and p.get_label() == label]


def test_the_run_figure_has_a_legend_naming_the_strategies_and_every_kind_of_artist(forest):
    traj, m = forest.trajectory, forest.metrics
    ax = plot_trajectory(traj, m)
    entries = _legend(ax)
    n = traj.pursuers.shape[1]
    for label in (f"{n} pursuers: oa-ecbvc", "evader: voronoi-centroid", "start", "end", "obstacles", "world box",
                  "escape window", "capture disc $r_c$ = 1 m", LABELS["pursuer_cells"], LABELS["evader_cells"],
                  LABELS["box"], LABELS["hull"]):  # fmt: skip
        assert label in entries, (label, sorted(entries))
    assert entries[f"{n} pursuers: oa-ecbvc"].get_color() == PURSUER_COLOUR
    assert entries["evader: voronoi-centroid"].get_color() == evader_colour(0)
    assert not cut_off(ax.figure)


def test_start_end_capture_disc_world_box_and_escape_window_are_drawn_where_they_are(forest):
    traj = forest.trajectory
    sc = traj.scenario
    ax = plot_trajectory(traj)
    starts = np.vstack([np.c_[line.get_xdata(), line.get_ydata()] for line in ax.lines if line.get_gid() == "start"])
    assert np.allclose(starts, np.vstack([traj.pursuers[0], traj.evader[:1]]))
    assert all(line.get_markerfacecolor() == "white" for line in ax.lines if line.get_gid() == "start")  # hollow
    ends = [p.center for p in ax.patches if p.get_gid() == "pursuer"]
    assert np.allclose(ends, traj.pursuers[-1])
    (evader,) = [line for line in ax.lines if line.get_gid() == "evader"]
    assert np.allclose(np.c_[evader.get_xdata(), evader.get_ydata()], traj.evader[-1:])
    (disc,) = [p for p in ax.patches if p.get_gid() == "capture-disc"]
    assert np.allclose(disc.center, traj.evader[-1]) and disc.radius == sc.capture_radius
    w, e = sc.world, sc.escape
    ((world,),) = [_rectangles(ax, "world box")]
    assert (*world.get_xy(), world.get_width(), world.get_height()) == pytest.approx(
        (w.xmin, w.ymin, w.xmax - w.xmin, w.ymax - w.ymin))  # fmt: skip
    ((window,),) = [_rectangles(ax, "escape window")]
    assert (*window.get_xy(), window.get_width(), window.get_height()) == pytest.approx(
        (e.xmin, e.ymin, e.xmax - e.xmin, e.ymax - e.ymin))  # fmt: skip
    # Midway there is no capture disc and the "end" entry says when the picture is.
    mid = plot_trajectory(traj, k=30)
    assert not [p for p in mid.patches if p.get_gid() == "capture-disc"]
    assert "at t = 3.0 s" in _legend(mid) and "end" not in _legend(mid)


def test_the_axes_hold_every_path_the_world_box_and_are_in_metres(forest):
    traj = forest.trajectory
    P = traj.pursuers.copy()
    P[:, 0, 0] = np.linspace(P[0, 0, 0], 23.0, P.shape[0])  # a pursuer out to x = 23 m, as runs do
    P[:, 1, 1] = np.linspace(P[0, 1, 1], -4.0, P.shape[0])
    ax = plot_trajectory(dataclasses.replace(traj, pursuers=P))
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    w = traj.scenario.world
    points = np.vstack([P.reshape(-1, 2), traj.evader, [(w.xmin, w.ymin), (w.xmax, w.ymax)]])
    assert x0 <= points[:, 0].min() and x1 >= points[:, 0].max() >= 23.0
    assert y0 <= points[:, 1].min() <= -4.0 and y1 >= points[:, 1].max()
    assert ax.get_xlabel() == "x [m]" and ax.get_ylabel() == "y [m]"
    (bar,) = [a for a in ax.artists if a.get_gid() == "scale-bar"]
    assert bar.size == round_length(x1 - x0)
    assert bar.txt_label.get_text() == f"{bar.size:g} m"


@given(st.floats(0.01, 1e4))
def test_the_scale_bar_is_a_round_length_of_at_most_a_quarter_of_the_view(span):
    length = round_length(span)
    mantissa = length / 10.0 ** np.floor(np.log10(length) + 1e-12)
    assert round(mantissa, 9) in (1.0, 2.0, 5.0)
    assert length <= span / 4 * (1 + 1e-9)
    following = length * {1.0: 2.0, 2.0: 2.5, 5.0: 2.0}[round(mantissa, 9)]  # the next round length
    assert following > span / 4 * (1 - 1e-9)


def test_several_evaders_have_a_colour_and_marker_each_and_the_assignment_is_drawn():
    traj = encircle.simulate("multi", max_time=6.0).trajectory
    fc = F.frame_cells(traj)
    k = 40
    ax = plot_trajectory(traj, k=k, frames=fc)
    evaders = [line for line in ax.lines if line.get_gid() == "evader"]
    m = traj.evaders.shape[1]
    assert [line.get_marker() for line in evaders] == [evader_marker(j) for j in range(m)]
    assert [line.get_color() for line in evaders] == list(EVADER_COLOURS[:m])
    assert len(set(EVADER_COLOURS[:m])) == m and len({evader_marker(j) for j in range(m)}) == m
    entries = _legend(ax)
    assert {f"evader {j}: voronoi-centroid" for j in range(m)} <= set(entries)
    chase = [line for line in ax.lines if line.get_gid() == "assignment"]
    assert LABELS["assignment"] in entries
    lines = {tuple(np.round(np.c_[line.get_xdata(), line.get_ydata()][0], 9)): line for line in chase}
    in_game = traj.evader_status[k] == 0
    expected = [(i, j) for i, j in enumerate(fc.assignment[k]) if in_game[j]]
    assert len(expected) >= 2 and len(lines) == len(expected)
    for i, j in expected:
        line = lines[tuple(np.round(traj.pursuers[k, i], 9))]
        assert np.allclose(np.c_[line.get_xdata(), line.get_ydata()][1], traj.evaders[k, j])
        assert line.get_color() == evader_colour(j)
    # Lighter cells than with one evader.
    cells = [p for p in ax.patches if p.get_gid() in ("pursuer-cell", "evader-cell")]
    assert cells and max(p.get_alpha() for p in cells) <= 0.1
    assert not cut_off(ax.figure)


def test_a_captured_evader_loses_its_cell_and_gets_its_capture_disc():
    traj = encircle.simulate("multi", max_time=60.0).trajectory
    status = traj.evader_status[-1]
    assert (status == 1).any(), "the fixture should capture an evader"
    ax = plot_trajectory(traj)
    evader_cells = [p for p in ax.patches if p.get_gid() == "evader-cell"]
    assert len(evader_cells) == int((status == 0).sum())
    discs = [p for p in ax.patches if p.get_gid() == "capture-disc"]
    assert np.allclose([d.center for d in discs], traj.evaders[-1])


def test_sensing_discs_of_radius_r_s_at_the_final_positions():
    sc = dataclasses.replace(BUILTIN_SCENARIOS["fig5"](), sensing=SensingRange(4.0, "neighbours"))
    traj = encircle.simulate(sc, max_time=2.0).trajectory
    ax = plot_trajectory(traj)
    discs = [p for p in ax.patches if p.get_gid() == "sensing"]
    robots = np.vstack([traj.pursuers[-1], traj.evader[-1:]])
    centres = {tuple(np.round(d.center, 9)) for d in discs}
    assert centres == {tuple(np.round(q, 9)) for q in robots}
    assert all(d.radius == 4.0 for d in discs)
    assert max(d.get_alpha() or 1.0 for d in discs if d.get_fill()) <= 0.1  # lightly
    assert "sensing disc $R_s$ = 4 m, communication: neighbours" in _legend(ax)
    # None without a sensing key.
    assert not [p for p in plot_trajectory(encircle.simulate("fig5", max_time=0.5).trajectory).patches
                if p.get_gid() == "sensing"]  # fmt: skip


def test_the_palette_is_okabe_ito(forest):
    ax = plot_distances(forest.trajectory)
    safe = {c.lower() for c in OKABE_ITO.values()}
    assert {line.get_color().lower() for line in ax.lines} <= safe
    assert PURSUER_COLOUR.lower() in safe and {c.lower() for c in EVADER_COLOURS} <= safe
    assert not cut_off(ax.figure)


def test_snapshots_keep_their_text_inside_the_figure(forest):
    axes = plot_snapshots(forest.trajectory, [1.0, 4.0, 8.0], forest.metrics)
    assert [a.get_legend() is not None for a in axes] == [False, False, True]
    assert not cut_off(axes[0].figure)


def test_vector_formats_are_written_and_parse(forest, tmp_path):
    svg = save_figure(plot_trajectory(forest.trajectory), tmp_path / "run.svg")
    root = ET.parse(svg).getroot()
    assert root.tag.endswith("svg")
    texts = "".join(root.itertext())
    assert "oa-ecbvc" in texts and "escape window" in texts  # text kept as text, editable
    pdf = save_figure(plot_trajectory(forest.trajectory), tmp_path / "run.pdf").read_bytes()
    assert pdf.startswith(b"%PDF-") and pdf.rstrip().endswith(b"%%EOF")
    assert b"/Type3" not in pdf and b"/FontFile2" in pdf  # TrueType fonts embedded, as publishers ask


def test_cli_plot_writes_svg_and_pdf(tmp_path):
    from click.testing import CliRunner

    from encircle.cli import cli

    for suffix in ("svg", "pdf"):
        out = tmp_path / f"f.{suffix}"
        res = CliRunner().invoke(cli, ["run", "open", "--max-time", "1", "--plot", str(out)])
        assert res.exit_code == 0, res.output
        data = out.read_bytes()
        assert data.startswith(b"%PDF-") if suffix == "pdf" else ET.fromstring(data).tag.endswith("svg")
