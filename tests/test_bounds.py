"""The bounds every pursuer strategy is measured against (issue 11): a certified escape
really escapes, against every strategy, when the evader takes it; the hindsight bound is
never later than a capture and is met by a straight chase."""

import dataclasses

import numpy as np
import pytest

import encircle
from encircle.experiments.bounds import escape_run, hindsight_time
from encircle.world import load_scenario

RIVALS = [
    ("blockade", {}),
    ("oa-ecbvc", {}),
    ("greedy", {}),
    ("oavc", {"sigma": 0.25}),
    ("sh", {}),
    ("am", {}),
]


def _certified(scenario: str, params: dict, count: int):
    found = []
    for seed in range(60):
        sc = load_scenario(scenario, seed=seed, **params)
        run = escape_run(sc, directions=360)
        if run is not None:
            found.append((seed, sc, run))
        if len(found) == count:
            return found
    raise AssertionError(f"fewer than {count} escapable starts of {scenario} in seeds 0-59")


@pytest.mark.parametrize("scenario, params", [("open", {}), ("fig5", {"obstacles": 16})], ids=["open", "fig5-16"])
def test_an_evader_that_takes_the_certified_run_escapes_every_strategy(scenario, params):
    for seed, sc, run in _certified(scenario, params, 3):
        assert sc.escape.xmin <= run.end[0] - run.direction[0] * 0.2 <= sc.escape.xmax  # ends just outside
        for name, pp in RIVALS:
            m = encircle.simulate(
                sc, name, "waypoints", seed=seed, pursuer_params=pp, evader_params={"points": [run.end.tolist()]}
            ).metrics
            assert m.escaped and not m.captured, (scenario, seed, name)


def test_a_ring_of_pursuers_leaves_no_certified_run():
    sc = load_scenario("open", seed=0)
    angles = np.linspace(0.0, 2 * np.pi, 8, endpoint=False)
    ring = np.array([10.0, 10.0]) + 2.0 * np.column_stack([np.cos(angles), np.sin(angles)])
    team = dataclasses.replace(sc.pursuers, positions=ring, radii=np.full(8, 0.15))
    evader = dataclasses.replace(sc.evader, positions=np.array([[10.0, 10.0]]))
    assert escape_run(dataclasses.replace(sc, pursuers=team, evader=evader)) is None


def test_the_escape_bound_refuses_what_it_cannot_bound():
    sc = load_scenario("open", seed=0)
    with pytest.raises(ValueError, match="escape window"):
        escape_run(dataclasses.replace(sc, escape=None))
    slow = dataclasses.replace(sc.pursuers, max_speed=0.5)
    with pytest.raises(ValueError, match="faster than the evader"):
        escape_run(dataclasses.replace(sc, pursuers=slow))


def test_a_straight_chase_of_a_still_evader_meets_the_hindsight_bound():
    for seed in range(5):
        r = encircle.simulate(load_scenario("open", seed=seed, pursuers=1), "greedy", "static", seed=seed)
        assert r.metrics.captured
        assert hindsight_time(r.trajectory) == pytest.approx(r.metrics.capture_time)


@pytest.mark.parametrize("evader", ["voronoi-centroid", "gap-seeking", "predictive", "flee-nearest"])
def test_no_capture_comes_before_the_hindsight_bound(evader):
    for seed in range(8):
        r = encircle.simulate(load_scenario("fig5", seed=seed, obstacles=16), "blockade", evader, seed=seed)
        if r.metrics.captured:
            assert hindsight_time(r.trajectory) <= r.metrics.capture_time + 1e-9
