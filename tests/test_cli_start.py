"""A command line that starts at once: ``--help``, the listings and shell completion
import none of numpy, numba, scipy or matplotlib (checked on the modules a fresh
interpreter imports, ``python -X importtime``, never on the clock), and the light
catalogues they read agree with the classes and layouts they describe."""

from __future__ import annotations

import dataclasses
import importlib
import os
import subprocess
import sys

import pytest

import encircle
from encircle.strategies.base import STRATEGIES
from encircle.strategies.catalogue import BUILTIN_STRATEGIES
from encircle.world.catalogue import BUILTIN_SCENARIOS

HEAVY = {"numpy", "numba", "scipy", "matplotlib"}


#: Run as ``python -c``: records every module in ``sys.modules`` at exit (importtime does not
#: see what ``importlib.import_module`` loads), then runs the command line as the
#: ``encircle`` script does, with ``sys.argv`` from the test.
_PRELUDE = """
import atexit, sys
atexit.register(lambda: sys.stderr.write("modules: " + " ".join(sorted(sys.modules)) + "\\n"))
"""


def _imported(args: list[str], env: dict[str, str] | None = None) -> tuple[set[str], str]:
    """The top-level modules ``python -X importtime ARGS`` imports (its report, and with
    ``-c`` the modules loaded at exit too), and its stdout."""
    if args[0] == "-c":
        args = ["-c", _PRELUDE + args[1], *args[2:]]
    run = subprocess.run(
        [sys.executable, "-X", "importtime", *args],
        capture_output=True,
        text=True,
        env={**os.environ, **(env or {})},
        check=True,
    )
    names = {
        line.rsplit("|", 1)[1].strip().split(".")[0]
        for line in run.stderr.splitlines()
        if line.startswith("import time:") and "|" in line
    }
    assert "encircle" in names  # the parse read the report
    for line in run.stderr.splitlines():
        if line.startswith("modules: "):
            names |= {name.split(".")[0] for name in line.split()[1:]}
    return names, run.stdout


def _main(args: list[str]) -> list[str]:
    """``python -c`` arguments that run ``encircle ARGS`` as the installed script does."""
    return ["-c", f"import sys; sys.argv = ['encircle', *{args!r}]; from encircle.cli import main; main()"]


@pytest.mark.parametrize(
    "args",
    [["--help"], ["scenarios"], ["scenarios", "--json"], ["strategies"], ["recipes"], ["run", "--help"]],
    ids=" ".join,
)
def test_light_commands_import_no_heavy_module(args):
    for form in (["-m", "encircle", *args], _main(args)):
        names, out = _imported(form)
        assert out  # it printed its message
        assert not names & HEAVY, f"encircle {' '.join(args)} imports {sorted(names & HEAVY)}"


def test_every_help_imports_no_heavy_module():
    """Every command's and sub-command's ``--help``, in one interpreter."""
    script = """
import click
from encircle.cli import cli

def paths(group, prefix=()):
    for name, cmd in sorted(group.commands.items()):
        yield (*prefix, name)
        if isinstance(cmd, click.Group):
            yield from paths(cmd, (*prefix, name))

for path in [(), *paths(cli)]:
    cli.main([*path, "--help"], prog_name="encircle", standalone_mode=False)
"""
    names, out = _imported(["-c", script])
    assert out.count("Usage: encircle") >= 14  # the group, ten commands, ros's three
    assert not names & HEAVY, f"some --help imports {sorted(names & HEAVY)}"


@pytest.mark.parametrize(
    "words,expected",
    [
        ("encircle run f", "fig5"),
        ("encircle run --pursuers o", "oa-ecbvc"),
        ("encircle run --evader ", "voronoi-centroid"),
        ("encircle compare open --strategies oa-ecbvc,", "oa-ecbvc,blockade"),
    ],
)
def test_shell_completion_imports_no_heavy_module(words, expected):
    env = {"_ENCIRCLE_COMPLETE": "bash_complete", "COMP_WORDS": words, "COMP_CWORD": str(len(words.split(" ")) - 1)}
    names, out = _imported(_main([]), env)
    assert f"plain,{expected}" in out.splitlines()
    assert not names & HEAVY, f"completing {words!r} imports {sorted(names & HEAVY)}"


def test_import_encircle_is_light_and_its_names_resolve():
    names, _ = _imported(["-c", "import encircle"])
    assert not names & HEAVY
    assert set(encircle.__all__) <= set(dir(encircle))
    for name in encircle.__all__:
        assert getattr(encircle, name) is not None
    with pytest.raises(AttributeError):
        encircle.no_such_name  # noqa: B018


@pytest.mark.parametrize("package", ["encircle", "encircle.world", "encircle.strategies"])
def test_lazy_packages_name_the_module_each_name_comes_from(package):
    module = importlib.import_module(package)
    for name, source in module._SOURCES.items():
        assert getattr(module, name) is getattr(importlib.import_module(source), name)


def test_every_builtin_strategy_class_matches_its_catalogue_entry():
    for name, spec in BUILTIN_STRATEGIES.items():
        cls = STRATEGIES[name].factory
        assert (cls.name, cls.side, cls.summary, cls.Params, cls.__module__) == (
            spec.name,
            spec.side,
            spec.summary,
            spec.params,
            spec.module,
        )
        assert dataclasses.is_dataclass(spec.params)
    # Nothing registers a built-in the catalogue does not declare (none is listed late).
    from encircle.strategies.base import _CLASSES

    own = {n for n, c in _CLASSES.items() if c.__module__.startswith("encircle.")}
    assert own == set(BUILTIN_STRATEGIES)


def test_every_builtin_scenario_has_its_layout():
    from encircle.world.builtin import LAYOUTS

    assert set(LAYOUTS) == set(BUILTIN_SCENARIOS)
    assert BUILTIN_SCENARIOS["open"](seed=2).name == "open"


def test_scenarios_line_up_their_summaries():
    _, out = _imported(_main(["scenarios"]))
    rows = [line for line in out.splitlines() if not line.startswith("every scenario")]
    names = sorted(BUILTIN_SCENARIOS)
    assert [row.split(" ", 1)[0] for row in rows] == names
    column = max(map(len, names)) + 1
    for row, name in zip(rows, names):
        assert row[column - 1] == " " and row[column] != " "
        assert row[column:].startswith(BUILTIN_SCENARIOS[name].summary)
