"""The triple integrator's planner settings, as scenario data (the ``mpc`` key).

The receding-horizon QP itself (paper Eq. 19) is :mod:`encircle.control.mpc`; this
module holds only what a scenario file says about it, so that the world layer describes
a scenario completely without importing the movers.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from ..settings import choice, number, settings_from_dict

__all__ = ["LIMIT_SHAPES", "MAX_HORIZON", "SOLVERS", "MPCSettings", "mpc_from_dict"]

#: QP solvers the planner can call.
SOLVERS = ("daqp", "osqp")

#: Inner polygons of the norm balls (see :mod:`encircle.control.mpc`).
LIMIT_SHAPES = ("octagon", "box")

#: Longest horizon accepted [steps]; the QP grows with its square.
MAX_HORIZON = 100


@dataclass(frozen=True)
class MPCSettings:
    """Horizon, weights and solver settings of the receding-horizon QP.

    horizon_steps: N (2 to :data:`MAX_HORIZON`); position_weight, terminal_weight: w_p on
    p_1..p_{N−1} and on p_N [1/m²]; velocity_weight, acceleration_weight, jerk_weight:
    regularisers; limit_shape: "octagon" or "box" (inner polygons of the norm balls, see
    :mod:`encircle.control.mpc`); margin: tightening [m] of the containment rows in the
    QP (never beyond the committed plan's slack); limit_margin: relative tightening of the
    limit rows in the QP (the exact check uses the true limits); solver: "daqp" or
    "osqp"; eps, max_iter: OSQP's absolute and relative tolerances and its iteration cap.
    """

    horizon_steps: int = 10
    position_weight: float = 1.0
    terminal_weight: float = 5.0
    velocity_weight: float = 0.0
    acceleration_weight: float = 0.001
    jerk_weight: float = 1e-4
    limit_shape: str = "octagon"
    margin: float = 1e-3
    limit_margin: float = 1e-2
    solver: str = "daqp"
    eps: float = 1e-4
    max_iter: int = 60

    def __post_init__(self):
        checked = {
            "horizon_steps": number(self.horizon_steps, "horizon_steps", integer=True, at_least=2, at_most=MAX_HORIZON),
            "max_iter": number(self.max_iter, "max_iter", integer=True, positive=True),
            "limit_shape": choice(self.limit_shape, "limit_shape", LIMIT_SHAPES),
            "solver": choice(self.solver, "solver", SOLVERS),
            "limit_margin": number(self.limit_margin, "limit_margin", non_negative=True, below=1),
        }
        for name in ("position_weight", "terminal_weight", "eps"):
            checked[name] = number(getattr(self, name), name, positive=True)
        for name in ("velocity_weight", "acceleration_weight", "jerk_weight", "margin"):
            checked[name] = number(getattr(self, name), name, non_negative=True)
        for name, value in checked.items():
            object.__setattr__(self, name, value)

    def to_dict(self) -> dict[str, Any]:
        """Only the keys that differ from the defaults."""
        default = asdict(MPCSettings())
        return {k: v for k, v in asdict(self).items() if v != default[k]}


def mpc_from_dict(d: Any, where: str = "mpc") -> MPCSettings:
    """Parse the scenario's ``mpc`` mapping (fields of :class:`MPCSettings`); errors name the key."""
    return settings_from_dict(MPCSettings, d, where)
