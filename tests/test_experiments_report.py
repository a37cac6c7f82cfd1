"""The report's figures and tables hold the database's numbers (checked with independent
SQL and scipy), and the Parquet export holds the database's rows."""

import json
import math
import sqlite3

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.stats import binomtest

from encircle.cli import cli
from encircle.experiments.report import evader_table, fig4b_table, fig5_table, fig6_table, load_rows
from encircle.experiments.spec import experiment_from_dict
from encircle.experiments.sweep import run_sweep
from encircle.viz.report_plots import plot_evader_matrix, plot_fig4b, plot_fig5, plot_fig6

EXPERIMENT = {
    "name": "report",
    "scenarios": {"fig5": {"obstacles": [0, 8]}},
    "pursuers": ["oa-ecbvc", "greedy"],
    "seeds": 6,
    "max_time": 12,  # short enough that some trials time out
}


@pytest.fixture(scope="module")
def db(tmp_path_factory):
    path = tmp_path_factory.mktemp("report") / "r.sqlite"
    exp = experiment_from_dict(EXPERIMENT)
    run_sweep(exp, path, jobs=1)
    # A failed trial must not enter the figures: one that raises while it runs.
    import encircle.experiments.sweep as sweep_module

    def raising(spec):
        raise RuntimeError("boom")

    bad = experiment_from_dict(EXPERIMENT | {"name": "bad", "scenarios": ["open"], "seeds": 1})
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(sweep_module, "run_trial", raising)
        assert run_sweep(bad, path, jobs=1, engine="simulate").failed == 2
    return path


def sql(db, query, args=()):
    conn = sqlite3.connect(db)
    try:
        return conn.execute(query, args).fetchall()
    finally:
        conn.close()


GROUPS = (
    "SELECT pursuers, CAST(json_extract(scenario_params, '$.obstacles') AS INTEGER) AS m, COUNT(*), "
    "SUM(captured), AVG(min_obstacle_distance), AVG(min_pursuer_distance), MIN(min_pursuer_distance) "
    "FROM trials WHERE status = 'ok' GROUP BY pursuers, m ORDER BY pursuers, m"
)


def test_the_tables_hold_the_databases_numbers(db):
    rows = load_rows(db)
    f4 = {(r["series"], r["obstacles"]): r for r in fig4b_table(rows)}
    f5 = {(r["series"], r["obstacles"]): r for r in fig5_table(rows)}
    expected = sql(db, GROUPS)
    assert len(expected) == 4 and set(f4) == set(f5) == {(p, m) for p, m, *_ in expected}
    some_misses = False
    for p, m, n, k, d_mo, d_mp, d_mp_min in expected:
        assert f5[p, m]["n"] == f4[p, m]["n"] == n == 6
        assert f5[p, m]["captured"] == k and f5[p, m]["capture_rate"] == pytest.approx(k / n)
        ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        assert (f5[p, m]["ci_lo"], f5[p, m]["ci_hi"]) == pytest.approx((ci.low, ci.high), abs=1e-9)
        if m == 0:
            assert d_mo is None and f4[p, m]["d_mo_mean"] is None  # no obstacles, no d_mo
        else:
            assert f4[p, m]["d_mo_mean"] == pytest.approx(d_mo)
        assert f4[p, m]["d_mp_mean"] == pytest.approx(d_mp) and f4[p, m]["d_mp_min"] == pytest.approx(d_mp_min)
        some_misses |= k < n
    assert some_misses, "the fixture should have uncaptured trials, so rates differ from 1"


def test_paired_capture_times_match_a_self_join(db):
    (comparison, second) = fig6_table(load_rows(db))
    assert comparison["reference"] == "oa-ecbvc" and comparison["other"] == "greedy"
    assert comparison["setting"].startswith("fig5 obstacles=0") and second["setting"].startswith("fig5 obstacles=8")
    pairs = sql(
        db,
        "SELECT a.capture_time, b.capture_time FROM trials a JOIN trials b ON a.seed = b.seed "
        "AND a.scenario_params = b.scenario_params WHERE a.pursuers = 'oa-ecbvc' AND b.pursuers = 'greedy' "
        "AND a.captured AND b.captured AND json_extract(a.scenario_params, '$.obstacles') = 0",
    )
    ta, tb = np.array(pairs).T
    assert comparison["pairs"] == len(pairs) > 0
    assert comparison["reference_tc_mean"] == pytest.approx(ta.mean())
    assert comparison["other_tc_mean"] == pytest.approx(tb.mean())
    assert comparison["tc_ratio"] == pytest.approx(tb.sum() / ta.sum())
    assert comparison["ci_lo"] <= comparison["tc_ratio"] <= comparison["ci_hi"]


