"""The uncertainties of real hardware, as scenario data (the ``uncertainty`` key).

=====================  =========================================================  ==========
key                    meaning                                                    unit
=====================  =========================================================  ==========
``position_noise``     σ of Gaussian noise on every sensed position (per axis)    m
``noise_bound``        truncates each sensing-noise vector to this norm           m
``delay``              positions arrive this many steps late                      steps
``drop_probability``   per step and side, the update is lost (plan on the last)   –
``actuation_noise``    σ of a per-step displacement of every robot (per axis)     m
``actuation_bound``    truncates each actuation-noise vector to this norm         m
``error_bound``        declared bound on the position error; radii inflate by it  m
=====================  =========================================================  ==========

The models themselves are in :mod:`encircle.sim.sensing`.

What a declared ``error_bound`` must cover (:func:`needed_error_bound`, docs/dynamics.md):
the most by which a robot's true path can leave the polygon it was planned in over one
step. For the single integrator and the unicycle, which steer from the sensed position,
that is the sensing error plus the step's actuation displacement::

    β ≥ noise_bound + delay·(v_max·Δt + actuation_bound) + actuation_bound

(the noise's bound; the motion, own steps and actuation noise, made while the
observation is ``delay`` steps stale; v_max the fastest team's speed). Gaussian noise
without its bound, or dropped updates (an observation stale for any number of steps),
have no bound; nor has actuation noise on the unicycle: pushed inside a buffer, its
arcs from there are refused and it turns on the spot while the noise adds up. The triple
integrator separates robots by their committed plans, which each robot knows exactly:
sensing error moves only its goals, and β ≥ actuation_bound.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from ..errors import InputError
from ..settings import number, settings_from_dict

__all__ = ["LENGTHS", "Uncertainty", "needed_error_bound", "uncertainty_from_dict"]

#: The keys that are lengths [m] (checked against the scene's size by the scenario).
LENGTHS = ("position_noise", "noise_bound", "actuation_noise", "actuation_bound", "error_bound")


@dataclass(frozen=True)
class Uncertainty:
    """Sensing and actuation uncertainty of a scenario (all zero: none)."""

    position_noise: float = 0.0
    noise_bound: float | None = None
    delay: int = 0
    drop_probability: float = 0.0
    actuation_noise: float = 0.0
    actuation_bound: float | None = None
    error_bound: float | None = None

    def __post_init__(self):
        checked = {
            "delay": number(self.delay, "delay", integer=True, non_negative=True),
            "drop_probability": number(self.drop_probability, "drop_probability", non_negative=True, below=1),
        }
        for name in ("position_noise", "actuation_noise"):
            checked[name] = number(getattr(self, name), name, non_negative=True)
        for name in ("noise_bound", "actuation_bound", "error_bound"):
            if getattr(self, name) is not None:
                checked[name] = number(getattr(self, name), name, non_negative=True)
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    def check_trial(self, steps: int) -> None:
        """InputError unless a trial of ``steps`` steps outlasts the ``delay``: with a delay
        of ``steps`` or more every robot would see only the start positions."""
        if self.delay >= steps:
            raise InputError(
                f"uncertainty.delay: {self.delay:,} steps is not shorter than the trial ({steps:,} steps); "
                "every observation would be the start positions"
            )

    @property
    def active(self) -> bool:
        """Whether anything differs from perfect sensing and actuation."""
        return self != Uncertainty()

    @property
    def inflation(self) -> float:
        """By how much [m] the planners inflate every radius: the declared error bound."""
        return float(self.error_bound or 0.0)

    def to_dict(self) -> dict[str, Any]:
        """Only the keys that differ from the defaults."""
        default = asdict(Uncertainty())
        return {k: v for k, v in asdict(self).items() if v != default[k]}


def needed_error_bound(u: Uncertainty, dynamics: str, dt: float, max_speed: float) -> tuple[float, str]:
    """The error bound [m] the safety argument needs under ``u`` (``math.inf``: none
    suffices), with how it adds up: robots of model ``dynamics`` stepping ``dt`` [s] at
    up to ``max_speed`` [m/s] (the fastest team's). See the module docstring."""
    act, why_act = 0.0, ""
    if u.actuation_noise > 0.0:
        if u.actuation_bound is None:
            return math.inf, "actuation_noise has no actuation_bound (Gaussian: unbounded)"
        act, why_act = u.actuation_bound, f"actuation_bound {u.actuation_bound:g}"
    if dynamics == "triple":  # sensing error moves only the goals (committed plans are exact)
        return act, why_act or "no actuation noise"
    if act and dynamics == "unicycle":
        return math.inf, "a unicycle pushed into a buffer turns on the spot, and actuation noise adds up"
    if u.drop_probability > 0.0:
        return math.inf, "drop_probability > 0 leaves the observation stale for any number of steps"
    terms = []
    noise = 0.0
    if u.position_noise > 0.0:
        if u.noise_bound is None:
            return math.inf, "position_noise has no noise_bound (Gaussian: unbounded)"
        noise = u.noise_bound
        terms.append(f"noise_bound {noise:g}")
    stale = u.delay * (max_speed * dt + act)
    if u.delay:
        motion = f"max_speed {max_speed:g} m/s × dt {dt:g} s" + (f" + {why_act}" if act else "")
        terms.append(f"delay {u.delay} × ({motion})")
    if act:
        terms.append(why_act)
    return noise + stale + act, " + ".join(terms) or "no noise, no delay"


def uncertainty_from_dict(d: Any, where: str = "uncertainty") -> Uncertainty:
    """Parse the ``uncertainty`` mapping; errors name the key."""
    if d is None:
        return Uncertainty()
    return settings_from_dict(Uncertainty, d, where)
