"""Solve: the compiled NLP handed to IPOPT (the one CasADi's wheel ships) by the C runner (runner.py), with
hybridc's options, warm starts, progress reports and signals.

Every derivative comes from the generated library; IPOPT calls it directly.
"""
from __future__ import annotations

import contextlib
import os
import signal
import time
from dataclasses import dataclass, field

import numpy as np

from .options import ipopt_options
from .runner import Runner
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


class _Iterations:
    """IPOPT's per-iteration report, from the runner's intermediate callback. It reports progress: (iteration,
    objective, largest constraint violation, seconds since the start) go to `report` once `interval` seconds
    have passed since the start or the last report, so a short solve reports nothing; the violation is measured
    against the NLP's own bounds, unscaled. And it stops IPOPT (a non-zero return) once `interrupted` names a
    signal."""

    def __init__(self, report, interval: float):
        self.report, self.interval, self.last = report, interval, -np.inf
        self.t0, self.interrupted = time.perf_counter(), None

    def __call__(self, iteration, objective, violation, *_):
        if self.interrupted:
            return 1
        now = time.perf_counter()
        if self.report is not None and now - max(self.t0, self.last) >= self.interval:
            self.last = now
            try:
                self.report(iteration, objective, violation, now - self.t0)
            except OSError:  # e.g. the reader of a piped stdout went away: stop reporting, not the solve
                self.report = None
        return 0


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


_RUNNERS: dict = {}  # library path -> Runner: its libraries are loaded once per process


def _runner(library: str) -> Runner:
    if library not in _RUNNERS:
        _RUNNERS[library] = Runner(library, os.path.dirname(os.path.abspath(library)))
    return _RUNNERS[library]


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
    if max_time is not None:
        opts["ipopt.max_wall_time"] = float(max_time)
    interval = PROGRESS_INTERVAL_S if progress_interval is None else progress_interval
    callback = _Iterations(progress, interval)
    runner = _runner(library)
    callback.t0 = time.perf_counter()
    with _stop_on_signals(callback):
        # the runtime parameters (Simpson and cost weights, targets) are IPOPT's fixed `p` of the solve
        out = runner.solve(problem, opts, x0, duals, callback, hessian=solver.hessian == "exact",
                           shift=solver.hessian_shift)
    wall = time.perf_counter() - callback.t0
    stats = {"shifted_iterations": out["shifted_iterations"],
             **{f"evaluations_{name}": n for name, n in out["evaluations"].items()}}
    # a stopped solve's x is IPOPT's last iterate
    sol = Solution(
        x=out["x"], lam_g=out["lam_g"], status=out["status"], success=out["success"] and callback.interrupted is None,
        iterations=out["iterations"], objective=float(out["f"]), wall_time_s=wall,
        function_time_s=out["function_time_s"], stats=stats, lam_x=out["lam_x"], stopped_by=callback.interrupted)
    if sol.stopped_by == "SIGINT":
        raise SolveInterrupted(sol)
    return sol
