"""`hybridc export LIBRARY --c DIR`: a line or a grid of gaits as dependency-free C99 for a robot's controller.

For parameter values inside the library's range it evaluates, per domain, the phase variable θ(q) and
τ = (θ - θ+)/(θ- - θ+), the desired outputs B(τ) and their first two τ-derivatives from the Bézier coefficients,
and the actual outputs y^a(q). α and θ± are interpolated between the solved points: linearly on a line (failed
points are left out), bilinearly on the cells of a grid of two keys (a cell with a failed corner is refused: the
C returns -3, `evaluate` raises naming the point). When the gaits carry an event-based law (gait.yaml
`event_law`, simulate/event_law.py), its gain K and the orbit's pre-impact state ξ* are interpolated the same way
and the C returns δα = -K (ξ - ξ*) for a pre-impact state. The C takes only linear outputs and phase variables
(coefficients on the joint coordinates): one with a point term (a position through the kinematics) would need
the robot's kinematics in the controller, and the export refuses it, naming it. `evaluate` and `event_law` are
the same in Python, built on hybridc's own Bézier evaluation (model/mechanics.py) and law (EventLaw), for
comparison.
"""
from __future__ import annotations

import itertools
import os
import re

import numpy as np
import yaml

from ..errors import BuildError
from ..fileio import atomic_write


def read_library(directory: str) -> dict:
    """library.yaml and its solved points' gaits as the export's arrays: the keys and their values (`axes`, each
    increasing), which grid points are solved, per domain θ± and α (outputs × coefficients) per grid point, the
    phase variable's and outputs' coefficients, and the event-based law's K and ξ* per point if the gaits carry
    one. A line keeps its solved points only; a grid keeps every point, NaN where one failed."""
    path = os.path.join(directory, "library.yaml")
    try:
        with open(path) as fh:
            doc = yaml.safe_load(fh)
    except FileNotFoundError:
        raise BuildError(f"{directory} holds no library.yaml: export takes the directory `hybridc sweep` wrote")
    keys = [v["key"] for v in doc["vary"]]
    if len(keys) > 2:
        raise BuildError(f"{path}: a grid of {len(keys)} keys; export takes a line or a grid of two keys")
    solved = [e for e in doc["points"] if e["status"] == "solved"]
    if len(keys) == 1:
        solved.sort(key=lambda e: e["values"][keys[0]])
        axes = [np.array([e["values"][keys[0]] for e in solved], dtype=float)]
        if len(solved) < 2:
            raise BuildError(f"{path}: {len(solved)} solved point(s); interpolating needs two at least")
    else:
        axes = [np.array(sorted(v["values"]), dtype=float) for v in doc["vary"]]
        if any(len(a) < 2 for a in axes):
            raise BuildError(f"{path}: a grid needs two values of each key at least")
    shape = tuple(len(a) for a in axes)
    where = {}  # grid index -> library entry
    for e in (solved if len(keys) == 1 else doc["points"]):
        where[tuple(int(np.argmin(np.abs(a - e["values"][k]))) for a, k in zip(axes, keys))] = e
    grid = list(itertools.product(*(range(n) for n in shape)))  # row-major, as the tables are laid out
    ok = np.array([where[i]["status"] == "solved" for i in grid]).reshape(shape)
    gaits = {}
    for i in grid:
        if ok[i]:
            with open(os.path.join(directory, where[i]["directory"], "gait.yaml")) as fh:
                gaits[i] = yaml.safe_load(fh)
    first = next(iter(gaits.values()))
    coordinates = first["controller"]["coordinates"]
    domains = []
    for name, d in first["domains"].items():
        outputs = [o["name"] for o in d["outputs"]["position"]]
        per_point = lambda get: [get(gaits[i]["domains"][name]) if ok[i] else None for i in grid]  # noqa: E731
        dom = {"name": name, "outputs": outputs,
               "phase": _coefficients(d["phase_variable"]["linear"], coordinates, f"{name}: the phase variable"),
               "output_coefficients": np.array([_coefficients(o["linear"], coordinates, f"{name}: output "
                                                                                        f"{o['name']}")
                                                for o in d["outputs"]["position"]]).reshape(len(outputs), -1),
               "theta_plus": _table(per_point(lambda g: g["phase_variable"]["theta_plus"]), shape, ()),
               "theta_minus": _table(per_point(lambda g: g["phase_variable"]["theta_minus"]), shape, ()),
               "alpha": _table(per_point(lambda g: [o["alpha"] for o in g["outputs"]["position"]]), shape,
                               np.shape([o["alpha"] for o in d["outputs"]["position"]]))}
        domains.append(dom)
    data = {"name": doc["name"], "keys": keys, "axes": axes, "solved": ok, "coordinates": coordinates,
            "domains": domains, "points": {i: where[i]["index"] for i in grid}}
    data["law"] = _read_law(path, gaits, grid, shape, data)
    return data


