"""Deterministic initial guesses that a user can replace: 'nominal', a seeded 'random' one, or a 'file'.

The nominal guess walks: every domain ramps the phase variable θ(q) forward over the step around the middle
of the coordinate bounds, with the contact links levelled on the ground and kept level by the ramp (moving the
base at the required average velocity), so τ is well defined, the
outputs' Bézier coefficients reproduce the guess exactly, and the contact wrenches, spring deflections and
torques balance the dynamics as far as the contacts allow.
"""
from __future__ import annotations

import os
import re

import numpy as np

from ..errors import SpecError
from ..hybrid.numeric import holonomic_values, linear_gradient, linear_value
from ..hybrid.system import SOLE_EDGE_ROWS
from ..model.mechanics import Mechanics, contact_constraints_9
from ..model.numeric import PinocchioModel
from ..spec.types import AverageVelocity, StepLength


def _mid(lo, hi, fallback=0.0):
    if np.isfinite(lo) and np.isfinite(hi):
        return 0.5 * (lo + hi)
    if np.isfinite(lo):
        return max(lo, fallback)
    if np.isfinite(hi):
        return min(hi, fallback)
    return fallback


def nominal_guess(system, problem) -> np.ndarray:
    mb = system.model
    spec = system.spec
    num = PinocchioModel(mb, system.gravity)
    x = np.zeros(problem.n_x)
    # the first node's bounds pin free coordinates; use a later node's bounds for the middle
    s1 = problem.node_slices[(0, 1)]
    q_mid = np.array([_mid(a, b) for a, b in zip(problem.x_lb[s1["q"]], problem.x_ub[s1["q"]])])
    for name, value in spec.initial_guess.posture.items():  # the user's nominal posture, where given
        q_mid[mb.index(name)] = value
    q_mid = _level_contacts(system, q_mid, [mb.index(n) for n in spec.initial_guess.posture],
                            problem.x_lb[s1["q"]], problem.x_ub[s1["q"]])
    durations = []
    for dom in system.domains:
        s = problem.node_slices[(dom.index, 0)]
        durations.append(_mid(problem.x_lb[s["P"].start], problem.x_ub[s["P"].start], 0.5))
    period = sum(durations)
    # the base moves forward at the gait's speed: an average-velocity constraint, a step length over the guessed
    # period, or a desired velocity
    speed, axis = 0.0, "x"
    for c in spec.constraints:
        if isinstance(c, AverageVelocity):
            speed, axis = c.value, c.axis
        elif isinstance(c, StepLength) and speed == 0.0:
            speed, axis = c.value / period, c.axis
    b = spec.bounds.desired_velocity
    if speed == 0.0 and b is not None and np.isfinite(b.lower) and np.isfinite(b.upper):
        speed = 0.5 * (b.lower + b.upper)
    drift = np.zeros(mb.n)
    if "BasePos" + axis.upper() in mb.coordinates:
        drift[mb.index("BasePos" + axis.upper())] = speed
    # the phase variable of the first domain ramps forward by 0.4 over the cycle
    g = linear_gradient(num, system.domains[0].phase, q_mid)
    delta = _level_ramp(system, q_mid, g, system.domains[0].phase_direction * 0.4)

    def q_at(t):
        return q_mid + (t / period - 0.5) * delta + drift * t

    starts = np.cumsum([0.0] + durations)
    group_span = {}
    for dom, t0, T in zip(system.domains, starts, durations):
        lo, hi = group_span.get(dom.phase_group, (t0, t0 + T))
        group_span[dom.phase_group] = (min(lo, t0), max(hi, t0 + T))
    weight = mb.total_mass * system.gravity
    for dom, t0, T in zip(system.domains, starts, durations):
        g0, g1 = group_span[dom.phase_group]
        order = dom.bezier_order
        params = np.zeros(len(dom.param_names))
        params[0] = T
        for o in dom.outputs:  # Bézier coefficients that reproduce the guess's outputs
            params[dom.alpha_indices(o.name)] = [linear_value(num, o.expr, q_at(g0 + k / order * (g1 - g0)))
                                                 for k in range(order + 1)]
        if dom.velocity_output is not None:
            k = dom.param_index(f"desired_velocity[{dom.velocity_output.name}]")
            params[k] = float(linear_gradient(num, dom.velocity_output.expr, q_mid) @ (delta / period + drift))
        params[dom.param_index("theta_plus")] = linear_value(num, dom.phase, q_at(g0))
        params[dom.param_index("theta_minus")] = linear_value(num, dom.phase, q_at(g1))
        if dom.cot:
            params[dom.param_index("distance")] = max(abs(speed) * period, 0.1)
        N = dom.intervals
        for i in range(dom.nodes):
            t = t0 + T * i / N
            sl = problem.node_slices[(dom.index, i)]
            x[sl["q"]] = q_at(t)
            x[sl["dq"]] = delta / period + drift
            x[sl["lambda"]] = _normal_forces(dom, system.edge_from(dom.index), weight, i / N)
            x[sl["P"]] = params
    _balance(system, problem, x, weight)
    for dom in system.domains:
        q0 = x[problem.node_slices[(dom.index, 0)]["q"]]
        x[problem.domain_slices[dom.index]["eta_bar"]] = np.asarray(holonomic_values(num, dom, q0)[0])[dom.eta_bar_rows]
    return x


