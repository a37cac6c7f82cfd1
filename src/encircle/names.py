"""The names every layer shares and the command line offers before any heavy import:
the two sides, the strategy each runs when none is named, the robot models, and what
a trained policy's algorithm may be.

Plain data, importable without numpy: ``encircle --help`` and shell completion read it.
:mod:`encircle.core` and :mod:`encircle.world.scenario` export the same objects.
"""

from __future__ import annotations

from typing import Literal

__all__ = [
    "DEFAULT_EVADER",
    "DEFAULT_PURSUERS",
    "DEFAULT_STRATEGIES",
    "DYNAMICS",
    "SB3_ALGORITHMS",
    "SIDES",
    "TORCHSCRIPT",
    "Side",
]

Side = Literal["pursuer", "evader"]
#: The two sides, pursuers first (the order of every per-side tuple).
SIDES: tuple[Side, Side] = ("pursuer", "evader")

#: The paper's method and its evader (Eq. 20): what runs when no strategy is named.
DEFAULT_PURSUERS = "oa-ecbvc"
DEFAULT_EVADER = "voronoi-centroid"
DEFAULT_STRATEGIES: dict[Side, str] = {"pursuer": DEFAULT_PURSUERS, "evader": DEFAULT_EVADER}

#: Robot models a scenario can name (``dynamics`` key); ``single`` is the clamped
#: single integrator of ALGORITHM.md §3.
DYNAMICS = ("single", "triple", "unicycle")

#: What a trained policy's ``algorithm`` may be: Stable-Baselines3's algorithms for
#: continuous actions, by class name, or a TorchScript module.
SB3_ALGORITHMS = ("A2C", "DDPG", "PPO", "SAC", "TD3")
TORCHSCRIPT = "torchscript"
