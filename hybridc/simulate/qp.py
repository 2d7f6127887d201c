"""A QP controller for domains with more actuators than outputs (e.g. double support).

There eq. (19) leaves m - (n - n_v) directions of the torques free, and the least-squares choice of the
closed loop ignores the contact wrenches. At every control step this controller solves, in z = (ddq, u, λ),

    min  ½ ||u - u_ref||² + ½ δ ||z||²                 u_ref: the optimised torques at this phase
    s.t. D ddq + H - B u - Jᵀλ = 0,  J ddq + J̇ dq = 0     the constrained dynamics (eqs. 9-10)
         ÿ + 2ε ẏ + ε² y = 0  (and the velocity output)    eq. (19)'s output dynamics (eqs. 20-21)
         A_v(q, dq, λ) >= its NLP bounds                  the spec's wrench rows (kernel admissibility_<v>)
         u_min <= u <= u_max

with the rows of the NLP's own kernels: the equality rows are those of `dynamics_<v>` (affine in z), the
wrench rows those of `admissibility_<v>` that depend on λ (normal force, friction pyramid or cone, torsional
friction, ZMP), linearised at the previous λ where they are not linear (the cone), so that they are the spec's
definitions and no others. If the output dynamics cannot hold with admissible wrenches and bounded torques, they
become an objective of weight `soft_weight`; if even that is infeasible (no admissible wrench at all: the robot
is falling), eq. (19) itself is used and the step counted. After the QP, (ddq, λ) are solved again exactly from
the dynamics rows with the QP's u, so the integrated motion satisfies the equations of motion to round-off, not
to the QP's tolerance.

Where the domain has as many actuators as outputs, the equality rows fix z and the QP returns eq. (19)'s
solution (tests/test_qp.py)."""
from __future__ import annotations

import time

import numpy as np

from ..errors import BuildError

STAGES = ("hard", "soft", "io")
INF = 1e20  # proxsuite's "no bound"


