"""One point of a sweep, as a Dask worker (or the sweep's own process) runs it: the compiled problem solved with
the point's runtime values from a neighbour's solution, verified, written as `hybridc build` writes a result,
its closed loop analysed; and a point's directory read back as a row of the library.

A worker gets the compiled library through the build cache: the first point a worker process runs compiles the
spec with the sweep's build directory, which is a cache look-up where that directory is shared (a LocalCluster,
or a cluster on a shared file system), and a compile of its own once per worker process elsewhere. The worker
checks that it compiled the same code as the sweep (the generation key), so a worker with another hybridc or
another copy of the spec fails the sweep clearly instead of solving another problem.
"""
from __future__ import annotations

import json
import os
import shutil
import sys
import time

import numpy as np
import yaml

from ..errors import BuildError

_COMPILED = {}  # per process: (spec, overrides, build dir) -> CompiledProblem


def _key(job: dict) -> tuple:
    return job["spec"], tuple(job["overrides"]), job["build_dir"]


def remember(job: dict, problem) -> None:
    """The sweep's own compiled problem, for the points it solves in its own process."""
    _COMPILED[_key(job)] = problem


def compiled(job: dict):
    """The sweep's compiled problem in this process (compiled once, through the build cache)."""
    from .. import api
    key = _key(job)
    if key not in _COMPILED:
        problem = api.compile(job["spec"], job["overrides"], build_dir=job["build_dir"],
                              max_memory=job.get("max_memory"))
        if problem.pipeline.key != job["key"]:
            raise BuildError(f"a worker compiled {job['spec']} to other code ({problem.pipeline.key}, the sweep "
                             f"has {job['key']}): it runs another hybridc or sees another spec or URDF")
        _COMPILED[key] = problem
    return _COMPILED[key]


def prepare(job: dict) -> str:
    """Compile on a worker before the first point (Client.run), so that a worker that cannot fails at once."""
    return compiled(job).pipeline.key


class SweepTerminated(Exception):
    """SIGTERM (`timeout`, a batch scheduler) stopped the sweep: the finished points are kept, and the same command
    continues. An Exception, not a KeyboardInterrupt, so that a Dask worker hands it back like any other."""


def solve_point(job: dict, name: str, overrides: list, start: dict | None) -> dict:
    """Solve, verify and write one point into <out>/points/<name>; then simulate it (stability). `start`: the
    neighbour's x (and lam_x, lam_g for a primal-dual warm start; `time_scale`, how many times faster this point
    walks), or None for the spec's initial guess.
    Returns the point's row (`read_row`) and, if solved, its start for the next points."""
    from ..nlp.initial_guess import time_scaled
    problem = compiled(job)
    t0 = time.perf_counter()
    guess = duals = None
    if start is not None:
        # a neighbour at another speed: its gait time-scaled to this point's (its multipliers as they are)
        guess = time_scaled(problem.problem, start["x"], start.get("time_scale", 1.0))
        if job["duals"] and start.get("lam_x") is not None:
            duals = (start["lam_x"], start["lam_g"])
    result = problem.solve(overrides, guess=guess, duals=duals)
    result.verify()
    target = os.path.join(job["out"], "points", name)
    written = result.write(target, {"solve": result.solution.wall_time_s}, time.perf_counter() - t0)
    # what an earlier run left at this point is not a result of these values (a kept point is not solved
    # again): the solved or failed one goes
    shutil.rmtree(target if not result.success else target + ".failed", ignore_errors=True)
    if result.solution.stopped_by == "SIGTERM":  # the solve's last iterate is kept as a failed point
        raise SweepTerminated(name)
    if result.success:
        if job["stability"]:
            _analyse(result)
    return {"row": read_row(written), "start": start_of(result.solution) if result.success else None,
            "worker_time_s": time.perf_counter() - t0}


def _analyse(result) -> None:
    """The closed-loop analysis `hybridc build` makes (3 steps from a 1 % perturbation), into summary.json; a
    failure is recorded there and the point stays solved."""
    from ..gait import directory as result_directory
    from ..pipeline import record_analysis
    try:
        record_analysis(result, result.simulate(steps=3))
    except Exception as exc:  # noqa: BLE001 - recorded; the verified gait stays
        msg = f"{type(exc).__name__}: {exc}"
        print(f"hybridc: warning: {result.directory}: the closed-loop simulation failed ({msg})", file=sys.stderr)
        result_directory.update_summary(result.directory, {"stability": {"error": msg}})


def start_of(solution) -> dict:
    return {"x": solution.x, "lam_x": solution.lam_x, "lam_g": solution.lam_g}


def read_start(directory: str) -> dict:
    from ..gait import directory as result_directory
    stored = result_directory.read(directory)
    return {"x": stored.x, "lam_x": stored.lam_x, "lam_g": stored.lam_g}


def read_row(directory: str) -> dict:
    """A point's directory (solved, or `.failed`) as the library's row: status, the solve, the gait's figures,
    and per domain T, θ±, α and η̄."""
    try:  # summary.json and gait.yaml only (a row per point: libyaml where there is one, 10x faster)
        with open(os.path.join(directory, "summary.json")) as fh:
            s = json.load(fh)
        with open(os.path.join(directory, "gait.yaml")) as fh:
            g = yaml.load(fh, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader)) or {}
    except (OSError, ValueError, yaml.YAMLError) as exc:
        raise BuildError(f"{directory} holds a damaged result ({type(exc).__name__}: {exc}); remove it to solve "
                         "the point again") from None
    solved = bool(s.get("success"))
    figures = s.get("gait") or {}
    stability = s.get("stability") or {}
    row = {
        "status": "solved" if solved else "failed",
        "ipopt_status": s.get("status"),
        "iterations": int(s.get("iterations", 0)),
        "solve_time_s": float((s.get("solve") or {}).get("wall_time_s") or 0.0),
        "objective": float(s.get("objective", np.nan)),
        "max_constraint_violation": float((s.get("verification") or {}).get("max_constraint_violation", np.nan)),
        "directory": os.path.abspath(directory),
    }
    if not solved:
        row["failure"] = (s.get("failure") or {}).get("message")
        return row
    row.update({
        "cost_of_transport": figures.get("mechanical_cot"),
        "period_s": figures.get("period_s"),
        "step_length_m": figures.get("step_length_m"),
        "step_width_m": figures.get("step_width_m"),
        "speed_mps": figures.get("speed_mps"),
        "peak_torque_Nm": _peak_torque(directory),
        "max_eigenvalue": stability.get("max_eigenvalue"),
        # `hybridc simulate POINT --engine mujoco --robustness` run on the point: the value of each figure
        **({"robustness": {k: {"value": e["value"], "unit": e["unit"]} for k, e in s["robustness"]["figures"].items()}}
           if s.get("robustness") else {}),
        "domains": {name: {"T": d["duration_s"],
                           "theta_plus": d["phase_variable"]["theta_plus"],
                           "theta_minus": d["phase_variable"]["theta_minus"],
                           "alpha": {o["name"]: o["alpha"] for o in d["outputs"]["position"]},
                           "eta_bar": d["eta_bar"]}
                    for name, d in (g.get("domains") or {}).items()},
    })
    return row


def _peak_torque(directory: str) -> float:
    with np.load(os.path.join(directory, "trajectories.npz")) as t:
        return float(max((np.abs(t[k]).max() for k in t.files if k.endswith("/u") and t[k].size), default=0.0))
