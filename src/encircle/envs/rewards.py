"""The rewards of the environments: the terms (:class:`Rewards`) and the one formula of a step.

Who gets what is tabled in :mod:`encircle.envs.game`. :func:`step_rewards` is the rule
of a game of one evader, for any batch shape (the games and the compiled backend call
it); :func:`several_rewards` applies it per evader in a game of several.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..sim.loop import OUTCOMES

__all__ = ["CAPTURED", "ESCAPED", "Rewards", "several_rewards", "step_rewards"]

#: Indices into :data:`encircle.sim.loop.OUTCOMES`.
CAPTURED, ESCAPED = OUTCOMES.index("captured"), OUTCOMES.index("escaped")


@dataclass(frozen=True)
class Rewards:
    """Reward terms (see :mod:`encircle.envs.game` for who gets what)."""

    capture: float = 10.0  # [-] pursuers +, evader −
    escape: float = 10.0  # [-] evader +, pursuers −
    collision: float = 1.0  # [-] penalty for a rejected (colliding) move
    step: float = 0.01  # [-] per step: pursuers −, evader +
    capture_progress: float = 0.0  # [1/m] weight of the progress in d_c (encircle.envs.game)
    encircle_progress: float = 0.0  # [1/m] weight of the progress in d_e

    def __post_init__(self):
        for name in ("capture", "escape", "collision", "step", "capture_progress", "encircle_progress"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InputError(f"rewards.{name}: expected a finite number, got {value!r}")

    @property
    def shaped(self) -> bool:
        return self.capture_progress != 0.0 or self.encircle_progress != 0.0


def step_rewards(rewards: Rewards, evader, outcome, rejected, d_c, d_e) -> np.ndarray:
    """The rewards of one step of a game of one evader, for any batch shape.

    evader : bool, whether the learner is the evader; outcome : index into
    :data:`~encircle.sim.loop.OUTCOMES` after the step; rejected : bool, the learner's
    move was rejected; d_c, d_e : pairs (before, after) [m] of the true d_c and d_e.
    All broadcast together; returns float64.
    """
    sign = np.where(evader, -1.0, 1.0)
    outcome = np.asarray(outcome)
    r = -sign * rewards.step
    r = r + np.where(outcome == CAPTURED, sign * rewards.capture, 0.0)
    r = r - np.where(outcome == ESCAPED, sign * rewards.escape, 0.0)
    r = r - np.where(rejected, rewards.collision, 0.0)
    if rewards.shaped:
        (c0, c1), (e0, e1) = d_c, d_e
        shaping = rewards.capture_progress * (np.asarray(c0) - c1) + rewards.encircle_progress * (np.asarray(e0) - e1)
        r = r + sign * shaping
    return np.asarray(r, dtype=np.float64)


def several_rewards(rewards: Rewards, evader_of, in_game, left, rejected, d_c, d_e) -> np.ndarray:
    """The rewards (L,) float64 of one step of a game of several evaders.

    evader_of : (L,) int, each learner's evader index, −1 for a pursuer; in_game : (m,)
    bool, the evaders in the game before the step; left : (m,) int, how each left the
    game in this step (an OUTCOMES index: captured, escaped, or 0 if it did not);
    rejected : (L,) bool; d_c, d_e : pairs (before, after) of (m,) [m], each evader's.

    Evader k in the game before the step is paid :func:`step_rewards` of its own
    leaving and its own d_c, d_e; an evader already out of the game gets 0. A pursuer is
    paid :func:`step_rewards` of no event and the sums over the evaders in the game of
    their d_c, d_e, plus ``capture`` for each evader captured and less ``escape`` for
    each one escaped in the step.
    """
    evader_of = np.asarray(evader_of)
    (c0, c1), (e0, e1) = d_c, d_e
    live = np.flatnonzero(in_game)
    sums = (c0[live].sum(), c1[live].sum()), (e0[live].sum(), e1[live].sum())
    bonus = rewards.capture * np.count_nonzero(left == CAPTURED) - rewards.escape * np.count_nonzero(left == ESCAPED)
    out = np.zeros(len(evader_of))
    for j, k in enumerate(evader_of):
        if k < 0:
            out[j] = step_rewards(rewards, False, 0, rejected[j], *sums) + bonus
        elif in_game[k]:
            out[j] = step_rewards(rewards, True, left[k], rejected[j], (c0[k], c1[k]), (e0[k], e1[k]))
    return out