def _contact_rotations(system):
    """The contacts of every domain that hold orientation components, and a function q -> (their components
    relative to the ground, their Jacobian): 0 where a contact link stands level."""
    mech = Mechanics(system)
    contacts = [c for dom in system.domains for c in dom.contacts if c.rotations]

    def rows(q):
        kin = mech.kinematics(q)
        r, J = [], []
        for c in contacts:
            eta, _, _, jac = contact_constraints_9(kin, c)
            r += eta[len(c.axes):]
            J += jac[len(c.axes):]
        return np.array(r), np.array(J).reshape(len(r), len(q))
    return contacts, rows


def _level_contacts(system, q, kept, lo, hi, rounds: int = 8) -> np.ndarray:
    """q with the links of every domain's contacts level on the ground (their held orientation components 0):
    the middle of a joint's bounds can stand a foot on its edge (DURUS's asymmetric ankle-roll range rolls it by
    15°), and such a start needs kilonewtons of contact moments to balance. Gauss-Newton steps of least change,
    in which the user's posture coordinates (`kept`) move a thousand times less than the others; the result is
    kept inside the coordinate bounds."""
    contacts, rows = _contact_rotations(system)
    if not contacts:
        return q
    scale = np.ones(len(q))
    scale[kept] = 1e-3
    q = q.copy()
    for _ in range(rounds):
        r, J = rows(q)
        if np.max(np.abs(r)) < 1e-12:
            break
        step = scale * (J.T @ np.linalg.lstsq((J * scale) @ J.T, -r, rcond=1e-8)[0])
        q = np.clip(q + step, lo, hi)
    return q


def _level_ramp(system, q, g, change: float) -> np.ndarray:
    """The least direction δ that moves the phase variable (gradient g) by `change` and leaves the contact links'
    orientation unchanged, to first order: the hip travels over level feet instead of the whole posture tipping
    with the phase. Where the contacts leave the phase no room, the phase gradient's own direction."""
    fallback = change * g / float(g @ g)
    contacts, rows = _contact_rotations(system)
    if not contacts:
        return fallback
    _, J = rows(q)
    A = np.vstack([g, J])
    delta = np.linalg.lstsq(A, np.concatenate([[change], np.zeros(len(J))]), rcond=1e-8)[0]
    return delta if abs(float(g @ delta) - change) < 1e-6 * abs(change) else fallback


def _normal_forces(dom, edge, weight: float, s: float) -> np.ndarray:
    """λ with the weight shared by the contacts; a contact that a force guard ends (eq. 46) hands its share
    to the others linearly over the domain (s = 0 ... 1), so that its force is 0 at the guard."""
    lam = np.zeros(dom.n_eta)
    n = max(len(dom.contacts), 1)
    leaving = edge.guard_contact if len(dom.contacts) > 1 and edge.guard_edge is None else None
    off = 0
    for k, contact in enumerate(dom.contacts):
        if leaving is None:
            share = weight / n
        elif k == leaving:
            share = weight / n * (1.0 - s)
        else:
            share = weight * (1.0 - (1.0 - s) / n) / (n - 1)
        lam[off + contact.normal] = share
        if edge.guard_edge is not None and k == edge.guard_contact:
            # an edge guard: the centre of pressure moves to the opposite edge, where the guard's force is 0
            # (x_cop = -m_y / f_z, y_cop = m_x / f_z; the edge's ZMP row x+ or y+ vanishes at the upper bound)
            row, axis = SOLE_EDGE_ROWS[edge.guard_edge]
            rotation, sign = (1, -1.0) if axis == "x" else (0, 1.0)
            lo, hi = contact.zmp[axis]
            target = hi if row.endswith("+") else lo
            if rotation in contact.rotations:
                lam[off + len(contact.axes) + contact.rotations.index(rotation)] = sign * s * target * share
        off += contact.size
    return lam


