"""Figures of a simulated gait (matplotlib, PNG): the contact timeline of the cycle, phase portraits as in Fig. 10
of the paper, outputs, torques, contact forces, the optimised joint trajectories, and the Poincaré eigenvalues.

Every function takes the analysis of `hybridc.simulate.run` and returns a matplotlib Figure (no pyplot state);
`png` turns one into bytes.
"""
from __future__ import annotations

import io

import numpy as np
from matplotlib.figure import Figure
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.ticker import MaxNLocator, NullLocator

from ..gait import footsteps
from ..simulate.closed_loop import contact_blocks
from .html import contact_label

DOMAIN_COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22"]
CONTACT_COLORS = {"planar": "#8fb3d9", "line": "#c3d8ee", "point": "#e6eef8"}  # a sole, an edge, a point


def png(fig: Figure, dpi: int = 90) -> bytes:
    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def _layout(fig: Figure, rows: int, height: float) -> None:
    """Fixed margins (the constrained layout engine costs as much as drawing the figure)."""
    total = height * rows + 0.5
    fig.set_size_inches(fig.get_size_inches()[0], total)
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.55 / total, top=1.0 - 0.55 / total, hspace=0.55,
                        wspace=0.3)


def _ticks(ax) -> None:
    """Few ticks: each tick is several artists, and they are most of the drawing time."""
    ax.xaxis.set_major_locator(MaxNLocator(5))
    ax.yaxis.set_major_locator(MaxNLocator(5))
    ax.tick_params(labelsize=8)


def _grid(n: int, cols: int = 3, width: float = 11.0, height: float = 3.0):
    cols = max(1, min(cols, n))
    rows = (n + cols - 1) // cols
    fig = Figure(figsize=(width, height * rows))
    _layout(fig, rows, height)
    axes = [fig.add_subplot(rows, cols, k + 1) for k in range(n)]
    for ax in axes:
        _ticks(ax)
    return fig, axes


def _color(k: int) -> str:
    return DOMAIN_COLORS[k % len(DOMAIN_COLORS)]


def domain_spans(loop) -> list:
    """[(start, end, Domain)] of one cycle of the optimised gait, in cycle order."""
    spans, t = [], 0.0
    for d in loop.domains:
        spans.append((t, t + d.T, d))
        t += d.T
    return spans


def foot_of(mb, link: str) -> str:
    """The link of the body that `link` is fixed to (right_foot for a sole, toe or heel frame on it)."""
    body = mb.links[link].joint if link in mb.links else None
    return next((name for name, ln in mb.links.items() if ln.joint == body), link)


def contact_rows(loop) -> list:
    """[(foot, point, [(start, end, contact)])]: one row per contact point over one cycle of the optimised gait,
    the rows of a foot together; a contact held through consecutive domains is one bar."""
    rows = {}
    for t0, t1, d in domain_spans(loop):
        for c in d.dom.contacts:
            bars = rows.setdefault((foot_of(loop.mb, c.point.link), c.point.name), [])
            if bars and bars[-1][2].name == c.name and abs(bars[-1][1] - t0) < 1e-12:
                bars[-1] = (bars[-1][0], t1, c)
            else:
                bars.append((t0, t1, c))
    feet = list(dict.fromkeys(foot for foot, _ in rows))
    return [(foot, point, bars) for (foot, point), bars in sorted(rows.items(), key=lambda r: feet.index(r[0][0]))]


def portrait_joints(loop, limit: int = 6) -> list:
    """Default joints of the phase portraits: the unactuated base rotations (e.g. torso pitch), passive joints
    (e.g. springs), then the actuated joints of the first domain."""
    mb = loop.mb
    actuated = set(loop.domains[0].dom.actuated)
    rot = [i for i, j in enumerate(mb.joints) if j.kind == "revolute" and i not in actuated
           and i not in loop.free and mb.coordinates[i].startswith("Base")]
    passive = [i for i, j in enumerate(mb.joints) if i not in actuated and i not in rot and i not in loop.free
               and not mb.coordinates[i].startswith("Base")]  # e.g. a passive spring
    return (rot + passive + sorted(actuated))[:limit]


def _joined(parts) -> np.ndarray:
    """Arrays joined with NaN rows between them: one line artist for many pieces."""
    out = []
    for p in parts:
        p = np.asarray(p, dtype=float)
        out += [p, np.full((1,) + p.shape[1:], np.nan)]
    return np.concatenate(out) if out else np.zeros((0,))


