"""The batched engine's compiled loop: B trials, each stepped by the shared rules.

One step of trial b, from sample k to k + 1, is :func:`advance` — the same sequence
:func:`encircle.simulate` runs through :class:`~encircle.sim.loop.World`, with the same
compiled functions:

==============================  ======================================================
the pursuers' plan              :func:`~encircle.strategies.oa_ecbvc.box_half_rule`
                                (Eqs. 8, 15, phases) and
                                :func:`~encircle.cells.pursuer_cells_kernel` (Eqs.
                                10–14); OAVC: :func:`~encircle.strategies.oavc.
                                oavc_kernel`; the projected laws, their desired
                                points — greedy: :func:`~encircle.strategies.safety.
                                step_toward_into`, SH: :func:`~encircle.strategies.sh.
                                sh_desired`, AM: :func:`~encircle.strategies.am.
                                am_desired` — into S_i ∩ R_i by :func:`~encircle.
                                strategies.safety.safe_steps_kernel`
the evader's plan               :func:`~encircle.cells.evader_cell_kernel`, the wish —
                                :func:`~encircle.strategies.evaders.evader_wish`
                                (Eq. 20, flee, random walk, static), :func:`~encircle.
                                strategies.smart_evaders.gap_seeking_wish`,
                                :func:`~encircle.strategies.smart_evaders.
                                predictive_wish`, :func:`~encircle.strategies.evaders.
                                waypoint_wish` — then :func:`~encircle.cells.
                                project_into`
the move (Eqs. 16–17)           :func:`~encircle.control.clamp.clamped_step_into`
d_e (Eq. 1)                     :func:`~encircle.geometry._kernels.encirclement_distance`
capture, escape, timeout        :func:`~encircle.sim.loop.event_code`
the metrics                     :func:`~encircle.metrics.trajectory_metrics`
==============================  ======================================================

Per-trial constants and state are rows of small arrays (column names below), so one
compiled specialisation serves every covered strategy pair. :func:`run_trials` runs
each trial to its end in a ``prange`` (one trial per thread at a time, with its own
buffers); :func:`step_trials` advances every running trial by one step (the step-wise
API of :class:`encircle.batch.BatchWorld`); :func:`step_trials` has a ``_serial`` twin,
the same loop in the calling thread, for batches smaller than a few trials per thread.
A small batch runs :func:`run_trial` itself, one call per trial from Python: a serial
twin of :func:`run_trials` would be one more top-level kernel, and numba re-optimises
each top-level kernel together with everything it calls (seconds on first use).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from ..cells import evader_cell_kernel, max_vertices, project_into, pursuer_cells_kernel
from ..control.clamp import clamped_step_into
from ..geometry._kernels import ZERO, encirclement_distance
from ..geometry.exact import python_hypot
from ..geometry.obstacles import obstacle_count
from ..metrics import trajectory_metrics
from ..sim.loop import event_code
from ..strategies.am import am_desired
from ..strategies.evaders import EVADER_RULES, evader_wish, waypoint_wish
from ..strategies.oa_ecbvc import box_half_rule, shrink_distance
from ..strategies.oavc import oavc_kernel
from ..strategies.safety import safe_steps_kernel, step_toward_into
from ..strategies.sh import sh_desired
from ..strategies.smart_evaders import gap_seeking_wish, predictive_wish

# Pursuer rules (``ints[:, P_RULE]``).
OA_ECBVC, GREEDY, OAVC, SH, AM = 0, 1, 2, 3, 4
# Evader rules (``ints[:, E_RULE]``): evader_wish's (EVADER_RULES), then the others.
RANDOM_WALK = EVADER_RULES["random-walk"]
GAP_SEEKING, PREDICTIVE, WAYPOINTS = 4, 5, 6
# Float constants per trial (``floats[b, ·]``): Δt [s], v_p,max, v_e,max [m/s], r_c² [m²],
# r_c [m], r_e [m], v_e,max·Δt [m], then the pursuer rule's parameters PA..PE:
#   oa-ecbvc: shrink_gain, gain·v_p,max·Δt, encircle_min_half (NaN: none), ε, Δ_min
#   greedy, am: v_p,max·look-ahead τ; oavc: σ;
#   sh: v_p,max·τ, v_p,max (as (v_p,max·τ)/τ), λ, k, τ;
# and the evader rule's EA, EB: gap-seeking: distance_weight, overshoot [m];
#   predictive: horizon [s]; waypoints: tolerance [m].
DT, VP, VE, RC2, RC, ER, STEP_LEN, PA, PB, PC, PD, PE, EA, EB = range(14)
N_FLOATS = 14
# Integer constants per trial: the step budget, the rules, OA-ECBVC's shrink mode
# (1: displacement), a projected law's ``safe`` (greedy, sh, am), waypoints' ``loop``.
MAX_STEPS, P_RULE, E_RULE, DISPLACEMENT, SAFE, LOOP = range(6)
N_INTS = 6
# Float state: Δ of the last capture-phase box [m], the random walk's heading [rad],
# d_e of the current sample [m], the box E of the last plan [m] (NaN: none); then, from
# EVADER_MEMORY, the predictive evader's memory (3 n: each pursuer's x, y at its last
# plan and 1.0 once seen; ``smart_evaders.predictive_wish``).
HALF_X, HALF_Y, HEADING, D_E, BOX = 0, 1, 2, 3, 4
N_FSTATE = EVADER_MEMORY = 8
# Integer state: the sample index, the outcome code (event_code), the pursuers' phase
# (−1: none), the encirclement losses, whether ``previous`` holds positions, the
# waypoint the evader heads for.
STEP, CODE, PHASE, LOSSES, HAS_PREVIOUS, WAYPOINT = range(6)
N_ISTATE = 6
# Who takes external commands in step_trials.
NO_LEARNER, EVADER_LEARNS, PURSUERS_LEARN = 0, 1, 2
#: Relative slack on the top speed before a commanded velocity is scaled down.
SPEED_SLACK = 1e-12


@njit(cache=True, error_model="numpy")
def _plan_pursuers(b, P, E, previous, fs, st, fc, ic, radii, world, obstacles, quadrature, safe_k):
    """The pursuers' goals (n, 2) and safe polygons (n, ≥2, K) of trial b at its current
    sample; updates the phase state. ``safe_k`` (n,) receives the polygons' vertex counts."""
    p = P[b]
    e = E[b]
    n = p.shape[0]
    rule = ic[b, P_RULE]
    if rule == OA_ECBVC:
        has_previous = st[b, HAS_PREVIOUS] == 1
        shrink = shrink_distance(p, previous[b], has_previous, ic[b, DISPLACEMENT] == 1, fc[b, PA], fc[b, PB])
        phase, losses, hx, hy, half_x, half_y = box_half_rule(
            st[b, PHASE], st[b, LOSSES], fs[b, HALF_X], fs[b, HALF_Y], p, e, fs[b, D_E],
            fc[b, PC], fc[b, PD], fc[b, PE], shrink,
        )
        st[b, PHASE] = phase
        st[b, LOSSES] = losses
        fs[b, HALF_X] = half_x
        fs[b, HALF_Y] = half_y
        if ic[b, DISPLACEMENT] == 1:
            for i in range(n):
                previous[b, i, 0] = p[i, 0]
                previous[b, i, 1] = p[i, 1]
            st[b, HAS_PREVIOUS] = 1
        box = np.empty(4)
        box[0] = e[0] - hx
        box[1] = e[1] - hy
        box[2] = e[0] + hx
        box[3] = e[1] + hy
        for c in range(4):
            fs[b, BOX + c] = box[c]
        polygons, goals, counts = pursuer_cells_kernel(p, radii[b], e, box, obstacles)
        for i in range(n):
            safe_k[i] = counts[i, 0]
        return goals, polygons
    st[b, PHASE] = -1
    for c in range(4):
        fs[b, BOX + c] = math.nan
    if rule == OAVC:
        polygons, counts, goals = oavc_kernel(p, radii[b], e, world[b], fc[b, PA], obstacles, quadrature)
        for i in range(n):
            safe_k[i] = counts[i]
        return goals, polygons
    # A ProjectedPursuer: the law's desired points, projected into S_i ∩ R_i.
    if rule == GREEDY:
        want = np.empty((n, 2))
        step_toward_into(p, E[b : b + 1], fc[b, PA], want)
    elif rule == SH:
        want = sh_desired(p, e, fc[b, PB], fc[b, PC], fc[b, PD], fc[b, PE])
    else:
        want = am_desired(p, e, world[b], fc[b, PA])
    polygons, counts, goals = safe_steps_kernel(p, radii[b], e, fc[b, PA], want, obstacles)
    for i in range(n):
        safe_k[i] = counts[i]
    if ic[b, SAFE] == 0:
        for i in range(n):
            safe_k[i] = 0  # the raw law: no safe polygon to project a learner into
        return want, polygons
    return goals, polygons


