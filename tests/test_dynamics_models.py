"""The robot models and the planner's pieces against independent references: scipy's
matrix exponential and ODE integrator, Bernstein polynomials, hand-built QPs."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
from click.testing import CliRunner
from hypothesis import given, settings
from hypothesis import strategies as st

from encircle import simulate
from encircle.cli import cli
from encircle.control import MOVERS
from encircle.control.mpc import SOLVERS, MPCSettings, TripleMPC, limit_directions, prediction_matrices, rollout
from encircle.control.tails import committed_halfplanes
from encircle.dynamics import triple, unicycle
from encircle.errors import InputError
from encircle.geometry.obstacles import pack_obstacles
from encircle.sim.trajectory import load_trajectory
from encircle.world import load_scenario
from encircle.world.parsing import scenario_from_dict
from encircle.world.scenario import DYNAMICS
from encircle.world.uncertainty import Uncertainty, uncertainty_from_dict


@pytest.mark.parametrize("dt", [0.01, 0.1, 0.25, 1.3])
def test_zoh_matches_the_matrix_exponential(dt):
    A_c, B_c = triple.continuous_matrices()
    M = np.zeros((8, 8))
    M[:6, :6] = A_c * dt
    M[:6, 6:] = B_c * dt
    E = scipy.linalg.expm(M)  # Van Loan: [[e^{AΔt}, ∫e^{As}ds B], [0, I]]
    A, B = triple.discretize(dt)
    assert np.allclose(A, E[:6, :6], atol=1e-13, rtol=0)
    assert np.allclose(B, E[:6, 6:], atol=1e-13, rtol=0)


def test_step_and_prediction_matrices_agree_with_the_ode():
    rng = np.random.default_rng(1)
    x0 = rng.normal(size=6)
    jerks = rng.normal(size=(5, 2))
    dt = 0.2
    X = rollout(x0, jerks, dt)
    A_c, B_c = triple.continuous_matrices()
    x = x0.copy()
    for m in range(5):
        sol = scipy.integrate.solve_ivp(lambda t, s, m=m: A_c @ s + B_c @ jerks[m], (0, dt), x, rtol=1e-12, atol=1e-12)
        x = sol.y[:, -1]
        assert np.allclose(X[m + 1], x, atol=1e-9)
        assert np.allclose(triple.step(X[m], jerks[m], dt), X[m + 1], atol=1e-12)
    Phi, Gam = prediction_matrices(5, dt)
    assert Phi.shape == (36, 6) and Gam.shape == (36, 10)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.floats(-3, 3), min_size=8, max_size=8), st.floats(0.01, 1.0))
def test_bezier_control_points_reproduce_the_cubic(values, dt):
    x = np.array(values[:6])
    j = np.array(values[6:])
    b = triple.position_control_points(x, j, dt)
    c = triple.velocity_control_points(x, j, dt)
    s = np.linspace(0, 1, 7)
    bern3 = np.stack([(1 - s) ** 3, 3 * s * (1 - s) ** 2, 3 * s**2 * (1 - s), s**3], 1)
    bern2 = np.stack([(1 - s) ** 2, 2 * s * (1 - s), s**2], 1)
    states = triple.sample_piece(x, j, s * dt)
    assert np.allclose(bern3 @ b, states[:, 0:2], atol=1e-10)
    assert np.allclose(bern2 @ c, states[:, 2:4], atol=1e-10)


def test_unicycle_step_is_the_exact_arc():
    for v, w in [(1.0, 0.0), (0.7, 1.5), (0.3, -2.0), (0.5, 1e-7)]:
        x0 = np.array([1.0, -2.0, 0.4])
        sol = scipy.integrate.solve_ivp(
            lambda t, s, v=v, w=w: [v * math.cos(s[2]), v * math.sin(s[2]), w], (0, 0.3), x0, rtol=1e-12, atol=1e-12
        )
        assert np.allclose(unicycle.step(*x0, v, w, 0.3), sol.y[:, -1], atol=1e-9)


@settings(max_examples=100, deadline=None)
@given(st.floats(0.0, 1.0), st.floats(-5.0, 5.0), st.floats(-math.pi, math.pi))
def test_unicycle_arc_stays_in_its_tangent_triangle(v, w, theta):
    import shapely

    dt = 0.3  # |ωΔt| ≤ 1.5 < π
    end = unicycle.step(0.0, 0.0, theta, v, w, dt)[:2]
    apex = unicycle.arc_apex(0.0, 0.0, theta, v, w, dt)
    tri = shapely.Polygon([(0, 0), apex, end]).buffer(1e-9)
    for s in np.linspace(0, 1, 11):
        p = unicycle.step(0.0, 0.0, theta, v, w, s * dt)[:2]
        assert tri.covers(shapely.Point(p)) or tri.area == 0


@pytest.mark.parametrize("shape", ["octagon", "box"])
def test_limit_polygons_are_inside_the_disc(shape):
    D, c = limit_directions(shape)
    ang = np.linspace(0, 2 * np.pi, 721)
    # The farthest points allowed by the rows |d·x| ≤ c: the polygon's vertices.
    for a in ang:
        u = np.array([math.cos(a), math.sin(a)])
        t = c / np.abs(D @ u).max()  # how far along u the rows allow
        assert t <= 1.0 + 1e-12
    assert min(c / np.abs(D @ np.array([math.cos(a), math.sin(a)])).max() for a in ang) >= (0.92 if shape == "octagon" else 0.70)


def test_committed_sets_are_the_kernel_cells_at_rest_and_separate_moving_plans():
    # Two robots at rest: the bisector of Eq. (10), split free gap.
    tails = np.array([[[0.0, 0.0]] * 4, [[1.0, 0.0]] * 4])
    out = np.empty((2, 4 + 2 + 0 + 0, 3))
    obs = pack_obstacles([])
    counts = committed_halfplanes(tails, np.array([0.15, 0.15]), tails[:, 0].copy(), np.array([5.0, 5.0]), np.zeros((2, 2, 0)), np.zeros(2, dtype=np.int64), obs.packed, out)
    rows = [tuple(np.round(r, 12)) for r in out[0, : counts[0]]]
    assert (1.0, 0.0, 0.35) in rows  # x ≤ 0.5 − 0.15
    # Moving plans (segments): every plan point in its own set, the sets r_i + r_j apart.
    import shapely

    rng = np.random.default_rng(0)
    tested = 0
    while tested < 30:
        tails = rng.normal(size=(3, 7, 2)) * 0.3 + rng.uniform(-4, 4, size=(3, 1, 2))
        hulls = [shapely.MultiPoint(t).convex_hull for t in tails]
        if min(hulls[i].distance(hulls[j]) for i in range(3) for j in range(i + 1, 3)) < 0.2:
            continue
        tested += 1
        out = np.empty((3, 4 + 3, 3))
        counts = committed_halfplanes(tails, np.full(3, 0.1), tails[:, 0].copy(), np.full(3, 10.0), np.zeros((3, 2, 0)), np.zeros(3, dtype=np.int64), obs.packed, out)
        for i in range(3):
            H = out[i, : counts[i]]
            assert np.all(tails[i] @ H[:, :2].T <= H[:, 2] + 1e-12)  # its own plan is inside
            for j in range(3):
                if j != i:  # some row keeps i at least r_i + r_j from all of j's plan
                    assert np.max((tails[j] @ H[:, :2].T - H[:, 2]).min(axis=0)) >= 0.2 - 1e-12


@pytest.mark.parametrize("solver", SOLVERS)
def test_mpc_plan_respects_every_constraint_exactly(solver):
    dt = 0.1
    mpc = TripleMPC(dt, 1.0, 2.0, 10.0, MPCSettings(solver=solver))
    x0 = np.zeros(6)
    jerks = np.zeros((10, 2))  # at rest: "stay" is the committed plan
    # A triangle that the goal lies outside of.
    halfplanes = np.array([[0.0, -1.0, 0.2], [-1.0, 0.0, 0.2], [math.sqrt(0.5), math.sqrt(0.5), 0.8]])
    statuses = []
    for _ in range(8):
        res = mpc.solve(x0, np.array([3.0, 3.0]), halfplanes, jerks)
        statuses.append(res.status)
        pts = np.concatenate([triple.position_control_points(res.states[m], res.jerks[m], dt) for m in range(10)])
        assert np.all(pts @ halfplanes[:, :2].T <= halfplanes[:, 2])
        assert np.abs(res.states[-1, 2:]).max() == 0.0
        assert np.hypot(*res.jerks.T).max() <= 10.0
        assert np.hypot(*res.states[:, 4:6].T).max() <= 2.0
        vel = np.concatenate([triple.velocity_control_points(res.states[m], res.jerks[m], dt) for m in range(10)])
        assert np.hypot(*vel.T).max() <= 1.0
        x0 = res.states[1]
        jerks = np.vstack([res.jerks[1:], np.zeros((1, 2))])
    assert "solved" in statuses
    # It went toward the goal, as far as the set allows (the edge x + y = 0.8·√2).
    assert x0[0] + x0[1] > 0.5


def _reference_plan(x0, goal, halfplanes, dt, N, limits, s):
    """The QP of Eq. 19 written out independently — states rolled with triple.step, control
    points from triple's Bézier formulas, the octagon by angle — solved by SLSQP."""
    import scipy.optimize

    vmax, amax, jmax = limits
    angles = np.pi / 4 * np.arange(4)
    D = np.c_[np.cos(angles), np.sin(angles)]
    c = math.cos(math.pi / 8)

    def states(j):
        X = [x0]
        for m in range(N):
            X.append(triple.step(X[-1], j[2 * m : 2 * m + 2], dt))
        return np.array(X)

    def cost(j):
        X = states(j)
        w = np.full(N, s.position_weight)
        w[-1] = s.terminal_weight
        return (np.sum(w * np.sum((X[1:, 0:2] - goal) ** 2, axis=1)) + s.acceleration_weight * np.sum(X[1:, 4:6] ** 2)
                + s.velocity_weight * np.sum(X[1:, 2:4] ** 2) + s.jerk_weight * np.sum(j**2))

    def inequalities(j):  # all ≥ 0
        X = states(j)
        pts = [triple.position_control_points(X[m], j[2 * m : 2 * m + 2], dt)[1 if m else 3 :] for m in range(N)]
        pts = np.concatenate(pts)
        g = [(halfplanes[:, 2] - pts @ halfplanes[:, :2].T).ravel()]
        vel = np.concatenate([triple.velocity_control_points(X[m], j[2 * m : 2 * m + 2], dt)[:2] for m in range(1, N)])
        for vectors, limit in ((vel, vmax), (X[1:N, 4:6], amax), (j.reshape(N, 2), jmax)):
            g.append((c * limit - np.abs(vectors @ D.T)).ravel())
        return np.concatenate(g)

    def terminal(j):
        return states(j)[-1, 2:]

    c0 = cost(np.zeros(2 * N))  # solved in scaled units: jerks / j_max, cost / its value at rest
    res = scipy.optimize.minimize(lambda u: cost(jmax * u) / c0, np.zeros(2 * N), method="SLSQP",
                                  options={"maxiter": 1000, "ftol": 1e-12},
                                  constraints=[{"type": "ineq", "fun": lambda u: inequalities(jmax * u)},
                                               {"type": "eq", "fun": lambda u: terminal(jmax * u)}])
    assert res.success, res.message
    return jmax * res.x.reshape(N, 2), cost