def phase_portraits(a, joints=None) -> Figure:
    """dq vs q of chosen joints over the perturbed simulation: ▲ start, dashed jumps at resets, ◇ before and
    ○ after each domain switch (the paper's Fig. 10)."""
    loop, sim = a.loop, a.perturbed
    joints = portrait_joints(loop) if joints is None else [loop.mb.index(j) if isinstance(j, str) else j
                                                           for j in joints]
    fig, axes = _grid(len(joints))
    nominal = a.first.segments
    domains = sorted({seg.domain for seg in sim.segments})
    trs = sim.transitions
    for ax, j in zip(axes, joints):
        if nominal:
            ax.plot(_joined([s.q[:, j] for s in nominal]), _joined([s.dq[:, j] for s in nominal]), color="0.75",
                    lw=3, zorder=1)
        for k in domains:
            segs = [s for s in sim.segments if s.domain == k]
            ax.plot(_joined([s.q[:, j] for s in segs]), _joined([s.dq[:, j] for s in segs]), color=_color(k),
                    lw=1, zorder=2, label=loop.domains[k].dom.name)
        if trs:
            ax.plot(_joined([[t.q_minus[j], t.q_plus[j]] for t in trs]),
                    _joined([[t.dq_minus[j], t.dq_plus[j]] for t in trs]), "k--", lw=0.7, zorder=2)
            ax.plot([t.q_minus[j] for t in trs], [t.dq_minus[j] for t in trs], "D", ms=4, mfc="none", mec="k",
                    zorder=3)
            ax.plot([t.q_plus[j] for t in trs], [t.dq_plus[j] for t in trs], "o", ms=4, mfc="none",
                    mec="tab:blue", zorder=3)
        if sim.segments:
            s0 = sim.segments[0]
            ax.plot(s0.q[0, j], s0.dq[0, j], "^", color="red", ms=8, zorder=4)
        name = loop.mb.coordinates[j]
        ax.set_xlabel(f"{name} (q)")
        ax.set_ylabel(f"d/dt {name}")
        ax.grid(alpha=0.3)
    fig.suptitle(f"Phase portraits: {sim.steps_completed} steps from a {100 * a.perturb:g} % perturbation "
                 "(grey: optimised orbit, ▲ start, dashed: reset jumps, ◇ before / ○ after a reset)")
    return fig


def _by_domain(segments, k):
    return [s for s in segments if s.domain == k]


def outputs(a) -> Figure:
    """Actual and desired outputs y^a and y^d(τ) along the perturbed simulation."""
    loop, sim = a.loop, a.perturbed
    names = []
    for d in loop.domains:
        for nm, _ in d.outputs:
            if nm not in names:
                names.append(nm)
    fig, axes = _grid(max(len(names), 1), cols=2, height=2.4)
    for ax, nm in zip(axes, names):
        for k, d in enumerate(loop.domains):
            idx = [o for o, _ in d.outputs]
            segs = _by_domain(sim.segments, k)
            if nm not in idx or not segs:
                continue
            j = idx.index(nm)
            t = _joined([s.t for s in segs])
            ax.plot(t, _joined([s.y_desired[:, j] for s in segs]), color="0.6", lw=2.5)
            ax.plot(t, _joined([s.y_actual[:, j] for s in segs]), color=_color(k), lw=1)
        ax.set_title(nm, fontsize=10)
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
    fig.suptitle("Outputs: actual (coloured by domain) and desired y^d(τ) (grey)")
    return fig


def torques(a) -> Figure:
    """Joint torques of the perturbed simulation against the spec's limits; the optimised gait in grey."""
    loop, sim = a.loop, a.perturbed
    joints = []
    for d in loop.domains:
        for i in d.dom.actuated:
            if i not in joints:
                joints.append(i)
    fig, axes = _grid(max(len(joints), 1), cols=2, height=2.4)
    for ax, j in zip(axes, joints):
        lo = hi = None
        for k, d in enumerate(loop.domains):
            if j not in d.dom.actuated:
                continue
            c = d.dom.actuated.index(j)
            first = _by_domain(a.first.segments, k)
            segs = _by_domain(sim.segments, k)
            if first:
                ax.plot(_joined([s.t for s in first]), _joined([s.u[:, c] for s in first]), color="0.7", lw=2.5)
            if segs:
                ax.plot(_joined([s.t for s in segs]), _joined([s.u[:, c] for s in segs]), color=_color(k), lw=1)
            lo, hi = d.u_lower[c], d.u_upper[c]
        for b in (lo, hi):
            if b is not None and np.isfinite(b):
                ax.axhline(b, color="red", ls="--", lw=1)
        ax.set_title(f"u[{loop.mb.coordinates[j]}] (N m)", fontsize=10)
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
    fig.suptitle("Torques (limits dashed red; first optimised step grey)")
    return fig


