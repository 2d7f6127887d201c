"""The IPOPT runner (hybridc/solve/ipopt.py): the progress report of a long solve, and how a signal or a time
budget stops it."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest


def test_progress_reports_iterations_and_leaves_the_solve_alone(rabbit, rabbit_solution):
    from hybridc.nlp.initial_guess import initial_guess
    from hybridc.solve.ipopt import solve

    seen = []
    x0 = initial_guess(rabbit.system, rabbit.problem)
    sol = solve(rabbit.problem, rabbit.library, rabbit.system.spec.solver, x0,
                progress=lambda *report: seen.append(report), progress_interval=0.0)
    # the same iterates as without the callback
    assert sol.iterations == rabbit_solution.iterations and sol.objective == rabbit_solution.objective
    assert np.array_equal(sol.x, rabbit_solution.x)
    assert [k for k, *_ in seen] == list(range(sol.iterations + 1))
    seconds = [t for *_, t in seen]
    assert seconds == sorted(seconds) and seconds[-1] <= sol.wall_time_s
    # the last report is the solution: its objective and its largest violation of the NLP's bounds
    p = rabbit.problem
    g = np.array(ca.external("nlp_g", rabbit.library)(sol.x, p.params)).ravel()
    assert seen[-1][1] == pytest.approx(sol.objective, rel=1e-12)
    assert seen[-1][2] == pytest.approx(max(np.max(np.maximum(p.g_lb - g, g - p.g_ub)), 0.0), abs=1e-14)
    assert seen[0][2] > 1e3 * seen[-1][2]  # the start is not feasible


def test_without_an_interval_passed_nothing_is_reported(rabbit):
    from hybridc.nlp.initial_guess import initial_guess
    from hybridc.solve.ipopt import solve

    seen = []
    solve(rabbit.problem, rabbit.library, rabbit.system.spec.solver, initial_guess(rabbit.system, rabbit.problem),
          progress=lambda *report: seen.append(report), progress_interval=3600.0)
    assert seen == []


def _signalled_solve(rabbit, sig, at: int = 3):
    """A RABBIT solve that sends itself `sig` at iteration `at`; returns (what solve() returned or raised, the
    iterations reported). SIGINT as at a terminal: a test runner started in the background of a shell inherits
    it ignored, and a process that ignores a signal keeps ignoring it during the solve too."""
    import os
    import signal

    from hybridc.nlp.initial_guess import initial_guess
    from hybridc.solve.ipopt import solve

    seen = []

    def progress(iteration, *_):
        seen.append(iteration)
        if iteration == at:
            os.kill(os.getpid(), sig)

    inherited = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            outcome = solve(rabbit.problem, rabbit.library, rabbit.system.spec.solver,
                            initial_guess(rabbit.system, rabbit.problem), progress=progress, progress_interval=0.0)
        except KeyboardInterrupt as exc:
            outcome = exc
        assert {s: signal.getsignal(s) for s in before} == before  # the handlers are restored
    finally:
        signal.signal(signal.SIGINT, inherited)
    return outcome, seen


def test_ctrl_c_stops_the_solve_at_the_next_iteration_with_its_last_iterate(rabbit, rabbit_solution):
    """SIGINT while IPOPT runs: the solve stops at the next iteration, rather than running to the end first, and
    raises KeyboardInterrupt (SolveInterrupted) with the last iterate, which the command line saves."""
    from hybridc.solve.ipopt import SolveInterrupted

    exc, seen = _signalled_solve(rabbit, __import__("signal").SIGINT)
    assert isinstance(exc, SolveInterrupted), exc
    assert seen == [0, 1, 2, 3]
    sol = exc.solution
    assert sol.stopped_by == "SIGINT" and not sol.success and sol.status == "User_Requested_Stop"
    assert sol.iterations == 4 and sol.x.shape == rabbit_solution.x.shape
    assert not np.allclose(sol.x, rabbit_solution.x, atol=1e-6)  # an iterate of the way, not the solution


def test_sigterm_stops_the_solve_and_returns_its_last_iterate(rabbit):
    import signal

    sol, seen = _signalled_solve(rabbit, signal.SIGTERM, at=2)
    assert seen == [0, 1, 2]
    assert sol.stopped_by == "SIGTERM" and not sol.success and sol.iterations == 3
    assert np.all(np.isfinite(sol.x))


def test_max_time_stops_the_solve_with_ipopts_status(rabbit):
    from hybridc.nlp.initial_guess import initial_guess
    from hybridc.solve.ipopt import solve

    # far less than one iteration: IPOPT stops at its first check, whatever the machine's speed
    sol = solve(rabbit.problem, rabbit.library, rabbit.system.spec.solver,
                initial_guess(rabbit.system, rabbit.problem), max_time=1e-9)
    assert sol.status == "Maximum_WallTime_Exceeded" and not sol.success and sol.stopped_by is None
    assert sol.iterations <= 1


def test_a_progress_report_that_cannot_be_written_does_not_stop_the_solve(rabbit, rabbit_solution):
    from hybridc.nlp.initial_guess import initial_guess
    from hybridc.solve.ipopt import solve

    calls = []

    def closed_pipe(*report):
        calls.append(report)
        raise BrokenPipeError("the reader went away")

    sol = solve(rabbit.problem, rabbit.library, rabbit.system.spec.solver, initial_guess(rabbit.system, rabbit.problem),
                progress=closed_pipe, progress_interval=0.0)
    assert len(calls) == 1 and sol.status == "Solve_Succeeded"
    assert sol.iterations == rabbit_solution.iterations and sol.objective == rabbit_solution.objective
