"""What the installed package carries and how a user reaches it: the shipped recipes
(listed, copied, found by name from any directory, each one valid), a built-in written
out as a scenario file that runs the same trial, one version, ``dt`` on the built-ins,
and the extras.

CI runs this file against the wheel installed outside the checkout (``.ci/run``), so
nothing here reads the recipes through the checkout's paths: only through
:mod:`encircle.recipes` and the CLI.
"""

from __future__ import annotations

import ast
import importlib.metadata
import json
import os
import tomllib
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

import encircle
from encircle.cli import cli
from encircle.errors import InputError
from encircle.experiments.spec import experiment_from_dict, load_experiment
from encircle.recipes import KINDS, RECIPES_DIR, find_recipe, recipes
from encircle.world import BUILTIN_SCENARIOS, builtin_scenario, load_scenario

PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


def invoke(*args: str):
    return CliRunner().invoke(cli, list(args))


def one_line_error(result, *parts: str) -> str:
    assert result.exit_code == 2, result.output
    line = result.stderr.strip()
    assert len(line.splitlines()) == 1 and line.startswith("error: "), line
    for part in parts:
        assert part in line, line
    return line


# --- recipes: listed, every one valid ---------------------------------------------------


def test_every_shipped_file_is_a_listed_recipe_with_a_kind_and_a_description():
    on_disk = {
        p.relative_to(RECIPES_DIR).as_posix()
        for p in RECIPES_DIR.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and p.name != "__init__.py"
    }
    listed = json.loads(invoke("recipes", "--json").output)
    files = {f"{Path(r['name']).parent.as_posix()}/{f}".removeprefix("./") for r in listed for f in r["files"]}
    assert files == on_disk  # the model's .json travels with its .zip; nothing unlisted
    assert {"paper/fig5", "paper/fig6", "quick", "scenarios/arena", "models/evader-open", "ros/encircle.launch"} <= {
        r["name"] for r in listed
    }
    assert all(r["kind"] in KINDS and r["description"].strip() for r in listed)
    text = invoke("recipes").output.splitlines()
    assert len(text) == len(listed)
    for line, r in zip(text, listed):  # name, kind, description, in aligned columns
        assert line.split()[0] == r["name"] and r["kind"] in line and line.rstrip().endswith(r["description"])
    assert len({line.index(r["kind"], len(r["name"])) for line, r in zip(text, listed)}) == 1  # one kind column


