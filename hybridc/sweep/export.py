"""`hybridc export LIBRARY --c DIR`: a line of gaits as dependency-free C99 for a robot's controller.

For a parameter value inside the library's range it evaluates, per domain, the phase variable θ(q) and
τ = (θ - θ+)/(θ- - θ+), the desired outputs B(τ) and their first two τ-derivatives from the Bézier coefficients,
and the actual outputs y^a(q). α and θ± are interpolated linearly in the parameter between the solved points
(failed ones are left out). The C takes only linear outputs and phase variables (coefficients on the joint
coordinates): one with a point term (a position through the kinematics) would need the robot's kinematics in
the controller, and the export refuses it, naming it. `evaluate` is the same in Python, built on hybridc's own
Bézier evaluation (model/mechanics.py), for comparison.
"""
from __future__ import annotations

import os
import re

import numpy as np
import yaml

from ..errors import BuildError
from ..fileio import atomic_write


def read_library(directory: str) -> dict:
    """library.yaml and its solved points' gaits as the export's arrays: the parameter (increasing), per domain
    θ± per point, α per point (outputs × coefficients), the phase variable's and outputs' coefficients."""
    path = os.path.join(directory, "library.yaml")
    try:
        with open(path) as fh:
            doc = yaml.safe_load(fh)
    except FileNotFoundError:
        raise BuildError(f"{directory} holds no library.yaml: export takes the directory `hybridc sweep` wrote")
    if len(doc["vary"]) != 1:
        raise BuildError(f"{path}: a grid of {len(doc['vary'])} keys; export takes a line of gaits (one --vary)")
    key = doc["vary"][0]["key"]
    points = sorted((e for e in doc["points"] if e["status"] == "solved"), key=lambda e: e["values"][key])
    if len(points) < 2:
        raise BuildError(f"{path}: {len(points)} solved point(s); interpolating needs two at least")
    gaits = []
    for e in points:
        with open(os.path.join(directory, e["directory"], "gait.yaml")) as fh:
            gaits.append(yaml.safe_load(fh))
    coordinates = gaits[0]["controller"]["coordinates"]
    domains = []
    for name, d in gaits[0]["domains"].items():
        outputs = [o["name"] for o in d["outputs"]["position"]]
        dom = {"name": name, "outputs": outputs,
               "phase": _coefficients(d["phase_variable"]["linear"], coordinates, f"{name}: the phase variable"),
               "output_coefficients": np.array([_coefficients(o["linear"], coordinates, f"{name}: output "
                                                                                        f"{o['name']}")
                                                for o in d["outputs"]["position"]]).reshape(len(outputs), -1),
               "theta_plus": np.array([g["domains"][name]["phase_variable"]["theta_plus"] for g in gaits]),
               "theta_minus": np.array([g["domains"][name]["phase_variable"]["theta_minus"] for g in gaits]),
               "alpha": np.array([[o["alpha"] for o in g["domains"][name]["outputs"]["position"]]
                                  for g in gaits]).reshape(len(gaits), len(outputs), -1)}
        domains.append(dom)
    return {"name": doc["name"], "key": key, "parameter": np.array([e["values"][key] for e in points]),
            "coordinates": coordinates, "domains": domains}


def _coefficients(linear: dict, coordinates: list, what: str) -> np.ndarray:
    nonlinear = [k for k in linear if k not in coordinates]
    if nonlinear:
        raise BuildError(f"{what} has the point term(s) {', '.join(nonlinear)}: the C export takes linear "
                         "outputs and phase variables of the joint coordinates only (a point needs the "
                         "kinematics in the controller)")
    return np.array([float(linear.get(c, 0.0)) for c in coordinates])


