"""A sweep's library: library.yaml (one entry per point, for people and controllers) and library.npz (the same
columns as arrays, NaN where a point failed), then report.html; each written atomically."""
from __future__ import annotations

import io
import os

import numpy as np
import yaml

from ..fileio import atomic_write
from ..gait.results import plain

FIGURES = ("iterations", "solve_time_s", "objective", "cost_of_transport", "period_s", "step_length_m", "step_width_m",
           "speed_mps", "peak_torque_Nm", "max_eigenvalue", "max_constraint_violation")


def entries(library) -> list:
    """The points in index order as library.yaml lists them."""
    grid = library.grid
    out = []
    for point in grid.points:
        row = library.rows.get(point)
        entry = {"index": grid.name(point), "values": grid.values(point)}
        if row is None:
            out.append({**entry, "status": "not solved"})
            continue
        entry.update({k: v for k, v in row.items() if k not in ("directory", "domains")})
        entry["directory"] = os.path.relpath(row["directory"], library.out)
        if "domains" in row:
            entry["domains"] = row["domains"]
        out.append(entry)
    return out


def arrays(library, compiled) -> dict:
    """library.npz: per point the varied values, status, the figures, and per domain T, θ±, α (points × outputs
    × coefficients, with the outputs' names) and η̄ (with their names)."""
    grid, rows = library.grid, library.rows
    n = len(grid)
    out = {f"value/{v.key}": np.array([grid.values(p)[v.key] for p in grid.points]) for v in grid.varies}
    out["grid_index"] = np.array(grid.points, dtype=int)
    out["status"] = np.array([rows[p]["status"] if p in rows else "not solved" for p in grid.points])
    for name in FIGURES:
        out[name] = np.array([_number(rows.get(p, {}).get(name)) for p in grid.points])
    for dom in compiled.system.domains:
        outputs = [o.name for o in dom.outputs]
        order = dom.bezier_order
        alpha = np.full((n, len(outputs), order + 1), np.nan)
        eta = np.full((n, len(dom.eta_names)), np.nan)
        scalars = {k: np.full(n, np.nan) for k in ("T", "theta_plus", "theta_minus")}
        for k, p in enumerate(grid.points):
            d = rows.get(p, {}).get("domains", {}).get(dom.name)
            if d is None:
                continue
            for j, o in enumerate(outputs):
                alpha[k, j] = d["alpha"][o]
            eta[k] = [d["eta_bar"][e] for e in dom.eta_names]
            for key, column in scalars.items():
                column[k] = d[key]
        out.update({f"{dom.name}/{k}": v for k, v in scalars.items()})
        out[f"{dom.name}/alpha"] = alpha
        out[f"{dom.name}/outputs"] = np.array(outputs)
        out[f"{dom.name}/eta_bar"] = eta
        out[f"{dom.name}/eta_names"] = np.array(list(dom.eta_names))
    return out


def _number(v) -> float:
    return np.nan if v is None else float(v)


def write_library(library, compiled, job: dict) -> None:
    from .report import report_html
    grid = library.grid
    doc = {
        "spec": job["spec"], "name": compiled.name, "overrides": job["overrides"],
        "vary": [{"key": v.key, "start": v.start, "stop": v.stop, "count": v.count, "bound": v.bound,
                  "values": [float(x) for x in v.values]} for v in grid.varies],
        "seed": grid.name(grid.seed),
        "warm_start": "primal-dual" if job["duals"] else "primal",
        "solved": sum(1 for r in library.rows.values() if r["status"] == "solved"),
        "failed": len(library.failed),
        "ran": library.where,
        "times_s": library.times,
        "points": entries(library),
    }
    os.makedirs(library.out, exist_ok=True)
    atomic_write(os.path.join(library.out, "library.yaml"),
                 yaml.safe_dump(plain(doc), sort_keys=False, default_flow_style=None, width=110))
    buf = io.BytesIO()
    np.savez(buf, **arrays(library, compiled))
    atomic_write(os.path.join(library.out, "library.npz"), buf.getvalue(), mode="wb")
    atomic_write(os.path.join(library.out, "report.html"), report_html(library, doc))
