"""The result directory of a gait (`results/<name>/`): the one module that writes, reads, reuses and restores it.

    gait.yaml          the gait for a controller: α, T, η̄ per domain, outputs, guards, resets
    trajectories.npz   t, q, dq, ddq, u, λ at every node, per domain
    solution.npz       the NLP's x (with its variable names) and multipliers (lam_g, lam_x): a warm start,
                       a `file` guess
    summary.json       what was solved and how (schema below, `schema_version`)
    simulation.npz     the closed-loop simulation (after `simulate`)
    report.html        the report, and animation.gif (after `report`)

A build writes the first four into a fresh temporary directory beside the target and swaps it into place at
the end, so an interrupted build leaves the previous result intact, and a failed solve never replaces a good
gait: it goes to `<out>.failed/` instead. The analysis files are written one by one, atomically.
"""
from __future__ import annotations

import io
import json
import os
import shutil
from dataclasses import dataclass, field

import numpy as np
import yaml

from ..errors import BuildError, SpecError
from ..fileio import atomic_write, new_directory_beside, replace_problem, swap_into_place
from .results import plain, trajectories

# 1: the summary below. A reader accepts a summary without the key (written before it was recorded) as 1.
SCHEMA_VERSION = 1
GAIT_FILES = ("gait.yaml", "trajectories.npz", "solution.npz", "summary.json")
ANALYSIS_FILES = ("report.html", "animation.gif", "simulation.npz", "mujoco.npz")
GAIT_FIGURES = ("period_s", "step_length_m", "speed_mps", "step_width_m", "feet_crossed", "footsteps",
                "desired_velocity_mps", "mechanical_cot", "impacts")


def summary(system, problem, solution, report, gait: dict, failure: dict | None = None) -> dict:
    """summary.json of a solve: the spec, IPOPT's outcome, the NLP's size, the solve's times, the gait's figures
    and the independent verification; `gait` is its `gait_description`. `stage_times_s` and `wall_time_s` are filled in when it is written;
    `stability` and `simulation` are added by the closed-loop analysis."""
    solver = system.spec.solver
    tol = system.spec.verify_tolerance
    out = {
        "schema_version": SCHEMA_VERSION,
        "spec": system.spec.file,
        "overrides": list(system.spec.overrides),
        "status": solution.status,
        "success": failure is None,
        "iterations": solution.iterations,
        "objective": solution.objective,
        "wall_time_s": None,
        "stage_times_s": None,
        "nlp": {"variables": problem.n_x, "constraints": problem.n_g, "jacobian_nnz": problem.jacobian_nnz,
                "jacobian_density": problem.jacobian_nnz / max(problem.n_x * problem.n_g, 1),
                "hessian_nnz": int(len(problem.hess_rows)), "hessian": solver.hessian},
        "solve": {"wall_time_s": solution.wall_time_s, "function_time_s": solution.function_time_s,
                  "function_share": solution.function_time_s / solution.wall_time_s if solution.wall_time_s else 0.0},
        "gait": {k: gait[k] for k in GAIT_FIGURES},
        "verification": {"max_constraint_violation": report.max_violation, "tolerance": tol, **report.to_dict()},
    }
    if failure is not None:
        out["failure"] = failure
    return out


def check_writable(out_dir: str) -> None:
    """A result directory that cannot be replaced is the user's to fix (exit 2), found before anything is
    solved or written."""
    problem = replace_problem(out_dir)
    if problem is not None:
        raise SpecError(None, f"cannot write the result to '{out_dir}': {problem}; earlier results are untouched",
                        "make it writable or choose another --out")


def write(out_dir: str, system, problem, solution, summary_: dict, gait: dict, failed: bool) -> str:
    """Write gait.yaml, trajectories.npz, solution.npz and summary.json as one directory; returns its path
    (`<out_dir>.failed` for a failed solve). A write that fails (a full disk) leaves no partial directory."""
    shown = out_dir.rstrip("/") + (".failed" if failed else "")
    check_writable(shown)
    target = os.path.abspath(shown)
    tmp = None
    try:
        tmp = new_directory_beside(target)
        gait = dict(gait)
        gait["converged"] = not failed
        gait["cost"] = float(solution.objective)
        gait["spec"] = system.spec.file
        with open(os.path.join(tmp, "gait.yaml"), "w") as fh:
            yaml.safe_dump(plain(gait), fh, sort_keys=False, default_flow_style=None, width=110)
        np.savez(os.path.join(tmp, "trajectories.npz"), **trajectories(system, problem, solution.x))
        duals = {"lam_g": solution.lam_g} if solution.lam_x is None else {"lam_g": solution.lam_g,
                                                                           "lam_x": solution.lam_x}
        np.savez(os.path.join(tmp, "solution.npz"), x=solution.x, x_names=np.array(problem.x_names), **duals)
        with open(os.path.join(tmp, "summary.json"), "w") as fh:
            fh.write(_json(summary_))
        swap_into_place(tmp, target)
    except BaseException as exc:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
        if isinstance(exc, OSError):
            raise BuildError(f"cannot write the result to '{shown}': {exc.strerror or exc}; earlier results are "
                             "untouched") from None
        raise
    return target


@dataclass
class Stored:
    """A result directory as read back."""

    directory: str
    summary: dict
    x: np.ndarray
    x_names: list
    lam_g: np.ndarray | None = None
    gait: dict = field(default_factory=dict)
    lam_x: np.ndarray | None = None  # the bound multipliers, where they were written

    @property
    def spec(self) -> str | None:
        return self.summary.get("spec")

    @property
    def overrides(self) -> list:
        return list(self.summary.get("overrides") or [])