def test_the_figures_plot_the_tables(db):
    rows = load_rows(db)
    f4, f5, f6 = fig4b_table(rows), fig5_table(rows), fig6_table(rows)
    ax = plot_fig4b(f4).axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    for r in f4:
        i = [0, 8].index(r["obstacles"])
        assert lines[f"d_mp: {r['series']}"].get_ydata()[i] == pytest.approx(r["d_mp_mean"])
        y = lines[f"d_mo: {r['series']}"].get_ydata()[i]
        assert math.isnan(y) if r["d_mo_mean"] is None else y == pytest.approx(r["d_mo_mean"])
    ax = plot_fig5(f5).axes[0]
    bars = {c.get_label(): c for c in ax.containers}
    for r in f5:
        i = [0, 8].index(r["obstacles"])
        x, y = bars[r["series"]].lines[0].get_data()
        assert round(x[i]) == r["obstacles"] and y[i] == pytest.approx(r["capture_rate"])
    fig = plot_fig6(f6)
    ratio = fig.axes[1].get_lines()[0]
    assert list(ratio.get_xdata()) == pytest.approx([r["tc_ratio"] for r in f6])
    left = {c.get_label(): [b.get_width() for b in c] for c in fig.axes[0].containers}
    # The bars are named by the strategies (the reference marked), not "reference" / "other".
    assert set(left) == {"oa-ecbvc (reference)", "greedy"}
    assert left["oa-ecbvc (reference)"] == pytest.approx([r["reference_tc_mean"] for r in f6])
    assert left["greedy"] == pytest.approx([r["other_tc_mean"] for r in f6])


def test_report_command_writes_pngs_markdown_and_json(db, tmp_path):
    out = tmp_path / "report"
    result = CliRunner().invoke(cli, ["report", str(db), "--out", str(out)])
    assert result.exit_code == 0, result.output
    for name in ("fig4b", "fig5", "fig6"):
        data = (out / f"{name}.png").read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    tables = json.loads((out / "report.json").read_text())
    rows = load_rows(db)
    assert tables == json.loads(json.dumps({"fig4b": fig4b_table(rows), "fig5": fig5_table(rows),
                                            "fig6": fig6_table(rows), "evaders": []}))
    md = (out / "report.md").read_text()
    assert "Trials: 24 ok, 2 failed" in md and "![fig5](fig5.png)" in md
    for r in tables["fig5"]:
        assert f"| {r['series']} | {r['obstacles']} | {r['n']} | {r['captured']} | {r['capture_rate']:.3f} |" in md