@pytest.mark.parametrize("solver", SOLVERS)
def test_mpc_optimum_matches_an_independent_qp_solve(solver):
    dt, N, limits = 0.1, 10, (1.0, 2.0, 10.0)
    s = MPCSettings(solver=solver, eps=1e-7, max_iter=5000)
    mpc = TripleMPC(dt, *limits, s)
    # The reference solves the QP as tightened: containment by the margin (every plan
    # here keeps more slack than that), limits by the fraction limit_margin.
    tight = 1.0 - s.limit_margin
    halfplanes = np.array([[0.0, -1.0, 0.3], [-1.0, 0.0, 0.3], [math.sqrt(0.5), math.sqrt(0.5), 0.6], [1.0, -0.2, 0.7]])
    x0, jerks, goal = np.zeros(6), np.zeros((N, 2)), np.array([2.0, 1.0])
    for _ in range(4):  # from rest, then from moving states
        res = mpc.solve(x0, goal, halfplanes, jerks)
        inner = halfplanes - [0.0, 0.0, s.margin]
        ref, cost = _reference_plan(x0, goal, inner, dt, N, tuple(tight * v for v in limits), s)
        assert res.status == "solved"
        assert cost(res.jerks.ravel()) <= cost(ref.ravel()) * (1.0 + 1e-7)
        assert np.allclose(res.jerks, ref, atol=1e-3 * limits[2])
        x0, jerks = res.states[1], np.vstack([res.jerks[1:], np.zeros((1, 2))])


