"""Research output ready to paste: compare's Markdown / CSV / LaTeX tables read back to
the numbers of ``--json``; report.md's tables are valid Markdown; figures as PDF and SVG;
the Kaplan–Meier capture-time estimate against scipy and a hand case; load_frame."""

import csv
import io
import json
import math
import re

import numpy as np
import pytest
from click.testing import CliRunner
from scipy import stats

from encircle.cli import cli
from encircle.experiments.spec import experiment_from_dict
from encircle.experiments.stats import kaplan_meier, km_quantile
from encircle.experiments.sweep import run_sweep
from encircle.experiments.tables import COLUMNS, ROUNDING, summary_records

COMPARE = ["compare", "open", "--strategies", "oa-ecbvc,greedy", "--seeds", "0:4", "--max-time", "8", "--jobs", "1"]


@pytest.fixture(scope="module")
def comparison():
    runner = CliRunner()
    out = runner.invoke(cli, [*COMPARE, "--json"])
    assert out.exit_code == 0, out.output
    summary = json.loads(out.stdout)["summary"]
    tables = {}
    for fmt in ("md", "csv", "latex"):
        r = runner.invoke(cli, [*COMPARE, "--format", fmt])
        assert r.exit_code == 0, r.output
        tables[fmt] = r.output
    return summary_records(summary), tables


def _value(text: str, missing: str):
    if text == missing:
        return None
    try:
        return int(text)
    except ValueError:
        try:
            return float(text)
        except ValueError:
            return text


def _compare_numbers(records, rows, rounded=False):
    """``rows``: parsed records; every value equal to the JSON's (``rounded``: to the
    column's :data:`ROUNDING`, and written with no more digits than it), timing columns aside."""
    assert len(rows) == len(records)
    for want, got in zip(records, rows):
        for name, _ in COLUMNS:
            if name == "planner_ms":  # wall-clock: differs between the two runs
                continue
            w, g = want[name], got[name]
            if rounded and isinstance(w, float) and math.isfinite(w):
                w = float(format(w, ROUNDING[name]))
            assert g == w or (isinstance(w, float) and isinstance(g, float) and math.isnan(w) and math.isnan(g)), name


def test_markdown_and_latex_round_every_float_column_and_csv_does_not(comparison):
    records, tables = comparison
    floats = {n for r in records for n, v in r.items() if isinstance(v, float) and math.isfinite(v)}
    assert floats <= set(ROUNDING), floats - set(ROUNDING)
    long = re.compile(r"\d\.\d{5,}")  # 5 or more decimals

    def unrounded(text: str) -> list[str]:
        """Numbers with 5 or more decimals and more than 3 significant digits (the planner's
        milliseconds keep 3 significant digits, so 0.00688 is rounded)."""
        return [m for m in long.findall(text) if len(m.replace(".", "").lstrip("0")) > 3]

    assert not unrounded(tables["md"]) and not unrounded(tables["latex"])
    assert unrounded(tables["csv"])  # the same comparison's exact numbers do have them


def test_csv_reads_back_to_the_json_numbers(comparison):
    records, tables = comparison
    rows = list(csv.DictReader(io.StringIO(tables["csv"])))
    assert list(rows[0]) == [n for n, _ in COLUMNS]
    _compare_numbers(records, [{k: _value(v, "") for k, v in r.items()} for r in rows])


def _md_rows(text: str) -> list[list[str]]:
    lines = [ln for ln in text.splitlines() if ln.startswith("|")]
    cells = [[c.strip() for c in ln.strip().strip("|").split("|")] for ln in lines]
    assert all(re.fullmatch(r"-{3,}", c) for c in cells[1]), "separator row"
    assert len({len(c) for c in cells}) == 1, "every row as wide as the header"
    return cells


def test_markdown_reads_back_to_the_rounded_json_numbers(comparison):
    records, tables = comparison
    header, _, *body = _md_rows(tables["md"])
    _compare_numbers(records, [{h: _value(c, "—") for h, c in zip(header, row)} for row in body], rounded=True)


def test_latex_reads_back_to_the_rounded_json_numbers(comparison):
    records, tables = comparison
    text = tables["latex"]
    assert text.startswith(r"\begin{table}") and r"\end{tabular}" in text
    body = text.split(r"\hline")[1:3]
    header = [h.strip().replace(r"\_", "_") for h in body[0].strip().removesuffix(r"\\").split("&")]
    assert header == [n for n, _ in COLUMNS]
    rows = [ln.strip().removesuffix(r"\\").split("&") for ln in body[1].strip().splitlines()]
    parsed = [{h: _value(c.strip().replace(r"\_", "_"), "--") for h, c in zip(header, r)} for r in rows]
    _compare_numbers(records, parsed, rounded=True)


