"""Receding-horizon QP for one triple-integrator robot (paper Eq. 19), solved with OSQP.

Decision variables z = [x_1 … x_N, j_0 … j_{N−1}]: the states after each step (6 each,
:mod:`encircle.dynamics.triple` layout) and the jerks held over each step (2 each).
The QP is assembled from small builders, once per (horizon, number of half-plane
slots); every step only vectors and the values of the containment rows change.

Equation-to-code map
--------------------
=============================================  =====================================================
x_{m+1} = A x_m + B j_m (Eq. 18, exact ZOH)    :func:`dynamics_rows`
position in S_i for all τ (Eq. 19)             :func:`containment_rows`: Bézier control points
                                               b1, b2, b3 of every piece m ≥ 1 in every half-plane
                                               n·p ≤ h of the safe polygon (the convex hull of the
                                               control points holds the cubic; piece 0's b0..b2
                                               depend only on x_0)
|v| ≤ v_max for all τ                          :func:`limit_rows` on the velocity control points
                                               v_m, v_m + a_mΔt/2 (quadratic piece)
|a| ≤ a_max, |j| ≤ j_max                       :func:`limit_rows` on a_m (linear piece), j_m
terminal braking v_N = a_N = 0                 :func:`terminal_rows`
cost Σ w_p‖p_m − g‖² + w_v‖v‖² + w_a‖a‖² + …   :func:`cost_matrices`
=============================================  =====================================================

Norm limits use an inner polygon of the disc: ``limit_shape="octagon"`` (default) asks
|d_k·x| ≤ cos(π/8)·L for the four directions d_k at 0°, 45°, 90°, 135° — the regular
octagon inscribed in the circle of radius L, so ‖x‖ ≤ L exactly, losing at most 7.6 % of
the limit on the diagonals; ``"box"`` asks |x|, |y| ≤ L/√2 (two rows instead of four).

OSQP is a first-order solver: its answers satisfy the constraints only to its
tolerances. :meth:`TripleMPC.solve` therefore never trusts them: it rolls the jerks
out exactly, zeroes the terminal velocity and acceleration exactly (last two jerks),
checks every inequality against the true bounds, and if one is violated blends the
candidate with a known feasible plan (the committed braking plan, ``fallback``):
the constraints are linear in the jerks for a fixed x_0, so the blend is feasible
for the largest λ that the check allows. Tightened bounds (``margin``) make λ = 1 the
usual case.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..dynamics import triple

__all__ = [
    "OSQP_INFINITY",
    "MPCSettings",
    "PlanResult",
    "TripleMPC",
    "containment_rows",
    "cost_matrices",
    "dynamics_rows",
    "limit_directions",
    "limit_rows",
    "rollout",
    "terminal_rows",
]

#: OSQP treats bounds beyond this as infinite.
OSQP_INFINITY = 1e30

#: QP structures by (horizon, Δt, limits, settings, slots), shared by every robot.
_TEMPLATES: dict[tuple, dict] = {}


@dataclass(frozen=True)
class MPCSettings:
    """Horizon, weights and solver settings of the receding-horizon QP.

    horizon_steps: N; position_weight, terminal_weight: w_p on p_1..p_{N−1} and on p_N
    [1/m²]; velocity_weight, acceleration_weight, jerk_weight: regularisers;
    limit_shape: "octagon" or "box" (inner polygons of the norm balls, see the module
    docstring); margin: tightening [m] of the containment rows in the QP (never beyond
    the committed plan's slack); limit_margin: relative tightening of the limit rows in
    the QP (the exact check uses the true limits); eps: OSQP's absolute and relative tolerances;
    max_iter: OSQP iteration cap.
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
    eps: float = 1e-4
    max_iter: int = 60

    def __post_init__(self):
        from ..errors import InputError

        if not (isinstance(self.horizon_steps, int) and self.horizon_steps >= 2):
            raise InputError(f"horizon_steps: must be an integer ≥ 2, got {self.horizon_steps!r}")
        if self.limit_shape not in ("octagon", "box"):
            raise InputError(f"limit_shape: expected 'octagon' or 'box', got {self.limit_shape!r}")
        for name in ("position_weight", "terminal_weight", "eps"):
            if not getattr(self, name) > 0:
                raise InputError(f"{name}: must be positive, got {getattr(self, name)!r}")
        for name in ("velocity_weight", "acceleration_weight", "jerk_weight", "margin", "limit_margin"):
            if not getattr(self, name) >= 0:
                raise InputError(f"{name}: must be non-negative, got {getattr(self, name)!r}")


def limit_directions(shape: str) -> tuple[np.ndarray, float]:
    """(D (d, 2) unit directions, c): |D x| ≤ c·L row-wise implies ‖x‖ ≤ L."""
    if shape == "box":
        return np.eye(2), 1.0 / math.sqrt(2.0)
    h = math.sqrt(0.5)
    return np.array([[1.0, 0.0], [h, h], [0.0, 1.0], [-h, h]]), math.cos(math.pi / 8)


class _Rows:
    """Triplets (row, col, value) and bounds of a block of constraint rows."""

    def __init__(self):
        self.rows: list[int] = []
        self.cols: list[int] = []
        self.vals: list[float] = []
        self.lower: list[float] = []
        self.upper: list[float] = []

    def add(self, entries: list[tuple[int, float]], lo: float, hi: float) -> int:
        r = len(self.lower)
        for c, v in entries:
            self.rows.append(r)
            self.cols.append(c)
            self.vals.append(v)
        self.lower.append(lo)
        self.upper.append(hi)
        return r


def _state(m: int, comp: int) -> int:
    """Index in z of component ``comp`` of x_m (m ≥ 1)."""
    return 6 * (m - 1) + comp


def _jerk(N: int, m: int, axis: int) -> int:
    return 6 * N + 2 * m + axis


def dynamics_rows(N: int, dt: float) -> _Rows:
    """6N equality rows x_{m+1} − A x_m − B j_m = 0 (the first: x_1 − B j_0 = A x_0,
    whose right-hand side :meth:`TripleMPC.solve` fills in)."""
    A, B = triple.discretize(dt)
    out = _Rows()
    for m in range(N):
        for r in range(6):
            entries = [(_state(m + 1, r), 1.0)]
            if m > 0:
                entries += [(_state(m, c), -A[r, c]) for c in range(6) if A[r, c] != 0.0]
            entries += [(_jerk(N, m, c), -B[r, c]) for c in range(2) if B[r, c] != 0.0]
            out.add(entries, 0.0, 0.0)
    return out


def terminal_rows(N: int) -> _Rows:
    """4 rows v_N = 0, a_N = 0: the plan ends at rest, so it can be held forever."""
    out = _Rows()
    for comp in range(2, 6):
        out.add([(_state(N, comp), 1.0)], 0.0, 0.0)
    return out


def position_points(N: int, dt: float) -> list[list[tuple[int, float]]]:
    """The control points constrained in S_i, per axis offset 0: lists of (component,
    coefficient) over x_m. b3 of every piece (p_1..p_N) and b1, b2 of pieces 1..N−1."""
    pts = []
    for m in range(1, N + 1):
        pts.append([(m, 0, 1.0)])
    for m in range(1, N):
        pts.append([(m, 0, 1.0), (m, 2, dt / 3.0)])
        pts.append([(m, 0, 1.0), (m, 2, 2.0 * dt / 3.0), (m, 4, dt * dt / 6.0)])
    return pts


def containment_rows(N: int, dt: float, slots: int) -> tuple[_Rows, np.ndarray, np.ndarray, np.ndarray]:
    """Rows n_h·b ≤ u_h for every constrained control point b and half-plane slot h.

    Returns the rows (with placeholder values) and, per triplet, its slot, axis and
    coefficient, so that the values are ``normals[slot, axis] · coefficient``.
    """
    out = _Rows()
    slot, axis, coef = [], [], []
    for point in position_points(N, dt):
        for h in range(slots):
            entries = []
            for ax in range(2):
                for m, comp, c in point:
                    entries.append((_state(m, comp + ax), c))
                    slot.append(h)
                    axis.append(ax)
                    coef.append(c)
            out.add(entries, -OSQP_INFINITY, OSQP_INFINITY)
    return out, np.array(slot), np.array(axis), np.array(coef)


def limit_rows(N: int, dt: float, shape: str, max_speed: float, max_acceleration: float, max_jerk: float) -> _Rows:
    """Inner-polygon norm limits on v_m, v_m + a_mΔt/2 (m = 1..N−1), a_m (m = 1..N−1),
    j_m (m = 0..N−1). Piece 0's own velocity control points depend on x_0 only."""
    D, c = limit_directions(shape)
    out = _Rows()

    def add(points: list[list[tuple[int, float]]], limit: float) -> None:
        for point in points:
            for d in D:
                entries = [(col_of(ax), v * d[ax]) for ax in range(2) if d[ax] != 0.0 for col_of, v in point]
                out.add(entries, -c * limit, c * limit)

    vel = []
    for m in range(1, N):
        vel.append([(lambda ax, m=m: _state(m, 2 + ax), 1.0)])
        vel.append([(lambda ax, m=m: _state(m, 2 + ax), 1.0), (lambda ax, m=m: _state(m, 4 + ax), 0.5 * dt)])
    add(vel, max_speed)
    add([[(lambda ax, m=m: _state(m, 4 + ax), 1.0)] for m in range(1, N)], max_acceleration)
    add([[(lambda ax, m=m: _jerk(N, m, ax), 1.0)] for m in range(N)], max_jerk)
    return out


def cost_matrices(N: int, s: MPCSettings) -> tuple[sp.csc_matrix, np.ndarray]:
    """(P diagonal, w (nz,) the position weights): ½zᵀPz + qᵀz with q = −w∘ĝ."""
    nz = 8 * N
    diag = np.zeros(nz)
    w = np.zeros(nz)
    for m in range(1, N + 1):
        wp = s.terminal_weight if m == N else s.position_weight
        for ax in range(2):
            w[_state(m, ax)] = wp
            diag[_state(m, ax)] = wp
            diag[_state(m, 2 + ax)] = s.velocity_weight
            diag[_state(m, 4 + ax)] = s.acceleration_weight
    for m in range(N):
        for ax in range(2):
            diag[_jerk(N, m, ax)] = s.jerk_weight
    return sp.diags(2.0 * diag, format="csc"), 2.0 * w


@functools.lru_cache(maxsize=32)
def prediction_matrices(N: int, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(Φ (6(N+1), 6), Γ (6(N+1), 2N)): the stacked states x_0..x_N = Φ x_0 + Γ j of the
    exact ZOH model (x_m = A^m x_0 + Σ_{l<m} A^{m−1−l} B j_l)."""
    A, B = triple.discretize(dt)
    Phi = np.zeros((N + 1, 6, 6))
    Gam = np.zeros((N + 1, 6, N, 2))
    Phi[0] = np.eye(6)
    for m in range(N):
        Phi[m + 1] = A @ Phi[m]
        Gam[m + 1] = np.einsum("ij,jlk->ilk", A, Gam[m])
        Gam[m + 1, :, m, :] = B
    return Phi.reshape(6 * (N + 1), 6), Gam.reshape(6 * (N + 1), 2 * N)


def rollout(x0: np.ndarray, jerks: np.ndarray, dt: float) -> np.ndarray:
    """States (N + 1, 6) from x0 under jerks (N, 2) (exact ZOH, prediction matrices)."""
    N = jerks.shape[0]
    Phi, Gam = prediction_matrices(N, float(dt))
    X = (Phi @ x0 + Gam @ jerks.reshape(-1)).reshape(N + 1, 6)
    X[0] = x0
    return X


def _brake_exactly(x0: np.ndarray, jerks: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Change the last two jerks so that v_N = a_N = 0 exactly; (states, jerks)."""
    X = rollout(x0, jerks, dt)
    v, a = X[-1, 2:4], X[-1, 4:6]
    # Δa_N = Δt(δ_{N−2} + δ_{N−1}); Δv_N = Δt²(3/2 δ_{N−2} + 1/2 δ_{N−1}).
    M = np.array([[dt, dt], [1.5 * dt * dt, 0.5 * dt * dt]])
    delta = np.linalg.solve(M, -np.vstack([a, v]))  # (2, 2): rows = jerk index, cols = axis
    jerks = jerks.copy()
    jerks[-2] += delta[0]
    jerks[-1] += delta[1]
    X = rollout(x0, jerks, dt)
    X[-1, 2:] = 0.0
    return X, jerks


@dataclass(frozen=True, eq=False)
class PlanResult:
    """One solve: states (N + 1, 6) from x_0, jerks (N, 2), and how they were obtained.

    status: "solved" (the QP's answer, exactly feasible), "repaired" (blended with the
    committed plan, factor ``blend`` < 1), "fallback" (the committed plan itself: the
    QP was infeasible or the solver failed); solve_ms: OSQP's solve time [ms].
    """

    states: np.ndarray
    jerks: np.ndarray
    status: str
    blend: float
    solve_ms: float
    iterations: int


class TripleMPC:
    """The QP of one robot; build once, call :meth:`solve` every step.

    Parameters
    ----------
    dt : step [s]; max_speed, max_acceleration, max_jerk : limits [m/s, m/s², m/s³];
    settings : :class:`MPCSettings`; slots : number of half-plane slots (grows on demand).
    """

    def __init__(self, dt: float, max_speed: float, max_acceleration: float, max_jerk: float, settings: MPCSettings, slots: int = 6):
        self.dt = float(dt)
        self.limits = (float(max_speed), float(max_acceleration), float(max_jerk))
        self.settings = settings
        self.N = settings.horizon_steps
        self._sizes: dict[int, dict] = {}
        self._build(slots)

    def _build(self, slots: int) -> None:
        """Switch to the QP with ``slots`` half-plane slots (one OSQP instance per size,
        kept with its warm start, so a robot whose set briefly has more edges does not
        pay for the larger QP afterwards)."""
        if getattr(self, "slots", None) == slots:
            return
        last = getattr(self, "_last_x", None)  # the jerks: the same in every size
        if hasattr(self, "slots"):
            self._sizes[self.slots] = {k: getattr(self, k) for k in self._names + ("_solver",)}
        if slots in self._sizes:
            for name, value in self._sizes[slots].items():
                setattr(self, name, value)
            self._last_x = last
            return
        key = (self.N, self.dt, self.limits, self.settings, slots)
        if key not in _TEMPLATES:
            _TEMPLATES[key] = self._template(slots)
        t = _TEMPLATES[key]
        self._names = tuple(t)
        for name, value in t.items():
            setattr(self, name, value.copy() if isinstance(value, (np.ndarray, sp.spmatrix)) else value)
        self._solver = None
        self._last_x = last

    #: Half-plane slot counts of the QPs a robot may use.
    SIZES = (6, 8, 12, 16, 24, 32)

    def _template(self, slots: int) -> dict:
        """Build the QP structure (cached across robots: only values change per step)."""
        N, dt, s = self.N, self.dt, self.settings
        self.slots = slots
        blocks = [dynamics_rows(N, dt), terminal_rows(N)]
        cont, self._slot, self._axis, self._coef = containment_rows(N, dt, slots)
        blocks.append(cont)
        blocks.append(limit_rows(N, dt, s.limit_shape, *self.limits))
        rows, cols, vals, lo, hi = [], [], [], [], []
        offset = 0
        starts = []
        for b in blocks:
            starts.append((offset, len(vals)))
            rows += [r + offset for r in b.rows]
            cols += b.cols
            vals += b.vals
            lo += b.lower
            hi += b.upper
            offset += len(b.lower)
        self.m = offset
        self.nz = 8 * N
        self._cont_rows = (starts[2][0], starts[3][0])
        self._cont_trip = (starts[2][1], starts[3][1])
        self._eq_rows = starts[2][0]  # rows below this are equalities
        self._vals = np.array(vals, dtype=np.float64)
        self._lower = np.array(lo)
        self._upper = np.array(hi)
        # Triplet order → CSC order, through integer placeholders.
        nnz = len(vals)
        A = sp.csc_matrix((np.arange(1, nnz + 1, dtype=np.float64), (rows, cols)), shape=(self.m, self.nz))
        A.sort_indices()
        self._order = A.data.astype(np.int64) - 1
        self._A = A
        self._P, self._w = cost_matrices(N, s)
        self._lim_lo = self._lower[starts[3][0] :].copy()
        self._lim_hi = self._upper[starts[3][0] :].copy()
        self._position_index = np.array([[_state(m, 0), _state(m, 1)] for m in range(1, N + 1)])
        # Condensed QP for OSQP: z = M_x x_0 + M_j j eliminates the dynamics rows, so the
        # solver sees the 2N jerks only (far better conditioned than the sparse form).
        Phi, Gam = prediction_matrices(N, dt)
        self._Mx = np.vstack([Phi[6:], np.zeros((2 * N, 6))])
        self._Mj = np.vstack([Gam[6:], np.eye(2 * N)])
        Pd = self._P.diagonal()
        self._Pd = Pd
        Pc = self._Mj.T @ (Pd[:, None] * self._Mj)
        self._Pc = sp.csc_matrix(np.triu(Pc))
        pattern = abs(A) @ np.abs(self._Mj)
        pattern = sp.csc_matrix(pattern[6 * N :] > 0)
        pattern.sort_indices()
        self._pat_rows = pattern.indices.copy()
        self._pat_cols = np.repeat(np.arange(2 * N), np.diff(pattern.indptr))
        self._Ac = sp.csc_matrix((np.ones(pattern.nnz), pattern.indices.copy(), pattern.indptr.copy()), shape=pattern.shape)
        # Values of the condensed A in CSC order: constant rows once; containment rows as
        # normal[slot, axis] · G[point, axis, jerk column] (G: control point per jerk).
        rows = self._pat_rows + 6 * N
        cont = (rows >= self._cont_rows[0]) & (rows < self._cont_rows[1])
        A_true = A.copy()
        A_true.data[:] = self._vals[self._order]
        self._Ax_base = (A_true @ self._Mj)[rows, self._pat_cols]
        k = rows[cont] - self._cont_rows[0]
        self._ax_at = np.flatnonzero(cont)
        self._ax_slot = k % slots
        point = k // slots
        pts = position_points(N, dt)
        G = np.zeros((len(pts), 2, 2 * N))
        for qi, pt in enumerate(pts):
            for m, comp, c in pt:
                for ax in range(2):
                    G[qi, ax] += c * self._Mj[_state(m, comp + ax)]
        ax_of = self._pat_cols[cont] % 2
        self._ax_axis = ax_of
        self._ax_g = G[point, ax_of, self._pat_cols[cont]]
        names = ("slots", "m", "nz", "_cont_rows", "_cont_trip", "_eq_rows", "_vals", "_lower", "_upper", "_order",
                 "_A", "_P", "_w", "_lim_lo", "_lim_hi", "_position_index", "_slot", "_axis", "_coef",
                 "_Mx", "_Mj", "_Pd", "_Pc", "_pat_rows", "_pat_cols", "_Ac",
                 "_Ax_base", "_ax_at", "_ax_slot", "_ax_axis", "_ax_g")
        return {k: getattr(self, k) for k in names}

    def _set_normals(self, normals: np.ndarray) -> None:
        a, b = self._cont_trip
        self._vals[a:b] = normals[self._slot, self._axis] * self._coef
        self._A.data[:] = self._vals[self._order]

    def _bounds(self, x0: np.ndarray, offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        A, _ = triple.discretize(self.dt)
        lo = self._lower.copy()
        hi = self._upper.copy()
        hi[0:6] = lo[0:6] = A @ x0
        a, b = self._cont_rows
        npts = (b - a) // self.slots
        hi[a:b] = np.tile(offsets, npts)
        return lo, hi

    @staticmethod
    def _z(states: np.ndarray, jerks: np.ndarray) -> np.ndarray:
        return np.concatenate([states[1:].ravel(), jerks.ravel()])

    def solve(self, x0: np.ndarray, goal: np.ndarray, halfplanes: np.ndarray, fallback_jerks: np.ndarray) -> PlanResult:
        """Plan from state x0 (6,) toward ``goal`` (2,) inside ``halfplanes`` (H, 3) rows
        [n_x, n_y, h] meaning n·p ≤ h (absolute coordinates). ``fallback_jerks`` (N, 2)
        drive the committed braking plan from x0, which must satisfy every constraint."""
        # Solve in the robot's frame: tolerances then scale with the motion, not the arena.
        origin = x0[0:2].copy()
        local = x0.copy()
        local[0:2] = 0.0
        hp = halfplanes.copy()
        hp[:, 2] -= hp[:, :2] @ origin
        res = self._solve_local(local, np.asarray(goal, dtype=np.float64) - origin, hp, fallback_jerks)
        states = res.states.copy()
        states[:, 0:2] += origin
        return PlanResult(states, res.jerks, res.status, res.blend, res.solve_ms, res.iterations)

    def _solve_local(self, x0: np.ndarray, goal: np.ndarray, halfplanes: np.ndarray, fallback_jerks: np.ndarray) -> PlanResult:
        import osqp

        H = halfplanes.shape[0]
        self._build(next((k for k in self.SIZES if k >= H), int(8 * math.ceil(H / 8))))
        normals = np.zeros((self.slots, 2))
        offsets = np.full(self.slots, OSQP_INFINITY)
        normals[:H] = halfplanes[:, :2]
        offsets[:H] = halfplanes[:, 2]
        self._set_normals(normals)
        lo, hi = self._bounds(x0, offsets)
        Xf = rollout(x0, fallback_jerks, self.dt)
        Xf[-1, 2:] = 0.0
        zf = self._z(Xf, fallback_jerks)
        # Tighten the containment rows by the margin, never beyond the committed plan's
        # slack (so it stays feasible); the limit rows by a fixed fraction (the committed
        # plan was planned with the same tightening).
        a, b = self._cont_rows
        Az = (self._A @ zf)[a:b]
        lo_t, hi_t = lo.copy(), hi.copy()
        hi_t[a:b] = np.where(hi[a:b] < OSQP_INFINITY, hi[a:b] - np.minimum(self.settings.margin, np.maximum(hi[a:b] - Az, 0.0)), hi[a:b])
        hi_t[b:] = hi[b:] * (1.0 - self.settings.limit_margin)
        lo_t[b:] = lo[b:] * (1.0 - self.settings.limit_margin)
        target = np.zeros(self.nz)
        target[: 6 * self.N] = np.tile(np.concatenate([goal, np.zeros(4)]), self.N)
        q_s = -self._w * target
        # Condense: rows from 6N on (terminal, containment, limits) in the jerks alone.
        e0 = 6 * self.N
        free = self._Mx @ x0
        offset = (self._A @ free)[e0:]
        lo_c = np.maximum(lo_t[e0:] - offset, -OSQP_INFINITY)
        hi_c = np.minimum(hi_t[e0:] - offset, OSQP_INFINITY)
        q = self._Mj.T @ (self._Pd * free + q_s)
        Ax = self._Ax_base.copy()
        Ax[self._ax_at] = normals[self._ax_slot, self._ax_axis] * self._ax_g
        if self._solver is None:
            self._solver = osqp.OSQP()
            s = self.settings
            self._Ac.data[:] = Ax
            self._solver.setup(
                self._Pc, q, self._Ac, lo_c, hi_c, verbose=False, warm_starting=True, polishing=False,
                eps_abs=s.eps, eps_rel=s.eps, max_iter=s.max_iter,
            )
        else:
            self._solver.update(q=q, l=lo_c, u=hi_c, Ax=Ax)
        # Warm start: the last answer shifted by a step, else the committed plan.
        self._solver.warm_start(x=fallback_jerks.reshape(-1) if self._last_x is None else self._last_x)
        res = self._solver.solve(raise_error=False)
        solve_ms = 1e3 * float(res.info.solve_time + res.info.update_time)
        iters = int(res.info.iter)
        ok = res.info.status_val in (1, 2, 7) and res.x is not None and np.all(np.isfinite(res.x))
        if ok:
            jerks = res.x.reshape(self.N, 2).copy()
            X, jerks = _brake_exactly(x0, jerks, self.dt)
            zc = self._z(X, jerks)
            lam = self._blend(zc, zf, lo, hi)
            if lam > 0.0:
                if lam < 1.0:
                    jerks = lam * jerks + (1.0 - lam) * fallback_jerks
                    X = rollout(x0, jerks, self.dt)
                    X[-1, 2:] = 0.0
                    if self._blend(self._z(X, jerks), zf, lo, hi) < 1.0:
                        lam = 0.0
                if lam > 0.0:
                    self._last_x = np.concatenate([jerks[1:].ravel(), np.zeros(2)])
                    return PlanResult(X, jerks, "solved" if lam == 1.0 else "repaired", lam, solve_ms, iters)
        self._last_x = None
        return PlanResult(Xf, fallback_jerks.copy(), "fallback", 0.0, solve_ms, iters)

    def _shift(self, z: np.ndarray) -> np.ndarray:
        """The plan one step later (warm start): drop x_1 and j_0, hold the end state."""
        N = self.N
        X = z[: 6 * N].reshape(N, 6)
        J = z[6 * N :].reshape(N, 2)
        return np.concatenate([X[1:].ravel(), X[-1], J[1:].ravel(), np.zeros(2)])

    #: Tolerance [row units] of the exact feasibility check: none, so that round-off
    #: cannot ratchet a robot that slides along its boundary step after step.
    TOLERANCE = 0.0

    def _blend(self, zc: np.ndarray, zf: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> float:
        """Largest λ ∈ [0, 1] with λ·zc + (1 − λ)·zf within the true inequality bounds."""
        e = self._eq_rows
        gc = (self._A @ zc)[e:]
        gf = (self._A @ zf)[e:]
        tol = self.TOLERANCE
        lam = 1.0
        for g_c, g_f, bound, sign in ((gc, gf, hi[e:], 1.0), (gc, gf, lo[e:], -1.0)):
            vc = sign * (g_c - bound) - tol
            vf = sign * (g_f - bound) - tol
            bad = vc > 0.0
            if np.any(bad):
                denom = vc[bad] - vf[bad]
                with np.errstate(divide="ignore", invalid="ignore"):
                    ratio = np.where(denom > 0.0, -vf[bad] / denom, 0.0)
                lam = min(lam, float(np.clip(ratio, 0.0, 1.0).min()) * (1.0 - 1e-12))
        return lam