def test_every_registered_mover_is_a_scenario_model_and_runs():
    assert set(MOVERS) == set(DYNAMICS) == {"single", "triple", "unicycle"}
    for name in MOVERS:
        r = simulate("open", dynamics=name, max_time=1.0)
        assert r.metrics.collisions == 0
        assert r.trajectory.scenario.dynamics == name


def test_single_stays_the_default_and_records_nothing_new():
    a = simulate("forest", max_time=3.0)
    b = simulate("forest", max_time=3.0, dynamics="single")
    assert np.array_equal(a.trajectory.pursuers, b.trajectory.pursuers)
    assert a.trajectory.pursuer_velocities is None
    assert a.metrics.solve_ms_median is None and a.metrics.fallbacks is None


def test_trajectory_keeps_derivatives_and_uncertainty_through_save(tmp_path):
    r = simulate("forest", dynamics="triple", max_time=1.0, uncertainty={"position_noise": 0.01, "error_bound": 0.05})
    path = tmp_path / "t.npz"
    r.trajectory.save(path)
    t = load_trajectory(path)
    assert np.array_equal(t.pursuer_accelerations, r.trajectory.pursuer_accelerations)
    assert np.array_equal(t.evader_velocities, r.trajectory.evader_velocities)
    assert t.scenario.dynamics == "triple"
    assert t.scenario.uncertainty == Uncertainty(position_noise=0.01, error_bound=0.05)
    assert r.metrics.solve_ms_p95 >= r.metrics.solve_ms_median > 0
    assert isinstance(r.metrics.fallbacks, int)