def _balance(system, problem, x, weight: float) -> None:
    """Contact wrenches, torques and spring deflections that agree with the guess's motion: per node, a few
    rounds of: the least change of λ that balances the unactuated rows of D q̈ + H - Jᵀλ (not touching a
    contact that its force guard has ended), a Newton step on the spring rows for the deflections; then the
    actuated rows give u."""
    mech = Mechanics(system)  # pinocchio dynamics with the springs
    springs = {mech.mb.index(sp.joint): sp.stiffness for sp in system.springs if sp.stiffness > 0}
    for dom in system.domains:
        edge = system.edge_from(dom.index)
        passive = [j for j in range(mech.mb.n) if j not in dom.actuated and j not in springs]
        for i in range(dom.nodes):
            sl = problem.node_slices[(dom.index, i)]
            q, dq, ddq, lam = (x[sl[b]].copy() for b in ("q", "dq", "ddq", "lambda"))
            free = np.ones(dom.n_eta, dtype=bool)
            if edge.guard_contact is not None and i == dom.intervals:
                free[dom.wrench_slice(edge.guard_contact)] = False
            for _ in range(3):
                _, J, _ = mech.holonomic(dom, q)
                r = mech.inverse_dynamics(q, dq, ddq) - J.T @ lam
                if passive and free.any():
                    # truncated: a guess standing on a toe line with its weight off the line has no balance, and
                    # the near-null directions would answer with kilonewton pairs of forces that cancel
                    lam[free] += np.linalg.lstsq(J[:, passive][free].T, r[passive], rcond=1e-2)[0]
                r = mech.inverse_dynamics(q, dq, ddq) - J.T @ lam
                for j, k in springs.items():
                    q[j] -= r[j] / k
            lam = _admissible_wrenches(dom, lam, weight)
            r = mech.inverse_dynamics(q, dq, ddq) - mech.holonomic(dom, q)[1].T @ lam
            x[sl["q"]], x[sl["lambda"]], x[sl["u"]] = q, lam, r[dom.actuated]


def _admissible_wrenches(dom, lam, weight: float) -> np.ndarray:
    """Contact forces moved into the friction cone where the balance left them outside: 0 <= f_z <= 3 m g,
    tangential forces within μ f_z (moments are left as balanced). Balancing a guess that stands on a toe line
    with its centre of mass off the line would otherwise ask for kilonewtons of friction, and IPOPT would start
    far from any admissible point; the residual is left to the dynamics rows instead."""
    lam = lam.copy()
    for k, c in enumerate(dom.contacts):
        b = dom.wrench_slice(k)
        w = lam[b]
        npos = len(c.axes)
        fz = float(np.clip(w[c.normal], 0.0, 3.0 * weight))
        w[c.normal] = fz
        t = [j for j in range(npos) if j != c.normal]
        norm = float(np.linalg.norm(w[t])) if t else 0.0
        if norm > c.design_friction * fz:
            w[t] *= c.design_friction * fz / norm
        lam[b] = w
    return lam


def random_guess(system, problem, seed: int, noise: float = 1.0) -> np.ndarray:
    """The nominal guess with seeded uniform noise on q, dq, ddq, u (a random start as in Table II), its
    amplitudes scaled by `noise`."""
    rng = np.random.default_rng(seed)
    x = nominal_guess(system, problem)
    for (d, i), sl in sorted(problem.node_slices.items()):
        for block, amp in (("q", 0.05), ("dq", 0.2), ("ddq", 0.5), ("u", 1.0)):
            s = sl[block]
            lo, hi = problem.x_lb[s], problem.x_ub[s]
            width = np.where(np.isfinite(hi - lo), hi - lo, 1.0) if block == "q" else 1.0
            x[s] += noise * amp * width * rng.uniform(-1.0, 1.0, s.stop - s.start)
    return x


