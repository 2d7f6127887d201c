"""The Python API: compile a spec once, solve it many times (docs/api.md).

    import hybridc

    problem = hybridc.compile("specs/rabbit.yaml")            # parse, check, derive, generate, compile (cached)
    result = problem.solve()                                   # IPOPT from the spec's initial guess
    faster = problem.solve(overrides={"constraints[0].value": 0.8}, guess=result)  # same library, warm start
    faster.verify().max_violation                              # re-checked with pinocchio, not the C
    faster.write("results/rabbit-0.8")

`overrides` are dotted key paths into the spec with their new values, checked like the spec itself. At
`compile` they may change anything; at `solve` only what leaves the generated code as it is (bounds, targets,
cost weights, solver options, the initial guess), else the error says to compile with them.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from .compiler.library import KernelLibrary
from .errors import BuildError, SpecError
from .gait import directory as result_directory
from .gait.results import gait_description
from .gait.verify import VerificationReport, verify
from .nlp.initial_guess import initial_guess, named_guess
from .pipeline import Pipeline, generation_key, record_analysis, simulate
from .solve.ipopt import DUAL_MU_INIT, Solution, SolveInterrupted, solve
from .spec.loader import load_spec, normalise_overrides


class CodeChange(SpecError):
    """An override given to a compiled problem that would change its generated code."""


def compile(spec: str, overrides=None, *, build_dir: str = ".hybridc-build", quiet: bool = True,
            out=None, max_memory: int | None = None) -> "CompiledProblem":
    """A spec taken to a compiled NLP. `overrides`: 'KEY=VALUE' strings or a {key: value} mapping applied to the
    spec first. `quiet=False` prints a line per stage (to `out`, default stdout). `max_memory`: bytes the NLP's
    layout may take (default half the machine's memory); a larger NLP is refused before it is laid out."""
    p = Pipeline(os.fspath(spec), build_root=build_dir, quiet=quiet, overrides=normalise_overrides(overrides),
                 max_memory=max_memory)
    p.out = out
    system, problem, library = p.build()
    return CompiledProblem(p, system, problem, library)


def load(directory: str, *, build_dir: str = ".hybridc-build") -> "Result":
    """A result directory written by `Result.write` (or `hybridc build`) as a Result, its spec compiled again
    (from the cache when it is unchanged)."""
    stored = result_directory.read(directory)
    spec = stored.spec
    if not spec or not os.path.exists(spec):
        raise BuildError(f"the spec of {directory} ({spec}) is not there any more")
    compiled = compile(spec, stored.overrides, build_dir=build_dir)
    problem = compiled.problem
    if len(stored.x) != problem.n_x or stored.x_names != list(problem.x_names):
        raise BuildError(f"{directory} was solved for another version of {os.path.relpath(spec)} "
                         f"({len(stored.x)} variables, the spec now has {problem.n_x}); run `hybridc build` again")
    s = stored.summary
    solve_times = s.get("solve") or {}
    solution = Solution(x=stored.x, lam_g=stored.lam_g if stored.lam_g is not None else np.zeros(problem.n_g),
                        status=s.get("status", "unknown"), success=s.get("status") in ("Solve_Succeeded",
                        "Solved_To_Acceptable_Level"), iterations=int(s.get("iterations", 0)),
                        objective=float(s.get("objective", np.nan)),
                        wall_time_s=float(solve_times.get("wall_time_s") or 0.0),
                        function_time_s=float(solve_times.get("function_time_s") or 0.0), lam_x=stored.lam_x)
    return Result(compiled, compiled.system, problem, solution, directory=stored.directory, summary=s)


class CompiledProblem:
    """One compiled NLP of a spec: its hybrid system, its layout and the shared library of its kernels."""

    def __init__(self, pipeline: Pipeline, system, problem, library: str):
        self.pipeline = pipeline
        self.system = system
        self.problem = problem
        self.library = library  # path of the shared library
        self.hessian = system.spec.solver.hessian == "exact"
        self._kernels = None

    @property
    def name(self) -> str:
        return self.system.name

    @property
    def spec(self):
        return self.system.spec

    @property
    def kernels(self) -> KernelLibrary:
        """Single kernels callable from Python (ctypes), for the simulator and for checks."""
        if self._kernels is None:
            self._kernels = KernelLibrary(self.library, self.pipeline.kernel_info)
        return self._kernels

    def variant(self, overrides) -> tuple:
        """(system, problem) of this spec with more overrides, on this compiled library: the spec is read and
        checked again and the layout made anew; nothing is derived, generated or compiled. Overrides that
        would change the generated code are an error."""
        extra = normalise_overrides(overrides)
        if not extra:
            return self.system, self.problem
        spec = load_spec(self.pipeline.spec_path, self.pipeline.overrides + extra)
        Pipeline.check_names(spec, self.system.model)
        system = Pipeline.system(spec, self.system.model, self.pipeline.max_memory)
        if generation_key(system, self.hessian) != self.pipeline.key:
            keys = ", ".join(k for k, _ in extra)
            raise CodeChange(None, f"{keys}: changes the generated code, not only its runtime values; compile with "
                                   "it instead (hybridc.compile(spec, overrides=...) or hybridc build --set)")
        return system, self.pipeline.layout(system)

    def solve(self, overrides=None, guess=None, *, progress=None, duals=None,
              max_time: float | None = None) -> "Result":
        """Solve with IPOPT. `guess`: None (the spec's initial guess), a Result or a result directory (matched by
        variable name, resampled if its node counts differ), or an array of x. `duals`: True (the multipliers of
        the `guess` Result or directory) or a pair (lam_x, lam_g) of a neighbouring solution of this layout: a
        primal-dual warm start, IPOPT's warm_start_init_point from a small barrier.
        `progress(iteration, objective, violation, seconds)` is called every 10 s of a long solve. `max_time`
        (seconds) or SIGTERM stop the solve with a Result of its last iterate; Ctrl-C raises SolveInterrupted (a
        KeyboardInterrupt) whose `result` is that Result."""
        system, problem = self.variant(overrides)
        duals = self._duals(problem, guess, duals)
        # a small initial barrier only for the spec's own `file` guess (a restart); a neighbouring gait of other
        # runtime values starts from IPOPT's default barrier: on RABBIT 0.6 -> 0.7 m/s that took 11 iterations
        # (27 from the nominal guess), where a barrier of 1e-5 stalled for 1000
        warm = guess is None and system.spec.initial_guess.type == "file"
        x0 = self._start(system, problem, guess)
        spec_solver = system.spec.solver
        try:
            sol = self.pipeline.stage(
                "solve", solve, problem, self.library, spec_solver, x0, warm and duals is None, progress, None,
                duals, DUAL_MU_INIT, max_time,
                note=lambda s: f"{s.status} after {s.iterations} iterations, objective {s.objective:.6g} "
                               f"(IPOPT + {spec_solver.linear_solver.upper()}, "
                               f"{'exact Hessian' if spec_solver.hessian == 'exact' else 'L-BFGS'})")
        except SolveInterrupted as exc:
            exc.result = Result(self, system, problem, exc.solution)
            raise
        return Result(self, system, problem, sol)

    @staticmethod
    def _duals(problem, guess, duals):
        """(lam_x, lam_g) for a primal-dual warm start, or None. Multipliers are kept only from a solution of this
        very layout: there is no resampling them onto other nodes."""
        if duals is None or duals is False:
            return None
        if duals is True:
            if isinstance(guess, Result):
                names, sol = guess.problem.x_names, guess.solution
                lam_x, lam_g = sol.lam_x, sol.lam_g
            elif isinstance(guess, (str, os.PathLike)):
                stored = result_directory.read(os.fspath(guess))
                names, lam_x, lam_g = stored.x_names, stored.lam_x, stored.lam_g
            else:
                raise BuildError("duals=True takes the multipliers of the guess: give a Result or a result "
                                 "directory as the guess, or the pair (lam_x, lam_g)")
            if list(names) != list(problem.x_names) or lam_x is None or lam_g is None:
                return None  # another layout, or written without bound multipliers: a primal warm start
            duals = (lam_x, lam_g)
        lam_x, lam_g = (np.asarray(v, dtype=float) for v in duals)
        if lam_x.shape != (problem.n_x,) or lam_g.shape != (problem.n_g,):
            raise BuildError(f"duals have {lam_x.size} and {lam_g.size} values, the NLP has {problem.n_x} "
                             f"variables and {problem.n_g} constraints")
        return lam_x, lam_g

    @staticmethod
    def _start(system, problem, guess) -> np.ndarray:
        if guess is None:
            return initial_guess(system, problem)
        if isinstance(guess, Result):
            return named_guess(system, problem, guess.problem.x_names, guess.x, "the given result")
        if isinstance(guess, (str, os.PathLike)):
            stored = result_directory.read(os.fspath(guess))
            return named_guess(system, problem, stored.x_names, stored.x, os.fspath(guess))
        x0 = np.asarray(guess, dtype=float)
        if x0.shape != (problem.n_x,):
            raise BuildError(f"guess has {x0.size} values, the NLP has {problem.n_x} variables")
        return x0


@dataclass
class Result:
    """A solve of a compiled problem: IPOPT's outcome, the independent verification, the gait."""

    compiled: CompiledProblem
    system: object
    problem: object
    solution: Solution
    directory: str | None = None  # where it was written or read from
    summary: dict | None = None  # summary.json, once written or read
    analysis: object = None  # the closed-loop Analysis, once simulated
    _report: VerificationReport | None = field(default=None, repr=False)
    _gait: dict | None = field(default=None, repr=False)

    @property
    def x(self) -> np.ndarray:
        return self.solution.x

    @property
    def success(self) -> bool:
        """IPOPT converged and the independent verification passed."""
        return self.solution.success and self.verify().max_violation <= self.system.spec.verify_tolerance

    @property
    def gait(self) -> dict:
        """Period, step, speed, α, T, η̄ per domain ... as in gait.yaml; computed once."""
        if self._gait is None:
            self._gait = gait_description(self.system, self.problem, self.x)
        return self._gait

    def verify(self) -> VerificationReport:
        """Every constraint re-evaluated with pinocchio + numpy (not the generated C); computed once."""
        if self._report is None:
            self._report = verify(self.system, self.problem, self.x)
        return self._report

    def failure(self) -> dict | None:
        """Why this is no gait (solver status, the worst constraint families and places), or None."""
        if self.success:
            return None
        report, sol, tol = self.verify(), self.solution, self.system.spec.verify_tolerance
        families = sorted(((v, f) for f, v in report.families.items() if v > tol), reverse=True)
        worst = [(v, d) for v, d in report.worst if v > tol][:3]
        why = (f"stopped by {sol.stopped_by} after {sol.iterations} iterations" if sol.stopped_by else
               f"IPOPT returned {sol.status} after {sol.iterations} iterations" if not sol.success else
               f"IPOPT returned {sol.status}, but the verification found violations above {tol:g}")
        text = f"{why}; max constraint violation {report.max_violation:.2e} (tolerance {tol:g})"
        if families:
            text += "; worst families: " + ", ".join(f"{f} {v:.2e}" for v, f in families[:4])
        if worst:
            text += "; largest violations: " + ", ".join(f"{d} {v:.2e}" for v, d in worst)
        return {"status": sol.status, "iterations": sol.iterations, "max_constraint_violation": report.max_violation,
                "tolerance": tol, "families": {f: v for v, f in families}, "worst": [[v, d] for v, d in worst],
                "message": text}

    def simulate(self, steps: int = 3, perturb: float = 0.01, seed: int = 0, epsilon=None, controller=None,
                 stabilize: bool = True):
        """The closed loop on this gait: the first step, the Poincaré map's eigenvalues, the spec's event-based
        law (`stabilize` section; not with stabilize=False), `steps` steps from a perturbed fixed point.
        `controller`: 'io' (eq. 19), 'qp', or None (the QP where a domain has more actuators than outputs).
        Kept as `self.analysis`; `write` records it."""
        self.analysis = simulate(self, steps, perturb, seed, epsilon, controller, stabilize)
        return self.analysis

    def simulate_mujoco(self, steps: int = 20, controller=None, epsilon=None, stabilize: bool = True):
        """`steps` steps of this gait in MuJoCo from the optimised orbit's start, under the controller chosen as
        in `simulate` (simulate/mujoco_run.py), and the event-based law the analysis designed (summary.json's
        `stability.event_law`, unless not `stabilize`): a MujocoRun with a record per step."""
        from .simulate.mujoco_run import simulate_mujoco
        return simulate_mujoco(self.compiled.kernels, self.system, self.problem, self.x, steps, controller,
                               epsilon, self._event_law(stabilize))

    def _event_law(self, stabilize: bool) -> dict | None:
        """The event-based law the analysis designed (or the summary keeps), for MuJoCo; None without one."""
        from .simulate.poincare import state_names
        law = None
        if stabilize and self.analysis is not None and self.analysis.law is not None:
            law = self.analysis.law.to_dict(state_names(self.system.model))
        elif stabilize:
            law = ((self.summary or {}).get("stability") or {}).get("event_law")
        return law if law and "gain" in law else None

    def robustness(self, steps: int = 20, bisections: int = 5, controller=None, epsilon=None,
                   stabilize: bool = True, names=None, progress=None) -> dict:
        """Robustness figures in MuJoCo (simulate/robustness.py): the largest push, ground step and torso mass
        error, and the smallest μ, that this gait survives for `steps` steps under the controller of
        `simulate_mujoco`, each by a bisection of `bisections` halvings; the summary's `robustness` block."""
        from .simulate.mujoco_run import MujocoWalk
        from .simulate.robustness import robustness
        walk = MujocoWalk(self.system, self.problem, self.compiled.kernels, self.x, controller=controller,
                          epsilon=epsilon, law=self._event_law(stabilize))
        return robustness(walk, steps=steps, bisections=bisections, names=names, progress=progress)

    def write(self, directory: str, stage_times: dict | None = None, wall_time_s: float | None = None) -> str:
        """gait.yaml, trajectories.npz, solution.npz and summary.json (and the simulation, if simulated) into
        `directory`, atomically; a failed solve goes to `<directory>.failed`. Returns the path written."""
        summary = result_directory.summary(self.system, self.problem, self.solution, self.verify(), self.gait,
                                           self.failure())
        summary["stage_times_s"] = dict(stage_times or {"solve": self.solution.wall_time_s})
        summary["wall_time_s"] = wall_time_s
        self.directory = result_directory.write(directory, self.system, self.problem, self.solution, summary,
                                                self.gait, failed=not self.success)
        self.summary = summary
        if self.analysis is not None and self.success:
            record_analysis(self, self.analysis)
        return self.directory