def test_format_and_json_together_is_a_one_line_error():
    r = CliRunner().invoke(cli, [*COMPARE, "--json", "--format", "csv"])
    assert r.exit_code == 2 and r.output.strip().startswith("error: --format csv") and r.output.count("\n") == 1


# --- Kaplan–Meier ----------------------------------------------------------------------


def test_kaplan_meier_by_hand():
    # 5 trials: captures at 2, 4, 4; censored at 3 and at the end (inf).
    t, survival = kaplan_meier([2.0, 3.0, 4.0, 4.0, math.inf], [True, False, True, True, False])
    assert t.tolist() == [2.0, 4.0]
    # S(2) = 4/5; at 4, 3 at risk (3 censored left), 2 events: S = 4/5 · 1/3.
    np.testing.assert_allclose(survival, [0.8, 0.8 / 3])
    assert km_quantile([2.0, 3.0, 4.0, 4.0, math.inf], [True, False, True, True, False]) == 4.0
    # Half the trials or more never captured: no median.
    assert math.isnan(km_quantile([1.0, math.inf, math.inf], [True, False, False]))


@pytest.mark.parametrize("seed", range(5))
def test_kaplan_meier_matches_scipy_ecdf_on_censored_data(seed):
    rng = np.random.default_rng(seed)
    n = 40
    event = np.round(rng.exponential(10.0, n), 1)  # ties on purpose
    censor = np.round(rng.uniform(0.0, 25.0, n), 1)
    observed = event <= censor
    times = np.where(observed, event, censor)
    t, survival = kaplan_meier(times, observed)
    ref = stats.ecdf(stats.CensoredData(uncensored=times[observed], right=times[~observed]))
    np.testing.assert_allclose(survival, ref.sf.evaluate(t), rtol=1e-12)
    # The median: the first event time where the ECDF reaches one half.
    cdf = 1.0 - ref.sf.evaluate(ref.sf.quantiles)
    hit = np.nonzero(cdf >= 0.5 - 1e-12)[0]
    want = float(ref.sf.quantiles[hit[0]]) if hit.size else math.nan
    got = km_quantile(times, observed)
    assert got == want or (math.isnan(got) and math.isnan(want))


def test_compare_summary_has_the_censored_median():
    from encircle.experiments.compare import summarise

    rows = [
        {"captured": c, "capture_time": t, "encirclement_time": None, "escaped": False, "timed_out": not c,
         "collisions": 0, "min_obstacle_distance": None, "min_pursuer_distance": 1.0, "planner_ms_per_step": 0.1}
        for c, t in [(True, 3.0), (False, None), (False, None), (True, 5.0)]
    ]
    (s,) = summarise({"x": rows})
    assert s["tc_median"] == 4.0 and s["tc_km_median"] == 5.0  # the captures' median flatters
    (s,) = summarise({"x": rows[:3]})
    assert s["tc_km_median"] is None


# --- the report ------------------------------------------------------------------------


@pytest.fixture(scope="module")
def db(tmp_path_factory):
    path = tmp_path_factory.mktemp("outputs") / "r.sqlite"
    spec = {"name": "outputs", "scenarios": {"fig5": {"obstacles": [0, 4]}}, "pursuers": ["oa-ecbvc"], "seeds": 2,
            "max_time": 6}
    run_sweep(experiment_from_dict(spec), path, jobs=1)
    return path


@pytest.mark.parametrize("fmt,magic", [("svg", b"<?xml"), ("pdf", b"%PDF")])
def test_report_figures_as_pdf_and_svg_with_valid_markdown(db, tmp_path, fmt, magic):
    out = tmp_path / fmt
    r = CliRunner().invoke(cli, ["report", str(db), "--out", str(out), "--format", fmt])
    assert r.exit_code == 0, r.output
    figures = sorted(out.glob(f"*.{fmt}"))
    assert figures and all(p.read_bytes().startswith(magic) for p in figures)
    md = (out / "report.md").read_text()
    assert f"({figures[0].name})" in md
    blocks = re.findall(r"(?:^\|.*\|\n)+", md, flags=re.MULTILINE)
    assert blocks
    for block in blocks:
        _md_rows(block)


def test_load_frame(db):
    pd = pytest.importorskip("pandas", reason="pandas is optional: pip install pandas")
    from encircle.experiments import load_frame
    from encircle.experiments.report import load_rows

    frame = load_frame(db)
    rows = load_rows(db)
    assert isinstance(frame, pd.DataFrame) and len(frame) == len(rows) == 4
    assert frame["captured"].tolist() == [r["captured"] for r in rows]
    assert frame["seed"].tolist() == [r["seed"] for r in rows]


def test_load_frame_missing_database_is_an_input_error(tmp_path):
    from encircle.errors import InputError
    from encircle.experiments import load_frame

    with pytest.raises(InputError, match="no such results database"):
        load_frame(tmp_path / "none.sqlite")