@njit(cache=True, error_model="numpy")
def _plan_evader(b, P, E, fs, st, fc, ic, evader_radii, world, obstacles, normals, normal_start, cell):
    """The evader's goal (2,) of trial b; its cell goes into ``cell`` (2, K); returns
    (goal, vertex count)."""
    e = E[b]
    p = P[b]
    k, gx, gy, _ = evader_cell_kernel(p, e, evader_radii[b, 0], world[b], obstacles, cell)
    rule = ic[b, E_RULE]
    wish = np.empty(2)
    if rule == GAP_SEEKING:
        wish[0], wish[1] = gap_seeking_wish(p, e, fs[b, D_E], fc[b, EA], fc[b, EB], fc[b, STEP_LEN])
    elif rule == PREDICTIVE:
        n = p.shape[0]
        memory = fs[b, EVADER_MEMORY : EVADER_MEMORY + 3 * n].copy()
        scratch = np.empty((2, cell.shape[1]))
        wish[0], wish[1] = predictive_wish(
            p, np.arange(n), memory, e, evader_radii[b, 0], world[b], obstacles, scratch, fc[b, DT], fc[b, EA],
            fc[b, STEP_LEN],
        )
        fs[b, EVADER_MEMORY : EVADER_MEMORY + 3 * n] = memory
    elif rule == WAYPOINTS:
        points = normals[normal_start[b] : normal_start[b + 1]]
        wish[0], wish[1], st[b, WAYPOINT] = waypoint_wish(
            points, st[b, WAYPOINT], e[0], e[1], fc[b, EA], ic[b, LOOP] == 1
        )
    else:
        heading = fs[b, HEADING]
        if rule == RANDOM_WALK:  # this plan's turn, drawn beforehand
            heading += normals[normal_start[b] + st[b, STEP]]
            fs[b, HEADING] = heading
        wish[0], wish[1] = evader_wish(rule, p, e, gx, gy, fc[b, STEP_LEN], heading)
    return project_into(cell, k, e, wish), k


