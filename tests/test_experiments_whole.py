"""An experiment is whole or refused: before any trial runs or anything is written, every
trial passes the checks of a single ``encircle run``; otherwise exit 2 naming the first
bad trial, and no database file."""

import pytest
import yaml
from click.testing import CliRunner

from encircle.cli import cli
from encircle.errors import InputError
from encircle.experiments import trials as trials_module
from encircle.experiments.compare import compare
from encircle.experiments.spec import experiment_from_dict
from encircle.experiments.trials import check_trials

GOOD = {"scenarios": {"fig5": {"obstacles": 4}}, "pursuers": ["oa-ecbvc"], "evaders": "voronoi-centroid"}


def sweep(tmp_path, bad_group):
    """``encircle sweep`` of a good group then ``bad_group``: (exit code, stderr lines, db)."""
    spec = {"name": "mixed", "seeds": 3, "max_time": 2, **GOOD, "groups": [{}, bad_group]}
    path = tmp_path / "mixed.yaml"
    path.write_text(yaml.safe_dump(spec), encoding="utf-8")
    db = tmp_path / "mixed.sqlite"
    result = CliRunner().invoke(cli, ["sweep", str(path), "--db", str(db), "-q"])
    return result.exit_code, result.stderr.strip().splitlines(), db


@pytest.mark.parametrize(
    "group, message",
    [
        (
            {"scenarios": {"fig5": {"obstacles": 4, "sensing_range": 1}}, "dynamics": "triple"},
            'trial oa-ecbvc vs voronoi-centroid on fig5 {"obstacles": 4, "sensing_range": 1}, seed 0, dynamics '
            "triple, max_time 2.0: sensing.range: 1 m is below the safe minimum 2.3 m",
        ),
        (
            {"scenarios": "multi-fig5", "pursuers": ["oa-ecbvc", "sh"], "evaders": {"policy": {"path": "none.zip"}}},
            'trial oa-ecbvc vs policy {"path": "none.zip"} on multi-fig5, seed 0, max_time 2.0: policy.path: '
            "none.zip: no such file",
        ),
        (
            {"evaders": {"policy": {"path": "missing.zip"}}},
            'trial oa-ecbvc vs policy {"path": "missing.zip"} on fig5 {"obstacles": 4}, seed 0, max_time 2.0: '
            "policy.path: missing.zip: no such file",
        ),
    ],
)
def test_a_bad_trial_refuses_the_whole_experiment_before_anything_is_written(tmp_path, group, message):
    code, lines, db = sweep(tmp_path, group)
    assert code == 2
    assert len(lines) == 1 and lines[0].startswith(f"error: mixed.yaml: {message}"), lines
    assert not db.exists() and not list(tmp_path.glob("mixed.sqlite*"))


def test_a_trained_policy_for_another_team_size_refuses_the_experiment(tmp_path):
    pytest.importorskip("torch")
    pytest.importorskip("stable_baselines3")
    code, lines, db = sweep(tmp_path, {"scenarios": "multi-fig5", "evaders": {"policy": {"path": "models/evader-open"}}})
    assert code == 2 and len(lines) == 1
    assert "(8 pursuers, 4 obstacle slots): it was trained for another team size" in lines[0], lines
    assert not db.exists()


def test_a_damaged_policy_file_refuses_the_experiment(tmp_path):
    pytest.importorskip("torch")
    pytest.importorskip("stable_baselines3")
    damaged = tmp_path / "evader.zip"
    damaged.write_bytes(b"PK\x03\x04 not really a zip")
    (tmp_path / "evader.json").write_text(
        '{"encircle_policy": 1, "observation_size": 30, '
        '"env": {"normalize": true, "obstacle_slots": 4, "safe_actions": true, "max_time": 30.0}}',
        encoding="utf-8",
    )
    code, lines, db = sweep(tmp_path, {"scenarios": "open", "evaders": {"policy": {"path": str(damaged)}}})
    assert code == 2 and len(lines) == 1
    assert f"{damaged}: the policy model is not a readable zip archive" in lines[0]
    assert lines[0].startswith("error: mixed.yaml: trial oa-ecbvc vs policy")
    assert not db.exists()


def test_each_distinct_trial_is_set_up_once_whatever_the_seeds(monkeypatch):
    """The check is cheap: 2 strategies x 2 obstacle counts x 50 seeds is 4 set-ups, no step."""
    from encircle.sim import simulator

    calls = []
    real = simulator.prepare

    def counting(*args, **kwargs):
        calls.append(kwargs["seed"])
        return real(*args, **kwargs)

    monkeypatch.setattr(simulator, "prepare", counting)
    exp = experiment_from_dict(
        {"name": "n", "scenarios": {"fig5": {"obstacles": [0, 8]}}, "pursuers": ["oa-ecbvc", "greedy"], "seeds": 50}
    )
    check_trials(exp.trials(), "n.yaml")
    assert calls == [0, 0, 0, 0]
    assert trials_module.check_trials is check_trials


def test_compare_refuses_a_strategy_that_cannot_play_before_any_trial_runs(monkeypatch):
    def never(spec):
        raise AssertionError("a trial ran")

    monkeypatch.setattr("encircle.experiments.compare.run_trial", never)
    monkeypatch.setattr("encircle.experiments.compare.run_batched", never)
    with pytest.raises(InputError, match=r"^fig5: trial oa-ecbvc vs voronoi-centroid on fig5 .*below the safe minimum"):
        compare("fig5", ["oa-ecbvc", "greedy"], [0, 1], scenario_params={"sensing_range": 1}, dynamics="triple", jobs=1)
