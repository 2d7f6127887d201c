"""Closed-loop hybrid simulation of a solved gait.

Within a domain v the state x = (q, dq) follows the constrained dynamics (eqs. 9–10) under the input–output
linearising controller of eq. (19), which imposes the output dynamics (20)–(21) on the optimised virtual
constraints (Bézier coefficients α of the gait). The NLP's generated kernel `dynamics_<v>` is

    F_v(q, dq, ddq, u, λ, P) = [D ddq + H - B u - Jᵀλ ;  J ddq + J̇ dq ;  ÿ + 2ε ẏ + ε² y]     (eq. 26)

and is affine in (ddq, u, λ): with F0 = F_v(q, dq, 0, 0, 0, P) and A = ∂F_v/∂(ddq, u, λ), the solution of
A (ddq, u, λ) = -F0 is at once the constrained dynamics (eq. 11) and the controller (eq. 19). Where the domain
has more actuators than controllable coordinates (m > n - n_v, eq. 16) the torques are not unique and the one
of least ||u|| is taken.

Guards are `solve_ivp` events on the first row of the kernel `terminal_<v>` (a point's height or a contact's
normal force) crossed in the edge's direction. A guard is armed once the domain's phase variable has covered
half of its range in the optimised gait, so the swing foot leaving the ground at the start of a step is not
taken for a touchdown; a foot that dips below the ground earlier is reported through the unilateral
constraints instead. Reset maps come from the kernel `reset_<e>`: q+ = R q- (eq. 15) and, for a plastic
impact, the rows D(q+)(dq+ - R dq-) - J+ᵀ δF = 0 (eq. 13), linear in (dq+, δF), solved together with the
target's J+ dq+ = 0. The free coordinates (e.g. the horizontal position) carry on in the world frame.

Along the way the admissibility of the motion is recorded (eq. 5, kernel `admissibility_<v>` with the NLP's
bounds): normal forces, friction, unilateral heights, the monotonic phase variable; and the torque limits.
"""
from __future__ import annotations

import ctypes
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

from ..model.mechanics import bezier
from ..model.numeric import PinocchioModel
from .qp import QPController, is_overactuated


class _OutOfTime(Exception):
    """The integration of one domain exceeded its wall-clock budget."""


INF = float("inf")
UNKNOWNS = ("ddq", "u", "lambda")


# ---------------------------------------------------------------------------------------------------------------
# Small accessors of the hybrid system's pieces


def output_name(o) -> str:
    return str(o.name) if hasattr(o, "name") else str(o[0])


def output_expr(o):
    return o.expr if hasattr(o, "expr") else o[1]


def expr_coeffs(expr) -> np.ndarray:
    return np.asarray(expr.coeffs if hasattr(expr, "coeffs") else expr, dtype=float)


def expr_points(expr) -> list:
    return list(getattr(expr, "points", []) or [])


def expr_terms(mb, expr) -> dict:
    """A linear expression as {coordinate or 'point.axis': coefficient} (the spec's own notation)."""
    out = {c: float(v) for c, v in zip(mb.coordinates, expr_coeffs(expr)) if v != 0}
    for point, axis, coeff in expr_points(expr):
        out[f"{point.name}.{'xyz'[axis]}"] = float(coeff)
    return out


def param_names(dom) -> list:
    """Names of the parameter block P of a domain: (T, α output-major, [v_d], θ+, θ-, [d])."""
    if hasattr(dom, "param_names"):
        return list(dom.param_names)
    names = ["T"] + [f"alpha[{output_name(o)}][{k}]" for o in dom.outputs for k in range(dom.bezier_order + 1)]
    return names + ["theta_plus", "theta_minus"]


def contact_blocks(dom) -> list:
    """[(contact, offset in λ, size, normal index in λ, tangential indices in λ)]."""
    out, off = [], 0
    for c in dom.contacts:
        size = c.size if hasattr(c, "size") else len(c.axes)
        tangential = [off + k for k in range(len(c.axes)) if k != c.normal]
        out.append((c, off, size, off + c.normal, tangential))
        off += size
    return out


def violation_kind(name: str) -> str:
    """A plain-words class of an admissibility row, for reports."""
    if name.startswith("unilateral"):
        return "below its minimum height"
    if "normal" in name:
        return "negative normal force"
    if "torsional" in name:
        return "torsional slip"
    if "friction" in name:
        return "slipping"
    if "zmp" in name:
        return "centre of pressure off the foot"
    if name == "phase_rate":
        return "phase variable not monotonic"
    if name.startswith("torque"):
        return "torque limit"
    return name


# ---------------------------------------------------------------------------------------------------------------
# One compiled kernel with an input buffer


