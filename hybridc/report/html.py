"""One self-contained report.html of a gait: its figures (speed, step length, period, peak torques, stability),
the simulation and Poincaré analysis, the plots and the animation (embedded as base64), the solver's summary
and the verification numbers."""
from __future__ import annotations

import base64
import html
import os
import time

import numpy as np

from ..fileio import atomic_write

CSS = """
body { font-family: -apple-system, 'Segoe UI', Helvetica, Arial, sans-serif; margin: 24px auto; max-width: 1100px;
       color: #222; line-height: 1.4; }
h1 { margin-bottom: 0; } h2 { border-bottom: 1px solid #ccc; padding-bottom: 4px; margin-top: 32px; }
.sub { color: #666; margin-top: 4px; }
table { border-collapse: collapse; margin: 8px 0; font-size: 14px; }
td, th { border: 1px solid #ddd; padding: 4px 8px; text-align: left; vertical-align: top; }
th { background: #f4f4f4; }
td.num { text-align: right; font-family: monospace; }
.verdict { padding: 12px 16px; border-radius: 6px; margin: 16px 0; font-size: 16px; }
.ok { background: #e6f4ea; border: 1px solid #9bd3ae; } .bad { background: #fdecea; border: 1px solid #f5b7b1; }
.warn { background: #fff6e0; border: 1px solid #f3d38a; }
img { max-width: 100%; border: 1px solid #eee; margin: 6px 0; }
figure { margin: 12px 0; } figcaption { color: #555; font-size: 13px; }
code { background: #f4f4f4; padding: 1px 4px; }
"""


def _e(x) -> str:
    return html.escape(str(x))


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


def _table(rows, header=None, numeric=True) -> str:
    out = ["<table>"]
    if header:
        out.append("<tr>" + "".join(f"<th>{_e(h)}</th>" for h in header) + "</tr>")
    for r in rows:
        cells = []
        for k, c in enumerate(r):
            if k and numeric and isinstance(c, (int, float, np.floating, np.integer)) and not isinstance(c, bool):
                cells.append(f"<td class='num'>{_num(c)}</td>")
            else:
                cells.append(f"<td>{c if isinstance(c, _Raw) else _e(c)}</td>")
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</table>")
    return "\n".join(out)


class _Raw(str):
    """Already HTML."""


def _img(data: bytes, mime: str, alt: str) -> str:
    return f"<img alt='{_e(alt)}' src='data:{mime};base64,{base64.b64encode(data).decode()}'>"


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