def read(directory: str) -> Stored:
    """The summary, solution and gait of a result directory; a clear error if it is not one."""
    directory = directory.rstrip("/") or "/"
    try:
        with open(os.path.join(directory, "summary.json")) as fh:
            data = json.load(fh)
        sol = np.load(os.path.join(directory, "solution.npz"))
        x, names = np.asarray(sol["x"], dtype=float), [str(v) for v in sol["x_names"]]
        lam_g = np.asarray(sol["lam_g"], dtype=float) if "lam_g" in sol.files else None
        lam_x = np.asarray(sol["lam_x"], dtype=float) if "lam_x" in sol.files else None
    except FileNotFoundError as exc:
        raise BuildError(f"{directory} is not a result directory of `hybridc build` ({exc.filename} is missing)")
    except (ValueError, KeyError, OSError) as exc:
        raise BuildError(f"{directory} holds a damaged result ({type(exc).__name__}: {exc}); build it again")
    version = data.get("schema_version", 1)
    if not isinstance(version, int) or version > SCHEMA_VERSION:
        raise BuildError(f"{directory} was written by a newer hybridc (summary schema {version}; this one reads "
                         f"up to {SCHEMA_VERSION})")
    gait = {}
    path = os.path.join(directory, "gait.yaml")
    if os.path.exists(path):
        with open(path) as fh:
            gait = yaml.safe_load(fh) or {}
    return Stored(directory, data, x, names, lam_g, gait, lam_x)


def update_summary(directory: str, blocks: dict, stage_times: dict | None = None) -> dict:
    """Merge blocks (and stage times, added to the wall time) into directory/summary.json, atomically."""
    path = os.path.join(directory, "summary.json")
    with open(path) as fh:
        data = json.load(fh)
    data.update(blocks)
    if stage_times:
        st = data.get("stage_times_s") or {}
        for k, v in stage_times.items():
            st[k] = float(v)
        data["stage_times_s"] = st
        if data.get("wall_time_s") is not None:
            data["wall_time_s"] = float(data["wall_time_s"]) + float(sum(stage_times.values()))
    atomic_write(path, _json(data))
    return data


def write_file(directory: str, name: str, data) -> str:
    """One analysis file (report.html, animation.gif) written atomically; returns its path."""
    assert name in ANALYSIS_FILES, name
    path = os.path.join(directory, name)
    atomic_write(path, data, mode="wb" if isinstance(data, bytes) else "w")
    return path


def write_arrays(directory: str, name: str, arrays: dict) -> str:
    """An .npz analysis file (simulation.npz) written atomically; returns its path."""
    assert name in ANALYSIS_FILES, name
    path = os.path.join(directory, name)
    data = io.BytesIO()
    np.savez(data, **arrays)
    atomic_write(path, data.getvalue(), mode="wb")
    return path


def kept_analysis(directory: str, x_names, x, code: str) -> dict | None:
    """The simulation and report already in `directory` if it holds exactly this gait and the same hybridc code
    (`code`, its source digest) made them; else None. What `restore_analysis` puts back after a rebuild."""
    try:
        stored = read(directory)
        same = stored.x_names == list(x_names) and np.array_equal(stored.x, x)
        if not same or not os.path.exists(os.path.join(directory, "report.html")):
            return None
        if stored.summary.get("simulation", {}).get("hybridc_code") != code:
            return None  # simulated by other code
        files = {}
        for name in ANALYSIS_FILES:
            path = os.path.join(directory, name)
            if os.path.exists(path):
                with open(path, "rb") as fh:
                    files[name] = fh.read()
        return {"files": files,
                "blocks": {k: stored.summary[k] for k in ("stability", "simulation", "mujoco") if k in stored.summary}}
    except (BuildError, OSError, KeyError, ValueError):
        return None


def restore_analysis(directory: str, kept: dict) -> None:
    for name, data in kept["files"].items():
        atomic_write(os.path.join(directory, name), data, mode="wb")
    update_summary(directory, kept["blocks"])
    update_gait_law(directory, kept["blocks"].get("stability", {}).get("event_law"))


# what gait.yaml keeps of the summary's `stability.event_law`: what a controller needs to apply the law
GAIT_LAW_KEYS = ("law", "outputs", "parameters", "coordinates", "fixed_point", "gain", "max_eigenvalue")


def update_gait_law(directory: str, law: dict | None) -> None:
    """gait.yaml's `event_law` (the gain the closed-loop analysis designs after the gait is written) from the
    summary's block, or no `event_law` without one; atomically."""
    path = os.path.join(directory, "gait.yaml")
    with open(path) as fh:
        gait = yaml.safe_load(fh) or {}
    if law and "gain" in law:
        gait["event_law"] = {k: law[k] for k in GAIT_LAW_KEYS}
    elif "event_law" in gait:
        del gait["event_law"]
    else:
        return
    atomic_write(path, yaml.safe_dump(plain(gait), sort_keys=False, default_flow_style=None, width=110))


def _json(data: dict) -> str:
    return json.dumps(plain(data), indent=2, sort_keys=False, default=_json_default) + "\n"


def _json_default(obj):
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, (np.floating, np.integer, np.bool_)):
        return obj.item()
    raise TypeError(type(obj).__name__)