def _interpolated(data: dict, dom: dict, parameter: float) -> tuple:
    """(θ+, θ-, α) at `parameter`, linear between the two library points around it."""
    p = data["parameter"]
    if not p[0] <= parameter <= p[-1]:
        raise ValueError(f"{data['key']} = {parameter} lies outside the library's [{p[0]}, {p[-1]}]")
    k = min(int(np.searchsorted(p, parameter, side="right")) - 1, len(p) - 2)
    w = (parameter - p[k]) / (p[k + 1] - p[k])
    mix = lambda a: (1.0 - w) * a[k] + w * a[k + 1]  # noqa: E731
    return mix(dom["theta_plus"]), mix(dom["theta_minus"]), mix(dom["alpha"])


def evaluate(data: dict, domain: int, parameter: float, q, tau: float | None = None) -> dict:
    """What the C computes, in Python: θ(q), τ(q), y_d, dy_d/dτ, d²y_d/dτ² (at `tau`, default τ(q)), y_a(q)."""
    from ..model.mechanics import bezier
    dom = data["domains"][domain]
    tp, tm, alpha = _interpolated(data, dom, parameter)
    q = np.asarray(q, dtype=float)
    theta = float(dom["phase"] @ q)
    tau_q = (theta - tp) / (tm - tp)
    y, dy, ddy = bezier(alpha, tau_q if tau is None else tau)
    tau = tau_q
    return {"theta": theta, "tau": tau, "y": y, "dy": dy, "ddy": ddy, "ya": dom["output_coefficients"] @ q}


def _array(values) -> str:
    return "{" + ", ".join(_array(v) if np.ndim(v) else repr(float(v)) for v in values) + "}"


def _ints(values) -> str:
    return "{" + ", ".join(str(int(v)) for v in values) + "}"


def c_files(data: dict) -> dict:
    """{file name: text} of the header and source."""
    from ..codegen.emit import TEMPLATES
    import jinja2
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES), keep_trailing_newline=True,
                             trim_blocks=True, lstrip_blocks=True, undefined=jinja2.StrictUndefined)
    prefix = re.sub(r"[^a-z0-9_]", "_", data["name"].lower()) + "_gaits"
    doms = data["domains"]
    n_out = max(len(d["outputs"]) for d in doms)
    n_coef = max(d["alpha"].shape[2] for d in doms)
    pad = lambda a, shape: np.pad(a, [(0, s - n) for s, n in zip(shape, a.shape)])  # noqa: E731
    n = len(data["parameter"])
    values = {
        "prefix": prefix, "guard": prefix.upper(), "name": data["name"], "key": data["key"],
        "n_q": len(data["coordinates"]), "n_points": n, "n_domains": len(doms), "n_outputs_max": n_out,
        "n_coefficients_max": n_coef, "coordinates": data["coordinates"],
        "domains": [{"name": d["name"], "outputs": d["outputs"]} for d in doms],
        "parameter": _array(data["parameter"]), "parameter_min": repr(float(data["parameter"][0])),
        "parameter_max": repr(float(data["parameter"][-1])),
        "n_outputs": _ints(len(d["outputs"]) for d in doms),
        "order": _ints(d["alpha"].shape[2] - 1 for d in doms),
        "phase": _array([d["phase"] for d in doms]),
        "output_coefficients": _array([pad(d["output_coefficients"], (n_out, len(data["coordinates"])))
                                       for d in doms]),
        "theta_plus": _array([d["theta_plus"] for d in doms]),
        "theta_minus": _array([d["theta_minus"] for d in doms]),
        "alpha": _array([pad(d["alpha"], (n, n_out, n_coef)) for d in doms]),
    }
    return {f"{prefix}.h": env.get_template("gaits.h.j2").render(**values),
            f"{prefix}.c": env.get_template("gaits.c.j2").render(**values)}


def export_c(library_dir: str, out_dir: str) -> list:
    """The two files into `out_dir`, each atomically; whatever else is there stays (a controller's sources)."""
    files = c_files(read_library(library_dir))
    for name, text in files.items():
        atomic_write(os.path.join(out_dir, name), text)
    return sorted(files)


def cmd_export(args) -> int:
    names = export_c(args.library, args.c)
    print(f"wrote {', '.join(os.path.join(args.c, n) for n in names)}: C99, no dependencies")
    return 0
