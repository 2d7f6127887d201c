"""Gait stage: the solution as a gait (α, T, η̄ per domain), its trajectories and the summary, written atomically.

A build writes into a fresh temporary directory beside the target and swaps it into place at the end, so an
interrupted build leaves the previous result intact, and a failed solve never replaces a good gait: it goes to
`<out>.failed/` instead.
"""
from __future__ import annotations

import json
import os
import shutil

import numpy as np
import yaml

from ..fileio import new_directory_beside, swap_into_place


def trajectories(system, problem, x) -> dict:
    """Per domain: t, q, dq, ddq, u, λ at every node (arrays named '<domain>/<quantity>')."""
    out = {}
    for dom in system.domains:
        rows = [problem.node_slices[(dom.index, i)] for i in range(dom.nodes)]
        T = float(x[rows[0]["P"].start])
        out[f"{dom.name}/t"] = T * np.arange(dom.nodes) / dom.intervals
        for block in ("q", "dq", "ddq", "u", "lambda"):
            out[f"{dom.name}/{block}"] = np.array([x[r[block]] for r in rows])
    return out


def _linear(mb, expr) -> dict:
    """A LinearExpr back in the spec's notation {coordinate or point.axis: coefficient}."""
    out = {c: float(v) for c, v in zip(mb.coordinates, expr.coeffs) if v != 0}
    out.update({f"{p.name}.{'xyz'[a]}": float(v) for p, a, v in expr.points})
    return out


def gait_description(system, problem, x) -> dict:
    mb = system.model
    doms = {}
    period = 0.0
    for dom in system.domains:
        s0 = problem.node_slices[(dom.index, 0)]
        p = x[s0["P"]]
        T = float(p[0])
        period += T
        alpha = {o.name: [float(v) for v in p[dom.alpha_indices(o.name)]] for o in dom.outputs}
        eta = x[problem.domain_slices[dom.index]["eta_bar"]]
        doms[dom.name] = {
            "duration_s": T,
            "cardinal_nodes": dom.cardinal_nodes,
            "phase_variable": {
                "linear": _linear(mb, dom.phase),
                "theta_plus": float(p[dom.param_index("theta_plus")]),
                "theta_minus": float(p[dom.param_index("theta_minus")]),
                "tau": "(theta(q) - theta_plus) / (theta_minus - theta_plus)",
            },
            "outputs": {
                "epsilon": dom.epsilon, "bezier_order": dom.bezier_order,
                "position": [{"name": o.name, "linear": _linear(mb, o.expr), "alpha": alpha[o.name]}
                             for o in dom.outputs],
            },
            "eta_bar": {e: float(v) for e, v in zip(dom.eta_names, eta)},
        }
    first = x[problem.node_slices[(0, 0)]["q"]]
    last_dom = system.domains[-1]
    last = x[problem.node_slices[(last_dom.index, last_dom.intervals)]["q"]]
    free = sorted({i for e in system.edges for i in e.free})
    displacement = {mb.coordinates[i]: float(last[i] - first[i]) for i in free}
    step = float(np.linalg.norm(list(displacement.values()))) if displacement else 0.0
    return {"domains": doms, "period_s": period, "displacement_m": displacement, "step_length_m": step,
            "speed_mps": step / period if period > 0 else 0.0}


def plain(obj):
    """Plain Python values for YAML/JSON: str subclasses (spec names) to str, numpy scalars to numbers."""
    if isinstance(obj, dict):
        return {plain(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if isinstance(obj, str):
        return str(obj)
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def write_results(out_dir: str, system, problem, solution, summary: dict, failed: bool) -> str:
    """Write gait.yaml, trajectories.npz, solution.npz and summary.json; returns the directory written."""
    target = os.path.abspath(out_dir.rstrip("/") + (".failed" if failed else ""))
    tmp = new_directory_beside(target)
    try:
        gait = gait_description(system, problem, solution.x)
        gait["converged"] = not failed
        gait["cost"] = float(solution.objective)
        gait["spec"] = system.spec.file
        with open(os.path.join(tmp, "gait.yaml"), "w") as fh:
            yaml.safe_dump(plain(gait), fh, sort_keys=False, default_flow_style=None, width=110)
        np.savez(os.path.join(tmp, "trajectories.npz"), **trajectories(system, problem, solution.x))
        np.savez(os.path.join(tmp, "solution.npz"), x=solution.x, x_names=np.array(problem.x_names),
                 lam_g=solution.lam_g)
        with open(os.path.join(tmp, "summary.json"), "w") as fh:
            json.dump(plain(summary), fh, indent=2, sort_keys=False)
            fh.write("\n")
        swap_into_place(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return target
