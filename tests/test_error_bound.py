"""The declared ``uncertainty.error_bound`` against what noise and delay can add.

A bound below the position error the uncertainty can cause is a one-line warning naming
the bound needed; the README's uncertainty example declares enough and, run as printed,
collides nowhere; and random scenes under random bounded noise, delays and actuation
noise, with an ``error_bound`` at least the one needed, never collide (clearances
recomputed with shapely, test_safety.assert_trajectory_safe).
"""

from __future__ import annotations

import json
import math
import shlex
import warnings
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scenes import random_scene
from test_safety import assert_trajectory_safe

import encircle
from encircle.cli import cli
from encircle.errors import ErrorBoundWarning
from encircle.world.uncertainty import Uncertainty, needed_error_bound

DYNAMICS_PAGE = Path(__file__).resolve().parents[1] / "docs" / "dynamics.md"


def _uncertainty_example() -> list[str]:
    """The first `encircle run ... --uncertainty ...` command of docs/dynamics.md (the one
    at the top of the page, which declares the bound it needs), as arguments."""
    text = DYNAMICS_PAGE.read_text(encoding="utf-8").replace("\\\n", " ")
    lines = [
        ln.removeprefix("$ ") for ln in text.splitlines() if ln.startswith("$ encircle run ") and "error_bound=" in ln
    ]
    assert len(lines) == 2, lines  # the example, and the warning shown with too small a bound
    args = shlex.split(lines[0].split("#")[0])
    assert args[:2] == ["encircle", "run"]
    return args[1:]


def test_the_uncertainty_example_declares_enough_and_collides_nowhere():
    args = _uncertainty_example()
    items = dict(a.split("=", 1) for a, flag in zip(args[1:], args) if flag == "--uncertainty")
    u = Uncertainty(**{k: float(v) if k != "delay" else int(v) for k, v in items.items()})
    assert u.delay >= 1 and u.position_noise > 0  # the example shows noise and delay at work
    res = CliRunner().invoke(cli, [*args, "--json"])
    assert res.exit_code == 0, res.output
    assert "warning" not in res.stderr
    metrics = json.loads(res.stdout)
    assert metrics["collisions"] == 0 and metrics["steps"] > 0


def test_an_error_bound_below_noise_plus_delay_warns_with_the_bound_needed():
    # forest: v_max = 1 m/s (pursuers), dt = 0.1 s; one step of delay adds 0.1 m to the 0.04 m noise bound.
    args = ["run", "forest", "--max-time", "0.5", "--json"] + [
        a for kv in ("position_noise=0.02", "noise_bound=0.04", "error_bound=0.04", "delay=1")
        for a in ("--uncertainty", kv)
    ]
    res = CliRunner().invoke(cli, args)
    assert res.exit_code == 0, res.output
    warned = [ln for ln in res.stderr.splitlines() if ln.startswith("warning: ")]
    assert len(warned) == 1, res.stderr
    assert warned[0].startswith("warning: uncertainty.error_bound: 0.04 m is less than")
    assert "declare error_bound: 0.14 or more" in warned[0]
    json.loads(res.stdout)  # stdout stays the JSON alone

    with pytest.warns(ErrorBoundWarning, match=r"error_bound: 0.14 or more"):
        encircle.simulate("forest", max_time=0.5, uncertainty={
            "position_noise": 0.02, "noise_bound": 0.04, "error_bound": 0.04, "delay": 1})
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # enough: no warning
        encircle.simulate("forest", max_time=0.5, uncertainty={
            "position_noise": 0.02, "noise_bound": 0.04, "error_bound": 0.14, "delay": 1})


