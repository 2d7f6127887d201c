"""The report: every figure renders, report.html is self-contained (every image embedded and decodable), and
the command line's build, simulate and report write what they say."""
from __future__ import annotations

import base64
import io
import json
import os
import re

import numpy as np
import pytest
from PIL import Image

from hybridc.cli import main

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RABBIT = os.path.join(ROOT, "specs", "rabbit.yaml")


@pytest.fixture(scope="module")
def analysis(rabbit, rabbit_solution):
    from hybridc.simulate.run import GaitResult, analyse
    result = GaitResult(rabbit.system, rabbit.problem, rabbit.kernels, rabbit_solution.x, None, {})
    return result, analyse(result, steps=2, samples=30)


@pytest.fixture(scope="module")
def springfoot_analysis(springfoot):
    """The two-domain springfoot gait (double support, single support) and its closed-loop analysis."""
    from hybridc.compiler.library import KernelLibrary
    from hybridc.simulate.run import GaitResult, analyse
    library = KernelLibrary(springfoot.library, springfoot.kernel_info)
    result = GaitResult(springfoot.system, springfoot.problem, library, springfoot.solution.x, None, {})
    return result, analyse(result, steps=2, samples=30)


def _images(text: str) -> list:
    return re.findall(r"<img alt='([^']*)' src='data:(image/[a-z]+);base64,([A-Za-z0-9+/=]+)'>", text)


def test_report_renders_self_contained(analysis, tmp_path):
    from hybridc.report.html import report_files
    from hybridc.report.plots import ALL
    result, a = analysis
    files = report_files(result, a, {}, fps=8.0)
    assert set(files) == {"report.html", "animation.gif"}
    text = files["report.html"]
    assert text.startswith("<!DOCTYPE html>") and text.rstrip().endswith("</html>")
    imgs = _images(text)
    assert len(imgs) == text.count("<img ")  # every image is embedded
    names = {alt for alt, _, _ in imgs}
    assert names == set(ALL) | {"animation"}
    for alt, mime, data in imgs:
        im = Image.open(io.BytesIO(base64.b64decode(data)))
        assert im.format == {"image/png": "PNG", "image/gif": "GIF"}[mime], alt
        assert im.size[0] > 200 and im.size[1] > 150
    gif = Image.open(io.BytesIO(base64.b64decode(next(d for alt, _, d in imgs if alt == "animation"))))
    assert gif.n_frames > 5
    assert "http://" not in text and "https://" not in text
    assert f"{a.stability.max_eigenvalue:.4f}" in text
    # the 3-D viewer's data (tests/test_viewer.py): a frame per 1/25 s of six steps, the five links in each
    from hybridc.report.viewer import unpack
    viewer = json.loads(unpack(re.search(r"id='hybridc-viewer-data'>([A-Za-z0-9+/=]+)<", text).group(1)))
    (gait,) = viewer["tracks"]
    assert gait["frames"] == len(gait["poses"]) == int(6 * a.loop.period * 25 + 0.5) + 1
    assert len(viewer["links"]) == 5 and {len(p) for p in gait["poses"]} == {7 * 5}


def test_report_shows_the_domains_and_their_contacts(springfoot_analysis):
    """A two-domain gait's report: the contact timeline (the stance foot on the ground all cycle, the rear foot in
    double support only) and the table of the domains in cycle order with their contacts, guards and resets."""
    from hybridc.report.html import report_files
    from hybridc.report.plots import contact_rows
    result, a = springfoot_analysis
    ds, ss = (d.T for d in a.loop.domains)
    rows = [(foot, point, [(t0, t1, c.name) for t0, t1, c in bars]) for foot, point, bars in contact_rows(a.loop)]
    assert rows == [("right_foot", "right_foot", [(0.0, ds + ss, "stance_foot")]),
                    ("left_foot", "left_foot", [(0.0, ds, "swing_foot")])]

    text = report_files(result, a, {}, animate=False)["report.html"]
    timeline = next(d for alt, _, d in _images(text) if alt == "contact_timeline")
    assert Image.open(io.BytesIO(base64.b64decode(timeline))).size[0] > 200
    assert "over one cycle &#39;right&#39; is the stance leg" in text
    table = text.split("<h2>Domains</h2>", 1)[1].split("</table>", 1)[0]
    cells = [re.findall(r"<td>(.*?)</td>", row) for row in re.findall(r"<tr>(.*?)</tr>", table)[1:]]
    assert [(c[0], c[2]) for c in cells] == [
        ("double_support", "stance_foot (flat) on right_foot, swing_foot (flat) on left_foot"),
        ("single_support", "stance_foot (flat) on right_foot")]
    assert cells[0][3:5] == ["lift_off: swing_foot normal force falls to 0 → single_support", "no impact"]
    assert cells[1][3:5] == ["strike: left_foot.z falls to 0 → double_support",
                             "plastic impact; relabel left_hip ↔ right_hip, left_knee ↔ right_knee, left_ankle ↔ "
                             "right_ankle, left_spring ↔ right_spring; BasePosX free"]


