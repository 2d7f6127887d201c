"""A QP controller for domains with more actuators than outputs (e.g. double support).

There eq. (19) leaves m - (n - n_v) directions of the torques free, and the closed loop's least-squares choice
ignores the contact wrenches. At every control step this controller solves, in z = (ddq, u, λ),

    min  ½ ||u - u_ref||²                                 u_ref: the optimised torques at this phase
    s.t. D ddq + H - B u - Jᵀλ = 0,  J ddq + J̇ dq = 0     the constrained dynamics (eqs. 9-10)
         ÿ + 2ε ẏ + ε² y = 0  (and the velocity output)    eq. (19)'s output dynamics (eqs. 20-21)
         A_v(q, dq, λ) >= its NLP bounds                  the spec's wrench rows (kernel admissibility_<v>)
         u_min <= u <= u_max

with the rows of the NLP's own kernels: the equality rows are those of `dynamics_<v>` (affine in z), the
wrench rows those of `admissibility_<v>` that depend on λ (normal force, friction pyramid or cone, torsional
friction, ZMP), so that they are the spec's definitions and no others. The friction cone
μ f_n >= sqrt(f_t1² + f_t2² + ε²) - ε is the second-order cone ||(f_t1, f_t2, ε)|| <= μ f_n + ε, affine in u,
and the QP holds it exactly (Clarabel solves second-order cones), so that the torques are a function of the
state alone: a linearisation at the previous control step's λ made them depend on the integrator's history,
and near a lifting toe, where the cone binds, alternate between two linearisations at every evaluation.
Another non-linear row would be linearised at the previous step's λ (and again at the QP's λ while the row
itself is violated there).

The dynamics rows give (ddq, λ) as an affine function of u (the matrix [D -Jᵀ; J 0] is invertible where the
contacts are independent), so the QP is solved in u alone and (ddq, λ) follow exactly: the
integrated motion satisfies the equations of motion to round-off, whatever the QP's tolerance. If the output
dynamics cannot hold with admissible wrenches and bounded torques, they become an objective of weight
`soft_weight`; if even that is infeasible (no admissible wrench at all, e.g. while falling), eq. (19) itself is
used. Each control step is counted by how it was solved. Without the inequalities the minimiser is u_ref
projected onto the output rows; where that projection is admissible it is the solution and no solver runs,
else Clarabel (an interior-point solver that reports an infeasible problem as such) solves the QP.

Where the domain has as many actuators as outputs, the output rows fix u and the QP returns eq. (19)'s
solution (tests/test_qp.py)."""
from __future__ import annotations

import time

import numpy as np

from ..errors import BuildError

STAGES = ("hard", "soft", "io")
INF = np.inf