@njit(cache=True, error_model="numpy")
def _command(p, v, max_speed, dt, safe, safe_k):
    """A learner's target p + sat(v)·Δt [m], projected into its safe polygon (2, K)
    with ``safe_k`` vertices (none when 0), as ``PursuitGame.step`` with safe actions."""
    vx = v[0]
    vy = v[1]
    speed = python_hypot(vx, vy)
    if speed > max_speed * (1.0 + SPEED_SLACK):
        f = max_speed / speed
        vx = vx * f
        vy = vy * f
    target = np.empty(2)
    target[0] = p[0] + vx * dt
    target[1] = p[1] + vy * dt
    if safe_k > 0:
        return project_into(safe, safe_k, p, target)
    return target


@njit(cache=True, error_model="numpy")
def land(p, target):
    """A learner's full-speed target can sit an ulp beyond the mover's reach: land on it."""
    if python_hypot(p[0] - target[0], p[1] - target[1]) <= 1e-12:
        p[0] = target[0]
        p[1] = target[1]


@njit(cache=True, error_model="numpy")
def close_step(b, P, E, fs, st, fc, ic, window):
    """The last part of :func:`advance`: sample k + 1, its d_e and events."""
    k = st[b, STEP] + 1
    st[b, STEP] = k
    fs[b, D_E] = encirclement_distance(P[b], E[b, 0], E[b, 1])
    st[b, CODE] = event_code(P[b], E[b], fc[b, RC2], window[b], k, ic[b, MAX_STEPS])


