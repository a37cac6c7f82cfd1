"""A trial as a command line names it: the scenario, the strategy names, ``--param``,
``--dynamics``, ``--uncertainty``, ``--mpc`` and ``--sensing``.

Shared by ``encircle run``, ``encircle compare`` and ``encircle ros run``: strategy
names default to the scenario file's own, else to :data:`encircle.core.DEFAULT_STRATEGIES`;
``--param KEY=VALUE`` items are routed by :func:`encircle.settings.route_params` to the
scenario's parameters and to each strategy's; ``--uncertainty``, ``--mpc`` and ``--sensing`` items are
merged over the scenario's own settings by :func:`encircle.settings.update_settings`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Collection, Sequence
from pathlib import Path
from typing import Any

from ..errors import InputError, suggest
from ..names import DEFAULT_EVADER, DEFAULT_PURSUERS, DEFAULT_STRATEGIES, Side

__all__ = [
    "EVADER_HELP",
    "PURSUERS_HELP",
    "TRUST_HELP",
    "check_outputs",
    "param_owners",
    "resolve_trial",
    "scenario_source",
    "strategy_name",
    "trial_settings",
    "trusted",
]

PURSUERS_HELP = f"pursuer strategy (default: the scenario's, else {DEFAULT_PURSUERS})"
EVADER_HELP = f"evader strategy (default: the scenario's, else {DEFAULT_EVADER})"
TRUST_HELP = (
    "let the policy evader load a model file that needs unpickling, or a TorchScript module: "
    "this runs code from the file, so only for a file from someone you trust (docs/rl.md)"
)


def trusted(evader: str, evader_params: dict[str, Any], trust: bool, option: str = "--trust-model") -> dict[str, Any]:
    """``evader_params`` with ``trust: true`` when ``trust`` (``--trust-model``) is given;
    an InputError naming ``option`` if the evader is not the ``policy`` evader."""
    if not trust:
        return evader_params
    if evader != "policy":
        raise InputError(f"{option}: trusts a policy evader's model file, but the evader is {evader!r}")
    return {**evader_params, "trust": True}


def scenario_source(spec: str):
    """``(builtin, scenario_file)``: the built-in scenario named ``spec`` (its factory,
    not yet built) or the scenario file ``spec`` loaded; the other is None."""
    from ..world import BUILTIN_SCENARIOS, load_scenario

    builtin = BUILTIN_SCENARIOS.get(spec)
    return builtin, (None if builtin else load_scenario(spec))


def strategy_name(side: Side, name: str | None, option: str, scenario_file=None, spec: str = "") -> str:
    """``name``, else the scenario file's ``strategy`` for ``side``, else the default; an
    unknown name is an InputError naming ``option`` (or the file's key)."""
    from ..strategies.base import strategy_names

    if name is not None and not name.strip():
        raise InputError(f"{option}: expected the {side} strategy's name, got {name!r}")
    key = "pursuers" if side == "pursuer" else "evader"
    own = getattr(scenario_file, key).strategy if scenario_file is not None else None
    chosen = name if name is not None else own or DEFAULT_STRATEGIES[side]
    if chosen not in strategy_names(side):
        where = option if name else f"{Path(spec).name}: {key}.strategy"
        raise InputError(f"{where}: unknown {side} strategy {chosen!r}{suggest(chosen, strategy_names(side))}")
    return chosen


def param_owners(
    scenario_params: Collection[str], pursuers: Sequence[str], evader: str
) -> dict[str, dict[str, set[str]]]:
    """What ``--param`` can set (the ``owners`` of :func:`encircle.settings.route_params`):
    the scenario's parameters, each pursuer strategy's and the evader strategy's."""
    from ..strategies.base import STRATEGIES

    def keys(name: str) -> set[str]:
        return {f.name for f in dataclasses.fields(STRATEGIES[name].params_type)}

    return {
        "scenario": {"scenario": set(scenario_params)},
        "pursuers": {name: keys(name) for name in pursuers},
        "evader": {evader: keys(evader)},
    }


def resolve_trial(scenario: str, pursuers: str | None, evader: str | None, seed: int, params: Sequence[str]):
    """The scenario, strategy names and strategy parameters a command line asks for.

    ``pursuers`` and ``evader`` are the ``--pursuers`` / ``--evader`` names (None: the
    scenario file's, else the defaults); ``params`` are ``--param KEY=VALUE`` items.
    Returns ``(scenario, pursuer_name, evader_name, pursuer_params, evader_params)``.
    """
    from ..settings import number, route_params
    from ..world import load_scenario

    seed = number(seed, "--seed", integer=True, non_negative=True)
    builtin, sc_file = scenario_source(scenario)
    p_name = strategy_name("pursuer", pursuers, "--pursuers", sc_file, scenario)
    e_name = strategy_name("evader", evader, "--evader", sc_file, scenario)
    routed = route_params(params, param_owners(builtin.params if builtin else {}, [p_name], e_name))
    s_kw: dict[str, Any] = routed["scenario"]["scenario"]
    sc = sc_file if sc_file is not None else load_scenario(scenario, seed=seed, **s_kw)
    return sc, p_name, e_name, routed["pursuers"][p_name], routed["evader"][e_name]


def trial_settings(
    sc, dynamics: str | None, uncertainty: Sequence[str], mpc: Sequence[str], sensing: Sequence[str] = ()
):
    """The scenario ``sc`` with ``--dynamics``, ``--uncertainty KEY=VALUE…``, ``--mpc
    KEY=VALUE…`` and ``--sensing KEY=VALUE…`` applied (the last three merged over the
    scenario's own settings)."""
    from ..settings import update_settings
    from ..world.planner import mpc_from_dict
    from ..world.sensing_range import sensing_from_dict
    from ..world.uncertainty import uncertainty_from_dict

    changes: dict[str, Any] = {}
    if dynamics is not None:
        changes["dynamics"] = dynamics
    if uncertainty:
        changes["uncertainty"] = update_settings(uncertainty, sc.uncertainty, uncertainty_from_dict, "--uncertainty")
    if mpc:
        if (dynamics or sc.dynamics) != "triple":
            raise InputError(
                f"--mpc: sets the triple integrator's planner, but the dynamics are {dynamics or sc.dynamics!r} "
                "(add --dynamics triple)"
            )
        changes["mpc"] = update_settings(mpc, sc.mpc, mpc_from_dict, "--mpc")
    if sensing:
        changes["sensing"] = update_settings(sensing, sc.sensing, sensing_from_dict, "--sensing")
    return dataclasses.replace(sc, **changes) if changes else sc


def check_outputs(
    save: str | None = None,
    plot: str | None = None,
    animation: str | None = None,
    html: str | None = None,
    result: str | None = None,
) -> None:
    """Check a trial's output files before any work (:func:`encircle.outputs.check_output`
    for each: the extension its writer writes, so no two can be the same file, and a
    writable directory); an InputError naming the first that cannot be written."""
    from ..outputs import check_output

    if save:
        check_output(save, (".npz",), "trajectory")
    if plot:
        from ..viz.static import check_figure_path

        check_figure_path(plot)
    if animation:
        from ..viz.animate import check_animation_path

        check_animation_path(animation)
    if html:
        from ..viz.replay import check_replay_path

        check_replay_path(html)
    if result:
        check_output(result, (".json",), "result")
