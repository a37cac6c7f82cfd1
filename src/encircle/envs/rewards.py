"""The rewards of the environments: the terms (:class:`Rewards`) and the one formula of a step.

Who gets what is tabled in :mod:`encircle.envs.game`. :func:`reward` is the rule of one
learner's step in a game of one evader, compiled, so the vector environments' fused step
(:mod:`encircle.envs.fused`) calls it too; :func:`step_rewards` applies it over any batch
shape (the games), :func:`several_rewards` per evader in a game of several.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from ..errors import InputError
from ..sim.loop import OUTCOMES

__all__ = ["CAPTURED", "ESCAPED", "REWARD_TERMS", "Rewards", "reward", "several_rewards", "step_rewards"]

#: Indices into :data:`encircle.sim.loop.OUTCOMES`.
CAPTURED, ESCAPED = OUTCOMES.index("captured"), OUTCOMES.index("escaped")
#: The order of :class:`Rewards`' terms in the ``terms`` array of :func:`reward`.
REWARD_TERMS = ("capture", "escape", "collision", "step", "capture_progress", "encircle_progress")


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
        for name in REWARD_TERMS:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise InputError(f"rewards.{name}: expected a finite number, got {value!r}")

    @property
    def shaped(self) -> bool:
        return self.capture_progress != 0.0 or self.encircle_progress != 0.0

    @property
    def terms(self) -> np.ndarray:
        """(6,) float64, the terms in :data:`REWARD_TERMS` order (what :func:`reward` takes)."""
        return np.array([getattr(self, t) for t in REWARD_TERMS], dtype=np.float64)


@njit(cache=True, error_model="numpy")
def reward(terms, evader, code, rejected, shaped, c0, c1, e0, e1):
    """One learner's reward of a step: terms (6,) in :data:`REWARD_TERMS` order; evader :
    whether the learner is the evader; code : the outcome after the step (an index into
    :data:`~encircle.sim.loop.OUTCOMES`); rejected : its move was rejected; c0, c1 and
    e0, e1 : the true d_c and d_e before and after [m] (used when ``shaped``)."""
    sign = -1.0 if evader else 1.0
    r = -sign * terms[3]
    r = r + (sign * terms[0] if code == CAPTURED else 0.0)
    r = r - (sign * terms[1] if code == ESCAPED else 0.0)
    r = r - (terms[2] if rejected else 0.0)
    if shaped:
        r = r + sign * (terms[4] * (c0 - c1) + terms[5] * (e0 - e1))
    return r


def step_rewards(rewards: Rewards, evader, outcome, rejected, d_c, d_e) -> np.ndarray:
    """The rewards of one step of a game of one evader, for any batch shape (:func:`reward`
    of each element).

    evader : bool, whether the learner is the evader; outcome : index into
    :data:`~encircle.sim.loop.OUTCOMES` after the step; rejected : bool, the learner's
    move was rejected; d_c, d_e : pairs (before, after) [m] of the true d_c and d_e.
    All broadcast together; returns float64.
    """
    (c0, c1), (e0, e1) = d_c, d_e
    args = np.broadcast_arrays(evader, outcome, rejected, c0, c1, e0, e1)
    terms, shaped = rewards.terms, rewards.shaped
    out = np.empty(args[0].shape)
    for at in np.ndindex(out.shape):
        ev, code, hit, *d = (x[at] for x in args)
        out[at] = reward(terms, bool(ev), int(code), bool(hit), shaped, *(float(v) for v in d))
    return out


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
