"""report.html of a sweep: its figures plotted against the varied parameter (a line per value of the second
key on a grid), failed points marked with a red cross on the axis, and a table of every point. One
self-contained page (images embedded), rendered from templates/sweep.html.j2."""
from __future__ import annotations

import time

import numpy as np
from matplotlib import colormaps

from ..report.html import _ENV, _figure, _num
from ..report.plots import _grid, png

PANELS = (("cost_of_transport", "mechanical cost of transport"), ("peak_torque_Nm", "peak |torque| (N m)"),
          ("period_s", "period (s)"), ("step_length_m", "step length (m)"),
          ("max_eigenvalue", "Poincaré max |eigenvalue|"), ("iterations", "IPOPT iterations"))


def _lines(grid):
    """(label, [points along the first key]) per value of the second key; one line for a 1-D sweep."""
    if len(grid.varies) == 1:
        return [(None, [(i,) for i in range(grid.shape[0])])]
    second = grid.varies[1]
    return [(f"{second.key} = {v:.4g}", [(i, j) for i in range(grid.shape[0])])
            for j, v in enumerate(second.values)]


def _plot(ax, library, value_of, title: str, lines=None, color=None, label=None, mark_failed=True) -> None:
    """value_of(row) against the first key, a line per entry of `lines` (default `_lines`); failed points of
    those lines marked."""
    grid, rows = library.grid, library.rows
    x_of = grid.varies[0].values
    lines = lines or _lines(grid)
    colors = [color] if color else colormaps["viridis"](np.linspace(0.0, 0.85, len(lines)))
    for (name, points), c in zip(lines, colors):
        ys = [value_of(rows[p]) if p in rows and rows[p]["status"] == "solved" else None for p in points]
        ax.plot([x_of[p[0]] for p in points], [np.nan if y is None else y for y in ys], "o-", ms=3, lw=1.2,
                color=c, label=label or name)
    on_lines = {p for _, points in lines for p in points}
    failed = [x_of[p[0]] for p in library.failed if p in on_lines]
    if failed and mark_failed:  # on the axis: a failed point has no value to plot
        ax.plot(failed, [0.04] * len(failed), "x", color="#d62728", ms=8, mew=2, label="failed",
                transform=ax.get_xaxis_transform(), clip_on=False)
    pad = 0.04 * (x_of.max() - x_of.min() or 1.0)
    ax.set_xlim(x_of.min() - pad, x_of.max() + pad)  # the whole range, whatever a panel has values for
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(grid.varies[0].key, fontsize=8)


def figures(library) -> dict:
    """{name: PNG}: the gait's figures, and per domain the Bézier coefficients of each output (on a grid, at
    the seed's value of the second key)."""
    grid = library.grid
    fig, axes = _grid(len(PANELS))
    for ax, (key, title) in zip(axes, PANELS):
        _plot(ax, library, lambda r, k=key: r.get(k), title)
    if any(axes[0].get_legend_handles_labels()[1]):
        axes[0].legend(fontsize=7)
    out = {"figures": png(fig)}
    solved = [r for r in library.rows.values() if r["status"] == "solved" and r.get("domains")]
    if not solved:
        return out
    seed_line = _lines(grid)[0 if len(grid.varies) == 1 else grid.seed[1]]
    for dom, d in solved[0]["domains"].items():
        names = list(d["alpha"])
        fig, axes = _grid(len(names))
        for ax, name in zip(axes, names):
            for j in range(len(d["alpha"][name])):
                _plot(ax, library, lambda r, o=name, k=j: r["domains"][dom]["alpha"][o][k], f"{dom}: α of {name}",
                      lines=[seed_line], color=f"C{j}", label=f"α{j}", mark_failed=j == 0)
        axes[0].legend(fontsize=7, ncol=2)
        out[f"alpha {dom}"] = png(fig)
    return out


def report_html(library, doc: dict) -> str:
    grid = library.grid
    images = figures(library)
    caption = ("Failed points are red crosses on the axis." +
               (f" A line per value of {grid.varies[1].key}." if len(grid.varies) == 2 else ""))
    plots = [_figure(images["figures"], "image/png", "figures", "The gait's figures against "
                     f"{grid.varies[0].key}. {caption}")]
    for name, data in images.items():
        if name.startswith("alpha "):
            note = "" if len(grid.varies) == 1 else f" at {grid.varies[1].key} = {grid.varies[1].values[grid.seed[1]]:.4g}"
            plots.append(_figure(data, "image/png", name, f"Bézier coefficients α of each output of {name[6:]}, "
                                 f"one line per coefficient{note}."))
    header = ["point", *[v.key for v in grid.varies], "status", "start", "iterations", "solve (s)", "objective",
              "CoT", "period (s)", "step (m)", "width (m)", "speed (m/s)", "peak torque (N m)", "max |eig|"]
    table = []
    for e in doc["points"]:
        table.append([e["index"], *[_num(e["values"][v.key]) for v in grid.varies], e["status"], e.get("start", "–"),
                      _num(e.get("iterations")), _num(e.get("solve_time_s"), "{:.2f}"), _num(e.get("objective")),
                      _num(e.get("cost_of_transport")), _num(e.get("period_s")), _num(e.get("step_length_m")),
                      _num(e.get("step_width_m")), _num(e.get("speed_mps")), _num(e.get("peak_torque_Nm")),
                      _num(e.get("max_eigenvalue"))])
    if any(e.get("robustness") for e in doc["points"]):  # figures measured on the points (docs/sweep.md)
        header.append("robustness in MuJoCo")
        for row, e in zip(table, doc["points"]):
            row.append(", ".join(f"{k} {_num(v['value'])} {v['unit']}" for k, v in (e.get("robustness") or {}).items())
                       or "–")
    t = doc["times_s"]
    return _ENV.get_template("sweep.html.j2").render(
        title=f"{doc['name']}: a library of {len(grid)} gaits", spec=doc["spec"],
        generated=time.strftime("%Y-%m-%d %H:%M"), solved=doc["solved"], failed=doc["failed"], total=len(grid),
        varies=[f"{v.key} from {v.start:g} to {v.stop:g} in {v.count} points" for v in grid.varies],
        seed=doc["seed"], warm=doc["warm_start"], where=doc["ran"],
        times=f"compile {t['compile_s']:.1f} s, workers {t.get('start_workers_s', 0):.1f} s, points "
              f"{t.get('points_s', 0):.1f} s", plots=plots, header=header, table=table,
        failures=[(e["index"], e.get("failure") or "") for e in doc["points"] if e["status"] == "failed"])