@pytest.mark.parametrize("name", [n for n, r in recipes().items() if r.kind == "experiment"])
def test_every_shipped_experiment_loads_by_name_and_validates(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # not the checkout: the name alone must find it
    exp = load_experiment(name)  # check=True: every scenario, strategy and parameter resolves
    assert exp.source == recipes()[name].path.name and sum(g.size for g in exp.groups) > 0


@pytest.mark.parametrize("name", [n for n, r in recipes().items() if r.kind == "scenario"])
def test_every_shipped_scenario_loads_by_name(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    sc = load_scenario(name)
    assert sc.name == Path(name).name and sc.description


def test_the_shipped_arena_is_the_ros_lab_of_the_docs():
    """docs/ros.md's lab: three pursuers and the evader (four --names), differential
    drive with a turn rate, a declared error bound, obstacles and an escape window."""
    sc = load_scenario("scenarios/arena")
    assert (sc.pursuers.size, sc.evader.size, sc.dynamics) == (3, 1, "unicycle")
    assert sc.pursuers.max_turn_rate and sc.evader.max_turn_rate
    assert sc.uncertainty is not None and sc.uncertainty.error_bound > 0
    assert sc.obstacles and sc.escape is not None


def test_the_shipped_model_and_launch_file_are_there_and_readable_without_importing_them():
    from encircle.learned import read_metadata

    model = recipes()["models/evader-open"]
    assert [f.suffix for f in model.files] == [".zip", ".json"] and all(f.is_file() for f in model.files)
    assert read_metadata(model.path)["algorithm"] == "PPO"
    launch = recipes()["ros/encircle.launch"]
    tree = ast.parse(launch.path.read_text(encoding="utf-8"))
    assert "generate_launch_description" in {f.name for f in ast.walk(tree) if isinstance(f, ast.FunctionDef)}


def test_the_policy_path_of_the_shipped_experiment_is_the_shipped_model_from_anywhere(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exp = load_experiment("paper/evaders")
    paths = {dict(t.evader_params)["path"] for t in exp.trials() if t.evader == "policy"}
    assert len(paths) == 1
    (path,) = paths
    assert not Path(path).exists() and find_recipe(path, "model") is recipes()["models/evader-open"]
    # a file at that path wins over the shipped model
    Path(path).parent.mkdir(parents=True)
    Path(path).write_bytes(b"mine")
    from encircle.learned import load_policy

    with pytest.raises(InputError, match="no metadata evader-open.json beside it"):
        load_policy(path)


# --- recipes copy and name resolution ---------------------------------------------------


def test_recipes_copy_writes_the_file_refuses_to_overwrite_and_names_it(tmp_path):
    out = tmp_path / "mine"
    r = invoke("recipes", "copy", "paper/fig5", str(out))
    assert r.exit_code == 0, r.output
    written = out / "fig5.yaml"
    assert r.output.strip() == f"wrote {written}"
    assert written.read_bytes() == recipes()["paper/fig5"].path.read_bytes()
    written.write_text(written.read_text() + "# my edit\n")
    again = invoke("recipes", "copy", "paper/fig5", str(out))
    one_line_error(again, str(written), "already exists")
    assert written.read_text().endswith("# my edit\n")  # untouched
    model = invoke("recipes", "copy", "models/evader-open", str(out))
    assert model.exit_code == 0 and {p.name for p in out.iterdir()} == {"fig5.yaml", "evader-open.zip", "evader-open.json"}
    one_line_error(invoke("recipes", "copy", "paper/fig55", str(out)), "unknown recipe 'paper/fig55'", "did you mean")
    path = invoke("recipes", "path", "scenarios/arena")
    assert path.exit_code == 0 and Path(path.output.strip()) == recipes()["scenarios/arena"].path


def test_a_copied_recipe_runs_as_a_file_and_a_real_path_wins_over_the_name(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("paper").mkdir()
    mine = {"name": "mine", "scenarios": ["open"], "pursuers": ["greedy"], "seeds": 1}
    Path("paper/fig5.yaml").write_text(yaml.safe_dump(mine))
    assert load_experiment("paper/fig5.yaml").name == "mine"  # the file that is there
    assert load_experiment("paper/fig5").name == "fig5"  # no file "paper/fig5": the shipped one
    Path("scenarios").mkdir()
    Path("scenarios/arena.yaml").write_text(yaml.safe_dump(builtin_scenario("open").to_dict()))
    assert load_scenario("scenarios/arena.yaml").name == "open"
    assert load_scenario("scenarios/arena").name == "arena"


def test_commands_take_recipe_names_from_any_directory_and_unknown_names_get_near_ones(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    r = invoke("run", "scenarios/my-forest", "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["scenario"] == "my-forest"
    one_line_error(invoke("sweep", "paper/fig55", "--db", "x.sqlite"), "paper/fig55: no such file", "'paper/fig5'")
    one_line_error(invoke("sweep", "experiments/paper/fig5.yaml", "--db", "x.sqlite"), "did you mean 'paper/fig5'")
    one_line_error(invoke("run", "scenarios/arenna"), "did you mean 'scenarios/arena'")
    one_line_error(invoke("run", "arena"), "unknown scenario 'arena'", "'scenarios/arena'")
    one_line_error(invoke("run", "paper/fig5"), "'paper/fig5' is a shipped experiment, not a scenario")
    one_line_error(invoke("run", "nonexistent.yaml"), "nonexistent.yaml: no such file")
    assert not Path("x.sqlite").exists()  # refused before any database was made


def test_a_shipped_recipe_sweeps_by_name(tmp_path, monkeypatch):
    """The quick recipe's grid, two of its trials, run by name from outside the checkout."""
    monkeypatch.chdir(tmp_path)
    exp = load_experiment("quick")
    assert len(exp.trials()) == 12
    small = yaml.safe_load(recipes()["quick"].path.read_text()) | {"seeds": 1, "max_time": 2}
    Path("q.yaml").write_text(yaml.safe_dump(small | {"pursuers": ["greedy"], "scenarios": {"fig5": {"obstacles": 0}}}))
    r = invoke("sweep", "q.yaml", "--db", "q.sqlite", "--quiet", "--engine", "simulate")
    assert r.exit_code == 0, r.output
    assert "ran 1 trials" in r.stderr and "(0 failed)" in r.stderr


# --- scenarios --yaml -------------------------------------------------------------------


@pytest.mark.parametrize(
    "name,seed,params", [("fig5", 3, ["obstacles=4"]), ("multi", 0, []), ("tunnel", 0, []), ("forest", 2, ["dt=0.2"])]
)
def test_a_builtin_written_as_yaml_loads_back_to_the_same_trial(name, seed, params, tmp_path):
    path = tmp_path / f"{name}.yaml"
    args = ["scenarios", "--yaml", name, "--seed", str(seed), "--out", str(path)]
    for p in params:
        args += ["--param", p]
    r = invoke(*args)
    assert r.exit_code == 0, r.output
    assert path.read_text().startswith(f"# The built-in scenario {name}")
    kw = dict(p.split("=") for p in params)
    built = builtin_scenario(name, seed, **{k: float(v) if "." in v else int(v) for k, v in kw.items()})
    loaded = load_scenario(path)
    assert loaded.to_dict() == built.to_dict()
    a = encircle.simulate(built, seed=seed, max_time=4.0).trajectory
    b = encircle.simulate(loaded, seed=seed, max_time=4.0).trajectory
    np.testing.assert_array_equal(a.pursuers, b.pursuers)
    np.testing.assert_array_equal(a.evader, b.evader)
    assert len(a.t) > 1


def test_scenarios_yaml_to_stdout_and_its_errors():
    r = invoke("scenarios", "--yaml", "open", "--seed", "1")
    assert r.exit_code == 0
    assert yaml.safe_load(r.stdout) == builtin_scenario("open", 1).to_dict()
    one_line_error(invoke("scenarios", "--yaml", "fig55"), "unknown scenario 'fig55'", "did you mean")
    one_line_error(invoke("scenarios", "--yaml", "fig5", "--param", "obstacles=-1"), "fig5.obstacles")
    one_line_error(invoke("scenarios", "--yaml", "fig5", "--out", "x.txt"), "x.txt", ".yaml")
    one_line_error(invoke("scenarios", "--seed", "3"), "--yaml")


# --- one version, dt, extras --------------------------------------------------------------


def test_the_version_is_written_once():
    assert importlib.metadata.version("encircle") == encircle.__version__
    r = invoke("--version")
    assert r.exit_code == 0 and encircle.__version__ in r.output
    project = tomllib.loads(PYPROJECT.read_text())
    assert "version" not in project["project"] and project["project"]["dynamic"] == ["version"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "encircle.__version__"}
    # the citation names a version too: the same one
    citation = yaml.safe_load((PYPROJECT.parent / "CITATION.cff").read_text(encoding="utf-8"))
    assert str(citation["version"]) == encircle.__version__


def test_pandas_is_in_the_extra_of_load_frame():
    extras = tomllib.loads(PYPROJECT.read_text())["project"]["optional-dependencies"]
    assert any(req.startswith("pandas") for req in extras["experiments"])


@pytest.mark.parametrize("name", sorted(BUILTIN_SCENARIOS))
def test_every_builtin_takes_dt(name):
    default = builtin_scenario(name)
    sc = builtin_scenario(name, dt=default.dt / 2)
    assert sc.dt == default.dt / 2 and sc.to_dict() | {"dt": default.dt} == default.to_dict()


def test_dt_from_the_command_line_and_an_experiment_grid():
    r = invoke("run", "forest", "--param", "dt=0.05", "--max-time", "1", "--json")
    assert r.exit_code == 0, r.output
    assert json.loads(r.stdout)["steps"] == 20  # 1 s at 0.05 s, not 10 at the default 0.1 s
    one_line_error(invoke("run", "forest", "--param", "dt=0"), "forest.dt: must be positive")
    one_line_error(invoke("run", "forest", "--param", "dt=1e-9"), "max_time / dt")
    exp = experiment_from_dict({"name": "dt", "scenarios": {"open": {"dt": [0.05, 0.1]}}, "seeds": 1})
    from encircle.experiments.spec import check_names

    check_names(exp)
    assert sorted(dict(t.scenario_params)["dt"] for t in exp.trials()) == [0.05, 0.1]


# --- where the tests import encircle from ---------------------------------------------------


@pytest.mark.skipif("ENCIRCLE_EXPECT_INSTALLED_IN" not in os.environ, reason="set by .ci/run's wheel job only")
def test_encircle_is_the_installed_wheel_not_the_checkout():
    where = Path(encircle.__file__).resolve()
    assert where.is_relative_to(Path(os.environ["ENCIRCLE_EXPECT_INSTALLED_IN"]).resolve()), where
    assert not where.is_relative_to(PYPROJECT.parent), where