def contact_forces(a) -> Figure:
    """Normal and tangential force of every contact, and the friction use |λt|/λn against μ."""
    loop, sim = a.loop, a.perturbed
    keys = []
    for d in loop.domains:
        for c, *_ in contact_blocks(d.dom):
            if (d.dom.index, c.name) not in keys:
                keys.append((d.dom.index, c.name))
    fig, axes = _grid(max(2 * len(keys), 1), cols=2, height=2.6)
    for k, (di, cname) in enumerate(keys):
        axf, axr = axes[2 * k], axes[2 * k + 1]
        mu = None
        d = loop.domains[di]
        segs = _by_domain(sim.segments, di)
        for c, off, size, normal, tangential in contact_blocks(d.dom):
            if c.name != cname or not segs:
                continue
            mu = c.friction
            t = _joined([s.t for s in segs])
            lam = _joined([s.lam for s in segs])
            lam_n = lam[:, normal]
            lam_t = np.linalg.norm(lam[:, tangential], axis=1) if tangential else 0 * lam_n
            axf.plot(t, lam_n, color="tab:blue", lw=1, label="normal")
            for j in tangential:
                axf.plot(t, lam[:, j], color="tab:orange", lw=1, label="tangential")
            with np.errstate(invalid="ignore", divide="ignore"):
                ratio = np.where(lam_n > 1e-6, lam_t / np.maximum(lam_n, 1e-6), np.nan)
            axr.plot(t, ratio, color=_color(di), lw=1)
        name = f"{loop.domains[di].dom.name}: {cname}"
        axf.set_title(f"{name} force (N)", fontsize=10)
        axf.axhline(0, color="k", lw=0.5)
        h, lab = axf.get_legend_handles_labels()
        uniq = dict(zip(lab, h))
        axf.legend(uniq.values(), uniq.keys(), fontsize=8, loc="best")
        if mu is not None:
            axr.axhline(mu, color="red", ls="--", lw=1, label=f"μ = {mu:g}")
            axr.legend(fontsize=8, loc="upper left")
        axr.set_title(f"{name} friction use |λt|/λn (margin to μ)", fontsize=10)
        for ax in (axf, axr):
            ax.set_xlabel("t (s)")
            ax.grid(alpha=0.3)
    fig.suptitle("Contact forces along the perturbed simulation")
    return fig


def gait_trajectories(a) -> Figure:
    """The optimised joint trajectories over one period, nodes marked, domain switches as vertical lines; the
    simulated first step dashed on top."""
    loop = a.loop
    mb = loop.mb
    coords = [i for i in range(mb.n) if i not in loop.free]
    fig, axes = _grid(len(coords), cols=3, height=2.3)
    spans = domain_spans(loop)
    for k, (t_start, _, d) in enumerate(spans):
        qi, _ = loop.gait_trajectory(k)
        t_nodes = d.T * np.arange(d.dom.nodes) / d.dom.intervals
        tt = np.linspace(0, d.T, 200)
        qq = qi(tt)
        for ax, j in zip(axes, coords):
            ax.plot(t_start + tt, qq[:, j], color=_color(k), lw=1.5)
            ax.plot(t_start + t_nodes, d.nodes_q[:, j], ".", color=_color(k), ms=3)
    starts = [(t0, d.dom.name) for t0, _, d in spans]
    t_start = spans[-1][1]
    for ax, j in zip(axes, coords):
        if a.first.segments:
            ax.plot(_joined([s.t for s in a.first.segments]), _joined([s.q[:, j] for s in a.first.segments]),
                    "k--", lw=0.8)
    for ax, j in zip(axes, coords):
        for ts, name in starts[1:]:
            ax.axvline(ts, color="0.4", lw=0.8, ls=":")
        ax.axvline(t_start, color="0.4", lw=0.8, ls=":")
        ax.set_title(mb.coordinates[j], fontsize=10)
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
    labels = ", ".join(f"{name} from {ts:.3f} s" for ts, name in starts)
    fig.suptitle(f"Optimised gait per domain ({labels}; switches dotted); simulated first step dashed")
    return fig


