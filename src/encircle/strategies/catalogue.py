"""The built-in strategies as data: name, side, summary and parameters, importable
without numpy or the kernels, so ``encircle strategies`` and shell completion start at
once.

Each built-in is declared here once (:data:`BUILTIN_STRATEGIES`) with its ``Params``, a
frozen dataclass that checks its values; the class that plans is registered by its
module under the same name (:func:`encircle.strategies.base.builtin`) and imported on
first use.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InputError
from ..names import SB3_ALGORITHMS, TORCHSCRIPT, Side

__all__ = [
    "BUILTIN_STRATEGIES",
    "MIN_SIGMA",
    "BlockadeParams",
    "BuiltinStrategy",
    "ChaseParams",
    "GapSeekingParams",
    "GreedyParams",
    "NoParams",
    "OAECBVCParams",
    "OAVCParams",
    "PolicyParams",
    "PredictiveParams",
    "ProjectedParams",
    "RandomWalkParams",
    "SurroundHuntParams",
    "WaypointsParams",
]


@dataclass(frozen=True)
class NoParams:
    """A strategy without parameters."""


@dataclass(frozen=True)
class ChaseParams:
    """How a pursuer strategy chases in a game of several evaders
    (:mod:`~encircle.strategies.assignment`): assignment: the rule that gives each pursuer
    its evader, ``balanced`` (balanced nearest assignment with hysteresis) or ``nearest``;
    min_group: pursuers per chased evader while enough remain [-] (balanced);
    reassign_hysteresis: the fraction by which a new assignment must shorten the total
    pursuer–evader distance to replace the current one (1: reassign only when an evader
    leaves the game) (balanced)."""

    assignment: str = "balanced"
    min_group: int = 3
    reassign_hysteresis: float = 0.2

    def __post_init__(self):
        from .assignment import ASSIGNMENTS

        if self.assignment not in ASSIGNMENTS:
            raise InputError(f"assignment: expected one of {', '.join(ASSIGNMENTS)}, got {self.assignment!r}")
        if not self.min_group >= 1:
            raise InputError(f"min_group: must be at least 1, got {self.min_group}")
        if not 0 <= self.reassign_hysteresis <= 1:
            raise InputError(f"reassign_hysteresis: must be in [0, 1], got {self.reassign_hysteresis}")

    def assigner(self):
        """A new assigner of this rule (:func:`~encircle.strategies.assignment.make_assigner`)."""
        from .assignment import make_assigner

        return make_assigner(self.assignment, self.min_group, self.reassign_hysteresis)


@dataclass(frozen=True)
class ProjectedParams(ChaseParams):
    """safe: project each step into S_i (False: the raw law, collisions possible);
    lookahead: how far ahead the law's motion is projected [s], None for the law's
    tuned value for the robot model (:attr:`ProjectedPursuer.LOOKAHEAD`; one step
    Δt for the single integrator, the exact law; movers that plan over a horizon
    and stop at their goal, such as ``triple``, want about 1 s); and the
    several-evader chase of :class:`ChaseParams`."""

    safe: bool = True
    lookahead: float | None = None

    def __post_init__(self):
        super().__post_init__()
        if self.lookahead is not None and not self.lookahead > 0:
            raise InputError(f"lookahead: must be positive, got {self.lookahead}")


@dataclass(frozen=True)
class GreedyParams(ProjectedParams):
    assignment: str = "nearest"


@dataclass(frozen=True)
class OAECBVCParams(ChaseParams):
    """shrink: "speed" or "displacement" (how D of Eq. 15 is set);
    shrink_gain: multiplies D [-]; min_box_half: Δ_min [m], None for r_c/√2;
    loss_hysteresis: ε [m] beyond the hull before encirclement counts as lost;
    encircle_min_half: floor [m] on Δx, Δy of Eq. (8) while encircling, None for
    none (the paper); default 0.5 m, chosen by measurement (benchmarks/fig5.py
    --floor-study). Without it, E can collapse to a segment when every pursuer
    reaches the evader's x or y: the cells become segments and the team can
    freeze in a line behind an obstacle.

    Several evaders: the chase of :class:`ChaseParams`."""

    shrink: str = "speed"
    shrink_gain: float = 1.0
    min_box_half: float | None = None
    loss_hysteresis: float = 0.05
    encircle_min_half: float | None = 0.5

    def __post_init__(self):
        super().__post_init__()
        if self.shrink not in ("speed", "displacement"):
            raise InputError(f"shrink: expected 'speed' or 'displacement', got {self.shrink!r}")
        if not self.shrink_gain > 0:
            raise InputError(f"shrink_gain: must be positive, got {self.shrink_gain}")
        if self.min_box_half is not None and not self.min_box_half > 0:
            raise InputError(f"min_box_half: must be positive, got {self.min_box_half}")
        if self.encircle_min_half is not None and not self.encircle_min_half > 0:
            raise InputError(f"encircle_min_half: must be positive, got {self.encircle_min_half}")
        if not self.loss_hysteresis >= 0:
            raise InputError(f"loss_hysteresis: must be non-negative, got {self.loss_hysteresis}")


#: The least σ [m] of OAVC: below a centimetre φ is a point mass next to robots of
#: decimetres, and the adaptive quadrature's work grows as 1/σ (fig5, 4 pursuers: 1 ms a
#: step at σ = 0.5, 25 ms at 0.01, over a second at 0.001; σ = 1e-300 never finishes a step).
MIN_SIGMA = 0.01


@dataclass(frozen=True)
class OAVCParams(ChaseParams):
    """sigma: σ of the evader's information density φ [m], at least :data:`MIN_SIGMA`;
    and the several-evader chase of :class:`ChaseParams`."""

    sigma: float = 2.0

    def __post_init__(self):
        super().__post_init__()
        if not self.sigma >= MIN_SIGMA:
            raise InputError(
                f"sigma: must be at least {MIN_SIGMA:g} m (a point mass at the robots' scale; "
                f"the adaptive quadrature's work grows as 1/sigma), got {self.sigma}"
            )


@dataclass(frozen=True)
class SurroundHuntParams(ProjectedParams):
    """deviation: λ, the largest deviation from the line of sight [rad];
    gain: k in β = λ(1 − exp(−k S C)) [-]."""

    deviation: float = math.pi / 2
    gain: float = 1.0

    def __post_init__(self):
        super().__post_init__()
        if not 0.0 <= self.deviation <= math.pi / 2:
            raise InputError(f"deviation: must be in [0, π/2], got {self.deviation}")
        if not self.gain >= 0.0:
            raise InputError(f"gain: must be non-negative, got {self.gain}")


@dataclass(frozen=True)
class BlockadeParams(ProjectedParams):
    """shrink_gain: D of Eq. (15) = shrink_gain · v_p,max · Δt [-], applied from the
    first step; min_box_half: Δ_min [m], None for r_c/√2; lead_max: cap on the
    interception time T_i [s] (0: aim at p_e itself); spread: gain of the turn toward
    the wider angular gap [-]; cell_weight: w, weight of the OA-ECBVC cell term in
    the heading [-] (0: none, 1: OA-ECBVC's goal only); escape_weight: weight of the
    escape-blocking direction added to the unit intercept direction [-] (0: none);
    lead_radius: intercept to within r_c (true) or to the point itself (false)."""

    shrink_gain: float = 4.0
    min_box_half: float | None = None
    lead_max: float = 4.0
    spread: float = 0.0
    cell_weight: float = 0.0
    escape_weight: float = 8.0
    lead_radius: bool = True

    def __post_init__(self):
        super().__post_init__()
        if not self.shrink_gain > 0:
            raise InputError(f"shrink_gain: must be positive, got {self.shrink_gain}")
        if self.min_box_half is not None and not self.min_box_half > 0:
            raise InputError(f"min_box_half: must be positive, got {self.min_box_half}")
        if not self.lead_max >= 0:
            raise InputError(f"lead_max: must be non-negative, got {self.lead_max}")
        if not self.spread >= 0:
            raise InputError(f"spread: must be non-negative, got {self.spread}")
        if not 0 <= self.cell_weight <= 1:
            raise InputError(f"cell_weight: must be in [0, 1], got {self.cell_weight}")
        if not self.escape_weight >= 0:
            raise InputError(f"escape_weight: must be non-negative, got {self.escape_weight}")


@dataclass(frozen=True)
class RandomWalkParams:
    turn_sigma: float = 0.5

    def __post_init__(self):
        # Beyond a few radians the heading is uniform anyway; the bound keeps the
        # summed heading finite over any run (MAX_STEPS turns of 1000 σ).
        if not 0 <= self.turn_sigma <= 1000:
            raise InputError(f"turn_sigma: must be between 0 and 1000 rad, got {self.turn_sigma}")


@dataclass(frozen=True)
class WaypointsParams:
    points: tuple = ()
    loop: bool = False
    tolerance: float = 0.05

    def __post_init__(self):
        import numpy as np  # here, not at import: the catalogue is read without numpy

        try:
            pts = np.asarray(self.points, dtype=float).reshape(-1, 2)
        except (TypeError, ValueError):
            raise InputError(f"points: expected [[x, y], ...], got {self.points!r}") from None
        if len(pts) == 0 or not np.all(np.isfinite(pts)):
            raise InputError("points: give at least one finite [x, y] waypoint")
        object.__setattr__(self, "points", tuple(map(tuple, pts.tolist())))


@dataclass(frozen=True)
class GapSeekingParams:
    """overshoot: how far beyond the gap's midpoint the evader aims [m];
    distance_weight: gap score = width − distance_weight · distance to its midpoint
    [-] (0: the widest gap)."""

    overshoot: float = 2.0
    distance_weight: float = 0.0

    def __post_init__(self):
        if not self.overshoot >= 0:
            raise InputError(f"overshoot: must be non-negative, got {self.overshoot}")
        if not self.distance_weight >= 0:
            raise InputError(f"distance_weight: must be non-negative, got {self.distance_weight}")


@dataclass(frozen=True)
class PredictiveParams:
    """horizon: extrapolation time τ [s]; p̂_i = p_i + τ (p_i − p_i⁻)/Δt, p_i⁻ pursuer
    i's position in the previous observation (no motion assumed for a pursuer it did
    not see then: at the first step, or under limited sensing)."""

    horizon: float = 1.0

    def __post_init__(self):
        if not self.horizon >= 0:
            raise InputError(f"horizon: must be non-negative, got {self.horizon}")


@dataclass(frozen=True)
class PolicyParams:
    path: str = ""
    algorithm: str = ""  # an SB3 class name (PPO, SAC, ...); default: the metadata's, else the zip's
    trust: bool = False  # load a file that needs unpickling (or a TorchScript module): runs its code

    def __post_init__(self):
        if not self.path:
            raise InputError("path: give the trained policy's file (path=MODEL.zip or MODEL.pt)")
        if not isinstance(self.trust, bool):
            raise InputError(f"trust: expected true or false, got {self.trust!r}")
        if self.algorithm:
            from ..settings import choice  # here: the catalogue is read without yaml

            choice(self.algorithm, "algorithm", (*SB3_ALGORITHMS, TORCHSCRIPT))


@dataclass(frozen=True)
class BuiltinStrategy:
    """A built-in strategy: what the registry lists before its class is imported.

    module : the module that registers its class (``encircle.learned`` for the trained
    policy, which sits above the strategies as the package's own plug-in).
    """

    name: str
    side: Side
    summary: str
    params: type
    module: str


#: Every built-in by name, pursuers first, in the order the registry shows them.
BUILTIN_STRATEGIES: dict[str, BuiltinStrategy] = {
    spec.name: spec
    for spec in (
        BuiltinStrategy(
            "am",
            "pursuer",
            "area minimisation: toward the midpoint of the edge shared with the evader's cell (baseline)",
            ProjectedParams,
            "encircle.strategies.am",
        ),
        BuiltinStrategy(
            "blockade",
            "pursuer",
            "the project's own: intercept, cut off the straight escape routes, shrink E from step one, inside S_i",
            BlockadeParams,
            "encircle.strategies.blockade",
        ),
        BuiltinStrategy(
            "greedy",
            "pursuer",
            "straight at the evader at full speed, step projected into S_i (baseline)",
            GreedyParams,
            "encircle.strategies.greedy",
        ),
        BuiltinStrategy(
            "oa-ecbvc",
            "pursuer",
            "OA-ECBVC: move to the centroid of S_i ∩ E; shrink E once encircled (the paper)",
            OAECBVCParams,
            "encircle.strategies.oa_ecbvc",
        ),
        BuiltinStrategy(
            "oavc",
            "pursuer",
            "OAVC (Pierson & Rus 2017): to the Gaussian-weighted centroid of the obstacle-aware BVC (baseline)",
            OAVCParams,
            "encircle.strategies.oavc",
        ),
        BuiltinStrategy(
            "sh",
            "pursuer",
            "surrounding and hunting (Fang et al. 2022): deviate to even the angular gaps (baseline)",
            SurroundHuntParams,
            "encircle.strategies.sh",
        ),
        BuiltinStrategy(
            "voronoi-centroid",
            "evader",
            "Eq. 20: toward the centroid of its own Voronoi cell, bounded by the world box (default)",
            NoParams,
            "encircle.strategies.evaders",
        ),
        BuiltinStrategy(
            "flee-nearest",
            "evader",
            "one full-speed step straight away from the nearest pursuer",
            NoParams,
            "encircle.strategies.evaders",
        ),
        BuiltinStrategy(
            "random-walk",
            "evader",
            "correlated random walk at full speed (heading noise turn_sigma per step)",
            RandomWalkParams,
            "encircle.strategies.evaders",
        ),
        BuiltinStrategy("static", "evader", "does not move", NoParams, "encircle.strategies.evaders"),
        BuiltinStrategy(
            "waypoints",
            "evader",
            "visits the scripted points in order (param points=[[x,y],...], loop=true|false)",
            WaypointsParams,
            "encircle.strategies.evaders",
        ),
        BuiltinStrategy(
            "gap-seeking",
            "evader",
            "through the widest gap between hull neighbours; outside the hull, straight away from it",
            GapSeekingParams,
            "encircle.strategies.smart_evaders",
        ),
        BuiltinStrategy(
            "predictive",
            "evader",
            "toward the centroid of its cell among the pursuers extrapolated over a horizon (param horizon [s])",
            PredictiveParams,
            "encircle.strategies.smart_evaders",
        ),
        BuiltinStrategy(
            "policy",
            "evader",
            "a trained policy: path= a Stable-Baselines3 .zip or TorchScript .pt with its .json metadata",
            PolicyParams,
            "encircle.learned",
        ),
    )
}
