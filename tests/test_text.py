"""Hostile names (rich markup, terminal escape codes, HTML, Markdown's ``|``) through
every renderer: the terminal table, the sweep's lines, report.md, compare's Markdown
table and the HTML replay (the replay's browser test is in test_viz_replay.py)."""

from __future__ import annotations

import json
import re

import pytest
import yaml
from click.testing import CliRunner

from encircle.cli import cli
from encircle.experiments.report import _markdown_table
from encircle.experiments.tables import format_summary
from encircle.text import markdown_cell, markup, output_json, printable, script_json

MARKUP = "results [/] final [bold]"
ESCAPES = "evil \x1b[31mred\x1b[0m \x07 \u202egnp.exe\x9b"
HTML = "<!--<script> </script> & <b>x</b>"
PIPE = "a | b"

SCENARIO = {
    "dt": 0.1,
    "max_time": 1.0,
    "capture_radius": 1.0,
    "world": {"xmin": 0, "ymin": 0, "xmax": 20, "ymax": 20},
    "pursuers": {"radius": 0.15, "max_speed": 1.0, "positions": [[10.5, 11.0], [13.0, 14.2], [14.1, 10.3]]},
    "evader": {"radius": 0.15, "max_speed": 0.9, "position": [12.5, 12.0]},
}


def _scenario_file(tmp_path, name: str):
    f = tmp_path / "hostile.yaml"
    f.write_text(yaml.safe_dump(SCENARIO | {"name": name, "description": name}))
    return f


def _no_raw_control(text: str) -> None:
    assert not re.search("[\x00-\x08\x0b-\x1f\x7f-\x9f\u202a-\u202e]", text), repr(text)


# -- the helpers ---------------------------------------------------------------------------


def test_printable_shows_every_control_character_as_an_escape():
    out = printable(ESCAPES)
    _no_raw_control(out)
    assert out == "evil \\x1b[31mred\\x1b[0m \\x07 \\u202egnp.exe\\x9b"
    assert printable("plain ünïcode → ok") == "plain ünïcode → ok"


def test_markup_renders_as_the_literal_text():
    from rich.console import Console

    console = Console(record=True, width=200, color_system=None)
    console.print(markup(MARKUP))
    assert console.export_text().strip() == MARKUP


def test_markdown_cell_escapes_pipes_html_and_line_breaks():
    cell = markdown_cell(f"{PIPE}\n{HTML}")
    assert "<" not in cell and ">" not in cell and "\n" not in cell
    assert re.fullmatch(r"(\\\||[^|])*", cell)  # every | escaped


def test_script_json_has_no_characters_html_parses_and_round_trips():
    data = {"name": HTML, "other": "\u2028 >"}
    text = script_json(data)
    assert not re.search("[<>&\u2028]", text)
    assert json.loads(text) == data
    with pytest.raises(ValueError):
        script_json({"x": float("nan")})


# -- the renderers -------------------------------------------------------------------------


@pytest.mark.parametrize("name", [MARKUP, ESCAPES], ids=["markup", "escapes"])
def test_run_table_prints_a_hostile_name_literally(tmp_path, name):
    res = CliRunner().invoke(cli, ["run", str(_scenario_file(tmp_path, name)), "--html", str(tmp_path / "r.html")])
    assert res.exit_code == 0, res.output
    _no_raw_control(res.output)
    assert printable(name).split()[0] in res.output
    if name == MARKUP:
        assert "results [/] final" in " ".join(res.output.split())


def test_an_error_naming_a_file_prints_no_raw_control_characters(tmp_path):
    res = CliRunner().invoke(cli, ["run", str(tmp_path / "no\x1b[2Jfile.yaml")])
    assert res.exit_code == 2
    _no_raw_control(res.output)
    assert "\\x1b[2J" in res.output


def test_sweep_lines_and_report_md_escape_the_experiment_name(tmp_path):
    exp = tmp_path / "exp.yaml"
    name = f"{MARKUP} {PIPE} {HTML} {ESCAPES}"
    exp.write_text(yaml.safe_dump({"name": name, "scenarios": ["open"], "seeds": 1, "max_time": 1}))
    db = tmp_path / "r.sqlite"
    res = CliRunner().invoke(cli, ["sweep", str(exp), "--db", str(db), "--quiet"])
    assert res.exit_code == 0, res.output
    _no_raw_control(res.output)
    assert "results [/] final" in res.output and "ran 1 trials" in res.output
    res = CliRunner().invoke(cli, ["report", str(db), "--out", str(tmp_path / "out")])
    assert res.exit_code == 0, res.output
    md = (tmp_path / "out" / "report.md").read_text()
    _no_raw_control(md)
    row = next(line for line in md.splitlines() if "results" in line)
    assert "<" not in row and ">" not in row
    assert len(re.findall(r"(?<!\\)\|", row)) == 7  # the 6 columns' separators, no more


def test_report_tables_escape_pipes_and_html_in_cells():
    table = _markdown_table([{"series": f"{PIPE} {HTML}", "n": 3}], [("series", "series"), ("n", "n")])
    row = table.splitlines()[2]
    assert len(re.findall(r"(?<!\\)\|", row)) == 3 and "<" not in row


def test_compare_markdown_escapes_html_and_pipes():
    summary = {
        "strategy": f"{PIPE} <script>", "trials": 1, "captured": 1, "capture_rate": 1.0, "capture_ci": (0.2, 1.0),
        "tc_mean": 1.0, "tc_median": 1.0, "tc_km_median": 1.0, "tc_ratio": {"ratio": None, "lo": None, "hi": None,
        "n": 0}, "encircled": 1, "te_mean": 1.0, "escapes": 0, "timeouts": 0, "collisions": 0, "d_mo_min": None,
        "d_mo_mean": None, "d_mp_min": 1.0, "d_mp_mean": 1.0, "planner_ms": 0.1,
    }  # fmt: skip
    row = format_summary([summary], "md").splitlines()[2]
    assert row.startswith("| a \\| b &lt;script&gt; |")


def test_output_json_maps_non_finite_numbers_to_null_and_names_them():
    text = output_json({"a": float("nan"), "b": [1.0, float("-inf")], "c": {"d": float("inf")}, "e": "x"})
    assert json.loads(text, parse_constant=lambda c: pytest.fail(c)) == {
        "a": None, "b": [1.0, None], "c": {"d": None}, "e": "x",
        "non_finite": {"a": "nan", "b[1]": "-inf", "c.d": "inf"},
    }  # fmt: skip
    assert output_json({"a": 1.0}) == '{"a": 1.0}'