def contact_timeline(a) -> Figure:
    """Which contacts are on the ground, and when, over one cycle of the optimised gait: a row per contact point,
    grouped by foot, a bar per contact (name and type); domains shaded and named on top, the switches as vertical
    lines (solid: an impact, dotted: none) with their times on the time axis."""
    loop = a.loop
    rows, spans = contact_rows(loop), domain_spans(loop)
    labels = [foot if point == foot else f"{foot}: {point}" for foot, point, _ in rows]
    height = 0.45 * len(rows) + 1.6
    fig = Figure(figsize=(11, height))
    fig.subplots_adjust(left=0.04 + 0.0065 * max(map(len, labels), default=0), right=0.97, bottom=0.5 / height,
                        top=1.0 - 0.75 / height)
    ax = fig.add_subplot(1, 1, 1)
    ax.tick_params(labelsize=8)
    top = ax.get_xaxis_transform()  # x in data, y in axes
    for k, (t0, t1, d) in enumerate(spans):
        ax.axvspan(t0, t1, color=_color(k), alpha=0.12, lw=0)
        ax.text(0.5 * (t0 + t1), 1.01, d.dom.name, transform=top, ha="center", va="bottom", fontsize=8,
                color=_color(k))
        ax.axvline(t1, color="0.3", lw=1, ls="-" if loop.edges[k].edge.impact else ":")
    for i, (foot, point, bars) in enumerate(rows):
        y = len(rows) - 1 - i
        for t0, t1, c in bars:
            ax.barh(y, t1 - t0, left=t0, height=0.6, color=CONTACT_COLORS.get(c.type, "0.8"), edgecolor="0.2",
                    lw=0.6)
            ax.text(0.5 * (t0 + t1), y, contact_label(c), ha="center", va="center", fontsize=7, clip_on=True)
        if i and rows[i - 1][0] != foot:
            ax.axhline(y + 0.5, color="0.5", lw=0.8)
    ax.set_yticks(range(len(rows) - 1, -1, -1), labels)
    ax.set_ylim(-0.6, len(rows) - 0.4)
    ticks = [0.0] + [t1 for _, t1, _ in spans]
    ax.set_xticks(ticks, [f"{t:.3g}" for t in ticks])
    ax.set_xlim(0.0, ticks[-1])
    ax.set_xlabel("t (s) at the domain switches", fontsize=8)
    stance = [f for f in dict.fromkeys(r[0] for r in rows)
              if all(any(foot_of(loop.mb, c.point.link) == f for c in d.dom.contacts) for d in loop.domains)]
    fig.suptitle(f"Contacts over one cycle of the optimised gait ({ticks[-1]:.3f} s), in the model's names"
                 + (f"; on the ground all cycle (the stance leg): {', '.join(stance)}" if stance else ""),
                 fontsize=10)
    return fig


SIDE_COLORS = {1: "tab:blue", -1: "tab:red", 0: "0.35"}  # left, right, on the mid-plane
SIDE_NAMES = {1: "left foot", -1: "right foot", 0: "foot on the mid-plane"}
CONTACT_MARKERS = {"planar": "s", "line": "D", "point": "o"}


