"""``encircle compare``: seeds, parameter routing, pairing, plug-ins, parallel runs, CLI."""

import json
from dataclasses import dataclass

import numpy as np
import pytest
from click.testing import CliRunner

import encircle
from encircle.cli import cli
from encircle.commands.compare import route_params
from encircle.errors import InputError
from encircle.experiments.compare import compare, parse_seeds
from encircle.strategies import STRATEGIES
from encircle.strategies.safety import ProjectedPursuer, step_toward

TIMING = {"wall_time_s", "sim_time_s", "planner_ms_per_step"}

WALL = """
name: wall
dt: 0.1
max_time: 6.0
capture_radius: 0.5
world: {xmin: -10, ymin: -10, xmax: 20, ymax: 10}
pursuers: {radius: 0.15, max_speed: 1.0, positions: [[2.0, -0.5], [2.0, 0.5]]}
evader: {radius: 0.15, max_speed: 0.1, position: [8.0, 0.0]}
obstacles:
  - [[4, -3], [5, -3], [5, 3], [4, 3]]
"""


def test_parse_seeds():
    assert parse_seeds("0:5") == [0, 1, 2, 3, 4]
    assert parse_seeds("3,1,7") == [3, 1, 7]
    assert parse_seeds("0:10:4, 20") == [0, 4, 8, 20]
    for bad in ("", "a", "5:2", "1,1", "0:4:0", "-1", "1:2:3:4"):
        with pytest.raises(InputError, match=f"^seeds {bad!r}: "):
            parse_seeds(bad)


def test_route_params():
    names = ["oa-ecbvc", "oavc", "sh", "greedy"]
    sc, p, e = route_params(
        (
            "obstacles=8",
            "shrink_gain=1.5",
            "sigma=0.5",
            "safe=false",
            "oa-ecbvc.loss_hysteresis=0.1",
            "evader.turn_sigma=0.2",
        ),
        {"obstacles": 16, "pursuers": 4},
        names,
        "random-walk",
    )
    assert sc == {"obstacles": 8}
    assert p == {
        "oa-ecbvc": {"shrink_gain": 1.5, "loss_hysteresis": 0.1},
        "oavc": {"sigma": 0.5},
        "sh": {"safe": False},
        "greedy": {"safe": False},
    }
    assert e == {"turn_sigma": 0.2}
    for bad, match in [
        ("nonsense=1", "unknown parameter"),
        ("sh.sigma=1", "sh has no parameter 'sigma'"),
        ("sigma", "expected KEY=VALUE"),
        ("oops.sigma=1", "unknown prefix"),
    ]:
        with pytest.raises(InputError, match=match):
            route_params((bad,), {"obstacles": 16}, names, "random-walk")


def _strip(row):
    return {k: v for k, v in row.items() if k not in TIMING}


def test_compare_pairs_every_strategy_on_the_same_trials():
    seeds = [0, 3]
    result = compare("open", ["greedy", "am"], seeds, jobs=1, max_time=30.0)
    assert result.seeds == (0, 3)
    for name in ("greedy", "am"):
        for seed, row in zip(seeds, result.trials[name]):
            direct = encircle.simulate("open", name, seed=seed, max_time=30.0).metrics.to_dict()
            assert _strip(row) == _strip(direct) | {"seed": seed}
    s_ref, s_am = result.summary
    assert s_ref["tc_ratio"] == {"ratio": 1.0, "lo": 1.0, "hi": 1.0, "n": s_ref["captured"]}
    pairs = zip(result.trials["greedy"], result.trials["am"])
    both = [(a["capture_time"], b["capture_time"]) for a, b in pairs if a["captured"] and b["captured"]]
    assert s_am["tc_ratio"]["n"] == len(both)
    if both:
        assert s_am["tc_ratio"]["ratio"] == pytest.approx(sum(b for _, b in both) / sum(a for a, _ in both))
    tcs = [r["capture_time"] for r in result.trials["am"] if r["captured"]]
    assert s_am["captured"] == len(tcs) and s_am["tc_median"] == (np.median(tcs) if tcs else None)


def test_a_users_strategy_registered_at_run_time_is_compared_by_name():
    @encircle.register
    class HalfSpeed(ProjectedPursuer):
        """Straight at the evader at half speed (made safe by the projection)."""

        name = "test-half-speed"
        summary = "half-speed greedy"

        @dataclass(frozen=True)
        class Params(ProjectedPursuer.Params):
            fraction: float = 0.5

        def desired(self, obs):
            return step_toward(obs.pursuers, obs.evader[None, :], self.params.fraction * self._reach)

    try:
        result = compare(
            "open",
            ["greedy", "test-half-speed"],
            [1, 2],
            evader="static",
            pursuer_params={"test-half-speed": {"fraction": 0.5}},
            jobs=1,
            max_time=30.0,
        )
        greedy, half = result.summary
        assert greedy["captured"] == half["captured"] == 2
        # Against a static evader, half speed takes about twice as long.
        assert 1.6 < half["tc_ratio"]["ratio"] < 2.2
        assert half["collisions"] == 0
    finally:
        del STRATEGIES["test-half-speed"]


def test_horizon_movers_get_a_lookahead_and_unsafe_is_recorded():
    result = compare("open", ["oa-ecbvc", "greedy"], [0], dynamics="triple", unsafe=True, jobs=1, max_time=1.0)
    assert result.pursuer_params == {"oa-ecbvc": {}, "greedy": {"lookahead": 1.0, "safe": False}}
    kept = compare(
        "open", ["greedy"], [0], pursuer_params={"greedy": {"lookahead": 0.3}}, dynamics="triple", jobs=1, max_time=1.0
    )
    assert kept.pursuer_params["greedy"] == {"lookahead": 0.3}
    single = compare("open", ["greedy"], [0], jobs=1, max_time=1.0)
    assert single.pursuer_params["greedy"] == {}


