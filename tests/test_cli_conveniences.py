"""The command line's conveniences: ``python -m encircle``, ``--json`` listings, the
examples closing every ``--help``, and shell completion of scenario and strategy names."""

import json
import subprocess
import sys

import click
import pytest
from click.testing import CliRunner

from encircle.cli import cli
from encircle.strategies import strategy_names
from encircle.world import BUILTIN_SCENARIOS


def _commands(group: click.Group, prefix=()):
    for name, cmd in sorted(group.commands.items()):
        yield (*prefix, name), cmd
        if isinstance(cmd, click.Group):
            yield from _commands(cmd, (*prefix, name))


COMMANDS = list(_commands(cli))


def test_python_dash_m_is_the_same_command_line():
    out = subprocess.run(
        [sys.executable, "-m", "encircle", "scenarios"], capture_output=True, text=True, check=True
    ).stdout
    assert out == CliRunner().invoke(cli, ["scenarios"]).output
    bad = subprocess.run([sys.executable, "-m", "encircle", "run", "nowhere-such"], capture_output=True, text=True)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1 and bad.stderr.startswith("error:")


def test_scenarios_json_lists_every_builtin_with_its_parameters():
    rows = json.loads(CliRunner().invoke(cli, ["scenarios", "--json"]).output)
    assert [r["name"] for r in rows] == sorted(BUILTIN_SCENARIOS)
    for r in rows:
        spec = BUILTIN_SCENARIOS[r["name"]]
        assert r["summary"] == spec.summary and r["seeded"] == spec.seeded
        assert {k: v["default"] for k, v in r["params"].items()} == {k: v[0] for k, v in spec.params.items()}


def test_strategies_json_lists_both_sides_with_defaults():
    rows = json.loads(CliRunner().invoke(cli, ["strategies", "--json"]).output)
    for side in ("pursuer", "evader"):
        assert [r["name"] for r in rows if r["side"] == side] == list(strategy_names(side))
    oa = next(r for r in rows if r["name"] == "oa-ecbvc")
    assert oa["params"]["shrink_gain"] == 1.0


@pytest.mark.parametrize("path,cmd", COMMANDS, ids=[" ".join(p) for p, _ in COMMANDS])
def test_every_help_ends_with_examples(path, cmd):
    out = CliRunner().invoke(cli, [*path, "--help"]).output
    tail = out.rstrip().split("Examples:")[-1].strip().splitlines()
    assert "Examples:" in out and 1 <= len(tail) <= 2
    for line in tail:
        assert line.strip().startswith("encircle ") and f"encircle {path[0]}" in line


def _complete(words: list[str], incomplete: str) -> list[str]:
    """What click's shell completion offers after ``encircle WORDS INCOMPLETE``."""
    from click.shell_completion import ShellComplete

    comp = ShellComplete(cli, {}, "encircle", "_ENCIRCLE_COMPLETE")
    return [c.value for c in comp.get_completions(words, incomplete)]


def test_scenario_and_strategy_names_complete():
    assert _complete(["run"], "f") == sorted(n for n in BUILTIN_SCENARIOS if n.startswith("f"))
    assert set(_complete(["compare"], "")) >= set(BUILTIN_SCENARIOS)
    oa = [n for n in strategy_names("pursuer") if n.startswith("oa")]
    assert _complete(["run", "forest", "--pursuers"], "oa") == oa
    assert _complete(["run", "--evader"], "") == list(strategy_names("evader"))
    listed = _complete(["compare", "open", "--strategies"], "oa-ecbvc,")
    assert listed == [f"oa-ecbvc,{n}" for n in strategy_names("pursuer") if n != "oa-ecbvc"]


def test_bash_completion_script_and_answers():
    """The README's recipe: ``_ENCIRCLE_COMPLETE=bash_source encircle`` prints the script,
    and the script's call (``bash_complete``) answers with the scenario names."""
    env = {"_ENCIRCLE_COMPLETE": "bash_source"}
    script = CliRunner().invoke(cli, [], prog_name="encircle", env=env).output
    assert "_encircle_completion" in script
    env = {"_ENCIRCLE_COMPLETE": "bash_complete", "COMP_WORDS": "encircle run fo", "COMP_CWORD": "2"}
    out = CliRunner().invoke(cli, [], prog_name="encircle", env=env).output
    assert "plain,forest" in out.splitlines()