def test_export_round_trips_every_row(db, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    result = CliRunner().invoke(cli, ["export", str(db), "--parquet", str(tmp_path / "pq")])
    assert result.exit_code == 0, result.output
    table = pq.read_table(tmp_path / "pq" / "trials.parquet").to_pylist()
    conn = sqlite3.connect(db)
    conn.row_factory = sqlite3.Row
    stored = {r["key"]: dict(r) for r in conn.execute("SELECT * FROM trials")}
    assert len(table) == len(stored) == 26
    for row in table:
        ref = stored[row["key"]]
        for k, v in ref.items():
            assert row[k] == (bool(v) if isinstance(row[k], bool) else v), k
        params = json.loads(ref["scenario_params"])
        assert row["scenario_obstacles"] == params.get("obstacles")
    experiments = pq.read_table(tmp_path / "pq" / "experiments.parquet").to_pylist()
    assert {e["name"] for e in experiments} == {"report", "bad"}


@pytest.mark.parametrize(
    "args", [["report", "nothing.sqlite", "--out", "x"], ["export", "nothing.sqlite", "--parquet", "x"]]
)
def test_a_missing_database_is_a_one_line_error(tmp_path, args):
    result = CliRunner().invoke(cli, [args[0], str(tmp_path / args[1]), args[2], str(tmp_path / args[3])])
    assert result.exit_code == 2
    assert result.output.strip().splitlines() == [f"error: {tmp_path / 'nothing.sqlite'}: no such database"]


def _row(pursuers, seed, captured, tc, params=None):
    return {
        "scenario": "open", "scenario_params": {}, "pursuers": pursuers, "pursuer_params": params or {},
        "evader": "voronoi-centroid", "evader_params": {}, "dynamics": None, "max_time": None, "seed": seed,
        "captured": captured, "capture_time": tc if captured else None,
    }


def test_fig6_pairs_by_seed_and_keeps_oa_ecbvc_as_the_reference_with_parameters():
    gain = {"shrink_gain": 1.5}
    rows = [
        _row("oa-ecbvc", 0, True, 10.0, gain),
        _row("oa-ecbvc", 1, True, 20.0, gain),
        _row("oa-ecbvc", 2, False, 0, gain),
        _row("am", 0, True, 12.0), _row("am", 1, True, 24.0), _row("am", 2, True, 5.0), _row("am", 3, True, 7.0),
    ]
    (only,) = fig6_table(rows)
    assert (only["reference"], only["other"]) == ("oa-ecbvc (shrink_gain=1.5)", "am")
    # seed 3 ran for one strategy only, seed 2 was captured by one only: 2 pairs
    assert (only["seeds"], only["pairs"], only["reference_captured"], only["other_captured"]) == (3, 2, 2, 3)
    assert only["tc_ratio"] == pytest.approx(36.0 / 30.0)
    assert (only["reference_tc_mean"], only["other_tc_mean"]) == (15.0, 18.0)


MATRIX = {
    "name": "matrix",
    "scenarios": ["open"],
    "pursuers": ["oa-ecbvc", "greedy"],
    "evaders": ["voronoi-centroid", "gap-seeking", "static"],
    "seeds": 5,
    "max_time": 8,
}
CELLS = (
    "SELECT pursuers, evader, COUNT(*), SUM(captured), SUM(escaped), SUM(timed_out), "
    "AVG(CASE WHEN captured THEN capture_time END) FROM trials WHERE status = 'ok' GROUP BY pursuers, evader"
)


def test_the_evader_matrix_holds_every_pursuer_against_every_evader(tmp_path):
    db = tmp_path / "m.sqlite"
    run_sweep(experiment_from_dict(MATRIX), db, jobs=1)
    table = evader_table(load_rows(db))
    cells = {(r["pursuers"], r["evader"]): r for r in table}
    expected = sql(db, CELLS)
    assert len(expected) == 6 and set(cells) == {(p, e) for p, e, *_ in expected}
    assert {r["setting"] for r in table} == {"open, max_time 8 s"}
    for p, e, n, k, esc, tout, tc in expected:
        r = cells[p, e]
        assert (r["n"], r["captured"], r["escaped"], r["timed_out"]) == (n, k, esc, tout)
        ci = binomtest(k, n).proportion_ci(confidence_level=0.95, method="wilson")
        assert (r["ci_lo"], r["ci_hi"]) == pytest.approx((ci.low, ci.high), abs=1e-9)
        assert r["tc_mean"] == (None if tc is None else pytest.approx(tc))
    assert len({r["capture_rate"] for r in table}) > 1, "the fixture should tell the evaders apart"
    image = plot_evader_matrix(table).axes[0].get_images()[0]
    pursuers, evaders = ["greedy", "oa-ecbvc"], ["gap-seeking", "static", "voronoi-centroid"]  # sorted
    expected_rates = [[cells[p, e]["capture_rate"] for e in evaders] for p in pursuers]
    assert np.asarray(image.get_array()).tolist() == expected_rates
    out = tmp_path / "report"
    assert CliRunner().invoke(cli, ["report", str(db), "--out", str(out)]).exit_code == 0
    md = (out / "report.md").read_text()
    assert "![evaders](evaders.png)" in md and (out / "evaders.png").read_bytes()[:4] == b"\x89PNG"
    r = cells["greedy", "gap-seeking"]
    tc = "—" if r["tc_mean"] is None else f"{r['tc_mean']:.1f} s"
    assert "| greedy | " in md and f"{r['capture_rate']:.0%} [{r['ci_lo']:.0%}–{r['ci_hi']:.0%}], {tc}" in md


def test_a_setting_with_one_evader_has_no_matrix():
    assert evader_table([_row("oa-ecbvc", 0, True, 3.0), _row("am", 0, True, 4.0)]) == []


PAIRED = (
    "SELECT SUM(o.capture_time), SUM(r.capture_time), COUNT(*) FROM trials o JOIN trials r "
    "ON o.seed = r.seed AND o.evader = r.evader AND r.pursuers = ? "
    "WHERE o.pursuers = ? AND o.evader = ? AND o.captured AND r.captured"
)


def test_the_matrix_pairs_every_cell_with_the_reference_by_seed(tmp_path):
    db = tmp_path / "m.sqlite"
    run_sweep(experiment_from_dict(MATRIX | {"pursuers": ["greedy", "blockade", "oavc"]}), db, jobs=1)
    table = evader_table(load_rows(db), reference="greedy")
    checked = 0
    for r in table:
        assert r["reference"] == "greedy"
        if r["pursuers"] == "greedy":
            assert r["tc_ratio"] is None
            continue
        ((other, ref, pairs),) = sql(db, PAIRED, ("greedy", r["pursuers"], r["evader"]))
        assert r["pairs"] == pairs
        if pairs:
            assert r["tc_ratio"] == pytest.approx(other / ref)
            assert r["ratio_lo"] <= r["tc_ratio"] <= r["ratio_hi"]
            checked += 1
    assert checked >= 4, "the fixture should pair some captures"
    assert plot_evader_matrix(table).axes[0].get_title().endswith("(×: Σt_c / Σt_c of greedy)")
    out = tmp_path / "report"
    result = CliRunner().invoke(cli, ["report", str(db), "--out", str(out), "--reference", "greedy"])
    assert result.exit_code == 0, result.output
    md = (out / "report.md").read_text()
    r = next(r for r in table if r["tc_ratio"] is not None)
    assert f"×{r['tc_ratio']:.2f} [{r['ratio_lo']:.2f}–{r['ratio_hi']:.2f}]" in md
    assert "Σ t_c of greedy" in md


def test_a_reference_that_never_ran_is_refused_by_name(tmp_path):
    db = tmp_path / "m.sqlite"
    run_sweep(experiment_from_dict(MATRIX | {"seeds": 1}), db, jobs=1)
    out = tmp_path / "report"
    result = CliRunner().invoke(cli, ["report", str(db), "--out", str(out), "--reference", "blockade"])
    assert result.exit_code == 2 and isinstance(result.exception, SystemExit), result.output
    assert "reference 'blockade'" in result.output and "greedy, oa-ecbvc" in result.output
    assert not out.exists(), "nothing is written for a refused report"


# --- honest reports: impossible rows are refused by name, none vanishes ------------------


def tampered(db, tmp_path, statement):
    copy = tmp_path / "tampered.sqlite"
    copy.write_bytes(db.read_bytes())
    conn = sqlite3.connect(copy)
    with conn:
        key = conn.execute("SELECT key FROM trials WHERE status = 'ok' AND collisions = 0 ORDER BY key").fetchone()[0]
        conn.execute(statement, (key,))
    conn.close()
    return copy, key


@pytest.mark.parametrize(
    "statement, why",
    [
        ("UPDATE trials SET min_pursuer_distance = -1e999 WHERE key = ?", "min_pursuer_distance is -inf"),
        ("UPDATE trials SET min_obstacle_distance = -0.5 WHERE key = ?", "min_obstacle_distance is -0.5"),
        ("UPDATE trials SET collisions = -3 WHERE key = ?", "collisions is -3"),
        ("UPDATE trials SET outcome = 'teleported' WHERE key = ?", "outcome is 'teleported'"),
        ("UPDATE trials SET status = 'weird' WHERE key = ?", "has 'weird'"),
    ],
)
@pytest.mark.parametrize("command", ["report", "export"])
def test_report_and_export_refuse_an_impossible_row_by_name(db, tmp_path, statement, why, command):
    copy, key = tampered(db, tmp_path, statement)
    out = ["--out", str(tmp_path / "out")] if command == "report" else ["--parquet", str(tmp_path / "pq")]
    if command == "export":
        pytest.importorskip("pyarrow")
    result = CliRunner().invoke(cli, [command, str(copy), *out])
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and why in lines[0] and key[:40] in lines[0], lines
    assert not (tmp_path / "out").exists() and not (tmp_path / "pq").exists()


def test_rows_of_an_unknown_status_do_not_vanish_from_the_counts(db, tmp_path):
    copy = tmp_path / "unknown.sqlite"
    copy.write_bytes(db.read_bytes())
    conn = sqlite3.connect(copy)
    with conn:
        conn.execute("UPDATE trials SET status = 'done'")
        total = conn.execute("SELECT COUNT(*) FROM trials").fetchone()[0]
    conn.close()
    result = CliRunner().invoke(cli, ["report", str(copy), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2
    assert f"{total} trials with a status neither ok nor failed" in result.stderr