def _table(values, shape: tuple, item: tuple) -> np.ndarray:
    """Per-point values (None for a failed point: NaN) as an array of the grid's shape followed by `item`."""
    out = np.full((len(values), *item), np.nan)
    for j, v in enumerate(values):
        if v is not None:
            out[j] = np.asarray(v, dtype=float).reshape(item)
    return out.reshape(*shape, *item)


def _read_law(path: str, gaits: dict, grid: list, shape: tuple, data: dict) -> dict | None:
    """The event-based law of the solved points (K and ξ* per point, its parameters, the coordinates of ξ), or
    None if no point carries one. All of them must, with the same parameters and coordinates."""
    from ..simulate.event_law import read_block
    from ..simulate.poincare import coordinate_state_names
    blocks = {i: g.get("event_law") for i, g in gaits.items()}
    if not any(blocks.values()):
        return None
    missing = [data["points"][i] for i, b in blocks.items() if not b]
    if missing:
        raise BuildError(f"{path}: point(s) {', '.join(missing)} carry no event-based law (gait.yaml event_law) "
                         "while the others do; the export interpolates the law between points and needs it at "
                         "every solved point (run the sweep with the closed-loop analysis)")
    names = coordinate_state_names(data["coordinates"])
    laws = {i: read_block(b, names) for i, b in blocks.items()}
    ref_i = next(iter(laws))
    ref = laws[ref_i]
    for i, law in laws.items():
        if law.parameters != ref.parameters or list(law.keep) != list(ref.keep):
            raise BuildError(f"{path}: the event-based law of point {data['points'][i]} changes other parameters "
                             f"or measures other coordinates than that of point {data['points'][ref_i]}; the "
                             "export interpolates one law")
    per = lambda get: [get(laws[i]) if i in laws else None for i in grid]  # noqa: E731
    outputs = {o for o, _ in ref.parameters}
    known = {o for d in data["domains"] for o in d["outputs"]}
    if outputs - known:
        raise BuildError(f"{path}: the event-based law changes output(s) {', '.join(sorted(outputs - known))} "
                         "that no domain has")
    return {"parameters": ref.parameters, "keep": ref.keep, "coordinates": [names[j] for j in ref.keep],
            "gain": _table(per(lambda law: law.K), shape, ref.K.shape),
            "fixed_point": _table(per(lambda law: law.xi_star), shape, ref.xi_star.shape)}


def _coefficients(linear: dict, coordinates: list, what: str) -> np.ndarray:
    nonlinear = [k for k in linear if k not in coordinates]
    if nonlinear:
        raise BuildError(f"{what} has the point term(s) {', '.join(nonlinear)}: the C export takes linear "
                         "outputs and phase variables of the joint coordinates only (a point needs the "
                         "kinematics in the controller)")
    return np.array([float(linear.get(c, 0.0)) for c in coordinates])


def _corners(data: dict, parameter) -> list:
    """[(grid index, weight)] of the points around `parameter` (a value, or one per key): 2 on a line, the 4 of
    the grid's cell, with the weights of linear (bilinear) interpolation."""
    p = np.atleast_1d(np.asarray(parameter, dtype=float))
    if len(p) != len(data["keys"]):
        raise ValueError(f"{len(p)} parameter value(s) for a library over {len(data['keys'])} key(s)")
    sides = []
    for key, axis, v in zip(data["keys"], data["axes"], p):
        if not axis[0] <= v <= axis[-1]:
            raise ValueError(f"{key} = {v} lies outside the library's [{axis[0]}, {axis[-1]}]")
        k = min(int(np.searchsorted(axis, v, side="right")) - 1, len(axis) - 2)
        w = (v - axis[k]) / (axis[k + 1] - axis[k])
        sides.append(((k, 1.0 - w), (k + 1, w)))
    corners = [(tuple(i for i, _ in c), float(np.prod([w for _, w in c]))) for c in itertools.product(*sides)]
    failed = [i for i, _ in corners if not data["solved"][i]]
    if failed:
        values = ", ".join(f"{k}={a[j]:g}" for k, a, j in zip(data["keys"], data["axes"], failed[0]))
        raise ValueError(f"the grid's cell around {', '.join(f'{v:g}' for v in p)} has the failed point "
                         f"{data['points'][failed[0]]} ({values}) at a corner: no gait to interpolate there")
    return corners


def _mix(corners: list, table: np.ndarray):
    out = 0.0
    for i, w in corners:
        out = out + w * table[i]
    return out