_NODE_NAME = re.compile(r"^(?P<domain>[^.\[]+)\[(?P<node>\d+)\]\.(?P<rest>.+)$")


def _resample(table: dict, system) -> dict:
    """Per-node values of a solution with another number of nodes in a domain, carried onto this problem's nodes
    by linear interpolation in normalised time (the nodes of a domain are equally spaced in [0, T]): a solution
    on a coarse mesh then starts a finer one (mesh refinement). Names of other variables pass unchanged."""
    series, out = {}, {}
    for name, value in table.items():
        m = _NODE_NAME.match(name)
        if m:
            series.setdefault(m["domain"], {}).setdefault(m["rest"], {})[int(m["node"])] = value
        else:
            out[name] = value
    for dom in system.domains:
        blocks = series.get(dom.name, {})
        for rest, by_node in blocks.items():
            n_old = max(by_node) + 1
            if len(by_node) != n_old:
                continue  # not a complete series: leave these names to the nominal guess
            old = np.array([by_node[i] for i in range(n_old)])
            s = np.linspace(0.0, 1.0, dom.nodes)
            new = old if n_old == dom.nodes else np.interp(s, np.linspace(0.0, 1.0, n_old), old)
            for i, v in enumerate(new):
                out[f"{dom.name}[{i}].{rest}"] = v
    return out


def file_guess(system, problem, path: str, loc=None) -> np.ndarray:
    """Start from a previous solution (`solution.npz` of a result directory), matched by variable name; a domain
    solved with another number of nodes is resampled onto this problem's nodes."""
    if os.path.isdir(path):
        path = os.path.join(path, "solution.npz")
    try:
        data = np.load(path, allow_pickle=False)
        names, values = [str(n) for n in data["x_names"]], data["x"]
    except (OSError, KeyError, ValueError) as exc:
        raise SpecError(loc, f"cannot read initial guess '{path}': {exc}")
    return named_guess(system, problem, names, values, f"initial guess '{path}'", loc)


def named_guess(system, problem, names, values, what: str, loc=None) -> np.ndarray:
    """x from another solution's values, matched by variable name (resampled where node counts differ); the
    nominal guess for the variables it does not have."""
    if list(names) == list(problem.x_names):
        return np.array(values, dtype=float)
    x = nominal_guess(system, problem)
    table = _resample(dict(zip(names, values)), system)
    hits = 0
    for k, name in enumerate(problem.x_names):
        if name in table:
            x[k] = table[name]
            hits += 1
    if hits == 0:
        raise SpecError(loc, f"{what} shares no variable with this problem")
    return x


def time_scaled(problem, x, factor: float) -> np.ndarray:
    """x of a gait walked `factor` times as fast along the same path: every duration T / factor, velocities
    (q̇, the desired velocity v_d, the impact impulses) x factor, accelerations x factor². The Hermite–Simpson
    defects, the phase variable's range, the outputs (functions of the path) and the step hold as they did; the
    inertial part of the dynamics does not (torques and wrenches are left as they were). A warm start for a
    neighbour at another speed: the velocity output y1 = d/dt δp_hip - v_d then starts where the new v_d wants it
    instead of (new - old) v_d away at every node."""
    x = np.array(x, dtype=float)
    if factor == 1.0:
        return x
    for k, name in enumerate(problem.x_names):
        if ".dq[" in name or ".impulse[" in name or re.search(r"\.desired_velocity\[[^\]]*\]$", name):
            x[k] *= factor
        elif ".ddq[" in name:
            x[k] *= factor * factor
        elif re.search(r"\]\.T$", name):
            x[k] /= factor
    return x


def initial_guess(system, problem) -> np.ndarray:
    ig = system.spec.initial_guess
    if ig.type == "random":
        return random_guess(system, problem, ig.seed, ig.noise)
    if ig.type == "file":
        return file_guess(system, problem, ig.path, ig.loc)
    return nominal_guess(system, problem)