class _Kernel:
    """A kernel of the compiled library with its own input vector: set blocks by name, evaluate, differentiate.

    Calls the C functions directly with preallocated buffers (the simulator evaluates the dynamics thousands of
    times per step); if that calling convention ever disagrees with `KernelLibrary`, it uses the library's own
    `eval` and `jacobian` instead."""

    def __init__(self, library, name: str):
        self.library, self.name = library, name
        self.info = info = library.info[name]
        self.z = np.zeros(info.n_in)
        self.slices = {b: info.block(b) for b, _ in info.inputs}
        self.rows = np.array([r for r, _ in info.jac], dtype=np.int64)
        self.cols = np.array([c for _, c in info.jac], dtype=np.int64)
        self.output_names = list(info.output_names)
        self._fast = False
        try:
            self._setup_fast()
            z = np.random.default_rng(0).uniform(-0.5, 0.5, info.n_in)
            np.copyto(self.z, z)
            ok = (np.allclose(self._eval_fast(), library.eval(name, z), rtol=1e-12, atol=1e-12, equal_nan=True)
                  and np.allclose(self._jac_fast(), library.jacobian(name, z), rtol=1e-12, atol=1e-12,
                                  equal_nan=True))
            self._fast = bool(ok)
        except Exception:  # noqa: BLE001 - any mismatch just means the slower path
            self._fast = False
        self.z[:] = 0.0

    def _setup_fast(self):
        D, I = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_longlong)
        lib = self.library.lib
        self._fe = getattr(lib, f"hc_{self.name}_eval")
        self._fj = getattr(lib, f"hc_{self.name}_jac")
        self._ix = np.arange(self.info.n_in, dtype=np.int64)
        self._p = np.zeros(max(self.info.n_params, 1))
        self._out = np.zeros(self.info.n_out)
        self._vals = np.zeros(max(len(self.info.jac), 1))
        self._m = np.arange(max(len(self.info.jac), 1), dtype=np.int64)
        ptr = lambda a, t: a.ctypes.data_as(t)  # noqa: E731
        self._args_e = (ptr(self.z, D), ptr(self._ix, I), ptr(self._p, D), ptr(self._out, D),
                        ptr(self.library.w, D))
        self._args_j = (ptr(self.z, D), ptr(self._ix, I), ptr(self._p, D), ptr(self._vals, D), ptr(self._m, I),
                        ptr(self.library.w, D))

    def _eval_fast(self):
        self._fe(*self._args_e)
        return self._out.copy()

    def _jac_fast(self):
        self._fj(*self._args_j)
        jac = np.zeros((self.info.n_out, self.info.n_in))
        jac[self.rows, self.cols] = self._vals[:len(self.rows)]
        return jac

    def has(self, block: str) -> bool:
        return block in self.slices

    def set(self, block: str, value) -> None:
        self.z[self.slices[block]] = value

    def eval(self) -> np.ndarray:
        return self._eval_fast() if self._fast else self.library.eval(self.name, self.z)

    def jacobian(self) -> np.ndarray:
        return self._jac_fast() if self._fast else self.library.jacobian(self.name, self.z)

    def columns(self, *blocks) -> np.ndarray:
        return np.concatenate([np.arange(self.info.n_in)[self.slices[b]] for b in blocks if b in self.slices])


def _bounds(problem, kernel: str, names: list, default=(-INF, INF)) -> tuple:
    """Lower and upper bounds of a kernel's outputs as the NLP states them (first instance of each name)."""
    table = {}
    prefix = kernel + ":"
    for k, g in enumerate(problem.g_names):
        if g.startswith(prefix):
            out = g.rsplit(":", 1)[1]
            if out not in table:
                table[out] = (float(problem.g_lb[k]), float(problem.g_ub[k]))
    lo = np.array([table.get(n, default)[0] for n in names])
    hi = np.array([table.get(n, default)[1] for n in names])
    return lo, hi


# ---------------------------------------------------------------------------------------------------------------
# Domains and edges of the closed loop