def render(a, summary: dict, gait: dict, figures: dict, gif: bytes | None, title: str) -> str:
    """The report as one HTML string."""
    from ..simulate.run import friction_demand, violations_table

    st, sim, fe = a.stability, a.perturbed, a.first_error
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{_e(title)}</title>"
             f"<style>{CSS}</style></head><body>"]
    parts.append(f"<h1>{_e(title)}</h1><p class='sub'>spec <code>{_e(summary.get('spec', ''))}</code> · "
                 f"generated {time.strftime('%Y-%m-%d %H:%M')}</p>")

    # -- verdict
    reasons = []
    if not st.stable:
        reasons.append(f"the periodic orbit is not stable (max |eigenvalue| {st.max_eigenvalue:.3f} ≥ 1)")
    if not a.converging:
        reasons.append(f"the perturbed simulation does not return to the orbit ({_e(sim.status)}; distance "
                       f"{a.distances[0]:.2e} → {a.distances[-1]:.2e})")
    table = violations_table(sim)
    for r in table:
        reasons.append(f"{_e(r['kind'])}: <code>{_e(r['row'])}</code> reaches {r['worst']:.4g} (bound "
                       f"{r['bound']:g}) in {len(r['steps'])} of {sim.steps_completed} steps, "
                       f"{1e3 * r['duration_s']:.2f} ms in all")
    if a.walks:
        cls, text = "ok", (f"<b>The gait walks.</b> The orbit is stable (max |eigenvalue| {st.max_eigenvalue:.3f}); "
                           f"{sim.steps_completed} steps from a {100 * a.perturb:g} % perturbation stay admissible "
                           f"and {'return' if a.returned else 'converge'} to the orbit.")
    elif st.stable and a.converging:
        cls, text = "warn", (f"<b>Stable, but not admissible all the way.</b> The orbit is stable (max |eigenvalue| "
                             f"{st.max_eigenvalue:.3f}) and the perturbed simulation returns to it, but: "
                             + "; ".join(reasons) + ".")
    else:
        cls, text = "bad", "<b>The gait does not walk as simulated:</b> " + "; ".join(reasons) + "."
    parts.append(f"<div class='verdict {cls}'>{text}</div>")

    # -- key figures
    g = summary.get("gait", {}) or {}
    peak = _peak_torques(a)
    peak_sim = _sim_peak_torques(a)
    rows = [("speed", f"{gait.get('speed_mps', g.get('speed_mps', 0)):.4g} m/s"),
            ("step length", f"{gait.get('step_length_m', g.get('step_length_m', 0)):.4g} m"),
            ("period", f"{gait.get('period_s', g.get('period_s', 0)):.4g} s "
                       f"({', '.join(f'{d.dom.name} {d.T:.4g} s' for d in a.loop.domains)})"),
            ("cost", _num(summary.get("objective"))),
            ("peak torques (optimised gait)", ", ".join(f"{k} {v:.1f} N m" for k, v in peak.items())),
            ("peak torques (perturbed simulation)", ", ".join(f"{k} {v:.1f} N m" for k, v in peak_sim.items())),
            ("Poincaré max |eigenvalue|", f"{st.max_eigenvalue:.4f} ({'stable' if st.stable else 'not stable'})")]
    for key, f in friction_demand(a.loop, sim).items():
        rows.append((f"friction needed, {key}", f"max |λt|/λn = {f['max_ratio']:.4f} (μ = {f['mu']:g}), min normal "
                                                f"force {f['min_normal_force']:.1f} N"))
    parts.append("<h2>The gait</h2>" + _table(rows, numeric=False))

    # -- simulation
    parts.append("<h2>Closed-loop simulation</h2>")
    parts.append("<p>Controller of eq. (19) with the optimised Bézier outputs and gains ε "
                 f"({_e(', '.join(f'{d.dom.name}: {d.epsilon_sim:g}' for d in a.loop.domains))}), constrained "
                 "dynamics (eqs. 9–11) from the generated kernels, guards as events, plastic impacts with "
                 f"relabelling; DOP853 with rtol {a.loop.rtol:g}.</p>")
    rows = [("max |Δq| over the first step", f"{fe['max_q_error']:.3e} (rad or m)"),
            ("max |Δdq| over the first step", f"{fe['max_dq_error']:.3e} (rad/s or m/s)"),
            ("state error on the guard at the end of the step", _num(fe.get("guard_state_error"), "{:.3e}")),
            ("period error", _num(1e3 * fe["period_error_s"], "{:+.4f} ms") if fe.get("period_error_s") is not None
             else "–"),
            ("first step admissible", _num(a.first.admissible))]
    parts.append("<h3>First step from the optimised orbit vs the optimised trajectory</h3>"
                 + _table(rows, numeric=False))
    rows = [("start", f"{100 * a.perturb:g} % perturbation of the fixed point on the section (seed {a.seed}), "
                      "kept on the guard and the contacts"),
            ("steps", f"{sim.steps_completed} of {sim.steps}: {sim.status}"),
            ("distance to the fixed point", f"{a.distances[0]:.3e} → {a.distances[-1]:.3e}"),
            ("back on the orbit", "yes" if a.returned else ("converging (not within 5 % of the start yet)"
                                                             if a.converging else "no")),
            ("admissible", _num(sim.admissible))]
    parts.append(f"<h3>{sim.steps} steps from a perturbed start</h3>" + _table(rows, numeric=False))
    if table:
        parts.append(_table([(r["kind"], r["row"], r["domain"], f"{r['steps'][0]}..{r['steps'][-1]} "
                              f"({len(r['steps'])})", f"{r['worst']:.4g}", f"{r['bound']:g}",
                              f"{1e3 * r['duration_s']:.3f}") for r in table],
                            ["admissibility", "row", "domain", "steps", "worst", "bound", "ms violated"], False))

    # -- stability
    parts.append("<h2>Stability (Poincaré return map)</h2>")
    parts.append(f"<p>Section: the guard of the last edge before its reset. {st.dimension} coordinates: the state "
                 f"(q, dq) without <code>{_e(st.solved)}</code> (solved from the guard) and without "
                 f"{', '.join(f'<code>{_e(f)}</code>' for f in st.free) or 'no'} free coordinate(s), to which the "
                 "dynamics are invariant. Jacobian by central differences (step "
                 f"{st.step:g}) at the fixed point found by Newton's method ({st.newton_iterations} iterations, "
                 f"residual {st.residual:.1e}; the optimised state itself returns {st.start_residual:.1e} away, "
                 f"the fixed point is {st.distance_from_gait:.1e} from it). "
                 + " ".join(_e(n) + "." for n in st.notes) + "</p>")
    parts.append(_table([(k + 1, _complex(v), f"{abs(v):.4g}") for k, v in enumerate(st.eigenvalues)],
                        ["#", "eigenvalue", "|eigenvalue|"], False))
    if "stability" in figures:
        parts.append(f"<figure>{_img(figures['stability'], 'image/png', 'stability')}"
                     f"<figcaption>{_e(CAPTIONS['stability'])}</figcaption></figure>")

    # -- plots
    parts.append("<h2>Plots</h2>")
    for name in ("phase_portraits", "outputs", "torques", "contact_forces", "gait_trajectories"):
        if name in figures:
            parts.append(f"<figure>{_img(figures[name], 'image/png', name)}"
                         f"<figcaption>{_e(CAPTIONS[name])}</figcaption></figure>")

    # -- animation
    parts.append("<h2>Animation</h2>")
    if gif:
        parts.append(f"<figure>{_img(gif, 'image/gif', 'animation')}<figcaption>Stick figure from the URDF's link "
                     "frames, walking the perturbed simulation (legs coloured by physical side).</figcaption></figure>")
    else:
        parts.append("<p>No animation in this report.</p>")

    # -- solver and verification
    parts.append("<h2>Solver</h2>")
    nlp = summary.get("nlp", {}) or {}
    solve = summary.get("solve", {}) or {}
    rows = [("status", summary.get("status")), ("iterations", _num(summary.get("iterations"))),
            ("objective", _num(summary.get("objective"))),
            ("NLP", f"{nlp.get('variables')} variables, {nlp.get('constraints')} constraints, "
                    f"{nlp.get('jacobian_nnz')} Jacobian non-zeros, Hessian {nlp.get('hessian')}"),
            ("solve time", f"{_num(solve.get('wall_time_s'))} s (function evaluations "
                           f"{_num(solve.get('function_time_s'))} s)"),
            ("build wall time", f"{_num(summary.get('wall_time_s'))} s")]
    st_times = summary.get("stage_times_s") or {}
    if st_times:
        rows.append(("stages", ", ".join(f"{k} {v:.3f} s" for k, v in st_times.items())))
    parts.append(_table(rows, numeric=False))
    ver = summary.get("verification", {}) or {}
    parts.append("<h2>Verification</h2>")
    parts.append(f"<p>Every constraint re-evaluated with pinocchio + numpy: largest violation "
                 f"{_e(_num(ver.get('max_violation'), '{:.3e}'))} (tolerance {_e(_num(ver.get('tolerance')))}), "
                 f"{ver.get('n_rows', '–')} rows.</p>")
    fam = ver.get("families") or {}
    if fam:
        parts.append(_table([(k, f"{v:.3e}") for k, v in fam.items()], ["family", "max violation"], False))
    drift = ver.get("drift") or {}
    if drift:
        parts.append(_table([(k, f"{v:.3e}") for k, v in drift.items()], ["drift between nodes", "max"], False))

    # -- controller export
    parts.append("<h2>For a controller</h2><p><code>gait.yaml</code> holds the domain order, the guards and "
                 "resets, and per domain the phase variable with its range, the outputs by joint name with their "
                 "Bézier coefficients, ε and the actuated joints.</p>")
    rows = []
    for d in a.loop.domains:
        e = a.loop.edges[d.dom.index]
        rows.append((d.dom.name, f"{d.T:.4g}", f"{d.epsilon:g}", ", ".join(nm for nm, _ in d.outputs),
                     ", ".join(a.loop.mb.coordinates[j] for j in d.dom.actuated),
                     f"{e.edge.name} → {a.loop.system.domains[e.edge.target].name}"))
    parts.append(_table(rows, ["domain", "T (s)", "ε", "outputs", "actuated", "edge"], False))
    parts.append("</body></html>")
    return "\n".join(parts)


