"""One self-contained report.html of a gait: its figures (speed, step length, period, peak torques, stability),
the simulation and Poincaré analysis, the plots and the animation (embedded as base64), the solver's summary
and the verification numbers. The page is templates/report.html.j2."""
from __future__ import annotations

import base64
import os
import time

import jinja2
import numpy as np
from markupsafe import Markup

from ..codegen.emit import TEMPLATES
from ..gait.footsteps import figures as footstep_figures, footsteps
from ..gait.results import edge_description
from ..simulate.run import friction_demand, violations_table

# autoescaped: the spec's names and paths reach the page as text
_ENV = jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES), autoescape=True, trim_blocks=True,
                          lstrip_blocks=True, undefined=jinja2.StrictUndefined)


def _num(v, fmt="{:.4g}") -> str:
    if v is None:
        return "–"
    if isinstance(v, (bool, np.bool_)):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    try:
        return fmt.format(float(v))
    except (TypeError, ValueError):
        return str(v)


def _figure(data: bytes, mime: str, alt: str, caption: str) -> dict:
    """An embedded image: base64 is HTML-safe as it is."""
    return {"alt": alt, "src": Markup(f"data:{mime};base64,{base64.b64encode(data).decode()}"), "caption": caption}


def _plot(figures: dict, name: str):
    return _figure(figures[name], "image/png", name, CAPTIONS[name]) if name in figures else None


CONTACT_TYPES = {"planar": "flat", "line": "line", "point": "point"}


def contact_label(c) -> str:
    """'stance_foot (flat)': a contact's name and what touches the ground (a sole, an edge, a point)."""
    return f"{c.name} ({CONTACT_TYPES.get(c.type, c.type)})"


def _edge_texts(system, e) -> tuple:
    """(the guard that ends the source domain, the reset) of an edge in words, from its description in gait.yaml."""
    desc = edge_description(system, e)
    g, r = desc["guard"], desc["reset"]
    what = f"{g['contact']} {g['quantity'].replace('_', ' ')}" if "contact" in g else f"{g['point']}.{g['axis']}"
    guard = f"{e.name}: {what} {'falls' if g['direction'] == 'falling' else 'rises'} to 0 → {desc['target']}"
    reset = ["plastic impact" if r["impact"] == "plastic" else "no impact"]
    swaps = [f"{a} ↔ {b}" if r["relabel"].get(b) == a else f"{a} ← {b}" for a, b in r["relabel"].items()
             if not (r["relabel"].get(b) == a and b < a)]  # a swap once
    if swaps:
        reset.append("relabel " + ", ".join(swaps))
    if r["free"]:
        reset.append(", ".join(r["free"]) + " free")
    return guard, "; ".join(reset)


def _complex(v) -> str:
    return f"{v.real:.4f}" if abs(v.imag) < 1e-12 else f"{v.real:.4f} {'+' if v.imag >= 0 else '-'} {abs(v.imag):.4f}i"