class Domain:
    """One domain under the controller: P from the gait, the kernels, the phase range of the optimised gait."""

    def __init__(self, loop: "ClosedLoop", dom):
        self.loop, self.dom = loop, dom
        problem, x = loop.problem, loop.x
        n = loop.n
        s0 = problem.node_slices[(dom.index, 0)]
        self.P = np.array(x[s0["P"]], dtype=float)
        self.pnames = param_names(dom)
        self.T = float(self.P[self.pnames.index("T")]) if "T" in self.pnames else float(self.P[0])
        self.theta_plus = float(self.P[self.pnames.index("theta_plus")])
        self.theta_minus = float(self.P[self.pnames.index("theta_minus")])
        self.nodes_q = np.array([x[problem.node_slices[(dom.index, i)]["q"]] for i in range(dom.nodes)])
        self.nodes_dq = np.array([x[problem.node_slices[(dom.index, i)]["dq"]] for i in range(dom.nodes)])
        self.outputs = [(output_name(o), output_expr(o)) for o in dom.outputs]
        self.velocity_output = getattr(dom, "velocity_output", None)
        self.P_gait = self.P.copy()  # the optimised P; the event-based law changes α from step to step
        self.alpha_index = np.array([[self.pnames.index(f"alpha[{name}][{k}]") for k in range(dom.bezier_order + 1)]
                                     for name, _ in self.outputs], dtype=int).reshape(len(self.outputs), -1)
        self.alpha = self.P[self.alpha_index]

        self.dyn = _Kernel(loop.library, f"dynamics_{dom.name}")
        self.dyn.set("P", self.P)
        self.unknown_cols = self.dyn.columns(*UNKNOWNS)
        self.sizes = {b: (self.dyn.slices[b].stop - self.dyn.slices[b].start) if b in self.dyn.slices else 0
                      for b in UNKNOWNS}
        self.n_u = self.sizes["u"]
        names = self.dyn.output_names
        self.out_rows = [k for k, nm in enumerate(names) if nm.startswith("output_dynamics[")]
        self.vel_rows = [k for k, nm in enumerate(names) if nm.startswith("velocity_output_dynamics[")]

        self.adm = _Kernel(loop.library, f"admissibility_{dom.name}")
        self.adm_names = self.adm.output_names
        self.adm_lower, self.adm_upper = _bounds(problem, self.adm.name, self.adm_names)
        self.friction_slack = friction_slack(dom.contacts, self.adm_names)
        self.u_lower = np.array(problem.x_lb[s0["u"]], dtype=float)
        self.u_upper = np.array(problem.x_ub[s0["u"]], dtype=float)

        th = np.array([self.theta(q, dq)[0] for q, dq in zip(self.nodes_q[[0, -1]], self.nodes_dq[[0, -1]])])
        self.theta_first, self.theta_last = float(th[0]), float(th[1])
        # the optimised torques against the phase: with redundant actuation they pick the contact forces
        progress = np.array([self.progress(q) for q in self.nodes_q])
        order = np.argsort(progress)
        self.nodes_progress = progress[order]
        self.nodes_u = np.array([x[problem.node_slices[(dom.index, i)]["u"]] for i in order])
        self.epsilon = float(dom.epsilon)
        self.epsilon_sim = self.epsilon if loop.epsilon is None else float(
            loop.epsilon.get(dom.name, dom.epsilon) if isinstance(loop.epsilon, dict) else loop.epsilon)
        self.n_eta = dom.n_eta
        self.qp = None  # a QPController where the domain is controlled by the QP (ClosedLoop's `controller`)

    @property
    def controller(self) -> str:
        return "qp" if self.qp is not None else "io"

    def set_parameters(self, P) -> None:
        """Run the domain with the constants P (T, α, ...) in every kernel that reads them: the event-based
        law's α of the next step (event_law.py)."""
        self.P = np.array(P, dtype=float)
        self.alpha = self.P[self.alpha_index]
        self.dyn.set("P", self.P)
        if self.adm.has("P"):
            self.adm.set("P", self.P)

    # -- linear expressions of q: phase variable and outputs -------------------------------------------------
    def linear(self, expr, q, dq) -> tuple:
        c = expr_coeffs(expr)
        v, r = float(c @ q), float(c @ dq)
        for point, axis, coeff in expr_points(expr):
            pin = self.loop.pin
            v += coeff * float(pin.point(q, point.link, point.offset)[axis])
            r += coeff * float(pin.point_jacobian(q, point.link, point.offset)[axis] @ dq)
        return v, r

    def theta(self, q, dq) -> tuple:
        return self.linear(self.dom.phase, q, dq)

    def tau(self, q, dq) -> tuple:
        th, thd = self.theta(q, dq)
        span = self.theta_minus - self.theta_plus
        return (th - self.theta_plus) / span, thd / span

    def progress(self, q) -> float:
        """How far the phase variable is through this domain's range in the optimised gait (0 -> 1)."""
        th = self.theta(q, np.zeros_like(q))[0]
        return (th - self.theta_first) / (self.theta_last - self.theta_first)

    def outputs_at(self, q, dq) -> tuple:
        """Actual and desired position outputs and their rates: y^a, y^d(τ), ẏ^a, ẏ^d."""
        tau, tau_dot = self.tau(q, dq)
        ya = np.array([self.linear(e, q, dq) for _, e in self.outputs]).reshape(-1, 2)
        b, b1 = bezier(self.alpha, tau, derivatives=1)
        return ya[:, 0], b, ya[:, 1], b1 * tau_dot

    # -- the controller and the constrained dynamics ---------------------------------------------------------
    def solve(self, q, dq) -> tuple:
        """(ddq, u, λ) of the closed loop at (q, dq): the affine kernel solved for its (ddq, u, λ) blocks."""
        k = self.dyn
        k.set("q", q)
        k.set("dq", dq)
        F0 = k.eval()
        A = k.jacobian()[:, self.unknown_cols]
        if self.epsilon_sim != self.epsilon:
            F0 = F0 + self._gain_change(q, dq)
        sol = self.qp.solve(q, dq, F0, A) if self.qp is not None else self.solve_affine(q, F0, A)
        a, b = self.sizes["ddq"], self.sizes["ddq"] + self.n_u
        return sol[:a], sol[a:b], sol[b:]

    def solve_affine(self, q, F0, A) -> np.ndarray:
        """Eq. (19): A z = -F0 for z = (ddq, u, λ); with redundant actuation the z of u nearest the optimised
        torques."""
        if A.shape[0] == A.shape[1]:
            sol = np.linalg.solve(A, -F0)
        else:  # redundant actuation: the solution whose u is nearest the optimised torques at this phase, so
            # that on the orbit the contact forces (and a force guard) are the gait's, not a minimum-norm split
            w = np.full(A.shape[1], 1e-9)
            off = self.sizes["ddq"]
            w[off:off + self.n_u] = 1.0
            ref = np.zeros(A.shape[1])
            ref[off:off + self.n_u] = self.torque_reference(q)
            kkt = np.block([[np.diag(w), A.T], [A, np.zeros((A.shape[0], A.shape[0]))]])
            sol = np.linalg.lstsq(kkt, np.concatenate([w * ref, -F0]), rcond=None)[0][:A.shape[1]]
        return sol

    def torque_reference(self, q) -> np.ndarray:
        """The optimised u interpolated at the phase progress of q (clipped to the gait's range)."""
        s = float(np.clip(self.progress(q), 0.0, 1.0))
        return np.array([np.interp(s, self.nodes_progress, u) for u in self.nodes_u.T])

    def _gain_change(self, q, dq) -> np.ndarray:
        """Row change of the output dynamics when simulating with a gain ε' other than the gait's ε."""
        e0, e1 = self.epsilon, self.epsilon_sim
        d = np.zeros(len(self.dyn.output_names))
        if self.out_rows:
            ya, yd, dya, dyd = self.outputs_at(q, dq)
            y, ydot = ya - yd, dya - dyd
            d[self.out_rows] = 2 * (e1 - e0) * ydot + (e1 ** 2 - e0 ** 2) * y
        if self.vel_rows and self.velocity_output is not None:
            vd = float(self.P[self.pnames.index(f"desired_velocity[{output_name(self.velocity_output)}]")])
            d[self.vel_rows] = (e1 - e0) * (self.linear(output_expr(self.velocity_output), q, dq)[1] - vd)
        return d

    def rhs(self, t, y):
        n = self.loop.n
        ddq = self.solve(y[:n], y[n:])[0]
        return np.concatenate([y[n:], ddq])

    def admissibility(self, q, dq, lam) -> np.ndarray:
        k = self.adm
        k.set("q", q)
        k.set("dq", dq)
        if k.has("lambda"):
            k.set("lambda", lam)
        return k.eval()

    def holonomic_jacobian(self, q) -> np.ndarray:
        """J_v(q): the rows 'holonomic_acceleration' of the dynamics kernel differentiated by ddq."""
        k = self.dyn
        k.set("q", q)
        jac = k.jacobian()
        rows = [i for i, nm in enumerate(k.output_names) if nm.startswith("holonomic_acceleration")]
        return jac[np.ix_(rows, k.columns("ddq"))]