def write_report(result, a, path: str | None = None, *, gif_steps: int | None = None, fps: float = 15.0,
                 dpi: int = 80, animate: bool = True, write_gif_file: bool = True) -> str:
    """Render figures and animation and write `report.html` (default: into the result directory)."""
    import yaml

    from . import plots
    from .animation import gif_bytes, write_gif

    directory = result.directory
    path = path or os.path.join(directory, "report.html")
    figures = plots.all_figures(a, dpi)
    gif = None
    if animate and a.perturbed.segments:
        steps = gif_steps if gif_steps is not None else min(a.perturbed.steps_completed, 6)
        max_time = a.perturbed.guard_times[steps - 1] if 0 < steps <= len(a.perturbed.guard_times) else None
        if write_gif_file and directory:
            gif_path = os.path.join(directory, "animation.gif")
            write_gif(a.loop, a.perturbed, gif_path, fps=fps, max_time=max_time)
            with open(gif_path, "rb") as fh:
                gif = fh.read()
        else:
            gif = gif_bytes(a.loop, a.perturbed, fps=fps, max_time=max_time)
    gait = {}
    if directory and os.path.exists(os.path.join(directory, "gait.yaml")):
        with open(os.path.join(directory, "gait.yaml")) as fh:
            gait = yaml.safe_load(fh) or {}
    text = render(a, result.summary or {}, gait, figures, gif, f"{result.system.name}: gait report")
    atomic_write(path, text)
    return path


