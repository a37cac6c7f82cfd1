"""One way to read settings: numbers, keys and ``KEY=VALUE`` items, the same wording everywhere."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from click.testing import CliRunner

from encircle.cli import cli
from encircle.errors import InputError
from encircle.experiments.spec import check_names, experiment_from_dict
from encircle.settings import (
    check_keys,
    choice,
    number,
    parse_items,
    read_value,
    route_params,
    settings_from_dict,
    update_settings,
)
from encircle.strategies import STRATEGIES, make_strategy
from encircle.world import load_scenario, scenario_from_dict
from encircle.world.planner import MPCSettings, mpc_from_dict
from encircle.world.uncertainty import Uncertainty, uncertainty_from_dict


def error(call, *args, **kwargs) -> str:
    with pytest.raises(InputError) as err:
        call(*args, **kwargs)
    message = str(err.value)
    assert "\n" not in message
    return message


# --- number ---------------------------------------------------------------------------------


def test_number_accepts_finite_reals_and_returns_floats():
    assert number(3, "dt") == 3.0 and isinstance(number(3, "dt"), float)
    assert number(np.int64(2), "dt") == 2.0 and number(np.float32(0.5), "dt") == 0.5
    assert number("1.5", "gain", text=True) == 1.5
    assert number(0, "margin", non_negative=True) == 0.0


@pytest.mark.parametrize(
    "value, rules, message",
    [
        (True, {}, "x: expected a number, got True"),
        ("1.5", {}, "x: expected a number, got '1.5'"),
        ("fast", {"text": True}, "x: expected a number, got 'fast'"),
        (None, {}, "x: expected a number, got None"),
        (math.nan, {}, "x: must be finite, got nan"),
        (-math.inf, {}, "x: must be finite, got -inf"),
        (0, {"positive": True}, "x: must be positive, got 0"),
        (-0.1, {"non_negative": True}, "x: must be non-negative, got -0.1"),
        (0.5, {"at_least": 1}, "x: must be at least 1, got 0.5"),
        (1.5, {"non_negative": True, "at_most": 1}, "x: must be at most 1, got 1.5"),
        (1.0, {"below": 1}, "x: must be below 1, got 1.0"),
    ],
)
def test_number_names_the_item_and_the_rule(value, rules, message):
    assert error(number, value, "x", **rules) == message


def test_integers_are_integral_and_say_what_they_must_be():
    assert number(3.0, "n", integer=True) == 3 and isinstance(number(3.0, "n", integer=True), int)
    assert number("4", "n", integer=True, text=True) == 4
    assert error(number, 1.5, "n", integer=True) == "n: expected an integer, got 1.5"
    assert error(number, -1, "n", integer=True, non_negative=True) == "n: expected a non-negative integer, got -1"
    assert error(number, 0, "n", integer=True, positive=True) == "n: expected a positive integer, got 0"
    assert error(number, 1, "n", integer=True, at_least=2, at_most=100) == "n: expected an integer from 2 to 100, got 1"
    assert error(number, True, "n", integer=True) == "n: expected an integer, got True"
    assert error(number, math.inf, "n", integer=True) == "n: expected an integer, got inf"


def test_choice_lists_the_choices_and_suggests_a_near_one():
    assert choice("osqp", "solver", ("daqp", "osqp")) == "osqp"
    assert error(choice, "osqpp", "solver", ("daqp", "osqp")) == (
        "solver: expected 'daqp' or 'osqp', got 'osqpp'; did you mean 'osqp'?"
    )
    assert error(choice, 3, "solver", ("daqp", "osqp")) == "solver: expected 'daqp' or 'osqp', got 3"


# --- mappings -------------------------------------------------------------------------------


def test_check_keys_names_the_path_of_the_key():
    assert check_keys({"a": 1}, "top", ("a", "b")) == {"a": 1}
    assert error(check_keys, {"colour": 1}, "", ("color",)) == "colour: unknown key; did you mean 'color'?"
    near = "world.xmn: unknown key; did you mean 'xmin' or 'xmax'?"
    assert error(check_keys, {"xmn": 1}, "world", ("xmin", "xmax")) == near
    assert error(check_keys, {"q": 1}, "world", ("xmin", "xmax")) == "world.q: unknown key; choose from xmax, xmin"
    assert error(check_keys, {}, "world", ("xmin",), required=("xmin",)) == "world.xmin: missing required key"
    assert error(check_keys, {"z": 1}, "sh", ("gain",), what="parameter") == "sh.z: unknown parameter; choose from gain"
    assert error(check_keys, [1], "mpc", ()) == "mpc: expected a mapping, got list"
    assert error(check_keys, 3, "", ()) == "expected a mapping, got int"


def test_settings_from_dict_prefixes_the_fields_own_errors():
    assert settings_from_dict(MPCSettings, {"horizon_steps": 12}, "mpc") == MPCSettings(horizon_steps=12)
    same = MPCSettings()
    assert settings_from_dict(MPCSettings, same, "mpc") is same
    assert error(settings_from_dict, MPCSettings, {"eps": 0}, "planner") == "planner.eps: must be positive, got 0"


def test_settings_normalise_their_numbers():
    assert Uncertainty(delay=2.0).delay == 2 and isinstance(Uncertainty(delay=2.0).delay, int)
    assert MPCSettings(horizon_steps=12.0) == MPCSettings(horizon_steps=12)
    assert Uncertainty(position_noise=1).position_noise == 1.0


# --- KEY=VALUE items ------------------------------------------------------------------------


def test_values_are_yaml_and_numbers_yaml_leaves_as_text():
    assert read_value("16") == 16 and read_value("0.5") == 0.5 and read_value("1e-3") == 0.001
    assert read_value("true") is True and read_value("[1, 2]") == [1, 2] and read_value("") is None
    assert read_value("osqp") == "osqp" and read_value("inf") == "inf" and read_value(".inf") == math.inf
    assert read_value("[1, 2") == "[1, 2"  # not YAML: the text itself


def test_parse_items_names_the_option_and_the_item():
    assert parse_items(["a=1", " b = x ", "a=2"], "--mpc") == {"a": 2, "b": "x"}
    assert error(parse_items, ["delay"], "--uncertainty") == "--uncertainty: expected KEY=VALUE, got 'delay'"
    assert error(parse_items, ["=3"], "--uncertainty") == "--uncertainty: expected KEY=VALUE, got '=3'"
    robot = "--delay: expected ROBOT=STEPS, got 'pursuer_0'"
    assert error(parse_items, ["pursuer_0"], "--delay", "ROBOT=STEPS") == robot


def test_update_settings_merges_items_over_the_current_settings():
    current = Uncertainty(position_noise=0.1, delay=1)
    updated = update_settings(["delay=3", "error_bound=0.2"], current, uncertainty_from_dict, "--uncertainty")
    assert updated == Uncertainty(position_noise=0.1, delay=3, error_bound=0.2)
    assert update_settings([], current, uncertainty_from_dict, "--uncertainty") is current
    assert update_settings([], None, mpc_from_dict, "--mpc") is None
    assert update_settings(["solver=osqp"], None, mpc_from_dict, "--mpc") == MPCSettings(solver="osqp")
    assert error(update_settings, ["delay=-1"], current, uncertainty_from_dict, "--uncertainty") == (
        "uncertainty.delay: expected a non-negative integer, got -1"
    )


OWNERS = {
    "scenario": {"scenario": {"obstacles"}},
    "pursuers": {"oa-ecbvc": {"shrink_gain", "lookahead"}, "sh": {"gain", "lookahead", "safe"}},
    "evader": {"random-walk": {"turn_sigma", "lookahead"}},
}


def test_route_params_by_group_member_and_unprefixed_key():
    routed = route_params(
        ["obstacles=8", "shrink_gain=1.5", "pursuers.lookahead=2", "sh.safe=false", "evader.turn_sigma=0.2"], OWNERS
    )
    assert routed == {
        "scenario": {"scenario": {"obstacles": 8}},
        "pursuers": {"oa-ecbvc": {"shrink_gain": 1.5, "lookahead": 2}, "sh": {"lookahead": 2, "safe": False}},
        "evader": {"random-walk": {"turn_sigma": 0.2}},
    }
    assert route_params(["random-walk.lookahead=1"], OWNERS)["evader"] == {"random-walk": {"lookahead": 1}}


@pytest.mark.parametrize(
    "item, message",
    [
        ("obstacle=3", "--param obstacle: unknown parameter; did you mean 'obstacles'"),
        ("lookahead=1", "--param lookahead: ambiguous, prefix it with pursuers. or evader."),
        ("sh.gian=1", "--param sh.gian: sh has no parameter 'gian'; did you mean 'gain'?"),
        ("evader.gain=1", "--param evader.gain: evader has no parameter 'gain'; choose from lookahead, turn_sigma"),
        ("purusers.gain=1", "--param purusers.gain: unknown prefix 'purusers'; did you mean 'pursuers'?"),
        ("gain", "--param: expected KEY=VALUE, got 'gain'"),
    ],
)
def test_route_params_errors_name_the_item(item, message):
    assert error(route_params, [item], OWNERS).startswith(message)


# --- the meta-test: every configurable mapping rejects an unknown key through settings ------

SCENARIO = load_scenario("open").to_dict()


def experiment(**change):
    return experiment_from_dict({"name": "t", "scenarios": ["open"], "seeds": 1} | change, source="exp.yaml")


def _strategies_with_parameters():
    return sorted(name for name, info in STRATEGIES.items() if dataclasses.fields(info.params_type))


UNKNOWN_KEYS = [
    # (what, call, the path of the misspelt key, the near key it suggests, "key" or "parameter")
    ("scenario", lambda: scenario_from_dict(SCENARIO | {"dtt": 0.1}), "dtt", "dt", "key"),
    (
        "scenario team",
        lambda: scenario_from_dict(SCENARIO | {"pursuers": SCENARIO["pursuers"] | {"max_sped": 1}}),
        "pursuers.max_sped", "max_speed", "key",
    ),
    (
        "scenario box",
        lambda: scenario_from_dict(SCENARIO | {"world": SCENARIO["world"] | {"xmaxx": 1}}),
        "world.xmaxx", "xmax", "key",
    ),
    (
        "uncertainty",
        lambda: scenario_from_dict(SCENARIO | {"uncertainty": {"delai": 1}}),
        "uncertainty.delai", "delay", "key",
    ),
    (
        "uncertainty alone",
        lambda: uncertainty_from_dict({"eror_bound": 0.1}),
        "uncertainty.eror_bound", "error_bound", "key",
    ),
    ("mpc", lambda: scenario_from_dict(SCENARIO | {"mpc": {"horizon": 20}}), "mpc.horizon", "horizon_steps", "key"),
    ("mpc alone", lambda: mpc_from_dict({"solvr": "osqp"}), "mpc.solvr", "solver", "key"),
    (
        "strategy params",
        lambda: make_strategy("oa-ecbvc", "pursuer", {"shrink_gian": 1.0}),
        "oa-ecbvc.shrink_gian", "shrink_gain", "parameter",
    ),
    ("built-in scenario params", lambda: load_scenario("fig5", obstacle=3), "fig5.obstacle", "obstacles", "parameter"),
    ("experiment file", lambda: experiment(seed=3), "exp.yaml: seed", "seeds", "key"),
    (
        "experiment group",
        lambda: experiment(groups=[{"evader": "static"}]),
        "exp.yaml: groups[0].evader", "evaders", "key",
    ),
    (
        "experiment range",
        lambda: experiment(seeds={"from": 0, "to": 3, "stpe": 1}),
        "exp.yaml: seeds.stpe", "step", "key",
    ),
    (
        "experiment strategy grid",
        lambda: check_names(experiment(pursuers={"sh": {"gian": [1, 2]}})),
        "exp.yaml: pursuers.sh.gian", "gain", "parameter",
    ),
    (
        "experiment scenario grid",
        lambda: check_names(experiment(scenarios={"fig5": {"obstacle": 3}})),
        "exp.yaml: scenarios.fig5.obstacle", "obstacles", "parameter",
    ),
]


@pytest.mark.parametrize("what, call, path, near, kind", UNKNOWN_KEYS, ids=[c[0] for c in UNKNOWN_KEYS])
def test_every_configurable_mapping_rejects_an_unknown_key_through_settings(what, call, path, near, kind):
    message = error(call)
    assert message.startswith(f"{path}: unknown {kind}; did you mean "), message
    assert repr(near) in message


@pytest.mark.parametrize("name", _strategies_with_parameters())
def test_every_registered_strategy_rejects_a_misspelt_parameter(name):
    info = STRATEGIES[name]
    field = dataclasses.fields(info.params_type)[0].name
    message = error(make_strategy, name, info.side, {field + "x": 1})
    assert message.startswith(f"{name}.{field}x: unknown parameter; did you mean ") and repr(field) in message


@pytest.mark.parametrize(
    "args, message",
    [
        (["run", "fig5", "--param", "obstacle=3"], "--param obstacle: unknown parameter; did you mean 'obstacles'?"),
        (["run", "open", "--uncertainty", "delai=1"], "uncertainty.delai: unknown key; did you mean 'delay'?"),
        (["run", "open", "--dynamics", "triple", "--mpc", "horizon=20"], "mpc.horizon: unknown key; did you mean"),
        (["compare", "open", "--seeds", "0", "--param", "sh.gian=1", "--strategies", "sh"],
         "--param sh.gian: sh has no parameter 'gian'; did you mean 'gain'?"),
    ],
)
def test_the_command_line_rejects_unknown_keys_in_one_line(args, message):
    result = CliRunner().invoke(cli, args)
    assert result.exit_code == 2, result.output
    assert result.stderr.strip().splitlines() == [result.stderr.strip()]
    assert result.stderr.strip().startswith(f"error: {message}")
