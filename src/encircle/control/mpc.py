"""Receding-horizon QP for one triple-integrator robot (paper Eq. 19).

The decision variables are the 2N jerks j = [j_0 … j_{N−1}] held over the N steps; the
states are eliminated with the prediction matrices of the exact ZOH model, so every
quantity the QP constrains is affine in j for the robot's start state x_0. The QP is
dense and small (2N variables, a few hundred rows at N = 10) and its half-plane normals
change every step; it is solved with DAQP (a dual active-set solver for small dense QPs,
the default) or OSQP (``MPCSettings.solver``). The settings are scenario data and live in
:mod:`encircle.world.planner`; they are re-exported here.

Equation-to-code map
--------------------
=============================================  =====================================================
x_{m+1} = A x_m + B j_m (Eq. 18, exact ZOH)    :func:`prediction_matrices`: x_m = Φ_m x_0 + Γ_m j
position in S_i for all τ (Eq. 19)             :func:`point_map`: Bézier control points b1, b2, b3
                                               of every piece m ≥ 1 and b3 of piece 0, each in
                                               every half-plane n·p ≤ h of the safe polygon (the
                                               convex hull of the control points holds the cubic;
                                               piece 0's b0..b2 depend only on x_0)
|v| ≤ v_max for all τ                          :func:`limit_map` on the velocity control points
                                               v_m, v_m + a_mΔt/2 (quadratic piece)
|a| ≤ a_max, |j| ≤ j_max                       :func:`limit_map` on a_m (linear piece), j_m
terminal braking v_N = a_N = 0                 :class:`Condensed` ``T``, equality rows
cost Σ w_p‖p_m − g‖² + w_v‖v‖² + w_a‖a‖² + …   :class:`Condensed` ``H``, ``Fx``, ``Fg``
=============================================  =====================================================

Norm limits use an inner polygon of the disc: ``limit_shape="octagon"`` (default) asks
|d_k·x| ≤ cos(π/8)·L for the four directions d_k at 0°, 45°, 90°, 135° — the regular
octagon inscribed in the circle of radius L, so ‖x‖ ≤ L exactly, losing at most 7.6 % of
the limit on the diagonals; ``"box"`` asks |x|, |y| ≤ L/√2 (two rows instead of four).

A solver's answer is never trusted as it stands: :meth:`TripleMPC.solve` zeroes the
terminal velocity and acceleration (last two jerks), checks every inequality of the plan
against the true bounds, with a depth of ``SAFETY`` to spare so that round-off in any
other evaluation (the rolled-out states shifted back to world coordinates, a test's own
formulas) cannot cross them, and if one is violated blends the candidate with a known
feasible plan (the committed braking plan, ``fallback``): the constraints are affine in
the jerks for a fixed x_0, so the blend is feasible for the largest λ that the check
allows. The returned states are the jerks rolled out, with v_N = a_N = 0 set exactly. The QP's bounds are
tightened (containment by ``margin``, never beyond the committed plan's slack; limits by
the fraction ``limit_margin``, with which the committed plan was planned), which makes
λ = 1 the usual case.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from ..dynamics import triple
from ..world.planner import SOLVERS, MPCSettings, mpc_from_dict

__all__ = [
    "SOLVERS",
    "Condensed",
    "MPCSettings",
    "PlanResult",
    "TripleMPC",
    "limit_directions",
    "limit_map",
    "mpc_from_dict",
    "point_map",
    "prediction_matrices",
    "rollout",
]

#: Both solvers treat bounds beyond this as infinite.
INFINITY = 1e30

#: Depth [m per m of distance from the origin, at least 1 m; relative for the limits] by
#: which an accepted plan satisfies every row in the exact check.
SAFETY = 1e-12


def limit_directions(shape: str) -> tuple[np.ndarray, float]:
    """(D (d, 2) unit directions, c): |D x| ≤ c·L row-wise implies ‖x‖ ≤ L."""
    if shape == "box":
        return np.eye(2), 1.0 / math.sqrt(2.0)
    h = math.sqrt(0.5)
    return np.array([[1.0, 0.0], [h, h], [0.0, 1.0], [-h, h]]), math.cos(math.pi / 8)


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


def _x(m: int, comp: int) -> int:
    """Index of component ``comp`` of x_m in the stacked states."""
    return 6 * m + comp


def point_map(N: int, dt: float) -> np.ndarray:
    """(q, 2, 6(N+1)) map from the stacked states to the constrained position control
    points: b3 of every piece (p_1..p_N), then b1 = p_m + v_mΔt/3 and
    b2 = p_m + 2v_mΔt/3 + a_mΔt²/6 of pieces m = 1..N−1."""
    terms = [[(m, 0, 1.0)] for m in range(1, N + 1)]
    for m in range(1, N):
        terms.append([(m, 0, 1.0), (m, 2, dt / 3.0)])
        terms.append([(m, 0, 1.0), (m, 2, 2.0 * dt / 3.0), (m, 4, dt * dt / 6.0)])
    out = np.zeros((len(terms), 2, 6 * (N + 1)))
    for q, point in enumerate(terms):
        for m, comp, c in point:
            for ax in range(2):
                out[q, ax, _x(m, comp + ax)] = c
    return out


def limit_map(
    N: int, dt: float, shape: str, max_speed: float, max_acceleration: float, max_jerk: float
) -> tuple[np.ndarray, np.ndarray]:
    """(L (l, 6(N+1) + 2N), bound (l,)): rows |L z| ≤ bound over z = [stacked states, jerks]
    — the inner-polygon norm limits on v_m and v_m + a_mΔt/2 (m = 1..N−1), a_m
    (m = 1..N−1) and j_m (m = 0..N−1). Piece 0's own velocity control points and a_0
    depend on x_0 only."""
    D, c = limit_directions(shape)
    nx = 6 * (N + 1)
    vectors: list[tuple[list[tuple[int, float]], float]] = []  # (axis-0 columns with weights, limit)
    for m in range(1, N):
        vectors.append(([(_x(m, 2), 1.0)], max_speed))
        vectors.append(([(_x(m, 2), 1.0), (_x(m, 4), 0.5 * dt)], max_speed))
    vectors += [([(_x(m, 4), 1.0)], max_acceleration) for m in range(1, N)]
    vectors += [([(nx + 2 * m, 1.0)], max_jerk) for m in range(N)]
    L = np.zeros((len(vectors) * len(D), nx + 2 * N))
    bound = np.empty(L.shape[0])
    for r, ((cols, limit), d) in enumerate((v, d) for v in vectors for d in D):
        for col, w in cols:
            for ax in range(2):
                L[r, col + ax] += w * d[ax]
        bound[r] = c * limit
    return L, bound


class Condensed:
    """The QP in the jerks for one (horizon, Δt, limits, settings), shared by every robot.

    With x_0 the start state and j the jerks (2N,):

    - control points  b = Pp x_0 + Pj j, as (q, 2) points (``Pp`` (q, 2, 6), ``Pj`` (q, 2, 2N));
    - limit rows      |Lx x_0 + Lj j| ≤ bound;
    - terminal rows   T j = −T0 x_0 (v_N = a_N = 0);
    - cost            ½ jᵀ H j + (Fx x_0 − Fg g)ᵀ j  for goal g.

    """

    def __init__(self, N: int, dt: float, limits: tuple[float, float, float], s: MPCSettings):
        Phi, Gam = prediction_matrices(N, dt)
        nx = 6 * (N + 1)
        B = point_map(N, dt)
        self.q = B.shape[0]
        self.Pp = B @ Phi
        self.Pj = B @ Gam
        self.Pj_flat = np.ascontiguousarray(self.Pj.transpose(1, 0, 2).reshape(2, -1))  # (2, q·2N)
        L, self.bound = limit_map(N, dt, s.limit_shape, *limits)
        self.Lx = L[:, :nx] @ Phi
        self.Lj = L[:, :nx] @ Gam + L[:, nx:]
        #: Depth the exact check asks of the limit rows' upper and lower sides.
        self.limit_depth = SAFETY * np.tile(self.bound, 2)
        end = slice(_x(N, 2), _x(N, 6))
        self.T, self.T0 = Gam[end], Phi[end]
        w = np.zeros(nx)  # state weights
        for m in range(1, N + 1):
            w[_x(m, 0) : _x(m, 2)] = s.terminal_weight if m == N else s.position_weight
            w[_x(m, 2) : _x(m, 4)] = s.velocity_weight
            w[_x(m, 4) : _x(m, 6)] = s.acceleration_weight
        self.H = 2.0 * (Gam.T @ (w[:, None] * Gam)) + 2.0 * s.jerk_weight * np.eye(2 * N)
        self.Fx = 2.0 * Gam.T @ (w[:, None] * Phi)
        S = np.zeros((nx, 2))  # the goal in the position slots
        for m in range(1, N + 1):
            S[_x(m, 0), 0] = S[_x(m, 1), 1] = 1.0
        self.Fg = 2.0 * Gam.T @ (w[:, None] * S)
        # Joint sparsity of a containment row of each point (both axes: any normal).
        self.point_pattern = np.abs(self.Pj).sum(axis=1) > 0.0
        # Braking: Δa_N = Δt(δ_{N−2} + δ_{N−1}), Δv_N = Δt²(3/2 δ_{N−2} + 1/2 δ_{N−1}).
        self.brake_gain = np.linalg.inv(np.array([[1.5 * dt * dt, 0.5 * dt * dt], [dt, dt]]))

    def brake(self, x0: np.ndarray, jerks: np.ndarray) -> np.ndarray:
        """The jerks (N, 2) with the last two changed so that v_N = a_N = 0 (to round-off;
        :func:`_plan_states` then zeroes them exactly)."""
        end = self.T @ jerks.reshape(-1) + self.T0 @ x0  # [v_N, a_N]
        out = jerks.copy()
        out[-2:] -= self.brake_gain @ end.reshape(2, 2)
        return out


@functools.lru_cache(maxsize=16)
def condensed(N: int, dt: float, limits: tuple[float, float, float], settings: MPCSettings) -> Condensed:
    return Condensed(N, dt, limits, settings)


def rollout(x0: np.ndarray, jerks: np.ndarray, dt: float) -> np.ndarray:
    """States (N + 1, 6) from x0 under jerks (N, 2) (exact ZOH, prediction matrices)."""
    N = jerks.shape[0]
    Phi, Gam = prediction_matrices(N, float(dt))
    X = (Phi @ x0 + Gam @ jerks.reshape(-1)).reshape(N + 1, 6)
    X[0] = x0
    return X


def _plan_states(x0: np.ndarray, jerks: np.ndarray, dt: float) -> np.ndarray:
    """The states of a braking plan: rolled out, v_N = a_N = 0 exactly."""
    X = rollout(x0, jerks, dt)
    X[-1, 2:] = 0.0
    return X


@dataclass(frozen=True, eq=False)
class PlanResult:
    """One solve: states (N + 1, 6) from x_0, jerks (N, 2), and how they were obtained.

    status: "solved" (the QP's answer, exactly feasible), "repaired" (blended with the
    committed plan, factor ``blend`` < 1), "fallback" (the committed plan itself: the
    QP was infeasible or the solver failed); solve_ms: the solver's own time [ms] (DAQP:
    set-up + solve; OSQP: update + solve); iterations: the solver's iterations.
    """

    states: np.ndarray
    jerks: np.ndarray
    status: str
    blend: float
    solve_ms: float
    iterations: int


@dataclass(frozen=True)
class QP:
    """min ½ jᵀHj + fᵀj  s.t.  lo ≤ A j ≤ hi, dense; the first ``eq`` rows are equalities
    (lo = hi: terminal braking), then the containment rows (slot-major: every point in
    half-plane 0, then in half-plane 1, …), then the limit rows."""

    H: np.ndarray
    f: np.ndarray
    A: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    eq: int


def _daqp(qp: QP, slots: int, warm: np.ndarray | None) -> tuple[np.ndarray | None, float, int]:
    """(jerks or None, solver time [ms], iterations) from DAQP (set up anew each step: its
    set-up is the factorisation that any change of the half-plane normals needs; ``warm``
    seeds the active set with the rows it nearly meets)."""
    import daqp

    sense = np.zeros(qp.lo.size, dtype=np.intc)
    sense[: qp.eq] = 5  # equality
    x, _, flag, info = daqp.solve(qp.H, qp.f, qp.A, qp.hi, qp.lo, sense, primal_start=warm)
    ms = 1e3 * (info["setup_time"] + info["solve_time"])
    ok = flag in (1, 2) and np.all(np.isfinite(x))
    return (np.asarray(x) if ok else None), ms, int(info["iterations"])


class _OSQP:
    """OSQP on the condensed QP: one instance per number of half-plane slots, set up once
    (fixed sparsity: the joint pattern of each point's rows), then updated every step with
    q, l, u and the values of A, which forces a refactorisation."""

    def __init__(self, c: Condensed, settings: MPCSettings):
        self.c, self.settings = c, settings
        self.solvers: dict[int, tuple] = {}

    def __call__(self, qp: QP, slots: int, warm: np.ndarray | None) -> tuple[np.ndarray | None, float, int]:
        import osqp
        import scipy.sparse as sp

        c, s = self.c, self.settings
        if slots not in self.solvers:
            pattern = np.vstack([c.T != 0.0, np.tile(c.point_pattern, (slots, 1)), c.Lj != 0.0])
            At = sp.csc_matrix(pattern.astype(np.float64))
            At.sort_indices()
            take = np.flatnonzero(pattern.T)  # CSC order: column by column, rows ascending
            solver = osqp.OSQP()
            At.data[:] = qp.A.T.reshape(-1)[take]
            solver.setup(
                sp.csc_matrix(np.triu(qp.H)), qp.f, At, qp.lo, qp.hi, verbose=False, warm_starting=True,
                polishing=False, eps_abs=s.eps, eps_rel=s.eps, max_iter=s.max_iter,
            )
            self.solvers[slots] = (solver, take)
        else:
            solver, take = self.solvers[slots]
            solver.update(q=qp.f, l=qp.lo, u=qp.hi, Ax=qp.A.T.reshape(-1)[take])
        if warm is not None:
            solver.warm_start(x=warm)
        res = solver.solve(raise_error=False)
        ms = 1e3 * float(res.info.solve_time + res.info.update_time)
        ok = res.info.status_val in (1, 2, 7) and res.x is not None and np.all(np.isfinite(res.x))
        return (res.x.copy() if ok else None), ms, int(res.info.iter)


class TripleMPC:
    """The QP of one robot; build once, call :meth:`solve` every step.

    Parameters
    ----------
    dt : step [s]; max_speed, max_acceleration, max_jerk : limits [m/s, m/s², m/s³];
    settings : :class:`MPCSettings`.
    """

    #: Half-plane slot counts of the OSQP instances (its sparsity pattern is fixed).
    SIZES = (6, 8, 12, 16, 24, 32)

    def __init__(self, dt: float, max_speed: float, max_acceleration: float, max_jerk: float, settings: MPCSettings):
        self.dt = float(dt)
        self.limits = (float(max_speed), float(max_acceleration), float(max_jerk))
        self.settings = settings
        self.N = settings.horizon_steps
        self.c = condensed(self.N, self.dt, self.limits, settings)
        self._osqp = _OSQP(self.c, settings) if settings.solver == "osqp" else None
        self._last: np.ndarray | None = None  # the last answer shifted by a step

    def solve(self, x0: np.ndarray, goal: np.ndarray, halfplanes: np.ndarray, fallback_jerks: np.ndarray) -> PlanResult:
        """Plan from state x0 (6,) toward ``goal`` (2,) inside ``halfplanes`` (H, 3) rows
        [n_x, n_y, h] meaning n·p ≤ h (absolute coordinates). ``fallback_jerks`` (N, 2)
        drive the committed braking plan from x0, which must satisfy every constraint."""
        # Solve in the robot's frame: tolerances then scale with the motion, not the arena.
        origin = x0[0:2].copy()
        local = x0.copy()
        local[0:2] = 0.0
        hp = np.array(halfplanes, dtype=np.float64).reshape(-1, 3)
        hp[:, 2] -= hp[:, :2] @ origin
        res = self._solve_local(local, np.asarray(goal, dtype=np.float64) - origin, hp, fallback_jerks,
                                SAFETY * max(1.0, float(np.abs(origin).max())))
        res.states[:, 0:2] += origin
        return res

    def _qp(
        self, x0: np.ndarray, goal: np.ndarray, normals: np.ndarray, offsets: np.ndarray, zf: np.ndarray
    ) -> tuple[QP, np.ndarray, np.ndarray]:
        """The tightened QP from x0 inside the half-planes, and (G, b): the exact rows as
        [G j; −G_l j] − b ≤ 0, G = [containment; limits] (the QP's rows after the
        equalities; G_l its limit rows), b the true bounds. ``zf``: the committed plan's jerks."""
        c, s = self.c, self.settings
        H, eq, nq, nl = normals.shape[0], c.T.shape[0], c.q * normals.shape[0], c.Lj.shape[0]
        A = np.empty((eq + nq + nl, c.Pj.shape[2]))
        A[:eq] = c.T
        # Containment: n_h·(Pp x0 + Pj j) ≤ h for every slot h and point.
        np.matmul(normals, c.Pj_flat, out=A[eq : eq + nq].reshape(H, -1))
        A[eq + nq :] = c.Lj
        hi = (offsets[:, None] - normals @ (c.Pp @ x0).T).reshape(-1)
        G = A[eq:]
        base = c.Lx @ x0  # limits: |Lx x0 + Lj j| ≤ bound
        b = np.concatenate([hi, c.bound - base, c.bound + base])
        slack = hi - G[:nq] @ zf
        # Tightened: containment by the margin within the committed plan's slack, limits
        # by limit_margin (the committed plan was planned with the same).
        bound = (1.0 - s.limit_margin) * c.bound
        t = -c.T0 @ x0
        lo = np.concatenate([t, np.full(nq, -INFINITY), -bound - base])
        up = np.concatenate([t, np.where(np.isfinite(hi), hi - np.clip(slack, 0.0, s.margin), INFINITY), bound - base])
        return QP(c.H, c.Fx @ x0 - c.Fg @ goal, A, lo, up, eq), G, b

    @staticmethod
    def _values(G: np.ndarray, b: np.ndarray, jerks: np.ndarray) -> np.ndarray:
        """Every inequality of the plan with these jerks as g ≤ 0 (see :meth:`_qp`)."""
        g = G @ jerks.reshape(-1)
        limits = b.size - G.shape[0]  # the last rows of G, bounded on both sides
        return np.concatenate([g, -g[G.shape[0] - limits :]]) - b

    def _solve_local(
        self, x0: np.ndarray, goal: np.ndarray, halfplanes: np.ndarray, fallback_jerks: np.ndarray, depth: float
    ) -> PlanResult:
        slots = halfplanes.shape[0]
        if self._osqp is not None:  # fixed slot counts: pad with inactive half-planes
            slots = next((k for k in self.SIZES if k >= slots), int(8 * math.ceil(slots / 8)))
        normals = np.zeros((slots, 2))
        offsets = np.full(slots, np.inf)
        normals[: halfplanes.shape[0]] = halfplanes[:, :2]
        offsets[: halfplanes.shape[0]] = halfplanes[:, 2]
        zf = fallback_jerks.reshape(-1)
        qp, G, b = self._qp(x0, goal, normals, offsets, zf)
        warm = zf if self._last is None else self._last
        x, solve_ms, iters = (self._osqp or _daqp)(qp, slots, warm)
        if x is not None:
            jerks = self.c.brake(x0, x.reshape(self.N, 2))
            # Every row g ≤ 0 must hold with depth to spare (so that any other evaluation of
            # the plan, and its shift back to world coordinates, still satisfies it), or
            # with the committed plan's own depth where that is less.
            gf = self._values(G, b, zf)
            tau = np.full(gf.size, depth)
            tau[gf.size - self.c.limit_depth.size :] = self.c.limit_depth
            need = -np.minimum(tau, np.maximum(-gf, 0.0))
            vf = gf - need
            lam = self._blend(self._values(G, b, jerks) - need, vf)
            if 0.0 < lam < 1.0:
                jerks = lam * jerks + (1.0 - lam) * fallback_jerks
                if self._blend(self._values(G, b, jerks) - need, vf) < 1.0:
                    lam = 0.0
            if lam > 0.0:
                self._last = np.concatenate([jerks[1:].ravel(), np.zeros(2)])
                status = "solved" if lam == 1.0 else "repaired"
                return PlanResult(_plan_states(x0, jerks, self.dt), jerks, status, lam, solve_ms, iters)
        self._last = None
        states = _plan_states(x0, fallback_jerks, self.dt)
        return PlanResult(states, fallback_jerks.copy(), "fallback", 0.0, solve_ms, iters)

    @staticmethod
    def _blend(vc: np.ndarray, vf: np.ndarray) -> float:
        """Largest λ ∈ [0, 1] with λ·vc + (1 − λ)·vf ≤ 0 (no tolerance to the outside, so
        that round-off cannot ratchet a robot that slides along its boundary)."""
        bad = vc > 0.0
        if not np.any(bad):
            return 1.0
        denom = vc[bad] - vf[bad]
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.where(denom > 0.0, -vf[bad] / denom, 0.0)
        return float(np.clip(ratio, 0.0, 1.0).min()) * (1.0 - 1e-12)