def test_scenario_keys_are_validated_by_name():
    d = load_scenario("open").to_dict()
    for bad, where in [
        ({"pursuers": d["pursuers"] | {"max_jerk": 0}}, "pursuers.max_jerk"),
        ({"evader": d["evader"] | {"max_turn_rate": "fast"}}, "evader.max_turn_rate"),
        ({"uncertainty": {"delay": 1.5}}, "uncertainty.delay"),
        ({"uncertainty": {"drop_probability": 1.0}}, "uncertainty.drop_probability"),
        ({"uncertainty": {"noise": 0.1}}, "uncertainty.noise"),
        ({"uncertainty": 3}, "uncertainty"),
        ({"dynamics": "tripel"}, "dynamics"),
        ({"mpc": {"horizon": 20}}, "mpc.horizon"),
        ({"mpc": {"horizon_steps": 1}}, "mpc.horizon_steps"),
        ({"mpc": {"solver": "gurobi"}}, "mpc.solver"),
        ({"mpc": {"position_weight": "high"}}, "mpc.position_weight"),
        ({"mpc": [10]}, "mpc"),
    ]:
        with pytest.raises(InputError, match=f"^{where.replace('.', '[.]')}"):
            scenario_from_dict(d | bad)
    sc = scenario_from_dict(d | {"dynamics": "triple", "pursuers": d["pursuers"] | {"max_acceleration": 1.5}})
    assert sc.pursuers.max_acceleration == 1.5
    assert scenario_from_dict(sc.to_dict()).pursuers.max_acceleration == 1.5
    assert uncertainty_from_dict({"delay": 2.0}).delay == 2


