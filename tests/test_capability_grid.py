"""Every capability with every other: the whole grid runs, and runs collision-free.

pursuer × evader × robot model × {1, 3 evaders} × {global, R_s at its minimum, R_s = 6 m}
× {perfect, noisy positions}: a short trial in every cell, every recorded sample's
clearance checked with shapely (tests/test_safety.py, tests/test_several_evaders.py).
A refusal fails the cell. Cells that cannot exist are listed in ``CANNOT_EXIST`` with
the physical reason: the trained ``policy`` evader (the shipped model, 4 pursuers, with
the train extra) under limited sensing, since its network has an input for every
robot's position and none for a robot it cannot see.
"""

from __future__ import annotations

import dataclasses
import importlib.util
import itertools

import pytest
from test_safety import assert_trajectory_safe
from test_several_evaders import assert_evaders_safe

import encircle
from encircle.strategies.base import strategy_names
from encircle.world import load_scenario
from encircle.world.scenario import validate
from encircle.world.sensing_range import SensingRange, minimum_sensing_range
from encircle.world.uncertainty import uncertainty_from_dict

PURSUERS = strategy_names("pursuer")
TRAINED = importlib.util.find_spec("stable_baselines3") is not None  # the policy evader needs the train extra
EVADERS = [e for e in strategy_names("evader") if e != "policy" or TRAINED]
MODELS = ("single", "triple", "unicycle")
SENSING = ("global", "minimum", "6 m")
NOISE = {"position_noise": 0.01, "noise_bound": 0.02, "error_bound": 0.02}

#: (pursuer, evader, model, evaders, sensing, noisy) cells that cannot exist, with why.
CANNOT_EXIST: dict[tuple, str] = {
    (p, "policy", model, m, sensing, noisy): "a trained network has no input for a robot it cannot see"
    for p in PURSUERS
    for model in MODELS
    for m in (1, 3)
    for sensing in SENSING[1:]
    for noisy in (False, True)
}
#: The evaders' parameters: the route of ``waypoints``, the shipped model of ``policy``.
EVADER_PARAMS = {"waypoints": {"points": [[10.0, 10.0], [12.0, 8.0]]}, "policy": {"path": "models/evader-open"}}


def _scenario(model: str, evaders: int, sensing: str, noisy: bool, seed: int):
    sc = load_scenario("multi-fig5", seed=seed, pursuers=4, evaders=evaders, obstacles=8)  # the model's team size
    changes = {"dynamics": model}
    if noisy:
        changes["uncertainty"] = uncertainty_from_dict(NOISE)
    sc = dataclasses.replace(sc, **changes)
    if sensing == "minimum":
        sc = dataclasses.replace(sc, sensing=SensingRange(minimum_sensing_range(sc)[0]))
    elif sensing == "6 m":
        sc = dataclasses.replace(sc, sensing=SensingRange(6.0))
    return validate(sc)  # every check a scenario file gets


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("pursuers", PURSUERS)
def test_every_cell_runs_without_a_collision(pursuers, model):
    refused, ran = [], 0
    cells = itertools.product(EVADERS, (1, 3), SENSING, (False, True))
    for seed, (evader, m, sensing, noisy) in enumerate(cells):
        key = (pursuers, evader, model, m, sensing, noisy)
        params = EVADER_PARAMS.get(evader)
        try:
            sc = _scenario(model, m, sensing, noisy, seed)
            result = encircle.simulate(sc, pursuers, evader, seed=seed, max_time=0.6, evader_params=params)
        except encircle.InputError as e:
            if key not in CANNOT_EXIST:
                refused.append(f"{key}: {e}")
            continue
        assert key not in CANNOT_EXIST, f"{key} runs: take it off CANNOT_EXIST"
        traj = result.trajectory
        assert_trajectory_safe(traj)
        if m > 1:
            assert_evaders_safe(traj)
        assert result.metrics.collisions == 0, key
        ran += 1
    assert not refused, "refused:\n" + "\n".join(refused)
    assert ran > 0
