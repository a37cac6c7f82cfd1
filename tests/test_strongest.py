"""Issue 11: the smarter evaders stay in their own cell, the helpers of ``blockade`` match
closed-form oracles, and the new built-in scenarios are deterministic."""

import math

import numpy as np
import pytest
import shapely
from scenes import random_scene

import encircle
from encircle.core import DEFAULT_PURSUERS, observe
from encircle.errors import InputError
from encircle.strategies import make_strategy, strategy_names
from encircle.strategies.blockade import dominance_radii, escape_gradient, gap_turns, intercept_times, window_room
from encircle.strategies.smart_evaders import widest_gap
from encircle.world import builtin_scenario
from encircle.world.scene import Scene

TOL = 1e-9


def test_the_new_strategies_are_registered():
    assert {"gap-seeking", "predictive"} <= set(strategy_names("evader"))
    assert "blockade" in strategy_names("pursuer")
    assert DEFAULT_PURSUERS == "oa-ecbvc"  # the paper's method stays the default


@pytest.mark.parametrize("name", ["gap-seeking", "predictive"])
def test_smart_evaders_stay_in_their_own_cell_and_clear_of_obstacles(name):
    for seed in range(6):
        rng = np.random.default_rng(70 + seed)
        sc = random_scene(
            rng, 3 + seed % 4, 10 + 3 * seed, origin=[(0.0, 0.0), (1e4, -1e4)][seed % 2], side=10.0, max_time=2.0
        )
        scene = Scene.from_scenario(sc)
        evader = make_strategy(name, "evader")
        evader.reset(scene, np.random.default_rng(seed))
        result = encircle.simulate(sc, "oa-ecbvc", name, seed=seed)
        traj = result.trajectory
        for t in range(0, traj.steps, 3):  # the plan of a recorded state keeps its goal in the cell
            obs = observe(0.1 * t, t, traj.pursuers[t], traj.evader[t])
            plan = evader.plan(obs)
            cell = shapely.Polygon(plan.cell_polygon(0))
            assert cell.buffer(1e-7 * max(1.0, abs(obs.evader).max())).covers(shapely.Point(plan.goals[0]))
        e = shapely.points(traj.evader)
        for poly in sc.obstacles:
            assert (shapely.distance(e, shapely.Polygon(poly)) - sc.evader.radii[0]).min() >= -TOL


def test_widest_gap_is_the_longest_hull_edge_and_points_out():
    square = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 1.0], [0.0, 1.0], [2.0, 0.5]])
    mid, normal = widest_gap(square, np.array([2.0, 0.5]))
    assert mid[1] in (0.0, 1.0) and mid[0] == pytest.approx(2.0)
    assert normal @ (mid - np.array([2.0, 0.5])) > 0  # outward


def test_gap_seeking_runs_away_from_the_hull_when_outside_it():
    sc = random_scene(np.random.default_rng(3), 3, 0, side=30.0, max_time=0.5)
    evader = make_strategy("gap-seeking", "evader")
    evader.reset(Scene.from_scenario(sc), np.random.default_rng(0))
    pursuers = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    obs = observe(0.0, 0, pursuers, np.array([3.0, 3.0]))
    step = evader.plan(obs).goals[0] - obs.evader
    assert step / np.hypot(*step) == pytest.approx(np.array([1.0, 1.0]) / math.sqrt(2.0))


def test_intercept_times_match_the_closed_form():
    # Evader at (5, 0) running +y at 0.6 m/s, pursuer at the origin at 1 m/s:
    # 25 + 0.36 T² = T²  →  T = 5/0.8 = 6.25 s.
    t = intercept_times(np.array([[0.0, 0.0]]), np.array([5.0, 0.0]), np.array([0.0, 0.6]), 1.0, 100.0)
    assert t[0] == pytest.approx(6.25)
    assert intercept_times(np.array([[0.0, 0.0]]), np.array([5.0, 0.0]), np.array([0.0, 0.6]), 1.0, 2.0)[0] == 2.0
    still = intercept_times(np.array([[0.0, 0.0]]), np.array([3.0, 4.0]), np.zeros(2), 1.0, 100.0)
    assert still[0] == pytest.approx(5.0)