class QPController:
    """The QP of one closed-loop Domain (closed_loop.Domain); `solve(q, dq, F0, A)` returns z = (ddq, u, λ)."""

    soft_weight = 1e6  # on the output rows when they cannot hold as equalities
    regularisation = 1e-9  # δ on all of z: keeps the Hessian positive definite
    tolerance = 1e-9
    cone_iterations = 3  # re-linearisations of non-linear wrench rows per control step

    def __init__(self, domain):
        try:  # loaded only where a QP is solved: `hybridc build --no-report` never is
            from proxsuite import proxqp
        except ImportError:
            raise BuildError("the QP controller needs proxsuite: pip install proxsuite") from None

        self._proxqp = proxqp
        self.d = d = domain
        n_ddq, m, n_lam = d.sizes["ddq"], d.n_u, d.sizes["lambda"]
        self.N = n_ddq + m + n_lam
        self.u_cols = np.arange(n_ddq, n_ddq + m)
        self.lam_cols = np.arange(n_ddq + m, self.N)
        self.rest_cols = np.concatenate([np.arange(n_ddq), self.lam_cols])
        out = set(d.out_rows) | set(d.vel_rows)
        self.out_rows = sorted(out)
        self.phys_rows = [k for k in range(len(d.dyn.output_names)) if k not in out]
        # the wrench rows: admissibility rows whose Jacobian has an entry in λ
        adm = d.adm
        if adm.has("lambda"):
            lam_in = set(adm.columns("lambda").tolist())
            self.wrench_rows = sorted({int(r) for r, c in zip(adm.rows, adm.cols) if int(c) in lam_in})
            self.adm_lam_cols = adm.columns("lambda")
        else:
            self.wrench_rows, self.adm_lam_cols = [], np.zeros(0, dtype=int)
        self.wrench_names = [adm.output_names[k] for k in self.wrench_rows]
        self.lower = d.adm_lower[self.wrench_rows]
        self._linear_rows = None  # which wrench rows are linear in λ (found at the first call)
        self.lam_prev = None
        self.stats = {s: 0 for s in STAGES}
        self.time_s = 0.0

    # ---------------------------------------------------------------------------------------------------
    def solve(self, q, dq, F0, A) -> np.ndarray:
        t0 = time.perf_counter()
        d = self.d
        io = None
        lam0 = self.lam_prev
        if lam0 is None:
            io = d.solve_affine(q, F0, A)
            lam0 = io[self.lam_cols]
        z, stage = None, "io"
        for _ in range(self.cone_iterations):
            C, lo = self._wrench_rows(q, dq, lam0)
            z, stage = self._qp(q, F0, A, C, lo)
            if z is None:
                break
            lam = z[self.lam_cols]
            if self._linear_rows.all() or np.abs(lam - lam0).max() <= 1e-9 * max(1.0, np.abs(lam).max()):
                break
            lam0 = lam
        if z is None:
            z = io if io is not None else d.solve_affine(q, F0, A)
            stage = "io"
        else:
            z = self._exact(F0, A, z)
        self.lam_prev = z[self.lam_cols].copy()
        self.stats[stage] += 1
        self.time_s += time.perf_counter() - t0
        return z

    def reset(self) -> None:
        """Forget the previous λ (a new visit of the domain starts from eq. (19)'s)."""
        self.lam_prev = None

    # ---------------------------------------------------------------------------------------------------
    def _wrench_rows(self, q, dq, lam0) -> tuple:
        """The wrench rows linearised at λ0, as C z >= lo (exact for the rows that are linear in λ)."""
        k = self.d.adm
        if not self.wrench_rows:
            self._linear_rows = np.ones(0, dtype=bool)
            return np.zeros((0, self.N)), np.zeros(0)
        k.set("q", q)
        k.set("dq", dq)
        k.set("lambda", lam0)
        g = k.eval()[self.wrench_rows]
        G = k.jacobian()[np.ix_(self.wrench_rows, self.adm_lam_cols)]
        C = np.zeros((len(self.wrench_rows), self.N))
        C[:, self.lam_cols] = G
        lo = self.lower - g + G @ lam0
        if self._linear_rows is None:  # a row is linear if it is its own linearisation one unit of λ away
            k.set("lambda", lam0 + 1.0)
            g1 = k.eval()[self.wrench_rows]
            self._linear_rows = np.abs(g1 - g - G.sum(axis=1)) <= 1e-9 * (1.0 + np.abs(g))
        return C, lo

    def _qp(self, q, F0, A, C, lo) -> tuple:
        d = self.d
        H = np.full(self.N, self.regularisation)
        H[self.u_cols] += 1.0
        g = np.zeros(self.N)
        g[self.u_cols] = -d.torque_reference(q)
        # the torque bounds as rows of C under the wrench rows
        Cu = np.zeros((d.n_u, self.N))
        Cu[np.arange(d.n_u), self.u_cols] = 1.0
        C = np.vstack([C, Cu])
        up = np.minimum(np.concatenate([np.full(len(lo), INF), d.u_upper]), INF)
        lo = np.maximum(np.concatenate([lo, d.u_lower]), -INF)
        Ap, bp = A[self.phys_rows], -F0[self.phys_rows]
        Ao, bo = A[self.out_rows], -F0[self.out_rows]
        for stage in ("hard", "soft"):
            if stage == "hard":
                Hm, gm, Aeq, beq = np.diag(H), g, np.vstack([Ap, Ao]), np.concatenate([bp, bo])
            else:  # ½ w ||Ao z - bo||² added to the objective
                w = self.soft_weight
                Hm, gm, Aeq, beq = np.diag(H) + w * Ao.T @ Ao, g - w * Ao.T @ bo, Ap, bp
            r = self._proxqp.dense.solve(Hm, gm, Aeq, beq, C, lo, up, eps_abs=self.tolerance, eps_rel=0.0,
                                         max_iter=300, verbose=False)
            if r.info.status == self._proxqp.QPSolverOutput.PROXQP_SOLVED:
                return np.array(r.x), stage
        return None, "io"

    def _exact(self, F0, A, z) -> np.ndarray:
        """(ddq, λ) from the dynamics rows with u fixed: the equations of motion hold to round-off."""
        Ap = A[self.phys_rows]
        rhs = -F0[self.phys_rows] - Ap[:, self.u_cols] @ z[self.u_cols]
        out = z.copy()
        out[self.rest_cols] = np.linalg.solve(Ap[:, self.rest_cols], rhs)
        return out


def is_overactuated(domain) -> bool:
    """More unknowns than rows in eq. (19): the torques are not fixed by the outputs."""
    A = domain.dyn.info
    return len(domain.unknown_cols) > A.n_out
