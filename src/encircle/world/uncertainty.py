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

from dataclasses import asdict, dataclass
from typing import Any

from ..settings import number, settings_from_dict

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


def uncertainty_from_dict(d: Any, where: str = "uncertainty") -> Uncertainty:
    """Parse the ``uncertainty`` mapping; errors name the key."""
    if d is None:
        return Uncertainty()
    return settings_from_dict(Uncertainty, d, where)