@pytest.mark.parametrize("seed", range(20))
def test_intercept_times_within_a_radius_match_a_brute_force_search(seed):
    # The first sampled T with ‖p_e + v T − p_i‖ ≤ speed·T + r, against the closed form.
    rng = np.random.default_rng(seed)
    p = rng.uniform(-6, 6, (5, 2))
    e, v = rng.uniform(-2, 2, 2), rng.uniform(-0.6, 0.6, 2)
    T = np.arange(0.0, 40.0, 1e-4)
    got = intercept_times(p, e, v, 1.0, 40.0, radius=1.0)
    for i in range(5):
        gap = np.hypot(*(e[None, :] + T[:, None] * v[None, :] - p[i]).T) - (T + 1.0)
        want = T[np.argmax(gap <= 0.0)] if (gap <= 0.0).any() else 40.0
        assert got[i] == pytest.approx(want, abs=2e-4)


def test_dominance_radii_are_where_a_pursuer_first_reaches_the_run():
    rng = np.random.default_rng(3)
    p, e, k, rc = rng.uniform(-6, 6, (4, 2)), np.zeros(2), 1.0 / 0.9, 1.0
    theta = np.linspace(0.0, 2 * math.pi, 36, endpoint=False)
    u = np.column_stack([np.cos(theta), np.sin(theta)])
    rho = dominance_radii(p, e, k, rc, u)
    s = np.arange(0.0, 200.0, 1e-3)
    for i in range(4):
        for j in range(36):
            reach = np.hypot(*(s[:, None] * u[j][None, :] - p[i]).T) - rc <= k * s
            assert rho[i, j] == pytest.approx(s[np.argmax(reach)], abs=2e-3)
    assert dominance_radii(np.array([[0.5, 0.0]]), e, k, rc, u).max() == 0.0  # already within r_c


@pytest.mark.parametrize("seed", range(10))
def test_the_escape_gradient_is_the_derivative_of_the_escape_excess(seed):
    rng = np.random.default_rng(seed)
    p, e, k, rc = rng.uniform(-5, 5, (4, 2)), rng.uniform(-1, 1, 2), 1.0 / 0.9, 1.0
    theta = np.linspace(0.0, 2 * math.pi, 72, endpoint=False)
    u = np.column_stack([np.cos(theta), np.sin(theta)])
    room = window_room(e, u, encircle.world.scenario.Box(-4.0, -4.0, 4.0, 4.0))
    assert np.all(room > 0) and room.max() <= 8.0 * math.sqrt(2)

    def excess(q):
        return 0.5 * (np.maximum(dominance_radii(q, e, k, rc, u).min(axis=0) - room, 0.0) ** 2).sum()

    numeric = np.zeros_like(p)
    for i in range(4):
        for d in range(2):
            hi, lo = p.copy(), p.copy()
            hi[i, d] += 1e-6
            lo[i, d] -= 1e-6
            numeric[i, d] = (excess(hi) - excess(lo)) / 2e-6
    assert np.allclose(escape_gradient(p, e, k, rc, u, room), numeric, atol=1e-5)


def test_gap_turns_even_out_the_angles():
    p = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])  # gaps π/2, π/2, π about the origin
    g = gap_turns(p, np.zeros(2))
    assert g.sum() == pytest.approx(0.0)
    assert g[0] == pytest.approx(-math.pi / 2) and g[2] == pytest.approx(math.pi / 2) and g[1] == pytest.approx(0.0)


def test_blockade_rejects_bad_parameters():
    with pytest.raises(InputError, match="cell_weight"):
        make_strategy("blockade", "pursuer", {"cell_weight": 2})
    with pytest.raises(InputError, match="escape_weight"):
        make_strategy("blockade", "pursuer", {"escape_weight": -1})
    with pytest.raises(InputError, match="horizon"):
        make_strategy("predictive", "evader", {"horizon": -1})


def test_new_scenarios_are_deterministic_and_large_world_keeps_fig5s_robots():
    a, b = builtin_scenario("forest-random", seed=4), builtin_scenario("forest-random", seed=4)
    assert len(a.obstacles) == 16 and all(np.array_equal(x, y) for x, y in zip(a.obstacles, b.obstacles))
    assert a.pursuers.size == 7 and np.all(a.pursuers.positions < a.evader.positions[0])  # south-west
    big, small = builtin_scenario("large-world", seed=4), builtin_scenario("fig5", seed=4)
    assert np.array_equal(big.pursuers.positions, small.pursuers.positions)
    assert big.world.xmax - big.world.xmin == 100.0 and big.escape == small.escape


