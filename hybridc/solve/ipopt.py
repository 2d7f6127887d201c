"""Runner: hands the compiled NLP to IPOPT (the one CasADi's wheel ships) through casadi.external + nlpsol.

Every derivative comes from the generated library (`grad_f`, `jac_g`, `hess_lag` options), so CasADi does no
differentiation of its own; it only marshals the calls.
"""
from __future__ import annotations

import contextlib
import signal
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .options import ipopt_options
from .signals import handling


@dataclass
class Solution:
    x: np.ndarray
    lam_g: np.ndarray
    status: str
    success: bool
    iterations: int
    objective: float
    wall_time_s: float
    function_time_s: float  # wall time inside the generated functions, as CasADi measured it
    stats: dict = field(default_factory=dict)
    lam_x: np.ndarray | None = None  # the bound multipliers (z_U - z_L): with lam_g, a primal-dual warm start
    stopped_by: str | None = None  # 'SIGTERM' or 'SIGINT' when a signal stopped the solve at an iteration


class SolveInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped the solve at an iteration: still a KeyboardInterrupt, with IPOPT's last iterate (not
    converged) as `solution`, so that the work so far can be kept."""

    def __init__(self, solution: Solution):
        super().__init__()
        self.solution = solution


class _Iterations(ca.Callback):
    """IPOPT's per-iteration callback. It reports progress: (iteration, objective, largest constraint violation,
    seconds since the start) go to `report` once `interval` seconds have passed since the start or the last
    report, so a short solve reports nothing; the violation is measured against the NLP's own bounds, unscaled.
    And it stops IPOPT (a non-zero return) once `interrupted` names a signal."""

    def __init__(self, problem, report, interval: float):
        ca.Callback.__init__(self)
        self.n_x, self.n_g = problem.n_x, problem.n_g
        self.g_lb, self.g_ub = problem.g_lb, problem.g_ub
        self.report, self.interval, self.last = report, interval, -np.inf
        self.iteration, self.t0, self.interrupted = -1, time.perf_counter(), None
        self.f_index, self.g_index = ca.nlpsol_out().index("f"), ca.nlpsol_out().index("g")
        self.construct("iterations", {})

    def get_n_in(self):
        return ca.nlpsol_n_out()

    def get_n_out(self):
        return 1

    def get_sparsity_in(self, i):
        name = ca.nlpsol_out(i)
        if name == "f":
            return ca.Sparsity.scalar()
        if name in ("x", "lam_x"):
            return ca.Sparsity.dense(self.n_x)
        if name in ("g", "lam_g"):
            return ca.Sparsity.dense(self.n_g)
        return ca.Sparsity(0, 0)

    def eval(self, arg):
        self.iteration += 1
        if self.interrupted:
            return [1]
        now = time.perf_counter()
        if self.report is not None and now - max(self.t0, self.last) >= self.interval:
            self.last = now
            g = np.asarray(arg[self.g_index]).ravel()
            violation = float(np.max(np.maximum(self.g_lb - g, g - self.g_ub), initial=0.0))
            try:
                self.report(self.iteration, float(arg[self.f_index]), violation, now - self.t0)
            except OSError:  # e.g. the reader of a piped stdout went away: stop reporting, not the solve
                self.report = None
        return [0]


@contextlib.contextmanager
def _stop_on_signals(callback: _Iterations):
    """Ctrl-C or SIGTERM (`timeout`, a batch scheduler) during a solve. IPOPT runs in C, where Python would only
    raise KeyboardInterrupt once the whole solve has returned (minutes for DURUS), and SIGTERM would end the
    process without a word; instead either signal marks the callback, which stops IPOPT at the next iteration,
    and solve() then returns (SIGTERM) or raises SolveInterrupted (SIGINT) with the last iterate. Only the main
    thread can set handlers, and a signal the process ignores stays ignored (`signals.handling`)."""
    def interrupted(signum, frame):
        callback.interrupted = signal.Signals(signum).name

    with handling((signal.SIGINT, signal.SIGTERM), interrupted):
        yield


PROGRESS_INTERVAL_S = 10.0  # seconds between progress reports of a solve
DUAL_MU_INIT = 1e-4  # initial barrier of a primal-dual warm start (bench/sweep.py)


def solve(problem, library: str, solver, x0: np.ndarray, warm_start: bool = False, progress=None,
          progress_interval: float | None = None, duals: tuple | None = None,
          dual_mu_init: float = DUAL_MU_INIT, max_time: float | None = None) -> Solution:
    """Solve from x0; `warm_start` (x0 is an earlier solution) starts the barrier parameter small, so that
    IPOPT does not first push the point back into the interior. `duals` = (lam_x, lam_g) of a neighbouring
    solution: a primal-dual warm start (IPOPT's warm_start_init_point) from the barrier `dual_mu_init`.
    `progress(iteration, objective, violation, seconds)`, when given, is called every `progress_interval`
    seconds of the solve (default PROGRESS_INTERVAL_S; see `_Iterations`). `max_time`: seconds after which IPOPT
    stops with its last iterate (its `max_wall_time`, which it replaces)."""
    f = ca.external("nlp_f", library)
    g = ca.external("nlp_g", library)
    grad_f = ca.external("nlp_grad_f", library)
    jac_g = ca.external("nlp_jac_g", library)
    opts = ipopt_options(solver)
    if warm_start:
        opts.setdefault("ipopt.mu_init", 1e-5)
        opts.setdefault("ipopt.bound_push", 1e-6)
        opts.setdefault("ipopt.bound_frac", 1e-6)
    if duals is not None:
        # the spec's own solver.options win, as for every default here
        for key, value in (("warm_start_init_point", "yes"), ("mu_init", dual_mu_init),
                           ("warm_start_bound_push", 1e-9), ("warm_start_bound_frac", 1e-9),
                           ("warm_start_slack_bound_push", 1e-9), ("warm_start_slack_bound_frac", 1e-9),
                           ("warm_start_mult_bound_push", 1e-9)):
            opts.setdefault(f"ipopt.{key}", value)
    opts["grad_f"] = grad_f
    opts["jac_g"] = jac_g
    if max_time is not None:
        opts["ipopt.max_wall_time"] = float(max_time)
    if solver.hessian == "exact":
        opts["hess_lag"] = ca.external("nlp_hess_l", library)
    interval = PROGRESS_INTERVAL_S if progress_interval is None else progress_interval
    callback = _Iterations(problem, progress, interval)  # referenced until the solve returns
    opts["iteration_callback"] = callback
    x = ca.MX.sym("x", problem.n_x)
    # the layout's runtime parameters (Simpson and cost weights, targets): IPOPT's `p`, fixed during the solve
    p = ca.MX.sym("p", len(problem.params))
    nlp = {"x": x, "p": p, "f": f(x, p), "g": g(x, p)}
    s = ca.nlpsol("hybridc", "ipopt", nlp, opts)
    lbx, ubx = problem.x_lb, problem.x_ub  # unbounded entries are ±inf already
    x0 = np.clip(x0, lbx, ubx)
    t0 = callback.t0 = time.perf_counter()
    with _stop_on_signals(callback):
        start = {} if duals is None else {"lam_x0": duals[0], "lam_g0": duals[1]}
        res = s(x0=x0, p=problem.params, lbx=lbx, ubx=ubx, lbg=problem.g_lb, ubg=problem.g_ub, **start)
    wall = time.perf_counter() - t0
    st = s.stats()
    ftime = sum(v for k, v in st.items() if k.startswith("t_wall_nlp_"))
    # a stopped solve's x is IPOPT's last iterate
    sol = Solution(
        x=np.array(res["x"]).ravel(), lam_g=np.array(res["lam_g"]).ravel(), status=st["return_status"],
        success=bool(st["success"]) and callback.interrupted is None, iterations=int(st["iter_count"]),
        objective=float(res["f"]), wall_time_s=wall, function_time_s=ftime,
        stats={k: v for k, v in st.items() if isinstance(v, (int, float, str, bool))},
        lam_x=np.array(res["lam_x"]).ravel(), stopped_by=callback.interrupted)
    if sol.stopped_by == "SIGINT":
        raise SolveInterrupted(sol)
    return sol