def friction_slack(contacts, names, prefix: str = "") -> list:
    """[(row, normal-force row, margin)] of the friction rows among `names` (a domain's wrench rows, or with
    prefix 'impulse.' an impact's) of contacts with a friction margin: the NLP designs them with μ - margin, and
    slipping is judged against μ itself (`judged_against_mu`)."""
    out = []
    for c in contacts:
        normal = f"{prefix}{c.name}.normal_force"
        if c.friction_margin and normal in names:
            out += [(j, names.index(normal), c.friction_margin) for j, nm in enumerate(names)
                    if nm.startswith(f"{prefix}{c.name}.friction")]
    return out


def judged_against_mu(rows, slack) -> np.ndarray:
    """The rows (last axis) with margin · f_n added back to each friction row of `slack`."""
    rows = np.asarray(rows, dtype=float)
    physical = rows.copy()
    for j, normal, margin in slack:
        physical[..., j] += margin * rows[..., normal]
    return physical


class Edge:
    """A guard (the first row of `terminal_<source>`) and the reset map of `reset_<edge>`."""

    def __init__(self, loop: "ClosedLoop", edge):
        self.loop, self.edge = loop, edge
        self.source = loop.domains[edge.source]
        self.target_dom = loop.system.domains[edge.target]
        self.term = _Kernel(loop.library, f"terminal_{self.source.dom.name}")
        if self.term.has("P"):
            self.term.set("P", self.source.P)
        # a force guard's terminal rows hold the leaving contact's whole wrench at 0 (symbolic/kernels.py);
        # the guard itself is the normal force (eq. 46) or an edge guard's force on a sole's edge, a position
        # guard the point's height (eq. 47)
        names = self.term.output_names
        self.guard_row = next((k for k, nm in enumerate(names) if nm.startswith("guard[") and nm.endswith("_force]")),
                              names.index("guard") if "guard" in names else None)
        self.direction = int(edge.guard_direction)
        # the QP keeps a leaving contact's normal force >= 0, so it would rest at 0 instead of crossing it: under
        # the QP that contact leaves when its force falls below a thousandth of the robot's weight
        self.threshold = (1e-3 * loop.mb.total_mass * loop.system.gravity
                          if edge.guard_contact is not None and self.source.qp is not None else 0.0)
        self.R = np.asarray(edge.relabel, dtype=float)
        self.reset_kernel = _Kernel(loop.library, f"reset_{edge.name}")
        names = self.reset_kernel.output_names
        self.impact_rows = [k for k, nm in enumerate(names) if nm.startswith("impact[")]
        self.impulse_rows = [k for k, nm in enumerate(names) if nm.startswith("impulse.")]
        self.impulse_names = [names[k] for k in self.impulse_rows]
        lo, hi = _bounds(loop.problem, self.reset_kernel.name, self.impulse_names)
        self.impulse_lower, self.impulse_upper = lo, hi
        self.friction_slack = friction_slack(self.target_dom.contacts, self.impulse_names, "impulse.")

    def value(self, q, dq, solution=None) -> float:
        """The guard at (q, dq); `solution`: the source domain's (ddq, u, λ) there, if already solved."""
        k = self.term
        k.set("q", q)
        k.set("dq", dq)
        if any(k.has(b) for b in UNKNOWNS):
            ddq, u, lam = solution if solution is not None else self.source.solve(q, dq)
            for b, v in (("ddq", ddq), ("u", u), ("lambda", lam)):
                if k.has(b):
                    k.set(b, v)
        return float(k.eval()[self.guard_row]) + self.direction * self.threshold

    def reset(self, q, dq) -> tuple:
        """(q+, dq+, δF, impulse rows): relabelling, then the plastic impact if the edge has one."""
        q_plus = self.R @ q
        if not self.edge.impact:
            return q_plus, self.R @ dq, np.zeros(0), np.zeros(0)
        k = self.reset_kernel
        n = self.loop.n
        k.set("q_minus", q)
        k.set("dq_minus", dq)
        k.set("q_plus", q_plus)
        k.set("dq_plus", np.zeros(n))
        k.set("impulse", np.zeros(k.slices["impulse"].stop - k.slices["impulse"].start))
        F0 = k.eval()[self.impact_rows]
        jac = k.jacobian()[self.impact_rows]
        D = jac[:, k.columns("dq_plus")]  # D(q+)
        Jt = -jac[:, k.columns("impulse")]  # J+(q+)ᵀ
        nc = Jt.shape[1]
        M = np.block([[D, -Jt], [Jt.T, np.zeros((nc, nc))]])
        sol = np.linalg.solve(M, np.concatenate([-F0, np.zeros(nc)]))
        dq_plus, impulse = sol[:n], sol[n:]
        k.set("dq_plus", dq_plus)
        k.set("impulse", impulse)
        rows = k.eval()[self.impulse_rows]
        return q_plus, dq_plus, impulse, rows


