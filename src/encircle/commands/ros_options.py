"""What every ``encircle ros`` sub-command checks and parses alike: cyclonedds present,
the scenario and its robots' ROS names, the DDS domain and ``ROBOT=VALUE`` items."""

from __future__ import annotations

from ..errors import InputError

__all__: list[str] = []


def _need_cyclonedds() -> None:
    try:
        import cyclonedds  # noqa: F401
    except ImportError:
        raise InputError("the ROS 2 runtime needs cyclonedds (the ros extra): pip install cyclonedds") from None


def _scenario(spec: str, seed: int, scenario_params: dict):
    from ..world import load_scenario

    return load_scenario(spec, seed=seed, **scenario_params)


def _robots(scenario: str, seed: int, names: str | None, loopback: bool):
    """The scenario and its robots' ROS names, for a node or the world process; with
    ``loopback`` this process's DDS is confined to the loopback interface."""
    import os

    from ..ros.fleet import robot_ros_names
    from ..ros.messages import loopback_config

    if loopback:
        os.environ["CYCLONEDDS_URI"] = loopback_config()
    sc = _scenario(scenario, seed, {})
    try:
        return sc, robot_ros_names(sc, _names(names))
    except ValueError as e:
        raise InputError(f"--names: {e}") from None


def _domain(domain: int | None) -> int:
    """``--domain``, else ``ROS_DOMAIN_ID``, else 0; checked to lie in 0..232."""
    import os

    where = "--domain"
    if domain is None:
        text = os.environ.get("ROS_DOMAIN_ID", "").strip()
        if not text:
            return 0
        where = "ROS_DOMAIN_ID"
        try:
            domain = int(text)
        except ValueError:
            raise InputError(f"ROS_DOMAIN_ID: expected an integer 0..232, got {text!r}") from None
    if not 0 <= domain <= 232:
        raise InputError(f"{where}: expected 0..232, got {domain}")
    return domain


def _parse_pairs(pairs, what: str, form: str, **rules) -> dict:
    """``{ROBOT: value}`` of the ``--what ROBOT=VALUE`` items, each value checked by
    :func:`encircle.settings.number` with ``rules``."""
    from ..settings import number, parse_items

    items = parse_items(pairs, f"--{what}", form)
    return {robot: number(v, f"--{what} {robot}", **rules) for robot, v in items.items()}

def _names(value: str | None):
    return [s.strip() for s in value.split(",")] if value else None
