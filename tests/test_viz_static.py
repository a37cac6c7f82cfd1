"""Paper-style figures: they render for every built-in scenario and dynamics, and draw
what the trajectory holds (checked on the artists, against the recorded arrays)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from matplotlib.patches import Circle, Polygon, Rectangle

import encircle
from encircle.control import MOVERS
from encircle.viz import frames as F
from encircle.viz.static import (
    PURSUER_COLOUR,
    new_figure,
    plot_distances,
    plot_snapshots,
    plot_trajectory,
    save_figure,
    trajectory_limits,
)
from encircle.world import BUILTIN_SCENARIOS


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
    circles = [p for p in patches if isinstance(p, Circle)]
    assert len(circles) == n
    assert np.allclose([c.center for c in circles], traj.pursuers[40])  # drawn in pursuer order
    assert np.allclose([c.radius for c in circles], traj.scenario.pursuers.radii)
    grey = [p for p in patches if isinstance(p, Polygon) and p.get_alpha() is None]
    assert len(grey) == len(traj.scenario.obstacles)
    shaded = [p for p in patches if isinstance(p, Polygon) and p.get_alpha() is not None]
    fc = F.frame_cells(traj)
    assert len(shaded) == sum(1 for c in fc.polygons(40) if len(c) >= 3)
    (box,) = [p for p in patches if isinstance(p, Rectangle) and p.get_linestyle() == "--"]
    b = fc.boxes[40]
    assert box.get_xy() == pytest.approx((b[0], b[1])) and box.get_width() == pytest.approx(b[2] - b[0])
    hull = [line for line in ax.lines if line.get_linestyle() == ":"]
    assert len(hull) == 1 and hull[0].get_color() == PURSUER_COLOUR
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