# ---------------------------------------------------------------------------------------------------------------
# Results of a simulation


@dataclass
class Segment:
    """One domain's flow in one step, sampled."""

    step: int
    domain: int
    name: str
    t: np.ndarray
    q: np.ndarray
    dq: np.ndarray
    ddq: np.ndarray
    u: np.ndarray
    lam: np.ndarray
    tau: np.ndarray
    y_actual: np.ndarray
    y_desired: np.ndarray
    admissibility: np.ndarray
    end: str  # 'guard' or why the domain ended otherwise


@dataclass
class Transition:
    step: int
    edge: int
    name: str
    t: float
    q_minus: np.ndarray
    dq_minus: np.ndarray
    q_plus: np.ndarray
    dq_plus: np.ndarray
    impulse: np.ndarray
    impulse_rows: np.ndarray


@dataclass
class Violation:
    kind: str
    row: str
    step: int
    domain: str
    t: float  # first time of the violation
    worst: float  # most violating value
    bound: float
    duration: float = 0.0  # s, how long the row is violated in this segment (0 at an impact)


def _violated_time(t, excess) -> float:
    """Time during which excess > 0 along samples (linear interpolation between samples)."""
    total = 0.0
    for k in range(len(t) - 1):
        a, b = excess[k], excess[k + 1]
        dt = t[k + 1] - t[k]
        if a > 0 and b > 0:
            total += dt
        elif a > 0 or b > 0:
            total += dt * max(a, b) / (abs(a) + abs(b))
    return float(total)