def footprint_cycles(loop, steps: int = 6) -> int:
    """Cycles enough to show about `steps` landings (two at least, so that every step of a cycle is drawn)."""
    per_cycle = max(1, len(footsteps.landings(footsteps.footprints(loop.system, loop.problem, loop.x, 1))))
    return max(2, -(-steps // per_cycle) + 1)


def footprint_view(a, steps: int = 6) -> Figure:
    """Top view (x-y) of where the feet land over several steps of the optimised periodic gait: the cycles laid
    end to end through each edge's relabelling (its mirror) and free coordinates; landings numbered and joined
    in order, coloured by physical side, the contact points held in between lighter; the base's path."""
    loop = a.loop
    system, problem, x = loop.system, loop.problem, loop.x
    cycles = footprint_cycles(loop, steps)
    prints = footsteps.footprints(system, problem, x, cycles)
    events = footsteps.landings(prints)
    steps_of_cycle = footsteps.footsteps(system, problem, x)
    fig = Figure(figsize=(11, 4.2))
    fig.subplots_adjust(left=0.07, right=0.98, bottom=0.13, top=0.86)
    ax = fig.add_subplot(1, 1, 1)
    _ticks(ax)
    base = footsteps.base_path(system, problem, x, cycles)
    ax.plot(base[:, 0], base[:, 1], color="0.6", lw=1, ls="--", label="base (its origin)")
    for p in prints:
        ax.plot(p.position[0], p.position[1], CONTACT_MARKERS.get(p.type, "o"), ms=5, mfc="none",
                mec=SIDE_COLORS[p.side], alpha=0.5)
    if events:
        path = np.array([pos for _, pos in events])
        ax.plot(path[:, 0], path[:, 1], color="0.3", lw=0.8)
    for k, (p, pos) in enumerate(events):
        ax.plot(pos[0], pos[1], CONTACT_MARKERS.get(p.type, "o"), ms=9, color=SIDE_COLORS[p.side])
        ax.annotate(str(k + 1), pos[:2], textcoords="offset points", xytext=(6, 6), fontsize=8)
    for side in sorted({p.side for p in prints}, reverse=True):
        ax.plot([], [], "o", color=SIDE_COLORS[side], label=SIDE_NAMES[side])
    ax.legend(fontsize=8, loc="best")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.set_xlabel("x (m), the direction of walking")
    ax.set_ylabel("y (m), left")
    figs = footsteps.figures(steps_of_cycle)
    width = f", width {figs['step_width_m']:.3f} m" if figs["step_width_m"] is not None else ""
    length = f"step length {figs['step_length_m']:.3f} m{width}" if steps_of_cycle else "no foot lands"
    title = f"Footprints over {len(events)} landings (top view, numbered in order): {length}"
    if figs["feet_crossed"]:
        title += ". The feet cross: a landing foot is on the stance foot's other side"
    ax.set_title(title, fontsize=10, color="tab:red" if figs["feet_crossed"] else "black")
    return fig


def stability(a) -> Figure:
    """Eigenvalues of the Poincaré map's Jacobian with the unit circle; distance to the fixed point per step."""
    fig = Figure(figsize=(11, 4))
    fig.subplots_adjust(left=0.06, right=0.98, bottom=0.13, top=0.9, wspace=0.25)
    ax = fig.add_subplot(1, 2, 1)
    _ticks(ax)
    th = np.linspace(0, 2 * np.pi, 200)
    ax.plot(np.cos(th), np.sin(th), color="0.5", lw=1)
    ev = a.stability.eigenvalues
    ax.plot(ev.real, ev.imag, "x", color="tab:red", ms=8)
    ax.set_aspect("equal")
    ax.set_xlim(-1.2, 1.2)
    ax.set_ylim(-1.2, 1.2)
    ax.grid(alpha=0.3)
    ax.set_title(f"Eigenvalues of DP ({a.stability.dimension} coordinates), max |λ| = "
                 f"{a.stability.max_eigenvalue:.3f}", fontsize=10)
    ax2 = fig.add_subplot(1, 2, 2)
    ax2.xaxis.set_major_locator(MaxNLocator(6, integer=True))
    ax2.tick_params(labelsize=8)
    d = np.maximum(np.array(a.distances), 1e-16)
    ax2.semilogy(np.arange(len(d)), d, "o-", ms=3)
    if len(d) > 1 and a.stability.max_eigenvalue > 0:
        k = np.arange(len(d))
        ax2.semilogy(k, d[0] * a.stability.max_eigenvalue ** k, "--", color="0.5", lw=1,
                     label="max |λ|^k from the start")
        ax2.legend(fontsize=8)
    ax2.set_xlabel("step")
    ax2.set_ylabel("max |ξ - ξ*| on the section")
    ax2.yaxis.set_minor_locator(NullLocator())
    ax2.grid(alpha=0.3)
    ax2.set_title("Return to the orbit from the perturbed start", fontsize=10)
    return fig


ALL = {
    "contact_timeline": contact_timeline,
    "footprints": footprint_view,
    "phase_portraits": phase_portraits,
    "outputs": outputs,
    "torques": torques,
    "contact_forces": contact_forces,
    "gait_trajectories": gait_trajectories,
    "stability": stability,
}


def all_figures(a, dpi: int = 80) -> dict:
    """name -> PNG bytes of every figure."""
    return {name: png(fn(a), dpi) for name, fn in ALL.items()}
