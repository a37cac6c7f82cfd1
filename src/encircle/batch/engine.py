"""Trials packed for the compiled loop, run to their end, and their results.

:func:`run_batch` is the entry point: B trials (scenarios and seeds, one pursuer and one
evader strategy each, which may differ between trials) are checked (:func:`coverage`),
packed into per-trial rows (:class:`Packed`: constants, state, obstacles with offsets),
stepped in :func:`encircle.batch.kernels.run_trials` and read back as
:class:`~encircle.metrics.Metrics` — equal, field for field, to what
:func:`encircle.simulate` gives for the same scenario and seed (the timing field
``planner_ms_per_step`` aside: see :class:`BatchResult`).
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import InputError
from ..metrics import Metrics, metrics_from
from ..sim.loop import NON_FINITE, OUTCOMES, team_strategy, trial_rngs
from ..sim.trajectory import Trajectory
from ..strategies.am import AreaMinimisation
from ..strategies.evaders import (
    EVADER_RULES,
    EvaderStrategy,
    FleeNearest,
    RandomWalk,
    Static,
    VoronoiCentroid,
    Waypoints,
)
from ..strategies.greedy import Greedy
from ..strategies.oa_ecbvc import OAECBVC
from ..strategies.oavc import OAVC
from ..strategies.safety import ProjectedPursuer
from ..strategies.sh import SurroundHunt
from ..strategies.smart_evaders import GapSeeking, Predictive
from ..world.scenario import Scenario, steps_for
from ..world.scene import Scene
from ..world.uncertainty import uncertainty_from_dict
from . import kernels as K

__all__ = ["BatchResult", "BatchTrial", "Packed", "coverage", "pack", "run_batch", "set_threads"]

#: The strategy classes the compiled loop runs, by side (exact classes: a subclass may
#: change the rule).
PURSUER_RULES = {OAECBVC: K.OA_ECBVC, Greedy: K.GREEDY, OAVC: K.OAVC, SurroundHunt: K.SH, AreaMinimisation: K.AM}
EVADER_CLASSES = {
    VoronoiCentroid: EVADER_RULES["voronoi-centroid"],
    FleeNearest: EVADER_RULES["flee-nearest"],
    RandomWalk: K.RANDOM_WALK,
    Static: EVADER_RULES["static"],
    GapSeeking: K.GAP_SEEKING,
    Predictive: K.PREDICTIVE,
    Waypoints: K.WAYPOINTS,
}

#: Trials per call of the compiled loop in :func:`run_batch`: bounds the memory of the
#: packed rows and of recorded trajectories.
CHUNK = 4096
#: Batches with fewer trials per thread than this run in the calling thread.
SHARED = 2


@dataclass(frozen=True, eq=False)
class BatchTrial:
    """One trial for the batch: what :func:`encircle.simulate` takes, by name.

    ``pursuers``/``evader`` are strategy names (None: the scenario's, else the
    defaults); parameters are merged over the scenario team's as in ``simulate``.
    """

    scenario: Scenario
    seed: int
    pursuers: str | None = None
    evader: str | None = None
    pursuer_params: dict[str, Any] = field(default_factory=dict)
    evader_params: dict[str, Any] = field(default_factory=dict)
    max_time: float | None = None
    dynamics: str | None = None
    uncertainty: Any = None


def _effective(trial: BatchTrial) -> Scenario:
    sc = trial.scenario
    changes: dict[str, Any] = {}
    if trial.dynamics is not None and trial.dynamics != sc.dynamics:
        changes["dynamics"] = trial.dynamics
    if trial.uncertainty is not None:
        changes["uncertainty"] = uncertainty_from_dict(trial.uncertainty)
    return dataclasses.replace(sc, **changes) if changes else sc


def coverage(trial: BatchTrial) -> str | None:
    """None when the compiled loop runs ``trial`` exactly as ``simulate`` does, else a
    one-line reason it does not (the robot model, uncertainty, several evaders, a
    ``sensing`` key, a strategy). Bad input
    (unknown strategy names or parameters) raises InputError as ``simulate`` would."""
    sc = _effective(trial)
    if sc.dynamics != "single":
        return f"dynamics {sc.dynamics!r}: the batch runs the single integrator only"
    u = sc.uncertainty
    if u is not None and u.active:
        return "uncertainty: the batch runs perfect sensing and actuation only"
    if sc.evader.size != 1:
        return f"evaders: {sc.evader.size} evaders; the batch runs games of one evader"
    if sc.sensing is not None:
        return "sensing: the batch runs global information only (no sensing key)"
    p = team_strategy(trial.pursuers, sc.pursuers, "pursuer", trial.pursuer_params)
    e = team_strategy(trial.evader, sc.evader, "evader", trial.evader_params)
    if type(p) not in PURSUER_RULES:
        return f"pursuers {p.name!r}: the batch runs {', '.join(c.name for c in PURSUER_RULES)}"
    if type(e) not in EVADER_CLASSES:
        return f"evader {e.name!r}: the batch runs {', '.join(c.name for c in EVADER_CLASSES)}"
    return None


@dataclass(eq=False)
class Packed:
    """B trials as the compiled loop takes them (every array's first axis is the trial).

    Constants: ``floats`` (B, N_FLOATS) and ``ints`` (B, N_INTS) (columns named in
    :mod:`encircle.batch.kernels`), ``radii`` (B, n), ``evader_radii`` (B, 1),
    ``window`` (B, 4) the escape window (±inf: none), ``world`` (B, 4); the obstacles
    of trial b are ``packed[obstacle_start[b]:obstacle_start[b + 1]]`` (its
    ``ObstacleSet.packed``), its evader's data ``normals[normal_start[b]:normal_start[b + 1]]``:
    a random walk's turns, or the waypoints x0, y0, x1, ... [m].
    State: ``pursuers`` (B, n, 2), ``evader`` (B, 2), ``previous`` (B, n, 2),
    ``fstate`` (B, N_FSTATE + 3 n), ``istate`` (B, N_ISTATE). ``trials`` and the resolved
    strategy names are kept for the results.
    """

    trials: list[BatchTrial]
    scenarios: list[Scenario]
    names: list[tuple[str, str]]
    floats: np.ndarray
    ints: np.ndarray
    radii: np.ndarray
    evader_radii: np.ndarray
    window: np.ndarray
    world: np.ndarray
    packed: np.ndarray
    obstacle_start: np.ndarray
    normals: np.ndarray
    normal_start: np.ndarray
    start_pursuers: np.ndarray
    start_evader: np.ndarray
    start_fstate: np.ndarray
    pursuers: np.ndarray = field(init=False)
    evader: np.ndarray = field(init=False)
    previous: np.ndarray = field(init=False)
    fstate: np.ndarray = field(init=False)
    istate: np.ndarray = field(init=False)

    def __post_init__(self):
        self.reset_state()

    def reset_state(self) -> None:
        """Every trial back at its start (positions, phase, heading)."""
        self.pursuers = self.start_pursuers.copy()
        self.evader = self.start_evader.copy()
        self.previous = np.zeros_like(self.pursuers)
        self.fstate = self.start_fstate.copy()
        self.istate = np.zeros((len(self.trials), K.N_ISTATE), dtype=np.int64)

    @property
    def size(self) -> int:
        return len(self.trials)

    def args(self) -> tuple:
        """The arguments every kernel of :mod:`encircle.batch.kernels` starts with."""
        from ..geometry.quadrature import default_rule

        return (
            self.pursuers, self.evader, self.previous, self.fstate, self.istate, self.floats, self.ints,
            self.radii, self.evader_radii, self.window, self.world, self.packed, self.obstacle_start,
            self.normals, self.normal_start, default_rule(),
        )


_NO_WINDOW = np.array([-np.inf, -np.inf, np.inf, np.inf])


def pack(trials: Sequence[BatchTrial]) -> Packed:
    """Check and pack ``trials`` (all with the same number of pursuers). A trial the
    batch does not cover is an InputError naming it (see :func:`coverage`)."""
    trials = list(trials)
    if not trials:
        raise InputError("trials: the batch needs at least one trial")
    n = trials[0].scenario.pursuers.size
    B = len(trials)
    floats = np.zeros((B, K.N_FLOATS))
    ints = np.zeros((B, K.N_INTS), dtype=np.int64)
    radii = np.zeros((B, n))
    evader_radii = np.zeros((B, 1))
    window = np.zeros((B, 4))
    world = np.zeros((B, 4))
    P0 = np.zeros((B, n, 2))
    E0 = np.zeros((B, 2))
    fs0 = np.zeros((B, K.N_FSTATE + 3 * n))  # with the predictive evader's memory
    obstacle_buffers: list[np.ndarray] = []
    normal_buffers: list[np.ndarray] = []
    scenarios: list[Scenario] = []
    names: list[tuple[str, str]] = []
    for b, trial in enumerate(trials):
        why = coverage(trial)
        if why is not None:
            raise InputError(f"trials[{b}] (seed {trial.seed}): not covered by the batch: {why}")
        sc = _effective(trial)
        if sc.pursuers.size != n:
            raise InputError(f"trials[{b}]: {sc.pursuers.size} pursuers, the batch's first trial has {n}")
        scenarios.append(sc)
        max_steps = sc.max_steps if trial.max_time is None else steps_for(trial.max_time, sc.dt)
        rngs = trial_rngs(trial.seed)
        scene = Scene.from_scenario(sc)  # planner_scene without uncertainty
        p = team_strategy(trial.pursuers, sc.pursuers, "pursuer", trial.pursuer_params)
        e = team_strategy(trial.evader, sc.evader, "evader", trial.evader_params)
        p.reset(scene, rngs.pursuer)  # the strategies resolve their own parameters
        e.reset(scene, rngs.evader)
        assert isinstance(e, EvaderStrategy)  # coverage() checked it
        names.append((p.name, e.name))
        f, i = floats[b], ints[b]
        f[K.DT] = sc.dt
        f[K.VP] = sc.pursuers.max_speed
        f[K.VE] = sc.evader.max_speed
        f[K.RC2] = sc.capture_radius**2
        f[K.RC] = sc.capture_radius
        f[K.ER] = e._radius
        f[K.STEP_LEN] = e._step_length
        i[K.MAX_STEPS] = max_steps
        i[K.P_RULE] = PURSUER_RULES[type(p)]
        i[K.E_RULE] = EVADER_CLASSES[type(e)]
        if isinstance(p, OAECBVC):
            q = p.params
            f[K.PA] = float(q.shrink_gain)
            f[K.PB] = p._speed_step
            f[K.PC] = math.nan if q.encircle_min_half is None else float(q.encircle_min_half)
            f[K.PD] = float(q.loss_hysteresis)
            f[K.PE] = float(p._min_half)
            i[K.DISPLACEMENT] = q.shrink == "displacement"
        elif isinstance(p, ProjectedPursuer):  # greedy, sh, am: the look-ahead is the strategy's
            f[K.PA] = p._reach
            i[K.SAFE] = bool(p.params.safe)
            if isinstance(p, SurroundHunt):
                f[K.PB] = p._reach / p._horizon  # the speed SurroundHunt.desired gives the law
                f[K.PC] = float(p.params.deviation)
                f[K.PD] = float(p.params.gain)
                f[K.PE] = p._horizon
        else:
            f[K.PA] = float(p.params.sigma)
        radii[b] = sc.pursuers.radii
        evader_radii[b] = sc.evader.radii[:1]
        window[b] = _NO_WINDOW if sc.escape is None else sc.escape.as_array()
        world[b] = e._world
        P0[b] = sc.pursuers.positions
        E0[b] = sc.evader.positions[0]
        fs0[b, K.BOX : K.BOX + 4] = math.nan
        obstacle_buffers.append(scene.packed)
        if isinstance(e, RandomWalk):
            # The strategy's own draws, taken ahead: its heading from reset and one turn
            # N(0, σ²) per plan, from the same generator in the same order.
            fs0[b, K.HEADING] = e._heading
            normal_buffers.append(e.rng.normal(0.0, e.params.turn_sigma, size=max_steps))
        elif isinstance(e, Waypoints):
            f[K.EA] = float(e.params.tolerance)
            i[K.LOOP] = bool(e.params.loop)
            normal_buffers.append(e._points)
        else:
            if isinstance(e, GapSeeking):
                f[K.EA] = float(e.params.distance_weight)
                f[K.EB] = float(e.params.overshoot)
            elif isinstance(e, Predictive):
                f[K.EA] = float(e.params.horizon)
            normal_buffers.append(np.zeros(0))
    obstacle_start = np.zeros(B + 1, dtype=np.int64)
    obstacle_start[1:] = np.cumsum([len(o) for o in obstacle_buffers])
    normal_start = np.zeros(B + 1, dtype=np.int64)
    normal_start[1:] = np.cumsum([len(x) for x in normal_buffers])
    return Packed(
        trials, scenarios, names, floats, ints, radii, evader_radii, window, world,
        np.concatenate(obstacle_buffers), obstacle_start, np.concatenate(normal_buffers), normal_start,
        P0, E0, fs0,
    )


def set_threads(threads: int | None) -> int:
    """Use ``threads`` worker threads in the compiled loops (None: every core numba
    sees); returns the number in use."""
    import numba

    if threads is not None:
        from ..settings import number

        threads = number(threads, "threads", integer=True, positive=True)
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]
    else:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)  # type: ignore[attr-defined]
    return numba.get_num_threads()


@dataclass(frozen=True, eq=False)
class BatchResult:
    """What :func:`run_batch` returns, in the order of the trials.

    ``codes`` (B,) int: an index into :data:`~encircle.sim.loop.OUTCOMES`, or
    :data:`~encircle.sim.loop.NON_FINITE` (4) for a trial stopped by a non-finite
    position (``simulate`` raises NonFiniteStateError there: :attr:`metrics` is None
    for it). ``steps`` (B,) the steps each trial took; ``metrics`` the
    :class:`~encircle.metrics.Metrics` of each, with ``planner_ms_per_step`` the
    compiled loop's wall time per step of the whole batch (every thread's share, planning
    and moving together, packing included), not a per-trial planner time;
    ``trajectories`` when recorded.
    """

    codes: np.ndarray
    steps: np.ndarray
    metrics: list[Metrics | None]
    trajectories: list[Trajectory] | None
    #: The whole call [s]; of it, packing the trials (Python, per trial) and the compiled loop.
    wall_time_s: float
    pack_time_s: float = 0.0
    loop_time_s: float = 0.0

    @property
    def outcomes(self) -> list[str]:
        return [OUTCOMES[c] if c < len(OUTCOMES) else "failed" for c in self.codes]


def run_batch(
    trials: Sequence[BatchTrial], *, threads: int | None = None, record: bool = False
) -> BatchResult:
    """Run every trial to its end in the compiled loop (:mod:`encircle.batch.kernels`).

    trials : :class:`BatchTrial` values (each covered: :func:`coverage`); trials with
        different numbers of pursuers run in separate calls.
    threads : worker threads (None: every core); record : also return each trial's
        :class:`~encircle.sim.trajectory.Trajectory` (positions, d_e, phase, box; no
        cells), as ``simulate`` records it.
    """
    trials = list(trials)
    set_threads(threads)
    t0 = time.perf_counter()
    codes = np.zeros(len(trials), dtype=np.int64)
    steps = np.zeros(len(trials), dtype=np.int64)
    metrics: list[Metrics | None] = [None] * len(trials)
    trajectories: list[Trajectory] | None = [None] * len(trials) if record else None  # type: ignore[list-item]
    groups: dict[int, list[int]] = {}
    for b, trial in enumerate(trials):
        groups.setdefault(trial.scenario.pursuers.size, []).append(b)
    times = [0.0, 0.0]
    for members in groups.values():
        for c in range(0, len(members), CHUNK):
            chunk = members[c : c + CHUNK]
            _run_chunk([trials[b] for b in chunk], chunk, record, codes, steps, metrics, trajectories, times)
    wall = time.perf_counter() - t0
    total = max(int(steps.sum()), 1)
    ms = 1e3 * wall * _threads() / total
    metrics = [None if m is None else dataclasses.replace(m, planner_ms_per_step=ms) for m in metrics]
    return BatchResult(codes, steps, metrics, trajectories, wall, times[0], times[1])


def _threads() -> int:
    import numba

    return numba.get_num_threads()


def _run_chunk(trials, where, record, codes, steps, metrics, trajectories, times) -> None:
    t0 = time.perf_counter()
    packed = pack(trials)
    times[0] += time.perf_counter() - t0
    B, n = packed.size, packed.pursuers.shape[1]
    T = int(packed.ints[:, K.MAX_STEPS].max()) + 1 if record else 0
    rec_P = np.zeros((B if record else 0, T, n, 2))
    rec_E = np.zeros((B if record else 0, T, 2))
    rec_D = np.zeros((B if record else 0, T))
    rec_phase = np.full((B if record else 0, T), -1, dtype=np.int8)
    rec_box = np.full((B if record else 0, T, 4), np.nan)
    mf = np.zeros((B, 6))
    mi = np.zeros((B, 6), dtype=np.int64)
    t0 = time.perf_counter()
    threads = _threads()
    if threads > 1 and B / threads >= SHARED:
        import numba

        with numba.parallel_chunksize(1):  # trials differ in length: hand them out one by one
            K.run_trials(*packed.args(), record, rec_P, rec_E, rec_D, rec_phase, rec_box, mf, mi)  # type: ignore[call-arg]
    else:
        args = packed.args()  # the same compiled run_trial as run_trials', trial by trial
        for b in range(B):
            K.run_trial(b, *args, record, rec_P, rec_E, rec_D, rec_phase, rec_box, mf, mi)  # type: ignore[call-arg]
    times[1] += time.perf_counter() - t0
    for j, b in enumerate(where):
        sc = packed.scenarios[j]
        code = int(packed.istate[j, K.CODE])
        k = int(packed.istate[j, K.STEP])
        codes[b] = code
        steps[b] = k
        t = np.round(np.arange(k + 1) * sc.dt, 9)
        if code != NON_FINITE:
            numbers = (
                mf[j, 0], mi[j, 0], mf[j, 1], mf[j, 2], mi[j, 1], mi[j, 2], mi[j, 3], bool(mi[j, 4]),
                mi[j, 5], mf[j, 3], mf[j, 4], mf[j, 5],
            )
            metrics[b] = metrics_from(numbers, t, sc.escape is not None, k, math.nan)
        if record:
            p_name, e_name = packed.names[j]
            trajectories[b] = Trajectory(
                scenario=sc,
                t=t,
                pursuers=rec_P[j, : k + 1].copy(),
                evader=rec_E[j, : k + 1].copy(),
                encirclement_distance=rec_D[j, : k + 1].copy(),
                phase=rec_phase[j, : k + 1].copy(),
                box=rec_box[j, : k + 1].copy(),
                meta={"seed": packed.trials[j].seed, "dynamics": sc.dynamics, "pursuers": p_name, "evader": e_name},
            )
