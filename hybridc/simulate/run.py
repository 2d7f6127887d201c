"""Does the gait walk? The analysis behind `hybridc simulate`, `hybridc report` and the end of `hybridc build`.

1. The first step from the optimised orbit's own start, compared with the optimised trajectory.
2. The fixed point of the Poincaré return map and the eigenvalues of its Jacobian.
3. Several steps from a perturbed state on the Poincaré section: admissibility along the way, and the
   distance to the fixed point after every step.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..provenance import source_digest
from .closed_loop import ClosedLoop, Simulation, contact_blocks
from .event_law import LawStability, design, law_spec
from .poincare import Stability, gait_stability, perturbed_guard_state, state_names


@dataclass
class GaitResult:
    """A solved gait and what simulating it needs."""

    system: object
    problem: object
    library: object  # KernelLibrary
    x: np.ndarray
    directory: str | None = None
    summary: dict = field(default_factory=dict)


@dataclass
class Analysis:
    loop: ClosedLoop
    first: Simulation  # one step from the optimised start
    first_error: dict
    stability: Stability
    perturbed: Simulation
    perturb: float
    seed: int
    start: np.ndarray  # the perturbed state on the section
    distances: list  # max-norm distance to the fixed point in section coordinates: start, then after each step
    times: dict
    law: LawStability | None = None  # the spec's event-based law (stabilize), which the perturbed steps apply
    law_error: str | None = None  # why the spec's law could not be designed

    @property
    def closed_loop_stable(self) -> bool:
        """The orbit is stable under the controller the perturbed steps ran: eq. (19) with the event-based law
        where the spec has one, else eq. (19) alone."""
        return self.law.stable if self.law is not None else self.stability.stable

    @property
    def returned(self) -> bool:
        """Completed every step and ended within 5 % of the starting distance from the fixed point."""
        d = self.distances
        return bool(self.perturbed.completed and len(d) > 1 and d[-1] <= 0.05 * max(d[0], 1e-12))

    @property
    def converging(self) -> bool:
        """Completed every step, ended nearer to the fixed point than it started, and still getting nearer."""
        d = self.distances
        return bool(self.perturbed.completed and len(d) > 1 and d[-1] < d[0] and (len(d) < 3 or d[-1] <= d[-2]))

    @property
    def walks(self) -> bool:
        """Stable, admissible all the way, and back on (or, for a short run, converging to) the orbit."""
        return bool(self.closed_loop_stable and self.converging and self.perturbed.admissible)


def _section_distance(stability: Stability, x, names) -> float:
    keep = [names.index(c) for c in stability.coordinates]
    return float(np.abs(np.asarray(x)[keep] - stability.fixed_point[keep]).max())


def analyse(result: GaitResult, steps: int = 20, perturb: float = 0.01, seed: int = 0, epsilon=None,
            samples: int = 80, controller: str | None = None, stabilize: bool = True) -> Analysis:
    """The analysis; with `stabilize` (and a `stabilize` section in the spec) the event-based law is designed
    on the Poincaré map and the perturbed steps apply it."""
    times = {}
    t0 = time.perf_counter()
    loop = ClosedLoop(result.system, result.problem, result.library, result.x, epsilon=epsilon,
                      controller=controller)
    q, dq = loop.gait_start()
    first = loop.simulate(q, dq, 1, samples=samples)
    first_error = loop.compare_first_step(first)
    times["first_step_s"] = time.perf_counter() - t0
    t1 = time.perf_counter()
    stability = gait_stability(loop)
    times["poincare_s"] = time.perf_counter() - t1
    law, law_error = None, None
    spec = law_spec(getattr(result.system.spec, "stabilize", None)) if stabilize else None
    if spec is not None:
        t1 = time.perf_counter()
        try:
            law = design(loop, stability, spec)
        except ValueError as exc:  # the named outputs cannot stabilise the orbit, or a step does not complete
            loop.law, law_error = None, str(exc)
        times["event_law_s"] = time.perf_counter() - t1
    t2 = time.perf_counter()
    n = loop.n
    start = perturbed_guard_state(loop, stability.fixed_point, perturb, seed)
    perturbed = loop.simulate(start[:n], start[n:], steps, from_guard=True, samples=samples)
    times["perturbed_s"] = time.perf_counter() - t2
    names = state_names(loop.mb)
    distances = [_section_distance(stability, start, names)]
    distances += [_section_distance(stability, g, names) for g in perturbed.guard_states]
    times["total_s"] = time.perf_counter() - t0
    return Analysis(loop, first, first_error, stability, perturbed, perturb, seed, start, distances, times, law,
                    law_error)


def violations_table(sim: Simulation) -> list:
    """Violations grouped by row: steps, worst value, bound, total time violated."""
    rows = {}
    for v in sim.violations:
        r = rows.setdefault((v.domain, v.row), {"kind": v.kind, "row": v.row, "domain": v.domain, "steps": [],
                                    "first_time_s": v.t, "worst": v.worst, "bound": v.bound, "duration_s": 0.0})
        r["steps"].append(v.step + 1)
        r["duration_s"] += v.duration
        if abs(v.worst - v.bound) > abs(r["worst"] - r["bound"]):
            r["worst"] = v.worst
    return list(rows.values())


def friction_demand(loop: ClosedLoop, sim: Simulation) -> dict:
    """Largest |λ_tangential| / λ_normal per contact over a simulation (the friction coefficient it needs)."""
    out = {}
    for seg in sim.segments:
        dom = loop.domains[seg.domain].dom
        for c, off, size, normal, tangential in contact_blocks(dom):
            lam_n = seg.lam[:, normal]
            lam_t = np.linalg.norm(seg.lam[:, tangential], axis=1) if tangential else np.zeros(len(lam_n))
            ratio = np.where(lam_n > 1e-9, lam_t / np.maximum(lam_n, 1e-9), np.inf)
            key = f"{dom.name}.{c.name}"
            prev = out.get(key, {"mu": float(c.friction), "max_ratio": 0.0, "min_normal_force": np.inf})
            prev["max_ratio"] = max(prev["max_ratio"], float(ratio.max()))
            prev["min_normal_force"] = min(prev["min_normal_force"], float(lam_n.min()))
            out[key] = prev
    return out


def summary_blocks(a: Analysis) -> dict:
    """The `stability` and `simulation` blocks of summary.json."""
    sim = a.perturbed
    stability = a.stability.to_dict()
    stability["walks"] = a.walks
    if a.law is not None:
        stability["event_law"] = a.law.to_dict(state_names(a.loop.mb))
    elif a.law_error is not None:
        stability["event_law"] = {"design": law_spec(a.loop.system.spec.stabilize).design(), "error": a.law_error}
    simulation = {
        "first_step": {
            "max_q_error": a.first_error["max_q_error"],
            "max_dq_error": a.first_error["max_dq_error"],
            "guard_state_error": a.first_error.get("guard_state_error"),
            "period_error_s": a.first_error.get("period_error_s"),
            "domains": a.first_error["domains"],
            "admissible": a.first.admissible,
            "violations": violations_table(a.first),
            "note": "simulated from the optimised start vs the optimised trajectory (cubic Hermite "
                    "interpolation of the nodes), in each domain's local time; free coordinates relative",
        },
        "perturbed": {
            "steps": sim.steps,
            "steps_completed": sim.steps_completed,
            "status": sim.status,
            "perturb": a.perturb,
            "seed": a.seed,
            "admissible": sim.admissible,
            "returned_to_orbit": a.returned,
            "converging_to_orbit": a.converging,
            "distance_to_fixed_point": [float(d) for d in a.distances],
            "step_periods_s": [float(v) for v in sim.step_periods()],
            "event_law": a.law is not None,
            "max_correction": max((float(np.abs(c).max()) for c in sim.corrections), default=0.0),
            "violations": violations_table(sim),
            "friction_demand": friction_demand(a.loop, sim),
        },
        "controller": controller_summary(a.loop),
        "integrator": {"method": "DOP853", "rtol": a.loop.rtol, "atol": a.loop.atol,
                       "admissibility_tolerance": a.loop.tolerance,
                       "epsilon": {d.dom.name: d.epsilon_sim for d in a.loop.domains}},
        "times_s": dict(a.times),
        # which hybridc simulated: a later build of the same gait reuses this analysis only if the code is the same
        "hybridc_code": source_digest(),
    }
    return {"stability": stability, "simulation": simulation}


def controller_summary(loop) -> dict:
    """Per domain: 'io' (eq. 19) or 'qp', and for the QP how its control steps went and their cost."""
    out = {}
    for d in loop.domains:
        entry = {"controller": d.controller}
        if d.qp is not None:
            calls = sum(d.qp.stats.values())
            entry.update({"output_dynamics_held": d.qp.stats["hard"], "output_dynamics_weighted": d.qp.stats["soft"],
                          "eq19_fallback": d.qp.stats["io"], "ms_per_step": 1e3 * d.qp.time_s / max(calls, 1)})
        out[d.dom.name] = entry
    return out


def simulation_arrays(a: Analysis) -> dict:
    """The perturbed simulation as arrays (simulation.npz): per segment '<k>/<quantity>', and the transitions."""
    arrays = {}
    for k, seg in enumerate(a.perturbed.segments):
        for name in ("t", "q", "dq", "ddq", "u", "lam", "tau", "y_actual", "y_desired", "admissibility"):
            arrays[f"segment{k}/{name}"] = getattr(seg, name)
        arrays[f"segment{k}/domain"] = np.array(seg.name)
    for k, tr in enumerate(a.perturbed.transitions):
        for name in ("q_minus", "dq_minus", "q_plus", "dq_plus", "impulse"):
            arrays[f"transition{k}/{name}"] = getattr(tr, name)
        arrays[f"transition{k}/t"] = np.array(tr.t)
        arrays[f"transition{k}/edge"] = np.array(tr.name)
    arrays["guard_states"] = np.array(a.perturbed.guard_states)
    arrays["fixed_point"] = a.stability.fixed_point
    arrays["eigenvalues"] = a.stability.eigenvalues
    if a.law is not None:
        arrays["event_law_gain"] = a.law.law.K
        arrays["event_law_eigenvalues"] = a.law.eigenvalues
        arrays["corrections"] = np.array(a.perturbed.corrections).reshape(-1, len(a.law.law.parameters))
    arrays["distance_to_fixed_point"] = np.array(a.distances)
    arrays["coordinates"] = np.array(a.loop.mb.coordinates)
    return arrays


def describe(a: Analysis) -> list:
    """Lines for the terminal."""
    st = a.stability
    fe = a.first_error
    sim = a.perturbed
    lines = [
        f"first step vs the optimised trajectory: max |Δq| {fe['max_q_error']:.2e}, max |Δdq| "
        f"{fe['max_dq_error']:.2e}, state on the guard {fe.get('guard_state_error', float('nan')):.2e}, "
        f"period {fe.get('period_error_s', float('nan')) * 1e3:+.3f} ms",
        f"Poincaré map on the guard ({st.dimension} coordinates, {st.solved} from the guard, "
        f"{', '.join(st.free) or 'nothing'} left out): max |eigenvalue| {st.max_eigenvalue:.4f} "
        f"({'stable' if st.stable else 'NOT stable'}); fixed point {st.distance_from_gait:.2e} from the optimised "
        f"orbit",
        "  eigenvalues: " + ", ".join(_complex(v) for v in st.eigenvalues),
    ]
    lines += law_lines(a)
    lines += [
        f"{sim.steps_completed}/{sim.steps} steps from a {100 * a.perturb:g} % perturbation (seed {a.seed}"
        f"{', event-based law' if a.law is not None else ''}): "
        f"{sim.status}; distance to the fixed point {a.distances[0]:.2e} -> {a.distances[-1]:.2e} "
        f"({orbit_words(a)})",
    ]
    lines.append("controller: " + ", ".join(f"{name} {c['controller']}" for name, c in
                                            controller_summary(a.loop).items()))
    table = violations_table(sim)
    if not table:
        lines.append("admissible all the way (contact forces, friction, unilateral heights, phase variable, "
                     "torque limits, impacts)")
    for r in table:
        steps = r["steps"]
        span = f"step {steps[0]}" if len(steps) == 1 else f"{len(steps)} steps ({steps[0]}..{steps[-1]})"
        lines.append(f"NOT admissible: {r['kind']}: {r['row']} reaches {r['worst']:.4g} (bound {r['bound']:g}) "
                     f"in {span}, {r['duration_s'] * 1e3:.2f} ms in all")
    for key, f in friction_demand(a.loop, sim).items():
        lines.append(f"friction needed at {key}: max |λt|/λn = {f['max_ratio']:.4f} (μ = {f['mu']:g}); "
                     f"min normal force {f['min_normal_force']:.1f} N")
    return lines


def law_lines(a: Analysis) -> list:
    """The event-based law for the terminal: its parameters and the return map's eigenvalues with it."""
    if a.law_error is not None:
        return [f"event-based law (stabilize): not designed: {a.law_error}"]
    if a.law is None:
        return []
    law, spec = a.law, a.law.spec
    return [
        f"event-based law (stabilize): {len(law.law.parameters)} parameters, α[{_ranges(law.law.parameters)}] of "
        f"{', '.join(spec.outputs)}, discrete LQR (weights: state {spec.state_weight:g}, parameters "
        f"{spec.parameter_weight:g}); with it max |eigenvalue| {law.max_eigenvalue:.4f} "
        f"({'stable' if law.stable else 'NOT stable'}; predicted from A - BK "
        f"{float(np.abs(law.predicted).max()):.4f}), largest gain {float(np.abs(law.law.K).max()):.3g}",
        "  eigenvalues with the law: " + ", ".join(_complex(v) for v in law.eigenvalues),
    ]


def _ranges(parameters) -> str:
    ks = sorted({k for _, k in parameters})
    return f"{ks[0]}..{ks[-1]}" if ks == list(range(ks[0], ks[-1] + 1)) and len(ks) > 1 else \
        ",".join(str(k) for k in ks)


def orbit_words(a: Analysis) -> str:
    if a.returned:
        return "back on the orbit"
    if a.converging:
        return "converging to the orbit, not back within 5 % yet"
    return "NOT converging to the orbit"


def _complex(v) -> str:
    return f"{v.real:.4f}" if abs(v.imag) < 1e-12 else f"{v.real:.4f}{v.imag:+.4f}j"
