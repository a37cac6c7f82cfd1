"""Experiment files: expansion into trials, validation naming the key, the shipped recipes."""

from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

from encircle.cli import cli
from encircle.errors import InputError
from encircle.experiments.spec import experiment_from_dict, load_experiment
from encircle.experiments.trials import TrialSpec



def write(tmp_path, data, name="exp.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


BASE = {
    "name": "small",
    "scenarios": {"fig5": {"obstacles": {"from": 0, "to": 8, "step": 4}}},
    "pursuers": {"oa-ecbvc": {"shrink_gain": [1.0, 1.5]}, "greedy": None},
    "seeds": {"from": 3, "to": 5},
    "max_time": 30,
}


def test_expansion_is_the_cartesian_product_in_file_order():
    exp = experiment_from_dict(BASE)
    trials = exp.trials()
    # 3 obstacle counts × (2 gains of oa-ecbvc + greedy) × 3 seeds
    assert len(trials) == 3 * 3 * 3
    assert len({t.key for t in trials}) == len(trials)
    assert trials[0] == TrialSpec.make(
        "fig5", 3, "oa-ecbvc", scenario_params={"obstacles": 0}, pursuer_params={"shrink_gain": 1.0}, max_time=30.0
    )
    assert {t.seed for t in trials} == {3, 4, 5}
    assert {dict(t.scenario_params)["obstacles"] for t in trials} == {0, 4, 8}
    assert sum(t.pursuers == "greedy" for t in trials) == 9
    assert all(t.evader == "voronoi-centroid" and t.dynamics is None for t in trials)


def test_groups_inherit_and_override_and_duplicates_count_once():
    data = {
        "name": "g",
        "seeds": 2,
        "groups": [
            {"scenarios": {"fig5": {"obstacles": 4}}, "pursuers": ["oa-ecbvc", "oavc"]},
            {"scenarios": ["open"], "pursuers": ["oa-ecbvc", "sh"], "seeds": [7], "dynamics": "single"},
            {"scenarios": {"fig5": {"obstacles": 4}}, "pursuers": ["oa-ecbvc"]},  # all already in group 0
        ],
    }
    trials = experiment_from_dict(data).trials()
    assert len(trials) == 2 * 2 + 2 * 1
    assert {(t.scenario, t.pursuers, t.seed) for t in trials if t.scenario == "open"} == {
        ("open", "oa-ecbvc", 7),
        ("open", "sh", 7),
    }
    assert all(t.dynamics == "single" for t in trials if t.scenario == "open")


def test_hash_follows_the_trials_not_the_layout():
    a = experiment_from_dict(BASE)
    b = experiment_from_dict(dict(reversed(list(BASE.items()))))
    c = experiment_from_dict(BASE | {"seeds": {"from": 3, "to": 6}})
    assert a.hash == b.hash != c.hash


@pytest.mark.parametrize(
    "change, message",
    [
        ({"seed": 3}, "seed: unknown key; did you mean 'seeds'?"),
        ({"name": ""}, "name:"),
        ({"seeds": {"from": 5, "to": 3}}, "seeds.to: must be >= from"),
        ({"seeds": {"from": 0, "to": 9, "step": 0}}, "seeds.step: must be positive"),
        ({"seeds": {"from": 0, "upto": 9}}, "seeds.upto: unknown key"),
        ({"seeds": [0, 1.5]}, "seeds: seeds must be non-negative integers"),
        ({"seeds": 0}, "seeds: a count of seeds must be >= 1"),
        ({"seeds": None}, "seeds: missing required key"),
        ({"scenarios": {"fig5": {"obstacles": {"from": 8, "to": 0}}}}, "scenarios.fig5.obstacles.to"),
        ({"scenarios": {"fig5": {"obstacles": []}}}, "scenarios.fig5.obstacles: empty list"),
        ({"max_time": -1}, "max_time: must be positive"),
        ({"pursuers": 3}, "pursuers: expected a name"),
        ({"groups": [{"scenario": ["open"]}]}, "groups[0].scenario: unknown key; did you mean 'scenarios'?"),
    ],
)
def test_structural_errors_name_the_key(change, message):
    with pytest.raises(InputError) as err:
        experiment_from_dict(BASE | change, source="exp.yaml")
    assert str(err.value).startswith("exp.yaml: ")
    assert message in str(err.value)


@pytest.mark.parametrize(
    "change, message",
    [
        ({"pursuers": ["oa-ecbvc", "ovac"]}, "pursuers: unknown pursuer strategy 'ovac'; did you mean 'oavc'"),
        ({"evaders": ["oa-ecbvc"]}, "evaders: unknown evader strategy 'oa-ecbvc'"),
        (
            {"pursuers": {"oa-ecbvc": {"shrink_gian": 1.0}}},
            "pursuers.oa-ecbvc.shrink_gian: unknown parameter; did you mean 'shrink_gain'",
        ),
        ({"pursuers": {"oa-ecbvc": {"shrink_gain": "fast"}}}, "pursuers.oa-ecbvc.shrink_gain: expected a number"),
        (
            {"scenarios": {"fig5": {"obstacle": 3}}},
            "scenarios.fig5.obstacle: unknown parameter; did you mean 'obstacles'?",
        ),
        ({"scenarios": {"fig5": {"obstacles": -2}}}, "scenarios.fig5.obstacles: expected a non-negative integer"),
        ({"scenarios": ["forrest"]}, "did you mean 'forest'"),
        ({"scenarios": ["missing/scene.yaml"]}, "scene.yaml: no such file"),
        ({"dynamics": "teleport"}, "dynamics: unknown model 'teleport'"),
    ],
)
def test_name_errors_name_the_key(tmp_path, change, message):
    path = write(tmp_path, BASE | change)
    with pytest.raises(InputError) as err:
        load_experiment(path)
    assert str(err.value).startswith("exp.yaml: ")
    assert message in str(err.value)


def test_scenario_files_resolve_next_to_the_experiment(tmp_path):
    scene = {
        "name": "tiny",
        "dt": 0.1,
        "max_time": 20.0,
        "capture_radius": 0.5,
        "world": {"xmin": 0, "ymin": 0, "xmax": 10, "ymax": 10},
        "pursuers": {"radius": 0.15, "max_speed": 1.0, "positions": [[1, 1], [3, 1], [2, 3]]},
        "evader": {"radius": 0.15, "max_speed": 0.9, "position": [2, 1.8]},
    }
    (tmp_path / "scenes").mkdir()
    (tmp_path / "scenes" / "tiny.yaml").write_text(yaml.safe_dump(scene))
    exp = load_experiment(write(tmp_path, {"name": "f", "scenarios": ["scenes/tiny.yaml"], "seeds": 1}))
    (trial,) = exp.trials()
    assert Path(trial.scenario) == (tmp_path / "scenes" / "tiny.yaml").resolve()


def test_cli_rejects_a_bad_experiment_with_one_line(tmp_path):
    path = write(tmp_path, BASE | {"seeds": {"from": 2, "to": 1}})
    result = CliRunner().invoke(cli, ["sweep", str(path), "--db", str(tmp_path / "r.sqlite")])
    assert result.exit_code == 2
    assert result.output.strip().splitlines() == ["error: exp.yaml: seeds.to: must be >= from (2), got 1"]
    assert not (tmp_path / "r.sqlite").exists()


EXPECTED = {
    # recipe: (trials, pursuer strategies, seeds)
    "fig4b": (9 * 40, {"oa-ecbvc"}, 40),
    "fig5": (9 * 2 * 40, {"oa-ecbvc", "oavc"}, 40),
    "fig6": (2 * 2 * 40, {"oa-ecbvc", "oavc", "sh"}, 40),
    "fig4b-200": (9 * 200, {"oa-ecbvc"}, 200),
    "fig5-200": (9 * 2 * 200, {"oa-ecbvc", "oavc"}, 200),
    "fig6-200": (2 * 2 * 200, {"oa-ecbvc", "oavc", "sh"}, 200),
}


@pytest.mark.parametrize("recipe", sorted(EXPECTED))
def test_recipes_validate_and_have_the_papers_grid(recipe):
    exp = load_experiment(f"paper/{recipe}")  # the shipped recipe; every name in it resolves
    n, strategies, seeds = EXPECTED[recipe]
    trials = exp.trials()
    assert exp.name == recipe and len(trials) == n
    assert {t.pursuers for t in trials} == strategies
    assert {t.seed for t in trials} == set(range(seeds))
    if recipe.startswith(("fig4b", "fig5")):
        assert {dict(t.scenario_params)["obstacles"] for t in trials} == set(range(0, 33, 4))
    else:
        pairs = {(t.scenario, dict(t.scenario_params).get("obstacles"), t.pursuers) for t in trials}
        assert pairs == {
            ("fig5", 16, "oa-ecbvc"),
            ("fig5", 16, "oavc"),
            ("open", None, "oa-ecbvc"),
            ("open", None, "sh"),
        }


def test_a_key_given_twice_in_an_experiment_file_is_an_error_naming_it(tmp_path):
    f = tmp_path / "twice.yaml"
    f.write_text("name: a\nscenarios: [open]\nseeds: {from: 0, to: 3, to: 9}\nmax_time: 1e1\n")
    with pytest.raises(InputError, match=r"twice\.yaml: duplicate key 'to' \(line 3\)"):
        load_experiment(f)
    f.write_text("name: a\nscenarios: [open]\nseeds: 2\nmax_time: 1e1\n")
    assert {t.max_time for t in load_experiment(f).trials()} == {10.0}
