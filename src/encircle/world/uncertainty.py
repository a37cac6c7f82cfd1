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
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

from ..errors import InputError, check_keys

__all__ = ["Uncertainty", "uncertainty_from_dict"]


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
        for name in ("position_noise", "actuation_noise"):
            _non_negative(getattr(self, name), f"uncertainty.{name}")
        for name in ("noise_bound", "actuation_bound", "error_bound"):
            if getattr(self, name) is not None:
                _non_negative(getattr(self, name), f"uncertainty.{name}")
        if isinstance(self.delay, bool) or not isinstance(self.delay, int) or self.delay < 0:
            raise InputError(f"uncertainty.delay: expected a non-negative integer (steps), got {self.delay!r}")
        p = _non_negative(self.drop_probability, "uncertainty.drop_probability")
        if p >= 1.0:
            raise InputError(f"uncertainty.drop_probability: must be below 1, got {self.drop_probability!r}")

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


def _non_negative(v: Any, where: str) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise InputError(f"{where}: expected a finite number, got {v!r}")
    if v < 0:
        raise InputError(f"{where}: must be non-negative, got {v!r}")
    return float(v)


def uncertainty_from_dict(d: Any, where: str = "uncertainty") -> Uncertainty:
    """Parse the ``uncertainty`` mapping; errors name the key."""
    if d is None:
        return Uncertainty()
    if isinstance(d, Uncertainty):
        return d
    values = dict(check_keys(d, where, Uncertainty.__dataclass_fields__))
    if "delay" in values and isinstance(values["delay"], float) and values["delay"].is_integer():
        values["delay"] = int(values["delay"])
    return Uncertainty(**values)