def test_report_escapes_names_and_paths(analysis):
    """Text from the spec reaches the page as text: a domain name or a spec path with HTML's special characters
    is escaped."""
    from hybridc.report.html import render
    _, a = analysis
    dom = a.loop.domains[0].dom
    name, dom.name = dom.name, "stance<x>&"
    try:
        text = render(a, {"spec": "specs/<y> & 'z'.yaml"}, {}, {}, None, "<t>")
    finally:
        dom.name = name
    assert "<x>" not in text and "<y>" not in text and "<t>" not in text
    assert text.count("stance&lt;x&gt;&amp;") >= 3  # period, gains, controller table
    assert "specs/&lt;y&gt; &amp; &#39;z&#39;.yaml" in text and "<title>&lt;t&gt;</title>" in text


def test_stick_figure_follows_the_links(rabbit, analysis):
    """Segments join the URDF's link frames: thigh and shin 0.4 m each, the torso drawn to twice its COM."""
    from hybridc.report.animation import StickFigure
    fig = StickFigure(rabbit.system.model, rabbit.system.points)
    segs, pts = fig.drawing(np.zeros(rabbit.system.model.n))
    lengths = sorted(round(float(np.linalg.norm(b - a)), 6) for a, b, _ in segs)
    assert lengths.count(0.4) == 4 and 0.48 in lengths
    assert np.allclose(pts["right_foot"], [0, 0, -0.8])


def test_build_simulate_report_commands(rabbit, tmp_path, capsys):
    """`hybridc build` ends with the simulate and report stages and records the stability in summary.json;
    `hybridc simulate` and `hybridc report` work on its result directory."""
    build = os.path.dirname(os.path.dirname(rabbit.library))  # compiled objects cached there already
    out = tmp_path / "res"
    assert main(["build", RABBIT, "--out", str(out), "--build-dir", build]) == 0
    text = capsys.readouterr().out
    assert re.search(r"\[ simulate\] +[0-9.]+ s  first step", text), text
    assert re.search(r"\[   report\] +[0-9.]+ s", text), text
    summary = json.loads((out / "summary.json").read_text())
    st = summary["stability"]
    assert 0.0 < st["max_eigenvalue"] < 1.0 and st["stable"] and st["dimension"] == 12
    assert len(st["eigenvalues"]) == 12
    assert {"simulate", "report"} <= set(summary["stage_times_s"])
    assert summary["simulation"]["first_step"]["max_q_error"] < 1e-3
    assert (out / "report.html").exists() and (out / "animation.gif").exists()

    assert main(["simulate", str(out), "--steps", "3", "--build-dir", build]) == 0
    text = capsys.readouterr().out
    assert "Poincaré map on the guard (12 coordinates" in text and "3/3 steps" in text
    data = np.load(out / "simulation.npz")
    assert data["guard_states"].shape == (3, 14)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["simulation"]["perturbed"]["steps"] == 3

    os.remove(out / "report.html")
    # with MuJoCo too: its steps in summary.json, mujoco.npz and the report
    assert main(["report", str(out), "--steps", "2", "--no-animation", "--engine", "mujoco", "--build-dir", build]) == 0
    text = capsys.readouterr().out
    assert "MuJoCo: 2/2 steps, completed" in text and "wrote" in text
    html = (out / "report.html").read_text()
    assert len(_images(html)) == html.count("<img ") == 8  # the figures, without the animation
    assert "<h2>MuJoCo</h2>" in html and "Walks 2 of 2 steps without falling." in html
    mj = json.loads((out / "summary.json").read_text())["mujoco"]
    assert mj["steps_completed"] == 2 and len(mj["records"]) == 2 and mj["settings"]["timestep_s"] == 0.0005
    assert np.load(out / "mujoco.npz")["q"].shape[1] == 7


def test_simulate_a_directory_that_is_not_a_result(tmp_path, capsys):
    assert main(["simulate", str(tmp_path)]) == 1
    assert "is not a result directory" in capsys.readouterr().err


def test_report_draws_the_footprints_and_warns_of_crossed_feet(analysis, monkeypatch):
    """The top view of the footprints is a figure of the report; a footstep with a negative width puts a warning
    line above the gait's table and marks the width."""
    from hybridc.gait.footsteps import Footstep
    from hybridc.report import html
    from hybridc.report.plots import ALL, footprint_view, png

    assert "footprints" in ALL
    _, a = analysis
    assert len(png(footprint_view(a))) > 5000
    crossed = [Footstep("left_strike", "right_stance", np.zeros(3), np.array([0.3, -0.04, 0.0]), 0.3, -0.04)]
    monkeypatch.setattr(html, "footsteps", lambda *args: crossed)
    text = html.render(a, {}, {}, {"footprints": b"png"}, None, "t")
    assert "alt='footprints'" in text
    gait = text.split("<h2>The gait</h2>", 1)[1].split("<table>", 1)[0]
    assert "The feet cross at left_strike: the landing foot is 0.04 m on the stance foot&#39;s other side" in gait
    assert "-0.04 m (the feet cross)" in text
