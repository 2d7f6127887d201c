"""Gait stage: the solution as a gait (α, T, η̄ per domain) and its trajectories. gait/directory.py writes them."""
from __future__ import annotations

import numpy as np

from ..hybrid.checks import impulse_contacts
from ..model.numeric import PinocchioModel
from ..nlp.problem import simpson_weight
from .footsteps import figures as footstep_figures, footsteps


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


def _coordinate_forces(problem, x, dom) -> dict:
    off = sum(c.size for c in dom.held_frames)
    out = {}
    for k, (name, _) in enumerate(dom.holonomic_coordinates):
        vals = [x[problem.node_slices[(dom.index, i)]["lambda"]][off + k] for i in range(dom.nodes)]
        out[name] = float(np.max(np.abs(vals)))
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
        tp, tm = float(p[dom.param_index("theta_plus")]), float(p[dom.param_index("theta_minus")])
        last_q = x[problem.node_slices[(dom.index, dom.intervals)]["q"]]
        tau_range = [(_value(mb, dom.phase, q) - tp) / (tm - tp) for q in (x[s0["q"]], last_q)]
        outputs = {
            "epsilon": dom.epsilon, "bezier_order": dom.bezier_order,
            "position": [{"name": o.name, "linear": _linear(mb, o.expr), "alpha": alpha[o.name]}
                         for o in dom.outputs],
        }
        vel = getattr(dom, "velocity_output", None)
        if vel is not None:
            outputs["velocity"] = {"name": vel.name, "linear": _linear(mb, vel.expr),
                                   "desired": float(p[dom.param_index(f"desired_velocity[{vel.name}]")])}
        doms[dom.name] = {
            "index": dom.index,
            "duration_s": T,
            "cardinal_nodes": dom.cardinal_nodes,
            "actuated": [mb.coordinates[i] for i in dom.actuated],
            "contacts": [{"name": c.name, "point": c.point.name, "link": c.point.link,
                          "offset": [float(v) for v in c.point.offset], "type": getattr(c, "type", "point"),
                          "friction": float(c.friction)} for c in dom.contacts],
            "phase_variable": {
                "linear": _linear(mb, dom.phase),
                "direction": "increasing" if dom.phase_direction > 0 else "decreasing",
                "theta_plus": tp,
                "theta_minus": tm,
                "tau": "(theta(q) - theta_plus) / (theta_minus - theta_plus)",
                "tau_range": [float(v) for v in tau_range],  # τ at this domain's first and last node
            },
            "outputs": outputs,
            # every held value, the contacts' in ground coordinates: their heights (z) are the ground's 0
            "eta_bar": {e: float(v) for e, v in zip(dom.eta_names, dom.full_eta_bar(eta))},
            # a held coordinate (e.g. the pelvis yaw) is held by a generalised force no actuator provides:
            # its largest size over the domain says how much the gait leans on it
            "holonomic_coordinate_force_max": _coordinate_forces(problem, x, dom),
        }
    first = x[problem.node_slices[(0, 0)]["q"]]
    last_dom = system.domains[-1]
    last = x[problem.node_slices[(last_dom.index, last_dom.intervals)]["q"]]
    free = sorted({i for e in system.edges for i in e.free})
    displacement = {mb.coordinates[i]: float(last[i] - first[i]) for i in free}
    travel = float(np.linalg.norm(list(displacement.values()))) if displacement else 0.0
    velocity = next((d["outputs"]["velocity"]["desired"] for d in doms.values() if "velocity" in d["outputs"]), None)
    steps = footstep_figures(footsteps(system, problem, x))
    if steps["step_length_m"] is None:  # no foot lands (no contacts change): the travel over the cycle
        steps["step_length_m"] = travel
    return {"domains": doms, "period_s": period, "displacement_m": displacement,
            "speed_mps": travel / period if period > 0 else 0.0,
            **steps,  # step_length_m, step_width_m, feet_crossed, footsteps: from where the feet land
            "desired_velocity_mps": velocity,  # v_d of the velocity output (eq. 48: the hip's, linearised)
            "mechanical_cot": _mechanical_cot(system, problem, x, travel),
            "cycle": [d.name for d in system.domains],
            # the plane the contacts stand on and the guards' heights are measured from (hybrid/ground.py)
            "ground": {"height": system.ground.height, "slope": system.ground.slope},
            "edges": [edge_description(system, e) for e in system.edges],
            "impacts": _impacts(system, problem, x),
            "controller": {
                "coordinates": list(mb.coordinates), "base": mb.base,
                "law": "u = -A^-1 (L_f^2 y + 2 eps L_f y + eps^2 y), y = y^a(q) - B(tau(q), alpha) (Hereid et al. "
                       "2018, eq. 19): per domain, outputs[].linear is y^a by joint name, alpha its Bezier "
                       "coefficients, phase_variable.linear theta(q); switch domains at the edges' guards",
            }}