@njit(cache=True, error_model="numpy")
def advance(
    b, P, E, previous, fs, st, fc, ic, radii, evader_radii, window, world, packed, obstacle_start,
    normals, normal_start, quadrature, learner, actions, project, goals, e_goal, finish,
):
    """One Δt of trial b: plan both sides at sample k and move every robot; learners
    take ``actions[b]`` (velocities [m/s]), their targets projected into their safe
    polygons when ``project``. The targets go into ``goals`` (n, 2) and ``e_goal`` (2,).
    With ``finish``, the learners then land on their targets (:func:`land`) and sample
    k + 1 gets its d_e and events (:func:`close_step`); without, the caller does both
    (the vector envs reject moves in between). ``project`` and ``finish`` are passed as
    ``np.bool_``, never as literals: one compiled specialisation serves every caller."""
    obstacles = packed[obstacle_start[b] : obstacle_start[b + 1]]
    n = P.shape[1]
    safe_k = np.zeros(n, dtype=np.int64)
    plan, polygons = _plan_pursuers(b, P, E, previous, fs, st, fc, ic, radii, world, obstacles, quadrature, safe_k)
    goals[:] = plan
    cell = np.empty((2, max_vertices(n, obstacle_count(obstacles))))
    wish, e_k = _plan_evader(b, P, E, fs, st, fc, ic, evader_radii, world, obstacles, normals, normal_start, cell)
    e_goal[:] = wish
    dt = fc[b, DT]
    if learner == PURSUERS_LEARN:
        for i in range(n):
            t = _command(P[b, i], actions[b, i], fc[b, VP], dt, polygons[i, 0:2], safe_k[i] if project else 0)
            goals[i, 0] = t[0]
            goals[i, 1] = t[1]
    elif learner == EVADER_LEARNS:
        e_goal[:] = _command(E[b], actions[b, 0], fc[b, VE], dt, cell, e_k if project else 0)
    clamped_step_into(P[b], goals, fc[b, VP], dt, P[b])
    eg = np.empty((1, 2))
    eg[0, 0] = e_goal[0]
    eg[0, 1] = e_goal[1]
    clamped_step_into(E[b : b + 1], eg, fc[b, VE], dt, E[b : b + 1])


    if not finish:
        return
    if learner == PURSUERS_LEARN:
        for i in range(n):
            land(P[b, i], goals[i])
    elif learner == EVADER_LEARNS:
        land(E[b], e_goal)
    close_step(b, P, E, fs, st, fc, ic, window)


@njit(cache=True, error_model="numpy")
def start(b, P, E, fs, st, ic):
    """Sample 0 of trial b (positions already in P, E): d_e, and the outcome a trial
    has before any step (running, or a timeout when it may take no step)."""
    fs[b, D_E] = encirclement_distance(P[b], E[b, 0], E[b, 1])
    st[b, STEP] = 0
    st[b, CODE] = 3 if ic[b, MAX_STEPS] == 0 else 0
    st[b, PHASE] = 0 if ic[b, P_RULE] == OA_ECBVC else -1
    st[b, LOSSES] = 0
    st[b, HAS_PREVIOUS] = 0
    st[b, WAYPOINT] = 0
    fs[b, EVADER_MEMORY:] = 0.0  # the predictive evader has seen no pursuer yet


@njit(cache=True, error_model="numpy")
def _record(k, b, P, E, fs, st, tP, tE, tD):
    for i in range(P.shape[1]):
        tP[k, i, 0] = P[b, i, 0]
        tP[k, i, 1] = P[b, i, 1]
    tE[k, 0] = E[b, 0]
    tE[k, 1] = E[b, 1]
    tD[k] = fs[b, D_E]