@pytest.mark.parametrize(
    "uncertainty, dynamics, needed",
    [
        ({"position_noise": 0.02, "noise_bound": 0.04}, "single", 0.04),
        ({"position_noise": 0.02, "noise_bound": 0.04, "delay": 2}, "single", 0.04 + 2 * 0.1),
        # actuation: the step's own displacement, and each stale step's too
        ({"position_noise": 0.02, "noise_bound": 0.04, "delay": 1, "actuation_noise": 0.01,
          "actuation_bound": 0.02}, "single", 0.04 + (0.1 + 0.02) + 0.02),
        ({"position_noise": 0.02, "noise_bound": 0.04, "delay": 1}, "unicycle", 0.04 + 0.1),
        # pushed into a buffer the unicycle turns on the spot: actuation noise adds up
        ({"actuation_noise": 0.01, "actuation_bound": 0.02}, "unicycle", math.inf),
        ({"delay": 3}, "single", 0.3),
        # the triple integrator separates robots by their committed plans: sensing error moves only goals
        ({"position_noise": 0.02, "noise_bound": 0.04, "delay": 1, "drop_probability": 0.2}, "triple", 0.0),
        ({"position_noise": 0.02, "actuation_noise": 0.01, "actuation_bound": 0.005}, "triple", 0.005),
        ({"position_noise": 0.02}, "single", math.inf),
        ({"position_noise": 0.02, "noise_bound": 0.04, "drop_probability": 0.1}, "single", math.inf),
        ({"actuation_noise": 0.01}, "triple", math.inf),
    ],
)
def test_the_bound_needed_adds_noise_stale_motion_and_actuation(uncertainty, dynamics, needed):
    got, why = needed_error_bound(Uncertainty(**uncertainty), dynamics, dt=0.1, max_speed=1.0)
    assert got == pytest.approx(needed)
    assert why


def test_an_unbounded_error_warns_that_no_bound_covers_it():
    with pytest.warns(ErrorBoundWarning, match=r"error_bound: 0.3 m cannot cover .*drop_probability"):
        encircle.simulate("open", max_time=0.3, uncertainty={
            "position_noise": 0.01, "noise_bound": 0.02, "drop_probability": 0.1, "error_bound": 0.3})


NOISE = st.fixed_dictionaries({
    "position_noise": st.sampled_from([0.0, 0.01, 0.03]),
    "noise_bound": st.sampled_from([0.01, 0.02, 0.05]),
    "delay": st.integers(0, 2),
    "actuation_noise": st.sampled_from([0.0, 0.003]),
    "actuation_bound": st.sampled_from([0.002, 0.005]),
})


@settings(max_examples=60, deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.integers(0, 2**31 - 1),
    st.sampled_from([2, 4, 7]),
    st.sampled_from([0, 10, 25]),
    NOISE,
    st.sampled_from([1.0, 1.25]),
    st.sampled_from(["single", "unicycle"]),
)
def test_an_error_bound_at_least_the_needed_one_never_collides(seed, n, m, noise, margin, dynamics):
    """Sensing noise and delay from near-contact starts (a hair outside the true radii,
    so inside the inflated ones); with actuation noise (single integrator: the unicycle
    has no bound then), starts clear by the declared bound, the argument's premise."""
    if dynamics == "unicycle":
        noise = noise | {"actuation_noise": 0.0}
    fastest = 1.5  # random_scene's fastest team
    clearance = 0.0
    if noise["actuation_noise"] > 0:
        clearance = margin * needed_error_bound(Uncertainty(**noise), dynamics, 0.1, fastest)[0]
    rng = np.random.default_rng(seed)
    sc = random_scene(rng, n, m, side=8.0 + 1.2 * m**0.5, max_time=5.0, clearance=clearance)
    speed = max(sc.pursuers.max_speed, sc.evader.max_speed)
    needed, _ = needed_error_bound(Uncertainty(**noise), dynamics, sc.dt, speed)
    assert (math.isfinite(needed) and needed * margin <= clearance) or clearance == 0.0
    unc = noise | {"error_bound": needed * margin}
    with warnings.catch_warnings():
        warnings.simplefilter("error", ErrorBoundWarning)
        result = encircle.simulate(sc, dynamics=dynamics, seed=seed, uncertainty=unc)
    assert_trajectory_safe(result.trajectory)
    assert result.metrics.collisions == 0