def test_the_committed_experiment_files_load_and_pair_every_strategy():
    from encircle.experiments.spec import load_experiment
    from encircle.recipes import recipes

    shipped = [r for r in recipes().values() if r.kind == "experiment"]
    assert {"strongest", "strongest-200"} <= {r.name for r in shipped}
    for r in shipped:
        assert load_experiment(r.path).groups, r.name
    for name, seeds in (("strongest", 100), ("strongest-200", 200)):
        exp = load_experiment(name)
        trials = list(exp.trials())
        assert len(trials) == 8 * 4 * seeds * 8  # 8 series, 4 evaders, 8 settings × dynamics
        # every series meets every evader on the same seeds in every setting
        cells = {}
        for t in trials:
            key = (t.scenario, tuple(sorted(t.scenario_params)), t.dynamics, t.evader)
            cells.setdefault(key, {}).setdefault((t.pursuers, tuple(sorted(t.pursuer_params))), set()).add(t.seed)
        for series in cells.values():
            assert len(series) == 8 and len({frozenset(s) for s in series.values()}) == 1


def test_the_tuning_search_prints_the_same_table_for_any_number_of_workers():
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "benchmarks" / "strongest_tuning.py"
    args = [sys.executable, str(script), "sh", "--settings", "open", "--evaders", "voronoi-centroid,gap-seeking",
            "--seeds", "1000:1003", "--axes", "deviation"]  # fmt: skip
    one, two = (subprocess.run([*args, "--jobs", j], capture_output=True, text=True, check=True).stdout for j in "12")
    assert one == two
    lines = one.strip().splitlines()
    assert lines[0].startswith("## sh: settings ['open']") and lines[-1].startswith("best sh: {'deviation': ")
    points = [line for line in lines if "captured" in line]
    assert len(points) == 5 and all(line.split("captured ")[1].startswith(tuple(f"{k}/6" for k in range(7)))
                                    for line in points)  # fmt: skip


def _joint_tuning():
    import importlib
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    try:
        return importlib.import_module("blockade_joint_tuning")
    finally:
        sys.path.pop(0)


def test_the_joint_tuning_runs_once_only_what_cannot_act():
    """The joint search runs a point's trial once when its changes cannot act in the cell
    (the several-evader chase with one evader, shrink_gain without the cell term): those
    trials are the defaults' trajectory for trajectory."""
    from encircle.experiments.trials import TrialSpec, run_trial

    tuning = _joint_tuning()
    idle = tuning.DEFAULTS | {"assignment": "nearest", "min_group": 5, "reassign_hysteresis": 1.0, "shrink_gain": 1.0}
    assert tuning.effective(idle, "Rs4 gap") == tuning.effective(tuning.DEFAULTS, "Rs4 gap") == "defaults"
    assert tuning.effective(idle, "multi gap") != "defaults"
    scenario, sparams, evader = tuning.CELLS["Rs4 gap"]

    def metrics(params):
        spec = TrialSpec.make(scenario, 1000, "blockade", evader, scenario_params=sparams, pursuer_params=params)
        m = run_trial(spec)
        return {k: v for k, v in m.items() if k not in ("wall_time_s", "sim_time_s", "planner_ms_per_step")}

    assert metrics(idle) == metrics(tuning.DEFAULTS)


def test_the_joint_tuning_prints_the_same_table_for_any_number_of_workers():
    import subprocess
    import sys
    from pathlib import Path

    script = Path(__file__).resolve().parents[1] / "benchmarks" / "blockade_joint_tuning.py"
    args = [sys.executable, str(script), "--candidates", "2", "--rounds", "1,2", "--keep", "1",
            "--seeds", "1000:1002", "--cells", "multi gap,Rs4 vc"]  # fmt: skip
    one, two = (subprocess.run([*args, "--jobs", j], capture_output=True, text=True, check=True).stdout for j in "12")
    assert one == two
    lines = one.strip().splitlines()
    assert lines[-1].startswith("best: #")
    rows = [line for line in lines if line.startswith("| ") and "/" in line.split("|")[-3]]
    # round 1: the defaults and 2 points; round 2: the defaults, the best, the best of each setting
    assert 3 + 1 <= len(rows) <= 3 + 3
    assert any("| 0 | defaults |" in row for row in rows)