CAPTIONS = {
    "stability": "Left: eigenvalues of the Jacobian of the Poincaré return map, with the unit circle. Right: "
                 "distance of the state on the Poincaré section from the fixed point after each step of the "
                 "perturbed simulation.",
    "phase_portraits": "Phase portraits of representative joints over the perturbed simulation, as in Fig. 10 of "
                       "Hereid et al. 2018: ▲ the initial point, dashed lines the jumps at the resets, ◇ before and "
                       "○ after a domain switch; the optimised orbit in grey.",
    "outputs": "Actual outputs y^a(q) and desired outputs y^d(τ(q), α) along the perturbed simulation; the "
               "controller (eq. 19) drives y = y^a - y^d to zero at rate ε.",
    "torques": "Joint torques along the perturbed simulation against the spec's torque limits (dashed red); the "
               "simulated first step from the optimised orbit in grey.",
    "contact_forces": "Contact forces along the perturbed simulation, and the friction used, |λt|/λn, against the "
                      "friction coefficient μ (the margin to slipping).",
    "gait_trajectories": "The optimised gait's joint trajectories (nodes as dots, cubic Hermite interpolation), "
                         "domain switches dotted; the simulated first step dashed on top.",
    "contact_timeline": "Contact timeline of one cycle of the optimised gait: a row per contact point, the rows of "
                        "a foot together (the body its link is fixed to); a bar per contact held, with its name and "
                        "type (flat: the sole, line: an edge of the sole, point). Domains shaded and named along "
                        "the top; their switches as vertical lines, solid for an impact, dotted without, with their "
                        "times on the time axis. Names are the model's: over one cycle 'right' is the stance leg, "
                        "and the relabelling at the end of the cycle swaps the legs, so physically the next cycle "
                        "repeats with left and right exchanged.",
    "footprints": "Top view of where the feet land over several steps of the optimised gait, cycle after cycle "
                  "through each reset's relabelling (its mirror) and free coordinates: landings numbered in order "
                  "and coloured by physical side (square: a sole, diamond: an edge, circle: a point), the contact "
                  "points held in between hollow, the base's path dashed. A step goes from one landing to the next "
                  "of the other foot; its width is positive when each foot is on its own side.",
    "animation": "Stick figure from the URDF's link frames, walking the perturbed simulation (legs coloured by "
                 "physical side).",
}


def _peak_torques(a) -> dict:
    loop = a.loop
    out = {}
    for d in loop.domains:
        for i in range(d.dom.nodes):
            u = loop.x[loop.problem.node_slices[(d.dom.index, i)]["u"]]
            for k, j in enumerate(d.dom.actuated):
                name = loop.mb.coordinates[j]
                out[name] = max(out.get(name, 0.0), abs(float(u[k])))
    return out


def _sim_peak_torques(a) -> dict:
    out = {}
    for seg in a.perturbed.segments:
        d = a.loop.domains[seg.domain]
        for k, j in enumerate(d.dom.actuated):
            name = a.loop.mb.coordinates[j]
            if len(seg.u):
                out[name] = max(out.get(name, 0.0), float(np.abs(seg.u[:, k]).max()))
    return out


def _mujoco_section(run: dict | None) -> dict | None:
    """The MuJoCo block of summary.json (simulate/mujoco_run.py) as the report's rows."""
    if not run:
        return None
    st, opt = run["settings"], run["optimised"]
    rows = [(r["step"], f"{r['period_s']:.4f}", f"{r['step_length_m']:.4f}", _num(r["post_impact_distance"], "{:.2e}"),
             f"{100 * r['peak_torque']:.1f} % ({r['peak_torque_joint']} {r['peak_torque_value']:.1f} N m)",
             f"{1e3 * r['slip_m']:.2f}") for r in run["records"]]
    done = f"{run['steps_completed']} of {run['steps']} steps"
    verdict = f"Walks {done} without falling." if run["status"] == "completed" else f"{done}: {run['status']}."
    qp = "; ".join(f"QP in {k}: {v['ms_per_step']:.3f} ms per control step" for k, v in run["qp"].items())
    return {"version": run.get("mujoco_version", ""), "timestep": f"{1e3 * st['timestep_s']:g} ms",
            "solref": ", ".join(f"{v:g}" for v in st["solref"]), "solimp": ", ".join(f"{v:g}" for v in st["solimp"]),
            "radius": f"{1e3 * st['contact_radius_m']:g} mm", "control": f"{1e3 * st['control_period_s']:g} ms",
            "controllers": ", ".join(f"{k} {'QP' if v == 'qp' else 'eq. (19)'}" for k, v in run["controller"].items()),
            "cls": "ok" if run["status"] == "completed" else "bad", "verdict": verdict, "rows": rows,
            "period": f"{opt['period_s']:.4f}", "step": f"{opt['step_length_m']:.4f}",
            "peak": f"{100 * opt.get('peak_torque', 0.0):.1f} %",
            "timing": f"{run['simulated_s']:.2f} s simulated in {run['wall_s']:.2f} s" + (f"; {qp}." if qp else ".")}


def _robustness_section(block: dict | None) -> dict | None:
    """The robustness block of summary.json (simulate/robustness.py): a head line and one line per figure."""
    if not block:
        return None
    from ..simulate.robustness import describe_figure, headline
    return {"head": headline(block), "lines": [describe_figure(e) for e in block["figures"].values()]}