def evaluate(data: dict, domain: int, parameter, q, tau: float | None = None, dalpha=None) -> dict:
    """What the C computes, in Python: θ(q), τ(q), y_d, dy_d/dτ, d²y_d/dτ² (at `tau`, default τ(q)), y_a(q);
    with `dalpha` (the event-based law's δα, as `event_law` returns it) the desired outputs of α + δα."""
    from ..model.mechanics import bezier
    dom = data["domains"][domain]
    corners = _corners(data, parameter)
    tp, tm, alpha = (_mix(corners, dom[k]) for k in ("theta_plus", "theta_minus", "alpha"))
    if dalpha is not None:
        alpha = alpha.copy()
        for (o, k), d in zip(data["law"]["parameters"], dalpha):
            if o in dom["outputs"]:
                alpha[dom["outputs"].index(o), k] += d
    q = np.asarray(q, dtype=float)
    theta = float(dom["phase"] @ q)
    tau_q = (theta - tp) / (tm - tp)
    y, dy, ddy = bezier(alpha, tau_q if tau is None else tau)
    return {"theta": theta, "tau": tau_q, "y": y, "dy": dy, "ddy": ddy, "ya": dom["output_coefficients"] @ q}


def event_law(data: dict, parameter, q, dq) -> np.ndarray:
    """δα = -K (ξ - ξ*) for the pre-impact state (q, dq), K and ξ* interpolated as α is (EventLaw.correction)."""
    from ..simulate.event_law import EventLaw
    law = data["law"]
    if law is None:
        raise ValueError("the library's gaits carry no event-based law")
    corners = _corners(data, parameter)
    return EventLaw(law["parameters"], _mix(corners, law["gain"]), law["keep"],
                    _mix(corners, law["fixed_point"])).correction(np.concatenate([q, dq]))


def _array(values) -> str:
    return "{" + ", ".join(_array(v) if np.ndim(v) else repr(float(v)) for v in values) + "}"


def _ints(values) -> str:
    return "{" + ", ".join(_ints(v) if np.ndim(v) else str(int(v)) for v in values) + "}"


def c_files(data: dict) -> dict:
    """{file name: text} of the header and source."""
    from ..codegen.emit import TEMPLATES
    import jinja2
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES), keep_trailing_newline=True,
                             trim_blocks=True, lstrip_blocks=True, undefined=jinja2.StrictUndefined)
    prefix = re.sub(r"[^a-z0-9_]", "_", data["name"].lower()) + "_gaits"
    doms, keys, axes = data["domains"], data["keys"], data["axes"]
    n_out = max(len(d["outputs"]) for d in doms)
    n_coef = max(d["alpha"].shape[-1] for d in doms)
    n = int(np.prod([len(a) for a in axes]))
    flat = lambda a: np.nan_to_num(a.reshape(n, *a.shape[len(axes):]))  # noqa: E731  (failed points: 0, unused)
    pad = lambda a, shape: np.pad(a, [(0, s - m) for s, m in zip(shape, a.shape)])  # noqa: E731
    n_axis = max(len(a) for a in axes)
    # the parameter list of the public functions: one value per key
    args = ["parameter"] if len(keys) == 1 else [f"p{j}" for j in range(len(keys))]
    law = data["law"]
    values = {
        "prefix": prefix, "guard": prefix.upper(), "name": data["name"], "keys": keys, "args": args,
        "params": ", ".join(f"double {a}" for a in args), "n_keys": len(keys),
        "n_q": len(data["coordinates"]), "n_points": n, "n_domains": len(doms), "n_outputs_max": n_out,
        "n_coefficients_max": n_coef, "coordinates": data["coordinates"],
        "domains": [{"name": d["name"], "outputs": d["outputs"]} for d in doms],
        "n_axis": n_axis, "axis_length": _ints(len(a) for a in axes),
        "axes": _array([pad(a, (n_axis,)) for a in axes]),
        "ranges": [(k, repr(float(a[0])), repr(float(a[-1]))) for k, a in zip(keys, axes)],
        "solved": _ints(data["solved"].reshape(n)),
        "failed": [(data["points"][i], ", ".join(f"{k}={a[j]:g}" for k, a, j in zip(keys, axes, i)))
                   for i in data["points"] if not data["solved"][i]],
        "n_outputs": _ints(len(d["outputs"]) for d in doms),
        "order": _ints(d["alpha"].shape[-1] - 1 for d in doms),
        "phase": _array([d["phase"] for d in doms]),
        "output_coefficients": _array([pad(d["output_coefficients"], (n_out, len(data["coordinates"])))
                                       for d in doms]),
        "theta_plus": _array([flat(d["theta_plus"]) for d in doms]),
        "theta_minus": _array([flat(d["theta_minus"]) for d in doms]),
        "alpha": _array([pad(flat(d["alpha"]), (n, n_out, n_coef)) for d in doms]),
        "law": None,
    }
    if law is not None:
        values["law"] = {
            "parameters": [f"alpha[{o}][{k}]" for o, k in law["parameters"]],
            "coordinates": law["coordinates"], "n_parameters": len(law["parameters"]), "n_xi": len(law["keep"]),
            "keep": _ints(law["keep"]), "gain": _array(flat(law["gain"])),
            "fixed_point": _array(flat(law["fixed_point"])),
            "output": _ints([[d["outputs"].index(o) if o in d["outputs"] else -1 for o, _ in law["parameters"]]
                             for d in doms]),
            "coefficient": _ints(k for _, k in law["parameters"]),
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