def test_planner_settings_from_the_scenario_reach_the_mover():
    from encircle.control import make_mover
    from encircle.world.scene import Scene

    d = load_scenario("open").to_dict() | {"dynamics": "triple", "mpc": {"horizon_steps": 14, "solver": "osqp"}}
    sc = scenario_from_dict(d)
    assert scenario_from_dict(sc.to_dict()).mpc == sc.mpc and sc.to_dict()["mpc"] == {"horizon_steps": 14, "solver": "osqp"}
    mover = make_mover("triple", sc.pursuers, Scene.from_scenario(sc), sc.dt)
    assert mover.settings == MPCSettings(horizon_steps=14, solver="osqp") and mover.plan_jerks.shape[1] == 14
    r = simulate(sc, max_time=1.0)
    assert r.metrics.collisions == 0 and r.metrics.solve_ms_median > 0


def test_limits_from_the_scenario_reach_the_mover():
    sc = load_scenario("open")
    sc = dataclasses.replace(sc, pursuers=dataclasses.replace(sc.pursuers, max_acceleration=0.5, max_jerk=2.0))
    r = simulate(sc, dynamics="triple", max_time=2.0)
    A = r.trajectory.pursuer_accelerations
    assert np.hypot(*A.transpose(2, 0, 1)).max() <= 0.5 + 1e-9
    J = np.diff(A, axis=0) / sc.dt
    assert np.hypot(*J.transpose(2, 0, 1)).max() <= 2.0 + 1e-6


def test_sensing_is_seeded_and_delay_means_old_positions():
    from encircle.sim.sensing import Sensing

    s = Sensing(Uncertainty(delay=2), np.random.default_rng(0))
    seen = []
    for k in range(5):
        seen.append(s.sense(np.array([[float(k), 0.0]]), np.array([0.0, float(k)]))[0][0, 0])
    assert seen == [0.0, 0.0, 0.0, 1.0, 2.0]
    s = Sensing(Uncertainty(position_noise=1.0, noise_bound=0.1), np.random.default_rng(0))
    P, _ = s.sense(np.zeros((50, 2)), np.zeros(2))
    assert np.hypot(*P.T).max() <= 0.1 + 1e-12
    u = {"position_noise": 0.05, "drop_probability": 0.3}
    a = simulate("open", max_time=2.0, seed=4, uncertainty=u)
    b = simulate("open", max_time=2.0, seed=4, uncertainty=u)
    assert np.array_equal(a.trajectory.pursuers, b.trajectory.pursuers)


def test_cli_runs_each_model_and_rejects_bad_uncertainty():
    runner = CliRunner()
    out = runner.invoke(cli, ["run", "open", "--dynamics", "triple", "--max-time", "1", "--json"])
    assert out.exit_code == 0, out.output
    d = json.loads(out.stdout)
    assert d["dynamics"] == "triple" and d["solve_ms_median"] > 0 and d["fallbacks"] >= 0
    out = runner.invoke(cli, ["run", "open", "--uncertainty", "position_noise=0.02", "--uncertainty", "error_bound=0.05", "--max-time", "1", "--json"])
    assert out.exit_code == 0, out.output
    out = runner.invoke(cli, ["run", "open", "--uncertainty", "sigma=1"])
    assert out.exit_code == 2 and "uncertainty.sigma" in out.output
    out = runner.invoke(cli, ["run", "open", "--uncertainty", "delay"])
    assert out.exit_code == 2 and "KEY=VALUE" in out.output
    out = runner.invoke(cli, ["run", "open", "--dynamics", "triple", "--max-time", "1", "--json", "--mpc", "horizon_steps=12",
                              "--mpc", "solver=osqp"])
    assert out.exit_code == 0, out.output
    out = runner.invoke(cli, ["run", "open", "--mpc", "horizon_steps=12"])
    assert out.exit_code == 2 and "add --dynamics triple" in out.output
    out = runner.invoke(cli, ["run", "open", "--dynamics", "triple", "--mpc", "horizon=12"])
    assert out.exit_code == 2 and "mpc.horizon: unknown key; did you mean 'horizon_steps'?" in out.output