def _law_section(a) -> dict | None:
    """The event-based law's part of the stability section, or None without a `stabilize` in the spec."""
    if a.law_error is not None:
        return {"error": a.law_error}
    law = a.law
    if law is None:
        return None
    spec, K = law.spec, law.law.K
    rows = [(k + 1, _complex(v), f"{abs(v):.4g}", _complex(p), f"{abs(p):.4g}")
            for k, (v, p) in enumerate(zip(law.eigenvalues, law.predicted))]
    return {"error": None, "outputs": ", ".join(spec.outputs), "count": len(law.law.parameters),
            "parameters": ", ".join(f"α[{o}][{k}]" for o, k in law.law.parameters),
            "weights": f"state {spec.state_weight:g}, parameters {spec.parameter_weight:g}",
            "gain": f"{K.shape[0]} × {K.shape[1]}, largest entry {float(np.abs(K).max()):.3g}",
            "max_eigenvalue": f"{law.max_eigenvalue:.4f}", "stable": law.stable,
            "corrections": f"{max((float(np.abs(c).max()) for c in a.perturbed.corrections), default=0.0):.3g}",
            "evaluations": law.evaluations, "time": f"{law.time_s:.1f}", "rows": rows}


def _viewer_section(data: dict | None) -> dict | None:
    """The 3-D viewer's parts for templates/report_viewer.html.j2; the script is the package's own and reaches
    the page as it is (base64 needs no escaping)."""
    if data is None:
        return None
    from .viewer import page_parts
    parts = page_parts(data)
    parts["script"] = Markup(parts["script"])
    return parts


