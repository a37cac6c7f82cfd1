"""The simulator: determinism, golden trajectories, metrics recomputed from saved runs, CLI."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import encircle
from encircle.cli import cli

GOLDEN = json.loads((Path(__file__).parent / "golden" / "trajectories.json").read_text())


@pytest.mark.parametrize("case", GOLDEN, ids=[g["scenario"] for g in GOLDEN])
def test_golden_trajectories(case):
    """Regenerate with `python tests/golden/regenerate.py` when a change is meant to alter runs."""
    sc = encircle.load_scenario(case["scenario"], seed=case["seed"], **case.get("params", {}))
    r = encircle.simulate(sc, case["pursuers"], case["evader"], seed=case["seed"])
    assert r.trajectory.steps == case["steps"]
    assert r.metrics.outcome == case["outcome"]
    np.testing.assert_allclose(r.trajectory.pursuers[case["samples"]], case["pursuer_positions"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(r.trajectory.evader[case["samples"]], case["evader_positions"], rtol=0, atol=1e-9)


@pytest.mark.parametrize("evader", ["voronoi-centroid", "random-walk"])
def test_same_seed_same_bits(evader):
    a = encircle.simulate("fig5", evader=evader, seed=11)
    b = encircle.simulate("fig5", evader=evader, seed=11)
    assert np.array_equal(a.trajectory.pursuers, b.trajectory.pursuers)
    assert np.array_equal(a.trajectory.evader, b.trajectory.evader)
    c = encircle.simulate("fig5", evader=evader, seed=12)
    assert not np.array_equal(a.trajectory.pursuers[:5], c.trajectory.pursuers[:5])


def test_saved_run_rechecks_to_the_same_metrics(tmp_path):
    r = encircle.simulate("forest")
    path = tmp_path / "run.npz"
    r.trajectory.save(path)
    with np.load(path) as z:
        assert z["t"].shape == (r.trajectory.steps + 1,)
        assert z["pursuers"].shape == (r.trajectory.steps + 1, 7, 2)
        assert z["evader"].shape == (r.trajectory.steps + 1, 2)
        assert json.loads(str(z["scenario"]))["name"] == "forest"
    again = encircle.compute_metrics(encircle.load_trajectory(path))
    mine = r.metrics.to_dict()
    theirs = again.to_dict()
    mine.pop("planner_ms_per_step"), theirs.pop("planner_ms_per_step")
    assert mine == theirs


def test_forest_default_captures_safely():
    m = encircle.simulate("forest").metrics
    assert m.captured and m.collisions == 0
    assert m.encirclement_time is not None and m.encirclement_time < m.capture_time
    assert m.min_obstacle_distance >= 0.15 - 1e-9 and m.min_pursuer_distance >= 0.3 - 1e-9


def test_capture_time_is_first_within_capture_radius():
    r = encircle.simulate("fig5", seed=2)
    t = r.trajectory
    d_c = np.linalg.norm(t.pursuers - t.evader[:, None, :], axis=2).min(axis=1)
    k = int(np.flatnonzero(d_c <= t.scenario.capture_radius)[0])
    assert k == t.steps and r.metrics.capture_time == pytest.approx(k * t.scenario.dt)


def test_escape_and_timeout_end_the_trial():
    import dataclasses

    sc = encircle.load_scenario("fig5", seed=1)
    # A slow team against a fast evader: it leaves the escape window.
    fast = dataclasses.replace(sc, evader=dataclasses.replace(sc.evader, max_speed=5.0))
    slow = dataclasses.replace(fast, pursuers=dataclasses.replace(sc.pursuers, max_speed=0.05))
    m = encircle.simulate(slow, evader="flee-nearest").metrics
    assert m.escaped and not m.captured and not m.timed_out
    m = encircle.simulate(dataclasses.replace(slow, escape=None), evader="static", max_time=2.0).metrics
    assert m.timed_out and m.steps == 20


def test_cli_run_json_save_plot(tmp_path):
    npz, png = tmp_path / "run.npz", tmp_path / "run.png"
    result = CliRunner().invoke(cli, ["run", "--json", "--save", str(npz), "--plot", str(png)])
    assert result.exit_code == 0, result.output
    out = json.loads(result.stdout)
    for key in (
        "captured", "capture_time", "encirclement_time", "escaped", "timed_out", "steps",
        "min_obstacle_distance", "min_pursuer_distance", "collisions", "encirclement_losses", "planner_ms_per_step",
    ):  # fmt: skip
        assert key in out
    assert out["scenario"] == "forest" and out["captured"] is True
    assert npz.stat().st_size > 0 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_table_and_listings():
    result = CliRunner().invoke(cli, ["run", "open", "--seed", "2", "--param", "pursuers=5"])
    assert result.exit_code == 0 and "capture_time" in result.stdout
    listing = CliRunner().invoke(cli, ["scenarios"]).stdout.splitlines()
    assert {line.split()[0] for line in listing} >= {"forest", "fig5", "open", "tunnel"}
    names = CliRunner().invoke(cli, ["strategies"]).stdout
    for name in ("oa-ecbvc", "voronoi-centroid", "flee-nearest", "random-walk", "static", "waypoints"):
        assert re.search(rf"\b{name}\b", names)


def test_waypoints_evader_follows_its_script():
    r = encircle.simulate("open", evader="waypoints", evader_params={"points": [[12.0, 12.0], [5.0, 5.0]]}, seed=0)
    assert r.metrics.steps > 0
    with pytest.raises(encircle.InputError, match="points"):
        encircle.simulate("open", evader="waypoints")


def test_scenario_params_belong_to_the_scenario_strategy():
    import dataclasses

    sc = encircle.load_scenario("fig5", seed=4)
    tuned = dataclasses.replace(sc, pursuers=dataclasses.replace(sc.pursuers, params={"shrink_gain": 3.0}))
    # Another pursuer strategy runs without inheriting oa-ecbvc's parameters...
    assert encircle.simulate(tuned, "greedy", seed=4).metrics.steps > 0
    # ...and oa-ecbvc runs with them (the scenario names no strategy: the default one).
    with pytest.raises(encircle.InputError, match="shrink_gain"):
        bad = dataclasses.replace(sc, pursuers=dataclasses.replace(sc.pursuers, params={"shrink_gain": -1.0}))
        encircle.simulate(bad, seed=4)


def test_a_trial_has_exactly_one_outcome():
    # Captured on the very sample it left the escape window: blockade vs predictive on
    # open, seed 73 (found by the evader matrix, with blockade's first defaults). The
    # capture is the outcome, and only it.
    first = {"escape_weight": 0.0, "lead_radius": False}
    m = encircle.simulate("open", "blockade", "predictive", seed=73, max_time=30.0, pursuer_params=first).metrics
    assert m.outcome == "captured"
    assert (m.captured, m.escaped, m.timed_out) == (True, False, False)
    for seed in range(6):
        m = encircle.simulate("fig5", "greedy", "flee-nearest", seed=seed, max_time=6.0).metrics
        assert [m.captured, m.escaped, m.timed_out].count(True) == 1
        assert m.outcome == ("captured" if m.captured else "escaped" if m.escaped else "timeout")