def post_build(pipeline, system, problem, library_path: str, x, directory: str, steps: int = 3,
               perturb: float = 0.01, seed: int = 0) -> None:
    """What `hybridc build` does after a verified gait is written: a short simulation with the stability
    analysis (`[ simulate]`), recorded in summary.json as `stability` and `simulation`, then report.html
    (`[   report]`). The gait is verified and written already: a failure here is reported (on stderr and in
    summary.json) but does not undo it."""
    import json
    import sys

    from ..compile.library import KernelLibrary
    from ..simulate.run import GaitResult, analyse, orbit_words, summary_blocks, update_summary

    with open(os.path.join(directory, "summary.json")) as fh:
        summary = json.load(fh)
    try:
        library = KernelLibrary(library_path, pipeline.kernel_info)
        result = GaitResult(system, problem, library, np.asarray(x, dtype=float), directory, summary)
        a = pipeline.stage(
            "simulate", analyse, result, steps, perturb, seed,
            note=lambda r: (f"first step {r.first_error['max_q_error']:.1e} from the optimised one; Poincaré max "
                            f"|eigenvalue| {r.stability.max_eigenvalue:.4f} "
                            f"({'stable' if r.stability.stable else 'NOT stable'}); {steps} steps from "
                            f"{100 * perturb:g} %: {'admissible' if r.perturbed.admissible else 'NOT admissible'}, "
                            f"{orbit_words(r)}"))
    except Exception as exc:  # noqa: BLE001 - reported, the verified gait stays
        msg = f"{type(exc).__name__}: {exc}"
        print(f"hybridc: warning: the closed-loop simulation failed ({msg}); the gait is written, without "
              "stability analysis or report", file=sys.stderr)
        update_summary(directory, {"stability": {"error": msg}})
        return
    result.summary = update_summary(directory, summary_blocks(a), {"simulate": pipeline.stage_times["simulate"]})
    try:
        pipeline.stage("report", lambda: write_report(result, a, gif_steps=min(2, steps), fps=12.0),
                       note=lambda p: os.path.relpath(p))
    except Exception as exc:  # noqa: BLE001 - reported, the verified gait and its analysis stay
        print(f"hybridc: warning: report.html was not written ({type(exc).__name__}: {exc})", file=sys.stderr)
        return
    result.summary = update_summary(directory, {}, {"report": pipeline.stage_times["report"]})
