"""The report's figures on hand-made tables: strategies named, a colour-blind-safe
palette, nothing cut off, long labels wrapped whole, one-count sweeps as dot plots,
and vector files that parse."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import pytest
from _figures import cut_off
from matplotlib.colors import to_hex

from encircle.viz.report_plots import plot_evader_matrix, plot_fig4b, plot_fig5, plot_fig6, save, wrap_label
from encircle.viz.style import HEATMAP, OKABE_ITO, SERIES_COLOURS

POLICY = "policy (path=experiments/models/evader-open.zip)"


def _fig6_row(setting, other, ratio):
    return {"setting": setting, "reference": "oa-ecbvc", "other": other, "pairs": 30, "reference_tc_mean": 12.0,
            "other_tc_mean": 12.0 * ratio, "tc_ratio": ratio, "ci_lo": ratio - 0.1, "ci_hi": ratio + 0.1}  # fmt: skip


FIG6 = [_fig6_row("fig5 obstacles=16", "oavc", 0.5), _fig6_row("open", "sh", 0.4),
        _fig6_row("fig5 obstacles=32, evader flee-nearest, max_time 30 s", "oavc", 0.7)]  # fmt: skip


def _matrix(evaders):
    rows = []
    for i, p in enumerate(["oa-ecbvc", "greedy", "blockade"]):
        for j, e in enumerate(evaders):
            rate = (i + j) % 5 / 4
            rows.append({"setting": "open, max_time 30 s", "pursuers": p, "evader": e, "capture_rate": rate,
                         "tc_mean": None if rate == 0 else 3.0 + j, "reference": "oa-ecbvc",
                         "tc_ratio": None if p == "oa-ecbvc" else 0.8})  # fmt: skip
    return rows


def _fig5_rows(series, counts):
    return [{"series": s, "obstacles": c, "n": 40, "captured": 30, "capture_rate": 0.75 - 0.1 * i, "ci_lo": 0.6 - 0.1 * i,
             "ci_hi": 0.86 - 0.1 * i, "d_mo_mean": 0.5 + i, "d_mp_mean": 0.7 + i}
            for i, s in enumerate(series) for c in counts]  # fmt: skip


def test_fig6_names_the_strategies_in_its_bars_legend_and_ratio_axis():
    fig = plot_fig6(FIG6)
    left, right = fig.axes
    bars = {c.get_label(): [b.get_width() for b in c] for c in left.containers}
    assert bars == {"oa-ecbvc (reference)": [12.0] * 3, "oavc": [6.0, 0.0, pytest.approx(8.4)],
                    "sh": [0.0, pytest.approx(4.8), 0.0]}  # fmt: skip
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == ["oa-ecbvc (reference)", "oavc", "sh"]
    assert "oa-ecbvc" in right.get_xlabel() and "reference" not in right.get_xlabel()
    assert "oa-ecbvc" in fig.get_suptitle()
    ticks = [t.get_text() for t in left.get_yticklabels()]
    assert ticks[0].endswith("oavc vs oa-ecbvc (30 pairs)") and "sh vs oa-ecbvc" in ticks[1]
    colours = [to_hex(c.patches[0].get_facecolor()) for c in left.containers]
    assert colours == [c.lower() for c in SERIES_COLOURS[:3]]
    assert not cut_off(fig)


def test_the_matrix_uses_cividis_and_wraps_a_long_evader_name_whole():
    evaders = ["flee-nearest", "gap-seeking", POLICY, "voronoi-centroid"]
    fig = plot_evader_matrix(_matrix(evaders))
    ax = fig.axes[0]
    assert ax.get_images()[0].get_cmap().name == HEATMAP == "cividis"
    ticks = [t.get_text() for t in ax.get_xticklabels()]
    assert [re.sub(r"\s", "", t) for t in ticks] == [re.sub(r"\s", "", e) for e in evaders]  # nothing dropped
    assert "\n" in ticks[2] and max(len(line) for line in ticks[2].splitlines()) <= 24
    assert ax.get_xlabel() == "evader strategy" and ax.get_ylabel() == "pursuer strategy"
    # Cell text stays legible: white on the dark end of the map, black on the light end.
    inks = {t.get_text().split("\n")[0]: t.get_color() for t in ax.texts}
    assert inks["0%"] == "white" and inks["100%"] == "black"
    assert not cut_off(fig)


def test_fig4b_and_fig5_lines_use_the_palette_and_markers():
    rows = _fig5_rows(["oa-ecbvc", "oavc", "sh"], [0, 8, 16])
    ax = plot_fig5(rows).axes[0]
    colours = [to_hex(c.lines[0].get_color()) for c in ax.containers]
    assert colours == [c.lower() for c in SERIES_COLOURS[:3]]
    assert len({c.lines[0].get_marker() for c in ax.containers}) == 3
    assert not cut_off(ax.figure)
    ax = plot_fig4b(rows).axes[0]
    safe = {c.lower() for c in OKABE_ITO.values()}
    assert {to_hex(line.get_color()) for line in ax.get_lines()} <= safe
    assert not cut_off(ax.figure)


def test_a_sweep_at_one_obstacle_count_is_a_dot_plot_with_a_row_per_series():
    series = [f"oa-ecbvc — fig5 communication={c}, sensing_range={r}" for r in (2, 4) for c in ("none", "multi-hop")]
    rows = _fig5_rows(series, [16])
    ax = plot_fig5(rows).axes[0]
    ticks = [re.sub(r"\s", "", t.get_text()) for t in ax.get_yticklabels()]
    assert ticks == [re.sub(r"\s", "", s) for s in series]  # top to bottom, in the table's order
    points = {c.get_label(): c.lines[0].get_xdata()[0] for c in ax.containers}
    assert points == {r["series"]: pytest.approx(r["capture_rate"]) for r in rows}
    assert "16 obstacles" in ax.get_title() and ax.get_xlabel().startswith("capture rate")
    assert not cut_off(ax.figure)
    ax = plot_fig4b(rows).axes[0]
    lines = {line.get_label(): list(line.get_xdata()) for line in ax.get_lines()}
    assert lines["d_mo: mean"] == pytest.approx([r["d_mo_mean"] for r in rows])
    assert not cut_off(ax.figure)


@pytest.mark.parametrize("suffix", ["svg", "pdf"])
def test_report_figures_are_written_as_vector_files_that_parse(tmp_path, suffix):
    path = save(plot_fig6(FIG6), tmp_path / f"fig6.{suffix}")
    data = path.read_bytes()
    if suffix == "svg":
        texts = "".join(ET.fromstring(data).itertext())
        assert "oa-ecbvc (reference)" in texts and "sh" in texts
    else:
        assert data.startswith(b"%PDF-") and b"/Type3" not in data and b"/FontFile2" in data


@pytest.mark.parametrize("text, width", [(POLICY, 16), ("a b c", 1), ("", 10), ("x" * 40, 8), ("a, b/c d", 3)])
def test_wrap_label_keeps_every_character(text, width):
    wrapped = wrap_label(text, width)
    assert re.sub(r"\s", "", wrapped) == re.sub(r"\s", "", text)
    assert all(len(line) <= max(width, *(len(w) for w in re.split(r"[ ,/]", text))) + 1 for line in wrapped.split("\n"))