def render(a, summary: dict, gait: dict, figures: dict, gif: bytes | None, title: str,
           viewer: dict | None = None) -> str:
    """The report as one HTML string: the numbers formatted here, the page in templates/report.html.j2; `viewer`
    is the 3-D viewer's data (report/viewer.py), or None for none."""
    st, sim, fe = a.stability, a.perturbed, a.first_error
    domains = a.loop.domains
    violations = violations_table(sim)
    verdict = "ok" if a.walks else "warn" if a.closed_loop_stable and a.converging else "bad"
    law = a.law
    max_eig = law.max_eigenvalue if law is not None else st.max_eigenvalue

    g = summary.get("gait", {}) or {}
    peak, peak_sim = _peak_torques(a), _sim_peak_torques(a)
    steps = footsteps(a.loop.system, a.loop.problem, a.loop.x)
    feet = footstep_figures(steps)
    gait_rows = [
        ("speed", f"{gait.get('speed_mps', g.get('speed_mps', 0)):.4g} m/s"),
        ("step length", f"{gait.get('step_length_m', g.get('step_length_m', 0)):.4g} m"),
        ("step width", _num(feet["step_width_m"], "{:.4g} m") + (" (the feet cross)" if feet["feet_crossed"] else "")),
        ("period", f"{gait.get('period_s', g.get('period_s', 0)):.4g} s "
                   f"({', '.join(f'{d.dom.name} {d.T:.4g} s' for d in domains)})"),
        ("cost", _num(summary.get("objective"))),
        ("peak torques (optimised gait)", ", ".join(f"{k} {v:.1f} N m" for k, v in peak.items())),
        ("peak torques (perturbed simulation)", ", ".join(f"{k} {v:.1f} N m" for k, v in peak_sim.items())),
        ("Poincaré max |eigenvalue|", f"{st.max_eigenvalue:.4f} ({'stable' if st.stable else 'not stable'})"
                                      + (" under eq. (19) alone" if law is not None or a.law_error else ""))]
    if law is not None:
        gait_rows.append(("Poincaré max |eigenvalue| with the event-based law",
                          f"{law.max_eigenvalue:.4f} ({'stable' if law.stable else 'not stable'})"))
    for key, f in friction_demand(a.loop, sim).items():
        gait_rows.append((f"friction needed, {key}", f"max |λt|/λn = {f['max_ratio']:.4f} (μ = {f['mu']:g}), min "
                                                     f"normal force {f['min_normal_force']:.1f} N"))

    first_step_rows = [
        ("max |Δq| over the first step", f"{fe['max_q_error']:.3e} (rad or m)"),
        ("max |Δdq| over the first step", f"{fe['max_dq_error']:.3e} (rad/s or m/s)"),
        ("state error on the guard at the end of the step", _num(fe.get("guard_state_error"), "{:.3e}")),
        ("period error", _num(1e3 * fe["period_error_s"], "{:+.4f} ms") if fe.get("period_error_s") is not None
         else "–"),
        ("first step admissible", _num(a.first.admissible))]
    perturbed_rows = [
        ("start", f"{100 * a.perturb:g} % perturbation of the fixed point on the section (seed {a.seed}), kept on "
                  "the guard and the contacts"),
        ("steps", f"{sim.steps_completed} of {sim.steps}: {sim.status}"),
        ("distance to the fixed point", f"{a.distances[0]:.3e} → {a.distances[-1]:.3e}"),
        ("back on the orbit", "yes" if a.returned else ("converging (not within 5 % of the start yet)"
                                                         if a.converging else "no")),
        ("admissible", _num(sim.admissible))]

    nlp = summary.get("nlp", {}) or {}
    solve = summary.get("solve", {}) or {}
    solver_rows = [
        ("status", str(summary.get("status"))), ("iterations", _num(summary.get("iterations"))),
        ("objective", _num(summary.get("objective"))),
        ("NLP", f"{nlp.get('variables')} variables, {nlp.get('constraints')} constraints, "
                f"{nlp.get('jacobian_nnz')} Jacobian non-zeros, Hessian {nlp.get('hessian')}"),
        ("solve time", f"{_num(solve.get('wall_time_s'))} s (function evaluations "
                       f"{_num(solve.get('function_time_s'))} s)"),
        ("build wall time", f"{_num(summary.get('wall_time_s'))} s")]
    if summary.get("stage_times_s"):
        solver_rows.append(("stages", ", ".join(f"{k} {v:.3f} s" for k, v in summary["stage_times_s"].items())))
    ver = summary.get("verification", {}) or {}
    system = a.loop.system
    domain_rows = []
    for d in domains:
        edge = a.loop.edges[d.dom.index].edge
        domain_rows.append((d.dom.name, f"{d.T:.4g}",
                            ", ".join(f"{contact_label(c)} on {c.point.name}" for c in d.dom.contacts) or "none",
                            *_edge_texts(system, edge), f"{d.epsilon:g}",
                            ", ".join(nm for nm, _ in d.outputs),
                            ", ".join(a.loop.mb.coordinates[j] for j in d.dom.actuated)))

    warnings = [f"The feet cross at {s.edge}: the landing foot is {-s.width:.3g} m on the stance foot's other side "
                f"(step width {s.width:.3g} m)." for s in steps if s.crossed]
    plot_names = ("phase_portraits", "outputs", "torques", "contact_forces", "gait_trajectories")
    return _ENV.get_template("report.html.j2").render(
        title=title, spec=summary.get("spec", ""), generated=time.strftime("%Y-%m-%d %H:%M"),
        perturb=f"{100 * a.perturb:g}",
        verdict={"cls": verdict, "stable": a.closed_loop_stable, "converging": a.converging, "returned": a.returned,
                 "max_eigenvalue": f"{max_eig:.3f}", "law": law is not None},
        law=_law_section(a),
        sim={"status": sim.status, "steps": sim.steps, "steps_completed": sim.steps_completed,
             "distance_start": f"{a.distances[0]:.2e}", "distance_end": f"{a.distances[-1]:.2e}",
             "gains": ", ".join(f"{d.dom.name}: {d.epsilon_sim:g}" for d in domains), "rtol": f"{a.loop.rtol:g}",
             "controllers": ", ".join(f"{d.dom.name} {'QP' if d.controller == 'qp' else 'eq. (19)'}" for d in domains)},
        mujoco=_mujoco_section(summary.get("mujoco")),
        robustness=_robustness_section(summary.get("robustness")),
        violations=[{"kind": r["kind"], "row": r["row"], "worst": f"{r['worst']:.4g}", "bound": f"{r['bound']:g}",
                     "steps": len(r["steps"]), "ms": f"{1e3 * r['duration_s']:.2f}"} for r in violations],
        violation_rows=[(r["kind"], r["row"], r["domain"], f"{r['steps'][0]}..{r['steps'][-1]} ({len(r['steps'])})",
                         f"{r['worst']:.4g}", f"{r['bound']:g}", f"{1e3 * r['duration_s']:.3f}") for r in violations],
        gait_rows=gait_rows, gait_warnings=warnings, footprints=_plot(figures, "footprints"),
        first_step_rows=first_step_rows, perturbed_rows=perturbed_rows,
        stability={"dimension": st.dimension, "solved": st.solved, "free": st.free, "step": f"{st.step:g}",
                   "newton_iterations": st.newton_iterations, "residual": f"{st.residual:.1e}",
                   "start_residual": f"{st.start_residual:.1e}", "distance_from_gait": f"{st.distance_from_gait:.1e}",
                   "notes": st.notes},
        eigenvalue_rows=[(k + 1, _complex(v), f"{abs(v):.4g}") for k, v in enumerate(st.eigenvalues)],
        stability_figure=_plot(figures, "stability"), timeline=_plot(figures, "contact_timeline"),
        plots=[_plot(figures, n) for n in plot_names if n in figures],
        animation=_figure(gif, "image/gif", "animation", CAPTIONS["animation"]) if gif else None,
        viewer=_viewer_section(viewer),
        solver_rows=solver_rows,
        verification={"max_violation": _num(ver.get("max_violation"), "{:.3e}"),
                      "tolerance": _num(ver.get("tolerance")), "rows": ver.get("n_rows", "–")},
        family_rows=[(k, f"{v:.3e}") for k, v in (ver.get("families") or {}).items()],
        drift_rows=[(k, f"{v:.3e}") for k, v in (ver.get("drift") or {}).items()],
        domain_rows=domain_rows)


