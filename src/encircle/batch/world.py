"""The batch one step at a time: :class:`BatchWorld`, for vectorised RL environments.

>>> import numpy as np
>>> from encircle.batch import BatchWorld
>>> world = BatchWorld("open", learners="evader")
>>> world.reset(range(4))                          # 4 trials, seeds 0..3
>>> codes, done = world.step(np.zeros((4, 1, 2)))  # the evader's velocities [m/s]
>>> world.pursuers.shape, world.evader.shape       # positions [m], updated in place
((4, 4, 2), (4, 2))
>>> world.reset([100], which=[2])                  # restart trial 2 with seed 100

Each :meth:`BatchWorld.step` advances every running trial by one Δt in compiled code
(:func:`encircle.batch.kernels.step_trials`), with the rules of ``simulate``: the
robots that do not learn follow their strategies; the learners (``"evader"`` or the
whole pursuer team, ``"pursuers"``) take velocity commands [m/s], saturated at their
top speed and projected into their safe polygon (the evader's cell; each pursuer's
S_i of its strategy's plan), as :class:`encircle.envs.PursuitGame` does with
``safe_actions=True``; the projection keeps them collision-free, so no move is
rejected. Without learners a BatchWorld steps exactly the trials :func:`run_batch`
and ``simulate`` run. A finished trial (outcome code ≠ 0) stays as it ended until it
is reset.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..world.scenario import Scenario
from . import kernels as K
from .engine import BatchTrial, Packed, pack, set_threads
from .slots import Slots

__all__ = ["LEARNERS", "STEP_SHARED", "BatchWorld", "step_threads"]

#: Steps of batches with fewer trials per thread than this run in the calling thread. A
#: step of one trial is tens of microseconds while waking the threads for every step
#: costs milliseconds on a busy machine (run_batch wakes them once per batch).
STEP_SHARED = 32


def step_threads(size: int, threads: int | None) -> int:
    """The threads one step of ``size`` trials runs on (1: the serial loop).

    ``threads`` as given (None: every core numba sees, ``NUMBA_NUM_THREADS``, except on
    a busy machine — a 1-minute load average of at least twice that many cores — where
    the threads would mostly wait for each other at every step: then one); and one when
    there would be fewer than :data:`STEP_SHARED` trials per thread.
    """
    count = set_threads(threads)
    if threads is None and count > 1 and hasattr(os, "getloadavg") and os.getloadavg()[0] >= 2 * count:
        count = 1
    return count if size / count >= STEP_SHARED else 1


#: Who takes external commands: nobody, the evader, or every pursuer.
LEARNERS = {"none": K.NO_LEARNER, "evader": K.EVADER_LEARNS, "pursuers": K.PURSUERS_LEARN}


class BatchWorld:
    """B trials of one scenario family, stepped together.

    Parameters
    ----------
    scenario : a built-in name or scenario file (built per seed with ``scenario_params``),
        a Scenario (the same layout for every seed), or a function seed → Scenario.
    learners : ``"none"``, ``"evader"`` or ``"pursuers"``.
    pursuers, evader, pursuer_params, evader_params, max_time : as in ``simulate``
        (every trial must be covered: :func:`encircle.batch.coverage`).
    threads : worker threads (None: chosen per step, :func:`step_threads`).

    State after :meth:`reset` (arrays owned by the world, updated in place):
    ``pursuers`` (B, n, 2) and ``evader`` (B, 2) positions [m], ``steps`` (B,) the
    sample index, ``codes`` (B,) outcome codes (0 running, 1 captured, 2 escaped, 3
    timeout, 4 non-finite), ``encirclement_distance`` (B,) d_e [m], ``phase`` (B,)
    the pursuers' phase (−1: none).
    """

    def __init__(
        self,
        scenario: str | Scenario | Callable[[int], Scenario],
        *,
        learners: str = "none",
        pursuers: str | None = None,
        evader: str | None = None,
        pursuer_params: dict[str, Any] | None = None,
        evader_params: dict[str, Any] | None = None,
        scenario_params: dict[str, Any] | None = None,
        max_time: float | None = None,
        threads: int | None = None,
    ):
        if learners not in LEARNERS:
            raise InputError(f"learners: expected one of {', '.join(LEARNERS)}, got {learners!r}")
        self.learners = learners
        self._source = scenario
        self._scenario_params = dict(scenario_params or {})
        self._strategies = (pursuers, evader, dict(pursuer_params or {}), dict(evader_params or {}))
        self.max_time = max_time
        self.threads = threads
        self.packed: Packed | None = None
        self.seeds: list[int] = []
        self._slots: Slots | None = None
        self._layout: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    # -- set-up -------------------------------------------------------------------------
    def scenario_for(self, seed: int) -> Scenario:
        """The scenario of trial ``seed`` (built in Python, once per reset)."""
        src = self._source
        if isinstance(src, Scenario):
            return src
        if callable(src):
            return src(seed)
        from ..world.loader import load_scenario

        return load_scenario(src, seed=seed, **self._scenario_params)

    def _trials(self, seeds: Sequence[int]) -> list[BatchTrial]:
        p, e, pp, ep = self._strategies
        return [BatchTrial(self.scenario_for(int(s)), int(s), p, e, pp, ep, self.max_time) for s in seeds]

    def _recipe(self, template: Packed) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The layout recipe's arrays when every trial can restart in compiled code: a
        seeded built-in family (not a file of that name), strategies whose constants do
        not depend on the layout (not the random walk, whose turns are drawn per trial)."""
        src = self._source
        if not isinstance(src, str) or Path(src).exists() or template.names[0][1] == "random-walk":
            return None
        from ..world.builtin import layout_recipe

        recipe = layout_recipe(src, self._scenario_params)
        return None if recipe is None else recipe.arrays()

    def reset(self, seeds: Sequence[int], which: Sequence[int] | None = None) -> None:
        """Start trials: all of them with ``seeds`` (one per trial; sets B), or only the
        trials at indices ``which`` with the new ``seeds`` (the others go on). Restarting
        k trials costs O(k) (fixed-size rows, :mod:`encircle.batch.slots`)."""
        seeds = [int(s) for s in seeds]
        if which is None or self._slots is None:
            if which is not None:
                raise InputError("reset: which= needs a first reset of every trial")
            if not seeds:
                raise InputError("trials: the batch needs at least one trial")
            template = pack(self._trials(seeds[:1]))
            self._layout = self._recipe(template)
            self._slots = Slots(template, len(seeds))
            self.packed = self._slots.packed
            self.seeds = list(seeds)
            idx = list(range(len(seeds)))
        else:
            idx = [int(i) for i in which]
            if len(idx) != len(seeds) or any(not 0 <= i < self.size for i in idx):
                raise InputError(f"reset: which= needs one index in [0, {self.size}) per seed, got {list(which)!r}")
        slots = self._slots
        if self._layout is None:
            fresh = pack(self._trials(seeds))
            if fresh.pursuers.shape[1] != slots.packed.pursuers.shape[1]:
                raise InputError("reset: the number of pursuers changed between seeds")
            for j, i in enumerate(idx):
                slots.copy_in(i, fresh, j)
                self.seeds[i] = seeds[j]
            return
        compiled = [j for j, s in enumerate(seeds) if 0 <= s < 2**63]  # seeded() takes int64 seeds
        index = np.array([idx[j] for j in compiled], dtype=np.int64)
        bad = slots.restart(index, np.array([seeds[j] for j in compiled], dtype=np.int64), self._layout)
        if bad >= 0:
            self.scenario_for(seeds[compiled[bad]])  # raises the builder's InputError naming what does not fit
            raise AssertionError(f"seed {seeds[compiled[bad]]}: the compiled layout failed where the builder did not")
        others = sorted(set(range(len(seeds))) - set(compiled))
        if others:
            fresh = pack(self._trials([seeds[j] for j in others]))
            for k, j in enumerate(others):
                slots.copy_in(idx[j], fresh, k)
        for i, seed in zip(idx, seeds):
            self.seeds[i] = seed

    # -- the step -----------------------------------------------------------------------
    def step(self, actions: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """One Δt of every running trial; returns (codes, done), both (B,).

        actions : the learners' velocities [m/s], (B, 1, 2) for the evader, (B, n, 2)
        for the pursuers; None without learners. Rows of finished trials are ignored.
        """
        p = self._state()
        n = p.pursuers.shape[1]
        code = LEARNERS[self.learners]
        if code == K.NO_LEARNER:
            if actions is not None:
                raise InputError("actions: this world has no learners")
            commands = np.zeros((1, 1, 2))
        else:
            shape = (self.size, 1 if code == K.EVADER_LEARNS else n, 2)
            if actions is None:
                raise InputError(f"actions: the {self.learners} learn; give velocities of shape {shape}")
            commands = np.ascontiguousarray(actions, dtype=np.float64)
            if commands.shape != shape:
                raise InputError(f"actions: expected shape {shape}, got {commands.shape}")
            running = p.istate[:, K.CODE] == 0
            if not np.isfinite(commands[running]).all():
                raise InputError("actions: not finite")
        loop = K.step_trials if step_threads(self.size, self.threads) > 1 else K.step_trials_serial
        loop(*p.args(), code, commands)  # type: ignore[call-arg]
        return self.codes, self.codes != 0

    # -- state --------------------------------------------------------------------------
    def _state(self) -> Packed:
        if self.packed is None:
            raise RuntimeError("no trials yet; call reset(seeds) first")
        return self.packed

    @property
    def size(self) -> int:
        """B, the number of trials (0 before the first reset)."""
        return 0 if self.packed is None else self.packed.size

    @property
    def pursuers(self) -> np.ndarray:
        return self._state().pursuers

    @property
    def evader(self) -> np.ndarray:
        return self._state().evader

    @property
    def codes(self) -> np.ndarray:
        return self._state().istate[:, K.CODE].copy()

    @property
    def steps(self) -> np.ndarray:
        return self._state().istate[:, K.STEP].copy()

    @property
    def phase(self) -> np.ndarray:
        return self._state().istate[:, K.PHASE].copy()

    @property
    def encirclement_distance(self) -> np.ndarray:
        return self._state().fstate[:, K.D_E].copy()

    @property
    def max_steps(self) -> np.ndarray:
        """(B,) each trial's step budget (a trial with that many steps has timed out)."""
        return self._state().ints[:, K.MAX_STEPS].copy()

    def scenario(self, b: int) -> Scenario:
        """The Scenario of trial ``b`` (its obstacles, world box, radii), built in Python
        from its seed (a compiled restart builds none: the builder draws the same layout)."""
        self._state()
        return self.scenario_for(self.seeds[b])