@dataclass
class Simulation:
    segments: list = field(default_factory=list)
    transitions: list = field(default_factory=list)
    guard_states: list = field(default_factory=list)  # pre-reset states on the last guard, one per step
    guard_times: list = field(default_factory=list)
    corrections: list = field(default_factory=list)  # δα of the event-based law, one per cycle it set
    violations: list = field(default_factory=list)
    status: str = "completed"
    steps: int = 0  # steps requested
    steps_completed: int = 0

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    @property
    def admissible(self) -> bool:
        return not self.violations

    @property
    def duration(self) -> float:
        return float(self.segments[-1].t[-1]) if self.segments else 0.0

    def step_periods(self) -> list:
        return list(np.diff([0.0] + list(self.guard_times)))


# ---------------------------------------------------------------------------------------------------------------
# The closed loop


class ClosedLoop:
    """The hybrid closed loop of a solved gait (its solution vector x in the layout of `problem`).

    `epsilon` overrides the gait's output gain ε (a number, or a dict by domain name) to study the effect of the
    gain; by default the simulation uses the gains the gait was optimised with. `controller`: 'io' (eq. (19) in
    every domain), 'qp' (the QP of qp.py in every domain) or None: the QP where a domain has more actuators
    than outputs, eq. (19) where they are as many."""

    def __init__(self, system, problem, library, x, *, epsilon=None, controller: str | None = None,
                 rtol: float = 1e-10, atol: float = 1e-10, arm: float = 0.5, max_duration: float = 3.0,
                 tolerance: float = 1e-6):
        self.system, self.problem, self.library = system, problem, library
        self.x = np.asarray(x, dtype=float)
        self.mb = system.model
        self.n = self.mb.n
        self.epsilon = epsilon
        self.rtol, self.atol, self.arm, self.max_duration = rtol, atol, arm, max_duration
        self.tolerance = tolerance
        self.pin = PinocchioModel(system.model, system.gravity)
        self.domains = [Domain(self, dom) for dom in system.domains]
        for d in self.domains:
            if controller == "qp" or (controller is None and is_overactuated(d)):
                d.qp = QPController(d)
        self.edges = [Edge(self, system.edge_from(d.dom.index)) for d in self.domains]
        self.free = sorted({i for e in system.edges for i in e.free})
        self.law = None  # an event-based law (event_law.EventLaw), applied at every crossing of the last guard

    def set_correction(self, delta=None) -> None:
        """The parameters of the next cycle: the gait's, plus δα = `delta` in the law's parameters (None or an
        empty correction: the gait's own)."""
        for d in self.domains:
            P = d.P_gait.copy()
            if delta is not None and self.law is not None:
                for p_index, j in self.law.columns(d):
                    P[p_index] += delta[j]
            d.set_parameters(P)
        for e in self.edges:
            if e.term.has("P"):
                e.term.set("P", e.source.P)

    # -- states of the optimised orbit ------------------------------------------------------------------------
    def gait_start(self) -> tuple:
        """(q, dq) at the first node of the first domain: the post-impact state of the periodic orbit."""
        d = self.domains[0]
        return d.nodes_q[0].copy(), d.nodes_dq[0].copy()

    def gait_guard_state(self) -> tuple:
        """(q, dq) at the last node of the last domain: the orbit's state on the last guard, before the reset."""
        d = self.domains[-1]
        return d.nodes_q[-1].copy(), d.nodes_dq[-1].copy()

    @property
    def period(self) -> float:
        return float(sum(d.T for d in self.domains))

    # -- one domain -------------------------------------------------------------------------------------------
    # wall-clock budget of one domain's integration: a closed loop that turns stiff or runs away must not
    # hold a build for minutes
    domain_time_limit = 20.0

    def _integrate(self, d: Domain, t0, t1, y0, event, dense):
        event.terminal = True
        deadline = time.perf_counter() + self.domain_time_limit

        def rhs(t, y):
            if time.perf_counter() > deadline:
                raise _OutOfTime()
            return d.rhs(t, y)

        return solve_ivp(rhs, (t0, t1), y0, method="DOP853", rtol=self.rtol, atol=self.atol, events=event,
                         dense_output=dense)

    def run_domain(self, k: int, t0: float, y0: np.ndarray, dense: bool = True) -> tuple:
        """Flow of domain k from (t0, y0) to its guard: ([solutions], end, t_end, y_end)."""
        d, e, n = self.domains[k], self.edges[k], self.n
        t_max = t0 + self.max_duration * d.T + 0.05
        pieces = []
        if d.qp is not None:
            d.qp.reset()
        try:
            if d.progress(y0[:n]) < self.arm:
                def armed(t, y):
                    return d.progress(y[:n]) - self.arm
                armed.direction = 1.0
                sol = self._integrate(d, t0, t_max, y0, armed, dense)
                pieces.append(sol)
                if sol.status < 0:
                    return pieces, f"integration failed: {sol.message}", sol.t[-1], sol.y[:, -1]
                if not len(sol.t_events[0]):
                    return pieces, "the phase variable did not advance (the robot falls back)", sol.t[-1], sol.y[:, -1]
                t0, y0 = float(sol.t_events[0][0]), sol.y_events[0][0]

            def guard(t, y):
                return e.value(y[:n], y[n:])
            guard.direction = float(e.direction)
            sol = self._integrate(d, t0, t_max, y0, guard, dense)
            pieces.append(sol)
            if sol.status < 0:
                return pieces, f"integration failed: {sol.message}", sol.t[-1], sol.y[:, -1]
            if not len(sol.t_events[0]):
                return pieces, f"no guard crossing within {self.max_duration:g} x the domain's duration", \
                    sol.t[-1], sol.y[:, -1]
            return pieces, "guard", float(sol.t_events[0][0]), sol.y_events[0][0]
        except _OutOfTime:
            return pieces, f"the integration took longer than {self.domain_time_limit:g} s of computing time " \
                           "(a stiff or runaway closed loop)", t0, y0
        except np.linalg.LinAlgError as exc:
            last = pieces[-1] if pieces else None
            return pieces, f"singular closed loop ({exc})", (last.t[-1] if last else t0), \
                (last.y[:, -1] if last else y0)

    # -- a whole simulation -----------------------------------------------------------------------------------
    def simulate(self, q0, dq0, steps: int = 1, *, from_guard: bool = False, record: bool = True,
                 samples: int = 80, correction=None) -> Simulation:
        """Simulate `steps` periods of the cycle from (q0, dq0): the start of the first domain, or (from_guard)
        a state on the last domain's guard, which goes through that edge's reset first.

        With an event-based law (`self.law`), every state on the last guard sets the next cycle's α, the one
        it starts from included (from_guard); `correction` instead fixes the first cycle's δα (the law's
        parameters, the return map's derivative in them)."""
        try:
            return self._simulate(q0, dq0, steps, from_guard, record, samples, correction)
        finally:
            self.set_correction(None)

    def _correct(self, sim: Simulation, y, correction=None) -> None:
        if correction is None and self.law is not None:
            correction = self.law.correction(y)
        if correction is not None:
            sim.corrections.append(np.asarray(correction, dtype=float).copy())
        self.set_correction(correction)

    def _simulate(self, q0, dq0, steps, from_guard, record, samples, correction) -> Simulation:
        n = self.n
        sim = Simulation(steps=steps)
        y = np.concatenate([q0, dq0]).astype(float)
        t = 0.0
        if from_guard:
            self._correct(sim, y, correction)
            y = self._transition(sim, len(self.edges) - 1, -1, t, y)
        else:
            self.set_correction(correction)
        for step in range(steps):
            for k in range(len(self.domains)):
                pieces, end, t_end, y_end = self.run_domain(k, t, y, dense=record)
                if record and pieces:
                    sim.segments.append(self._record(step, k, pieces, end, samples, t_end))
                if end != "guard":
                    sim.status = f"step {step + 1}, domain {self.domains[k].dom.name}: {end}"
                    self._check(sim)
                    return sim
                t, y = t_end, y_end
                if k == len(self.domains) - 1:
                    sim.guard_states.append(y.copy())
                    sim.guard_times.append(t)
                    sim.steps_completed = step + 1
                    if step == steps - 1:
                        break
                    if self.law is not None:
                        self._correct(sim, y)
                y = self._transition(sim, k, step, t, y)
        self._check(sim)
        return sim

    def _transition(self, sim, k, step, t, y):
        n = self.n
        e = self.edges[k]
        q_plus, dq_plus, impulse, rows = e.reset(y[:n], y[n:])
        sim.transitions.append(Transition(step, k, e.edge.name, t, y[:n].copy(), y[n:].copy(), q_plus, dq_plus,
                                          impulse, rows))
        return np.concatenate([q_plus, dq_plus])

    def _record(self, step, k, pieces, end, samples, t_end) -> Segment:
        d, n = self.domains[k], self.n
        ts, ys = [], []
        for sol in pieces:
            t0, t1 = float(sol.t[0]), float(sol.t[-1])
            uniform = np.linspace(t0, t1, max(int(samples * (t1 - t0) / max(d.T, 1e-9)), 2))
            # denser towards the guard, where contact forces change fastest before a touchdown
            near = t1 - (t1 - t0) * np.geomspace(1e-5, 0.05, 20)
            grid = np.unique(np.concatenate([sol.t, uniform, near[near > t0]]))
            ts.append(grid)
            ys.append(sol.sol(grid) if sol.sol is not None else sol.y)
        t = np.concatenate(ts)
        y = np.concatenate(ys, axis=1).T
        t, idx = np.unique(t, return_index=True)
        y = y[idx]
        rows = [d.solve(yy[:n], yy[n:]) for yy in y]
        ddq = np.array([r[0] for r in rows])
        u = np.array([r[1] for r in rows]).reshape(len(t), d.n_u)
        lam = np.array([r[2] for r in rows]).reshape(len(t), d.n_eta)
        adm = np.array([d.admissibility(yy[:n], yy[n:], l) for yy, l in zip(y, lam)])
        outs = [d.outputs_at(yy[:n], yy[n:]) for yy in y]
        ya = np.array([o[0] for o in outs]).reshape(len(t), len(d.outputs))
        yd = np.array([o[1] for o in outs]).reshape(len(t), len(d.outputs))
        tau = np.array([d.tau(yy[:n], yy[n:])[0] for yy in y])
        return Segment(step, k, d.dom.name, t, y[:, :n], y[:, n:], ddq, u, lam, tau, ya, yd, adm, end)

    def _check(self, sim: Simulation) -> None:
        """Every departure from admissibility along the recorded segments and at the impacts."""
        tol = self.tolerance
        out = []
        for seg in sim.segments:
            d = self.domains[seg.domain]
            physical = judged_against_mu(seg.admissibility, d.friction_slack)
            for j, name in enumerate(d.adm_names):
                lo, hi = d.adm_lower[j], d.adm_upper[j]
                v = physical[:, j]
                bad = (v < lo - tol * max(1.0, abs(lo))) | (v > hi + tol * max(1.0, abs(hi)))
                if bad.any():
                    i0 = int(np.argmax(bad))
                    low = v.min() < lo
                    excess = (lo - v) if low else (v - hi)
                    out.append(Violation(violation_kind(name), name, seg.step, seg.name, float(seg.t[i0]),
                                         float(v.min() if low else v.max()), float(lo if low else hi),
                                         _violated_time(seg.t, excess)))
            for j in range(d.n_u):
                v = seg.u[:, j]
                lo, hi = d.u_lower[j], d.u_upper[j]
                bad = (v < lo - tol * max(1.0, abs(lo))) | (v > hi + tol * max(1.0, abs(hi)))
                if bad.any():
                    i0 = int(np.argmax(bad))
                    low = v.min() < lo
                    joint = self.mb.coordinates[d.dom.actuated[j]]
                    excess = (lo - v) if low else (v - hi)
                    out.append(Violation("torque limit", f"torque[{joint}]", seg.step, seg.name, float(seg.t[i0]),
                                         float(v.min() if low else v.max()), float(lo if low else hi),
                                         _violated_time(seg.t, excess)))
        for tr in sim.transitions:
            e = self.edges[tr.edge]
            physical = judged_against_mu(tr.impulse_rows, e.friction_slack)
            for j, name in enumerate(e.impulse_names):
                v, lo = float(physical[j]), float(e.impulse_lower[j])
                if v < lo - tol * max(1.0, abs(lo)):
                    out.append(Violation("impact impulse not admissible", name, tr.step, e.edge.name, float(tr.t),
                                         v, lo))
        sim.violations = out

    # -- comparisons ------------------------------------------------------------------------------------------
    def gait_trajectory(self, k: int):
        """Cubic Hermite interpolants q(t), dq(t) of domain k's optimised nodes (local time from 0 to T)."""
        from scipy.interpolate import CubicHermiteSpline
        d = self.domains[k]
        problem, x = self.problem, self.x
        t = d.T * np.arange(d.dom.nodes) / d.dom.intervals
        ddq = np.array([x[problem.node_slices[(d.dom.index, i)]["ddq"]] for i in range(d.dom.nodes)])
        return CubicHermiteSpline(t, d.nodes_q, d.nodes_dq), CubicHermiteSpline(t, d.nodes_dq, ddq)

    def compare_first_step(self, sim: Simulation) -> dict:
        """How far the simulated first step is from the optimised trajectory: max |Δq|, max |Δdq| over the
        domains (in local time, over the part both cover), the duration error per domain and the error of the
        state reached on the last guard. Free coordinates are compared relative to their value at the domain's
        start."""
        free = self.free
        eq = edq = 0.0
        per_domain = {}
        for seg in sim.segments:
            if seg.step != 0:
                continue
            d = self.domains[seg.domain]
            qi, dqi = self.gait_trajectory(seg.domain)
            t_local = seg.t - seg.t[0]
            keep = t_local <= d.T
            q_ref, dq_ref = qi(t_local[keep]), dqi(t_local[keep])
            q_sim = seg.q[keep].copy()
            if free:
                q_sim[:, free] += (d.nodes_q[0, free] - seg.q[0, free])
            e1 = float(np.abs(q_sim - q_ref).max())
            e2 = float(np.abs(seg.dq[keep] - dq_ref).max())
            per_domain[seg.name] = {"q": e1, "dq": e2, "duration": float(seg.t[-1] - seg.t[0] - d.T)}
            eq, edq = max(eq, e1), max(edq, e2)
        out = {"max_q_error": eq, "max_dq_error": edq, "domains": per_domain}
        if sim.guard_states:
            qg, dqg = self.gait_guard_state()
            y = sim.guard_states[0]
            keep = [i for i in range(self.n) if i not in free]
            out["guard_state_error"] = float(max(np.abs(y[:self.n][keep] - qg[keep]).max(),
                                                 np.abs(y[self.n:] - dqg).max()))
            out["period_error_s"] = float(sim.guard_times[0] - self.period)
        return out