def _viewer_data(result, a) -> dict:
    """The 3-D viewer's data: the optimised gait, and the MuJoCo run when the result directory has one
    (mujoco.npz with the summary's `mujoco` block)."""
    from .viewer import viewer_data
    run = (result.summary or {}).get("mujoco")
    path = os.path.join(result.directory, "mujoco.npz") if result.directory else None
    arrays = None
    if run and path and os.path.exists(path):
        with np.load(path) as npz:
            arrays = {k: npz[k] for k in npz.files}
    spec = getattr(a.loop.system, "spec", None)
    urdf = spec.robot.urdf if spec is not None else None
    return viewer_data(a.loop, arrays, (run or {}).get("status", ""), urdf)


def report_files(result, a, gait: dict, *, gif_steps: int | None = None, fps: float = 15.0, dpi: int = 80,
                 animate: bool = True) -> dict:
    """{'report.html': text, 'animation.gif': bytes (when animated)}: the figures, plots and animation of a gait
    and its closed-loop analysis `a`, rendered; `gait` is its gait.yaml. Writing them is the result directory's
    business (gait/directory.py)."""
    # plots and animation load matplotlib (about 0.4 s): only when a report is drawn, not for every import of
    # the pipeline (`hybridc check` would pay it)
    from . import plots
    from .animation import gif_bytes

    figures = plots.all_figures(a, dpi)
    files = {}
    if animate and a.perturbed.segments:
        steps = gif_steps if gif_steps is not None else min(a.perturbed.steps_completed, 6)
        max_time = a.perturbed.guard_times[steps - 1] if 0 < steps <= len(a.perturbed.guard_times) else None
        files["animation.gif"] = gif_bytes(a.loop, a.perturbed, fps=fps, max_time=max_time)
    files["report.html"] = render(a, result.summary or {}, gait, figures, files.get("animation.gif"),
                                  f"{result.system.name}: gait report",
                                  viewer=_viewer_data(result, a) if animate else None)
    return files