def test_parallel_runs_give_the_same_trials():
    kw = {"max_time": 15.0, "scenario_params": {"obstacles": 6}}
    one = compare("fig5", ["oa-ecbvc", "sh"], [4, 5, 6], jobs=1, **kw)
    two = compare("fig5", ["oa-ecbvc", "sh"], [4, 5, 6], jobs=2, **kw)
    for name in one.trials:
        assert [_strip(r) for r in one.trials[name]] == [_strip(r) for r in two.trials[name]]


def test_the_batched_engine_gives_the_same_trials_and_summary():
    kw = {"max_time": 20.0, "scenario_params": {"obstacles": 8}, "evader": "flee-nearest"}
    names = ["oa-ecbvc", "oavc", "greedy", "am", "blockade"]  # blockade: not covered, runs through simulate
    batched = compare("fig5", names, range(10, 22), jobs=2, engine="auto", **kw)
    simulated = compare("fig5", names, range(10, 22), jobs=2, engine="simulate", **kw)
    for name in names:
        assert [_strip(r) for r in batched.trials[name]] == [_strip(r) for r in simulated.trials[name]], name
    timing = {"planner_ms"}
    assert [{k: v for k, v in s.items() if k not in timing} for s in batched.summary] == [
        {k: v for k, v in s.items() if k not in timing} for s in simulated.summary
    ]
    with pytest.raises(InputError, match="engine batch: trial blockade vs flee-nearest"):
        compare("fig5", ["oa-ecbvc", "blockade"], [0], jobs=1, engine="batch", **kw)


def _run(args):
    return CliRunner().invoke(cli, ["compare", *args])


def test_cli_json_and_table():
    out = _run(
        ["open", "--strategies", "oa-ecbvc,greedy", "--seeds", "0,1", "--jobs", "1", "--max-time", "20", "--json"]
    )
    assert out.exit_code == 0, out.output
    data = json.loads(out.stdout)
    assert data["strategies"] == ["oa-ecbvc", "greedy"] and data["seeds"] == [0, 1]
    assert [s["strategy"] for s in data["summary"]] == ["oa-ecbvc", "greedy"]
    assert len(data["trials"]["greedy"]) == 2
    for key in ("capture_rate", "capture_ci", "tc_mean", "tc_median", "tc_ratio", "encirclement_rate", "te_mean",
                "escapes", "timeouts", "collisions", "d_mo_min", "d_mp_min", "planner_ms"):
        assert key in data["summary"][1]
    table = _run(["open", "--strategies", "oa-ecbvc,greedy", "--seeds", "0", "--jobs", "1", "--max-time", "20"])
    assert table.exit_code == 0
    assert "capture rate" in table.output and "t_c ratio vs oa-ecbvc" in table.output and "t_c mean [s]" in table.output


def test_cli_unsafe_reports_the_raw_laws_collisions(tmp_path):
    path = tmp_path / "wall.yaml"
    path.write_text(WALL)
    base = [str(path), "--strategies", "greedy,sh", "--seeds", "0", "--evader", "static", "--jobs", "1", "--json"]
    safe = json.loads(_run(base).stdout)
    raw = json.loads(_run([*base, "--unsafe"]).stdout)
    assert [s["collisions"] for s in safe["summary"]] == [0, 0]
    assert raw["unsafe"] and all(s["collisions"] > 0 for s in raw["summary"])


@pytest.mark.parametrize(
    "args, message",
    [
        (["open", "--strategies", "oa-ecbvc,grdy"], "unknown pursuer strategy 'grdy'; did you mean 'greedy'"),
        (["open", "--strategies", "oa-ecbvc,oa-ecbvc"], "appears twice"),
        (["open", "--seeds", "9:3"], "--seeds"),
        (["open", "--param", "sigmaa=1"], "did you mean 'sigma'"),
        (["open", "--param", "obstacles=3"], "obstacles"),
        (["open", "--evader", "ghost"], "unknown evader strategy 'ghost'"),
        (["open", "--dynamics", "warp"], "--dynamics: unknown model 'warp'"),
        (["open", "--jobs", "0"], "--jobs"),
        (["open", "--max-time", "-1"], "--max-time"),
        (["nowhere"], "nowhere"),
        (["open", "--param", "sh.gain=-1"], "gain"),
    ],
)
def test_cli_bad_input_is_one_line_and_exit_2(args, message):
    out = _run([*args, "--seeds", "0"] if "--seeds" not in args else args)
    assert out.exit_code == 2, out.output
    lines = out.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], out.output


def test_under_the_batched_engine_each_strategy_reports_its_own_planner_cost(monkeypatch):
    """Issue 23: the batch timed all strategies as one chunk, so every strategy showed the
    same planner_ms. Each chunk now holds one strategy, timed on its own."""
    import encircle.batch

    real, chunks = encircle.batch.run_batch, []

    def recording(trials, **kw):
        chunks.append({t.pursuers for t in trials})
        return real(trials, **kw)

    monkeypatch.setattr(encircle.batch, "run_batch", recording)
    names = ["oa-ecbvc", "oavc", "greedy"]
    result = compare("fig5", names, range(3), scenario_params={"obstacles": 16}, jobs=1, max_time=5.0, engine="batch")
    assert sorted(map(sorted, chunks)) == [[n] for n in sorted(names)]
    planner = [s["planner_ms"] for s in result.summary]
    assert all(p is not None and p > 0 for p in planner) and len(set(planner)) == 3
    for name in names:  # one chunk's time per step: the same for each of a strategy's trials
        assert len({r["planner_ms_per_step"] for r in result.trials[name]}) == 1