@njit(cache=True, error_model="numpy")
def run_trial(
    b, P, E, previous, fs, st, fc, ic, radii, evader_radii, window, world, packed, obstacle_start,
    normals, normal_start, quadrature, record, rec_P, rec_E, rec_D, rec_phase, rec_box, metrics_f, metrics_i,
):
    """Trial b from its start to its end, with its own trajectory buffers; then its
    metrics (:func:`~encircle.metrics.trajectory_metrics`) into ``metrics_f`` (B, 6):
    d_mo, d_eo, d_mp, final d_c, mean pursuer path, evader path, and ``metrics_i``
    (B, 6): obstacle hits, pursuer hits, capture sample, encirclement sample, escaped,
    losses (not for a trial that ended non-finite). With ``record``, also its samples
    into ``rec_*`` (B, T_max + 1, ...)."""
    n = P.shape[1]
    start(b, P, E, fs, st, ic)
    T = ic[b, MAX_STEPS] + 1
    tP = np.empty((T, n, 2))
    tE = np.empty((T, 2))
    tD = np.empty(T)
    no_actions = np.zeros((1, 1, 2))
    goals = np.empty((n, 2))
    e_goal = np.empty(2)
    _record(ZERO, b, P, E, fs, st, tP, tE, tD)  # not a literal 0 (geometry._kernels.ZERO)
    while st[b, CODE] == 0:
        k = st[b, STEP]
        advance(
            b, P, E, previous, fs, st, fc, ic, radii, evader_radii, window, world, packed, obstacle_start,
            normals, normal_start, quadrature, np.int64(NO_LEARNER), no_actions,  # int64, as step_trials passes it:
            np.bool_(True), goals, e_goal, np.bool_(True),  # one compilation of advance serves every caller
        )
        if record:
            rec_phase[b, k] = st[b, PHASE]
            for c in range(4):
                rec_box[b, k, c] = fs[b, BOX + c]
        _record(k + 1, b, P, E, fs, st, tP, tE, tD)
    S = st[b, STEP] + 1
    if record:
        for k in range(S):
            for i in range(n):
                rec_P[b, k, i, 0] = tP[k, i, 0]
                rec_P[b, k, i, 1] = tP[k, i, 1]
            rec_E[b, k, 0] = tE[k, 0]
            rec_E[b, k, 1] = tE[k, 1]
            rec_D[b, k] = tD[k]
    if st[b, CODE] == 4:
        return
    obstacles = packed[obstacle_start[b] : obstacle_start[b + 1]]
    m = trajectory_metrics(tP[:S], tE[:S], tD[:S], radii[b], evader_radii[b], fc[b, RC], window[b], obstacles)
    metrics_f[b, 0] = m[0]
    metrics_i[b, 0] = m[1]
    metrics_f[b, 1] = m[2]
    metrics_f[b, 2] = m[3]
    metrics_i[b, 1] = m[4]
    metrics_i[b, 2] = m[5]
    metrics_i[b, 3] = m[6]
    metrics_i[b, 4] = m[7]
    metrics_i[b, 5] = m[8]
    metrics_f[b, 3] = m[9]
    metrics_f[b, 4] = m[10]
    metrics_f[b, 5] = m[11]


@njit(cache=True, error_model="numpy", parallel=True)
def run_trials(
    P, E, previous, fs, st, fc, ic, radii, evader_radii, window, world, packed, obstacle_start,
    normals, normal_start, quadrature, record, rec_P, rec_E, rec_D, rec_phase, rec_box, metrics_f, metrics_i,
):
    """:func:`run_trial` of every trial, in parallel over trials (numba's threads)."""
    for b in prange(P.shape[0]):
        run_trial(
            b, P, E, previous, fs, st, fc, ic, radii, evader_radii, window, world, packed, obstacle_start,
            normals, normal_start, quadrature, record, rec_P, rec_E, rec_D, rec_phase, rec_box, metrics_f, metrics_i,
        )


@njit(cache=True, error_model="numpy")
def start_trials(P, E, fs, st, ic):
    """:func:`start` for every trial."""
    for b in range(P.shape[0]):
        start(b, P, E, fs, st, ic)


@njit(cache=True, error_model="numpy", parallel=True)
def step_trials(
    P, E, previous, fs, st, fc, ic, radii, evader_radii, window, world, packed, obstacle_start,
    normals, normal_start, quadrature, learner, actions,
):
    """One :func:`advance` of every trial still running (outcome code 0), in parallel."""
    for b in prange(P.shape[0]):
        if st[b, CODE] == 0:
            advance(
                b, P, E, previous, fs, st, fc, ic, radii, evader_radii, window, world, packed, obstacle_start,
                normals, normal_start, quadrature, learner, actions, np.bool_(True), np.empty((P.shape[1], 2)),
                np.empty(2), np.bool_(True),
            )


@njit(cache=True, error_model="numpy")
def step_trials_serial(
    P, E, previous, fs, st, fc, ic, radii, evader_radii, window, world, packed, obstacle_start,
    normals, normal_start, quadrature, learner, actions,
):
    """:func:`step_trials` in this thread (small batches)."""
    for b in range(P.shape[0]):
        if st[b, CODE] == 0:
            advance(
                b, P, E, previous, fs, st, fc, ic, radii, evader_radii, window, world, packed, obstacle_start,
                normals, normal_start, quadrature, learner, actions, np.bool_(True), np.empty((P.shape[1], 2)),
                np.empty(2), np.bool_(True),
            )
