"""Limited sensing and communication, as scenario data (the ``sensing`` key).

=================  ===============================================================  ====
key                meaning                                                          unit
=================  ===============================================================  ====
``range``          R_s: each robot senses the robots and obstacles within R_s of    m
                   itself; ``null`` (or no ``sensing`` key): unlimited, the paper
``communication``  what the pursuers share: ``none``; ``neighbours`` (one hop: what   –
                   the pursuers within R_s sense); ``multi-hop`` (flooded over the
                   graph of pursuers within R_s of each other)
``evader_range``   the evaders' own R_s, set apart from the pursuers'; ``null``: the   m
                   same as ``range``
=================  ===============================================================  ====

The models are in :mod:`encircle.sim.knowledge`; why they stay collision-free, and the
smallest range that does (:func:`minimum_sensing_range`), in docs/sensing.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from ..settings import choice, number, settings_from_dict

if TYPE_CHECKING:
    from .scenario import Scenario

__all__ = ["COMMUNICATION", "SensingRange", "minimum_sensing_range", "sensing_from_dict"]

#: The communication modes, least shared first.
COMMUNICATION = ("none", "neighbours", "multi-hop")


@dataclass(frozen=True)
class SensingRange:
    """Limited sensing: ``range`` R_s [m] (None: unlimited), the pursuers'
    ``communication`` (one of :data:`COMMUNICATION`) and the evaders' own range
    ``evader_range`` [m] (None: ``range``)."""

    range: float | None = None
    communication: str = "none"
    evader_range: float | None = None

    def __post_init__(self):
        for key in ("range", "evader_range"):
            if getattr(self, key) is not None:
                object.__setattr__(self, key, number(getattr(self, key), key, positive=True))
        choice(self.communication, "communication", COMMUNICATION)

    @property
    def evaders(self) -> float | None:
        """The evaders' R_s [m] (None: unlimited)."""
        return self.range if self.evader_range is None else self.evader_range

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"range": self.range, "communication": self.communication}
        if self.evader_range is not None:
            d["evader_range"] = self.evader_range
        return d


def sensing_from_dict(d: Any, where: str = "sensing") -> SensingRange:
    """Parse the ``sensing`` mapping; errors name the key (``sensing.range``)."""
    if d is None:
        return SensingRange()
    return settings_from_dict(SensingRange, d, where)


def minimum_sensing_range(sc: Scenario, side: str | None = None) -> tuple[float, str]:
    """The smallest R_s [m] that keeps the game collision-free, and which pair sets it:
    of ``side``'s robots (``pursuer``: ``range``, ``evader``: ``evader_range``), or of
    both (None: one range for every robot).

    Single integrator and unicycle: two robots a, b more than (v_a + v_b)·Δt + r_a + r_b
    apart cannot touch within one step (each moves at most v·Δt), so they need no
    separating half-plane; with R_s at least that, every pair that could touch senses
    each other and is separated as with global information. The pairs: two pursuers
    (2·v_p·Δt + the two largest r_i), a pursuer and an evader ((v_p + v_e)·Δt + r_p + r_e:
    the bisector of Eq. 12, and an evader's disc once it left the game), two evaders
    (2·v_e·Δt + the two largest r_e, with several); an obstacle needs v·Δt + r, less
    than any of these.

    Triple integrator (horizon T_h = N·Δt): every plan a robot commits to, and every plan
    it solves for, stays within v·T_h of where it is, so teammates more than
    (v_a + v_b)·T_h + r_a + r_b apart need not know each other's committed plans: two
    pursuers 2·v_p·T_h + r_i + r_j, two evaders 2·v_e·T_h + r_a + r_b; the held discs and
    obstacles the mover cuts by lie within √2·v_p·T_h + r_p + r_e (its box's corner).

    The radii are the planners': inflated by a declared ``uncertainty.error_bound`` β.
    With sensing error the robots sense each other from sensed positions, within β of
    the truth with the step's motion, so the inflated radii add the 2β a pair needs.

    Both sides must sense a pursuer–evader pair (each cuts its own cell by their
    bisector); only the pursuers need the pursuer pairs and the held discs, only the
    evaders the evader pairs.
    """
    dt = sc.dt
    vp, ve = sc.pursuers.max_speed, sc.evader.max_speed
    beta = sc.uncertainty.inflation if sc.uncertainty is not None and sc.uncertainty.active else 0.0
    rp = sorted((sc.pursuers.radii + beta).tolist(), reverse=True)
    re = sorted((sc.evader.radii + beta).tolist(), reverse=True)
    inflated = f" (radii inflated by error_bound {beta:g})" if beta else ""
    pairs = [
        (
            (vp + ve) * dt + rp[0] + re[0],
            f"a pursuer and an evader: (v_p + v_e)·dt + r_p + r_e = ({vp:g} + {ve:g})·{dt:g} + {rp[0]:g} + {re[0]:g}"
            + inflated,
        )
    ]
    if len(rp) > 1 and side != "evader":
        pairs.append(
            (
                2 * vp * dt + rp[0] + rp[1],
                f"two pursuers: 2·v_p·dt + r_i + r_j = 2·{vp:g}·{dt:g} + {rp[0]:g} + {rp[1]:g}" + inflated,
            )
        )
    if len(re) > 1 and side != "pursuer":
        pairs.append(
            (
                2 * ve * dt + re[0] + re[1],
                f"two evaders: 2·v_e·dt + r_a + r_b = 2·{ve:g}·{dt:g} + {re[0]:g} + {re[1]:g}" + inflated,
            )
        )
    if sc.dynamics == "triple":
        from .planner import MPCSettings

        steps = (sc.mpc or MPCSettings()).horizon_steps
        th = steps * dt
        horizon = f"T_h = {steps}·{dt:g} s"
        if side != "evader":
            pairs.append(
                (
                    math.sqrt(2.0) * vp * th + rp[0] + re[0],
                    f"a pursuer's plan and a held disc: √2·v_p·T_h + r_p + r_e = √2·{vp:g}·{th:g} + {rp[0]:g} + "
                    f"{re[0]:g}, {horizon}" + inflated,
                )
            )
        if len(rp) > 1 and side != "evader":
            pairs.append(
                (
                    2 * vp * th + rp[0] + rp[1],
                    f"two pursuers' plans: 2·v_p·T_h + r_i + r_j = 2·{vp:g}·{th:g} + {rp[0]:g} + {rp[1]:g}"
                    f", {horizon}" + inflated,
                )
            )
        if len(re) > 1 and side != "pursuer":
            pairs.append(
                (
                    2 * ve * th + re[0] + re[1],
                    f"two evaders' plans: 2·v_e·T_h + r_a + r_b = 2·{ve:g}·{th:g} + {re[0]:g} + {re[1]:g}"
                    f", {horizon}" + inflated,
                )
            )
    return max(pairs)
