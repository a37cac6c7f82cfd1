"""The one loop's rules on their own: events, seeding, the step limit, the mover interface."""

import dataclasses
import json

import numpy as np
import pytest
from click.testing import CliRunner

import encircle
from encircle.cli import cli
from encircle.control import MOVERS, Mover, make_mover
from encircle.errors import InputError, NonFiniteStateError
from encircle.sim.outcomes import events
from encircle.sim.loop import World
from encircle.sim.planning import planner_scene, trial_rngs
from encircle.strategies.evaders import Static
from encircle.world.scenario import steps_for
from encircle.world.uncertainty import Uncertainty


@pytest.fixture(scope="module")
def forest():
    return encircle.load_scenario("forest")


def test_events_by_hand(forest):
    sc = forest  # r_c = 0.5 m (Eq. 2), escape window [0.1, 19.9]²
    P = np.array([[5.0, 5.0], [9.0, 9.0]])
    r_c = sc.capture_radius
    assert events(sc, P, np.array([5.0 + r_c, 5.0]), 1, 10) == "captured"  # d_c = r_c counts
    assert events(sc, P, np.array([5.0 + 1.001 * r_c, 5.0]), 1, 10) == "running"
    assert events(sc, P, np.array([19.95, 12.0]), 1, 10) == "escaped"
    assert events(sc, P, np.array([12.0, 12.0]), 10, 10) == "timeout"
    assert events(sc, P, np.array([5.2, 5.0]), 10, 10) == "captured"  # capture beats the timeout
    assert events(dataclasses.replace(sc, escape=None), P, np.array([50.0, 50.0]), 1, 10) == "running"


def test_the_outcome_agrees_with_the_metrics_recomputed_from_positions():
    for scenario, seed in (("forest", 0), ("fig5", 1), ("open", 2)):
        r = encircle.simulate(scenario, seed=seed)
        sc = r.trajectory.scenario
        last = events(sc, r.trajectory.pursuers[-1], r.trajectory.evader[-1], r.trajectory.steps, sc.max_steps)
        assert last == r.metrics.outcome


def test_seeding_and_step_limit():
    a, b = trial_rngs(7), trial_rngs(7)
    assert a.pursuer.random() == b.pursuer.random() and a.sensing.random() == b.sensing.random()
    c = trial_rngs(7)
    assert len({c.pursuer.random(), c.evader.random(), c.sensing.random()}) == 3  # independent streams
    # The same generators as SeedSequence(seed).spawn(3), children in order.
    ref = [np.random.default_rng(s).random() for s in np.random.SeedSequence(7).spawn(3)]
    d = trial_rngs(7)
    assert [d.pursuer.random(), d.evader.random(), d.sensing.random()] == ref
    assert steps_for(0.3, 0.1) == 3 and steps_for(0.31, 0.1) == 4 and steps_for(60.0, 0.1) == 600


def test_world_steps_to_its_limit_and_refuses_to_go_on(forest):
    w = World(forest, max_time=0.3)
    assert (w.max_steps, w.outcome, w.step) == (3, "running", 0)
    strategies = [encircle.make_strategy("oa-ecbvc", "pursuer"), encircle.make_strategy("voronoi-centroid", "evader")]
    for s, rng in zip(strategies, (w.rngs.pursuer, w.rngs.evader)):
        s.reset(w.scene, rng)
    while w.outcome == "running":
        obs = w.observe()
        w.advance(*(s.plan(obs) for s in strategies))
    assert (w.step, w.outcome) == (3, "timeout") and w.trajectory().steps == 3
    with pytest.raises(RuntimeError, match="ended"):
        w.move(*(s.plan(w.observe()) for s in strategies))
    with pytest.raises(InputError, match=r"^dt: 0.1 s is longer than max_time 1e-12 s"):
        World(forest, max_time=1e-12)  # a trial of no step is refused, not a timeout


def test_planners_see_the_radii_inflated_by_the_declared_bound(forest):
    sc = dataclasses.replace(forest, uncertainty=Uncertainty(position_noise=0.01, error_bound=0.05))
    scene = planner_scene(sc)
    np.testing.assert_allclose(scene.scenario.pursuers.radii, forest.pursuers.radii + 0.05)
    np.testing.assert_allclose(scene.scenario.evader.radii, forest.evader.radii + 0.05)
    assert planner_scene(forest).scenario.pursuers.radii is forest.pursuers.radii
    w = World(sc)
    assert w.scenario.pursuers.radii is forest.pursuers.radii  # the truth keeps the true radii


@pytest.mark.parametrize("dynamics", sorted(MOVERS))
def test_every_mover_provides_the_interface(forest, dynamics):
    scene = planner_scene(forest)
    mover = make_mover(dynamics, forest.pursuers, scene, forest.dt)
    assert isinstance(mover, Mover) and type(mover).name == dynamics
    P = mover.positions
    assert P.shape == (forest.pursuers.size, 2) and P is not mover.positions  # a copy
    mover.disturb(np.full_like(P, 0.01))
    np.testing.assert_allclose(mover.positions, P + 0.01)
    for name, value in mover.derivatives().items():
        assert name in ("velocities", "accelerations", "headings") and len(value) == forest.pursuers.size
    stats = mover.solver_stats()
    assert (stats is None) == (dynamics == "single")


def test_a_non_finite_position_stops_the_trial_naming_it(forest):
    P = np.array([[5.0, 5.0], [9.0, 9.0]])
    with pytest.raises(NonFiniteStateError, match=r"step 3 \(t = 0.3 s\): pursuers.positions\[1\] is \[inf, 9.0\]"):
        events(forest, np.array([[5.0, 5.0], [np.inf, 9.0]]), np.array([12.0, 12.0]), 3, 10)
    with pytest.raises(NonFiniteStateError, match=r"evader.position is \[nan, 12.0\]") as err:
        events(forest, P, np.array([np.nan, 12.0]), 4, 10)
    assert (err.value.quantity, err.value.step) == ("evader.position", 4)
    assert isinstance(err.value, InputError)  # the CLI prints it as one line, exit 2


class _Overflowing(Static):
    """An evader whose plan overflows: its goal is infinitely far away."""

    def plan(self, obs):
        plan = super().plan(obs)
        return dataclasses.replace(plan, goals=np.full_like(plan.goals, np.inf))


def test_a_non_finite_state_is_an_error_not_a_run_of_nans():
    with pytest.raises(NonFiniteStateError, match=r"at step 1 .*evader.position is \[nan, nan\]"):
        encircle.simulate("forest", evader=_Overflowing())


def test_noise_too_large_for_the_scene_is_refused_by_name():
    with pytest.raises(InputError, match=r"^uncertainty.position_noise: 1e\+300 m is too large for the scene"):
        encircle.simulate("forest", uncertainty={"position_noise": 1e300})
    res = CliRunner().invoke(cli, ["run", "forest", "--uncertainty", "position_noise=1.0e+300", "--json"])
    assert res.exit_code == 2 and res.stdout == ""
    lines = res.stderr.strip().splitlines()
    assert lines[-1].startswith("error: uncertainty.position_noise: 1e+300 m is too large for the scene")


def test_json_output_is_strict_json():
    def refuse(constant):
        raise AssertionError(f"{constant} in the JSON output")

    for args in (["run", "open", "--max-time", "2", "--json"],
                 ["compare", "open", "--strategies", "oa-ecbvc", "--seeds", "0", "--max-time", "2", "--json"]):
        res = CliRunner().invoke(cli, args)
        assert res.exit_code == 0, res.output
        json.loads(res.stdout, parse_constant=refuse)