def _mechanical_cot(system, problem, x, distance: float):
    """∫ Σ_j |u_j q̇_j| dt / (m g d) over the cycle (eq. 49 without smoothing, no regeneration), by the NLP's
    Simpson weights at the nodes; None without actuators or distance."""
    if distance <= 0:
        return None
    work = 0.0
    for dom in system.domains:
        if not dom.actuated:
            continue
        for i in range(dom.nodes):
            s = problem.node_slices[(dom.index, i)]
            u, dq, T = x[s["u"]], x[s["dq"]][dom.actuated], float(x[s["P"].start])
            work += simpson_weight(i, dom.intervals) * T * float(np.abs(u * dq).sum())
    return work / (system.model.total_mass * system.gravity * distance)


def _value(mb, expr, q) -> float:
    """A linear expression at q (point terms by pinocchio)."""
    v = float(np.dot(expr.coeffs, q))
    if expr.points:
        pm = PinocchioModel(mb)
        v += sum(c * float(pm.point(q, pt.link, pt.offset)[a]) for pt, a, c in expr.points)
    return v


def _impacts(system, problem, x) -> list:
    """Per plastic impact, each target contact's impulse: its normal component and the friction it asks for
    (|tangential| / normal against μ), whether the NLP kept it admissible (`impulse: admissible`) or not."""
    out = []
    for e in system.edges:
        if not e.impact:
            continue
        target = system.domains[e.target]
        impulse = x[problem.domain_slices[e.source]["impulse"]]
        contacts, off, kept = {}, 0, impulse_contacts(system, e)
        for j, c in enumerate(target.contacts):
            f = impulse[off:off + c.size]
            normal = float(f[c.normal])
            tangential = max((abs(float(f[k])) for k in range(len(c.axes)) if k != c.normal), default=0.0)
            contacts[c.name] = {"normal_Ns": normal,
                                # None: a tangential impulse with no normal one, which no friction gives
                                "friction_needed": tangential / normal if normal > 0 else (0.0 if tangential == 0
                                                                                           else None),
                                "friction": float(c.friction), "constrained": j in kept}
            off += c.size
        out.append({"edge": e.name, "impulse_rows": e.impulse,
                    "contacts": contacts,
                    "impulse": {n: float(v) for n, v in zip(target.eta_names, impulse)}})
    return out


def edge_description(system, e) -> dict:
    """An edge for a controller: its guard (what crosses zero, in which direction) and its reset."""
    mb = system.model
    src = system.domains[e.source]
    if getattr(e, "guard_contact", None) is not None:
        guard = {"contact": src.contacts[e.guard_contact].name, "quantity": "normal_force"}
        if getattr(e, "guard_edge", None):
            guard["quantity"] = f"{e.guard_edge}_edge_normal_force"
    else:
        guard = {"point": e.guard_point.name, "link": e.guard_point.link,
                 "offset": [float(v) for v in e.guard_point.offset], "axis": "xyz"[e.guard_axis]}
    guard["direction"] = "falling" if e.guard_direction < 0 else "rising"
    guard["min_speed"] = float(e.guard_min_speed)
    relabel = {}
    R = np.asarray(e.relabel)
    for i, c in enumerate(mb.coordinates):
        j = int(np.argmax(np.abs(R[i])))
        if j != i or R[i, j] != 1.0:
            relabel[c] = ("-" if R[i, j] < 0 else "") + mb.coordinates[j]
    return {"name": e.name, "source": src.name, "target": system.domains[e.target].name, "guard": guard,
            "reset": {"impact": "plastic" if e.impact else "none",
                      **({"impulse": e.impulse} if e.impact else {}),
                      "relabel": relabel,  # new value of a coordinate = (minus) the old value of another
                      "free": [mb.coordinates[i] for i in e.free]}}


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