class QPController:
    """The QP of one closed-loop Domain (closed_loop.Domain); `solve(q, dq, F0, A)` returns z = (ddq, u, λ)."""

    soft_weight = 1e6  # on the output rows when they cannot hold as equalities
    tolerance = 1e-9  # Clarabel's gap and feasibility tolerances (tighter stall on the rows' scale of 100 N)
    cone_iterations = 4  # linearisations per control step of the non-linear wrench rows that are not cones

    def __init__(self, domain):
        try:  # loaded only where a QP is solved: `hybridc build --no-report` never is
            import clarabel
        except ImportError:
            raise BuildError("the QP controller needs clarabel: pip install clarabel") from None
        self._clarabel = clarabel
        self._settings = clarabel.DefaultSettings()
        self._settings.verbose = False
        for name in ("tol_gap_abs", "tol_gap_rel", "tol_feas"):
            setattr(self._settings, name, self.tolerance)
        self._solved = (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved)
        self.d = d = domain
        n_ddq, m, n_lam = d.sizes["ddq"], d.n_u, d.sizes["lambda"]
        self.N = n_ddq + m + n_lam
        self.u_cols = np.arange(n_ddq, n_ddq + m)
        self.rest_cols = np.concatenate([np.arange(n_ddq), np.arange(n_ddq + m, self.N)])
        self.lam_in_rest = np.arange(n_ddq, n_ddq + n_lam)  # λ's place in (ddq, λ)
        out = set(d.out_rows) | set(d.vel_rows)
        self.out_rows = sorted(out)
        self.phys_rows = [k for k in range(len(d.dyn.output_names)) if k not in out]
        adm = d.adm  # the wrench rows: admissibility rows whose Jacobian has an entry in λ
        lam_in = set(adm.columns("lambda").tolist()) if adm.has("lambda") else set()
        self.wrench_rows = sorted({int(r) for r, c in zip(adm.rows, adm.cols) if int(c) in lam_in})
        self.adm_lam_cols = adm.columns("lambda") if lam_in else np.zeros(0, dtype=int)
        self.wrench_names = [adm.output_names[k] for k in self.wrench_rows]
        self.cones = friction_cones(d.dom, self.wrench_names)
        self.conic = np.isin(np.arange(len(self.wrench_rows)), [c.row for c in self.cones])  # held as cones
        self.lower = d.adm_lower[self.wrench_rows]
        self.u_lower, self.u_upper = d.u_lower, d.u_upper
        self.linear_rows = None  # which wrench rows are linear in λ (found at the first call)
        self.lam_prev = None
        self.stats = {s: 0 for s in STAGES}
        self.time_s = 0.0

    def reset(self) -> None:
        """Forget the previous λ (a new visit of the domain linearises first at the optimised torques' λ)."""
        self.lam_prev = None

    # ---------------------------------------------------------------------------------------------------
    def solve(self, q, dq, F0, A) -> np.ndarray:
        t0 = time.perf_counter()
        d = self.d
        # (ddq, λ) = r0 - R u from the dynamics rows; the output rows then read O u = o
        Ap = A[self.phys_rows]
        S = Ap[:, self.rest_cols]
        sol = np.linalg.solve(S, np.column_stack([-F0[self.phys_rows], Ap[:, self.u_cols]]))
        r0, R = sol[:, 0], sol[:, 1:]
        Ao = A[self.out_rows]
        O = Ao[:, self.u_cols] - Ao[:, self.rest_cols] @ R
        o = -F0[self.out_rows] - Ao[:, self.rest_cols] @ r0
        lam0, lamR = r0[self.lam_in_rest], R[self.lam_in_rest]
        u_ref = d.torque_reference(q)
        lin = self.lam_prev if self.lam_prev is not None else lam0 - lamR @ u_ref  # λ of the optimised torques
        u, stage = None, "io"
        # without the inequalities the QP's minimiser is u_ref projected onto O u = o; where that is admissible it
        # is the QP's solution too, and no solver runs (on and near the orbit, nearly always)
        u_eq = u_ref - np.linalg.lstsq(O, O @ u_ref - o, rcond=None)[0]
        for _ in range(self.cone_iterations):
            G, g = self._wrench_rows(q, dq, lin, lam0, lamR)
            if self._feasible(u_eq, O, o, G, g, lam0, lamR):
                u, stage = u_eq, "hard"
            else:
                u, stage = self._qp(u_ref, O, o, G, g, lam0, lamR)
            if u is None:
                break
            lam = lam0 - lamR @ u
            if not self.linearised.any() or self._admissible(lam):
                break
            lin = lam
        if u is None:
            z = d.solve_affine(q, F0, A)
        else:
            z = np.empty(self.N)
            z[self.u_cols] = u
            z[self.rest_cols] = r0 - R @ u
        self.lam_prev = z[self.u_cols[-1] + 1:].copy()
        self.stats[stage] += 1
        self.time_s += time.perf_counter() - t0
        return z

    def _feasible(self, u, O, o, G, g, lam0, lamR) -> bool:
        tol = self.tolerance
        return bool(np.abs(O @ u - o).max(initial=0.0) <= tol * (1.0 + np.abs(o).max(initial=0.0))
                    and (G @ u - g >= -tol * (1.0 + np.abs(g))).all()
                    and (u >= self.u_lower).all() and (u <= self.u_upper).all()
                    and all(c.holds(lam0 - lamR @ u, tol) for c in self.cones))

    def _admissible(self, lam) -> bool:
        """The non-linear wrench rows hold at λ themselves, not only in their linearisation (q, dq are set)."""
        k = self.d.adm
        k.set("lambda", lam)
        a = k.eval()[self.wrench_rows]
        return bool((a - self.lower >= -self.tolerance * (1.0 + np.abs(a)))[self.linearised].all())

    def _wrench_rows(self, q, dq, lin, lam0, lamR) -> tuple:
        """The wrench rows linearised at λ = lin, in u: G u >= g (exact where a row is linear in λ)."""
        k = self.d.adm
        if not self.wrench_rows:
            self.linear_rows = self.linearised = np.zeros(0, dtype=bool)
            return np.zeros((0, self.d.n_u)), np.zeros(0)
        k.set("q", q)
        k.set("dq", dq)
        k.set("lambda", lin)
        a = k.eval()[self.wrench_rows]
        W = k.jacobian()[np.ix_(self.wrench_rows, self.adm_lam_cols)]
        if self.linear_rows is None:  # a row is linear if it is its own linearisation one unit of λ away
            k.set("lambda", lin + 1.0)
            self.linear_rows = np.abs(k.eval()[self.wrench_rows] - a - W.sum(axis=1)) <= 1e-9 * (1.0 + np.abs(a))
            self.linearised = ~self.linear_rows & ~self.conic
        # a + W (λ(u) - lin) >= lower with λ(u) = lam0 - lamR u; the cones' rows are held as cones instead
        rows = ~self.conic
        return (-W @ lamR)[rows], (self.lower - a - W @ (lam0 - lin))[rows]

    def _qp(self, u_ref, O, o, G, g, lam0, lamR) -> tuple:
        """(u, 'hard') with the output rows as equalities, else (u, 'soft') with them weighted, else (None, 'io')."""
        cl = self._clarabel
        m, k = self.d.n_u, len(o)
        lo_ok, hi_ok = np.isfinite(self.u_lower), np.isfinite(self.u_upper)
        eye = np.eye(m)
        # inequalities as A x + s = b, s >= 0: -G u <= -g, u <= u_max, -u <= -u_min; then each cone's s = b - A u
        ineq = np.vstack([-G, eye[hi_ok], -eye[lo_ok]])
        b_in = np.concatenate([-g, self.u_upper[hi_ok], -self.u_lower[lo_ok]])
        n_lin = len(b_in)
        for c in self.cones:
            A_c, b_c = c.rows(lam0, lamR)
            ineq, b_in = np.vstack([ineq, A_c]), np.concatenate([b_in, b_c])
        cones = [cl.NonnegativeConeT(n_lin)] + [cl.SecondOrderConeT(4) for _ in self.cones]
        for stage in ("hard", "soft"):
            if stage == "hard":  # x = u
                P, c = eye, -u_ref
                Aeq, A_in = O, ineq
            else:  # x = (u, e), O u - e = o, ½ w ||e||² in the objective
                P = np.diag(np.concatenate([np.ones(m), np.full(k, self.soft_weight)]))
                c = np.concatenate([-u_ref, np.zeros(k)])
                Aeq = np.hstack([O, -np.eye(k)])
                A_in = np.hstack([ineq, np.zeros((len(ineq), k))])
            solver = cl.DefaultSolver(_csc(np.triu(P)), c, _csc(np.vstack([Aeq, A_in])),
                                      np.concatenate([o, b_in]), [cl.ZeroConeT(k)] + cones, self._settings)
            r = solver.solve()
            if r.status in self._solved:
                return np.array(r.x[:m]), stage
        return None, "io"


class FrictionCone:
    """One contact's friction cone row μ f_n - sqrt(f_t1² + f_t2² + ε²) + ε >= 0 (symbolic/kernels.py) as the
    second-order cone (μ f_n + ε, f_t1, f_t2, ε) ∈ K, with λ = lam0 - lamR u."""

    def __init__(self, row: int, normal: int, tangential: list, mu: float, eps: float):
        self.row, self.normal, self.tangential, self.mu, self.eps = row, normal, list(tangential), mu, eps

    def rows(self, lam0, lamR) -> tuple:
        """(A, b) with s = b - A u ∈ K."""
        n, (t1, t2) = self.normal, self.tangential
        A = np.vstack([self.mu * lamR[n], lamR[t1], lamR[t2], np.zeros(lamR.shape[1])])
        b = np.array([self.mu * lam0[n] + self.eps, lam0[t1], lam0[t2], self.eps])
        return A, b

    def holds(self, lam, tol: float) -> bool:
        t = np.hypot(np.hypot(lam[self.tangential[0]], lam[self.tangential[1]]), self.eps)
        return bool(self.mu * lam[self.normal] + self.eps - t >= -tol * (1.0 + abs(lam[self.normal])))


def friction_cones(dom, wrench_names) -> list:
    """The friction cones among a domain's wrench rows (their index there) with their λ components."""
    from ..symbolic.kernels import CONE_SMOOTHING
    out = []
    for k, c in enumerate(dom.contacts):
        name = f"{c.name}.friction_cone"
        if name not in wrench_names:
            continue
        sl = dom.wrench_slice(k)
        tangential = [sl.start + a for a in range(len(c.axes)) if a != c.normal]
        out.append(FrictionCone(wrench_names.index(name), sl.start + c.normal, tangential, float(c.design_friction),
                                CONE_SMOOTHING))
    return out


def _csc(M):
    """A dense matrix as a CSC matrix with every entry stored (scipy's conversion costs more than the solve)."""
    from scipy import sparse
    rows, cols = M.shape
    return sparse.csc_matrix((M.ravel(order="F"), np.tile(np.arange(rows, dtype=np.int64), cols),
                              np.arange(0, rows * cols + 1, rows, dtype=np.int64)), shape=M.shape)


def is_overactuated(domain) -> bool:
    """More unknowns than rows in eq. (19): the torques are not fixed by the outputs."""
    return len(domain.unknown_cols) > domain.dyn.info.n_out
