"""report.html's 3-D viewer: its data (links, shapes, poses over several steps through the relabellings, contacts)
is consistent with the robot and the gait; the page carries the data and the vendored three.js; the mirror of a
3-D relabelling puts every link back in place; and, where a Chromium is on PATH, the page draws the robot and
the time slider moves it (skipped elsewhere: a machine without Chromium, as CI's may be)."""
from __future__ import annotations

import io
import json
import os
import re
import shutil
import subprocess

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def loop(rabbit, rabbit_solution):
    from hybridc.simulate.closed_loop import ClosedLoop
    return ClosedLoop(rabbit.system, rabbit.problem, rabbit.kernels, rabbit_solution.x)


@pytest.fixture(scope="module")
def data(loop):
    from hybridc.report.viewer import viewer_data
    return viewer_data(loop, steps=4, fps=25.0)


def _pose(track, frame: int, link: int):
    row = np.asarray(track["poses"][frame][7 * link:7 * link + 7])
    return row[:3], Rotation.from_quat(row[3:])


def test_viewer_data_follows_the_gait(loop, data):
    """RABBIT: five links (torso, thighs, shins) as capsules from the joint origins; frames at 25 per second over
    four steps; unit quaternions; the contact on the physical foot that stands, the legs taking turns (the
    relabelling at every impact), each foot one step length ahead of the last, the normal force the weight on
    average."""
    names = [link["name"] for link in data["links"]]
    assert sorted(names) == ["left_shin", "left_thigh", "right_shin", "right_thigh", "torso"]
    thigh = data["links"][names.index("left_thigh")]["shapes"]
    assert [s["type"] for s in thigh] == ["capsule", "sphere"] and thigh[0]["b"] == [0.0, 0.0, -0.4]
    torso = data["links"][names.index("torso")]["shapes"][0]
    assert torso["type"] == "capsule" and torso["r"] > thigh[0]["r"]  # through the torso's COM

    period = sum(d.T for d in loop.domains)
    track = data["tracks"][0]
    assert len(data["tracks"]) == 1 and track["kind"] == "gait"
    assert track["frames"] == int(np.floor(4 * period * 25 + 0.5)) + 1
    assert abs(data["duration"] - (track["frames"] - 1) / 25) < 1e-9
    assert all(len(p) == 7 * len(names) for p in track["poses"])
    assert len(track["contacts"]) == len(track["domain"]) == len(track["step"]) == track["frames"]
    quats = np.array([p[7 * k + 3:7 * k + 7] for p in track["poses"] for k in range(len(names))])
    assert np.allclose(np.linalg.norm(quats, axis=1), 1.0, atol=2e-4)

    stance = {}
    for f in range(track["frames"]):
        (contact,) = track["contacts"][f]
        foot = {}
        for shin in ("left_shin", "right_shin"):
            p, r = _pose(track, f, names.index(shin))
            foot[shin] = np.linalg.norm(p + r.apply([0.0, 0.0, -0.4]) - contact[:3])
        leg = min(foot, key=foot.get)
        assert foot[leg] < 2e-3 and abs(contact[2]) < 1e-3  # on the ground, at the end of a shin
        stance.setdefault(track["step"][f], set()).add(leg)
    assert all(len(legs) == 1 for legs in stance.values())
    legs = [next(iter(stance[s])) for s in sorted(stance)]
    assert legs == ["right_shin", "left_shin"] * 2

    step = loop.domains[-1].nodes_q[-1][0] - loop.domains[0].nodes_q[0][0]  # BasePosX over the cycle
    feet = [track["contacts"][track["step"].index(s)][0][0] for s in range(4)]
    assert np.allclose(np.diff(feet), step, atol=2e-4)  # each stance foot one step ahead of the last
    normal = np.mean([c[0][5] for c in track["contacts"]])
    weight = loop.mb.total_mass * loop.system.gravity
    assert 0.8 * weight < normal < 1.2 * weight


def test_the_page_carries_the_data_and_three(data):
    """The section of report.html: three.js and the data gzip-compressed in base64 (the data as given, three.js
    the vendored bundle with its licence beside it), the viewer's script inline, the controls there."""
    from hybridc.report.html import _ENV, _viewer_section
    from hybridc.report.viewer import STATIC, unpack, viewer_js
    html = _ENV.get_template("report_viewer.html.j2").render(viewer=_viewer_section(data))
    packed = dict(re.findall(r"<script type='application/octet-stream' id='([a-z-]+)'>([A-Za-z0-9+/=]+)</script>",
                             html))
    assert json.loads(unpack(packed["hybridc-viewer-data"])) == json.loads(json.dumps(data))
    with open(os.path.join(STATIC, "three.min.js"), encoding="utf-8") as fh:
        assert unpack(packed["hybridc-three"]) == fh.read()
    assert os.path.exists(os.path.join(STATIC, "LICENSE.three.txt"))
    assert "window.THREE" in html and "DecompressionStream" in html  # the script, not escaped
    assert "</script" not in viewer_js()  # which would end it early
    for control in ("v3d-play", "v3d-slider", "data-toggle='forces'", "data-view='side'"):
        assert control in html
    assert "data-toggle='mujoco'" not in html  # no MuJoCo run in this data


def test_the_mirror_puts_the_links_back():
    """A 3-D gait's relabelling (DURUS: left and right swapped, y, yaw and roll negated) drawn mirrored puts every
    link at the place and orientation it has before the relabelling: the physical robot does not move."""
    from hybridc.model.mirror import propose_relabel
    from hybridc.model.multibody import load_multibody
    from hybridc.hybrid.system import relabel_permutation
    from hybridc.report.animation import _mirror
    from hybridc.report.viewer import Robot
    mb = load_multibody(os.path.join(ROOT, "specs", "robots", "durus.urdf"), "floating")
    swap, negate = propose_relabel(mb)
    names = mb.coordinates
    sigma = list(range(mb.n))
    for a, b in swap:
        sigma[names.index(a)], sigma[names.index(b)] = names.index(b), names.index(a)
    R = np.zeros((mb.n, mb.n))
    for i in range(mb.n):
        R[i, sigma[i]] = -1.0 if names[i] in negate else 1.0
    robot = Robot(mb, {}, np.zeros(mb.n))
    q = np.random.default_rng(0).uniform(-0.4, 0.4, mb.n)
    before = robot.poses(q)
    after = robot.poses(R @ q, relabel_permutation(R), _mirror(mb, R))
    assert np.abs(after[:, :3] - before[:, :3]).max() < 1e-9
    same = np.minimum(np.abs(after[:, 3:] - before[:, 3:]), np.abs(after[:, 3:] + before[:, 3:]))
    assert same.max() < 1e-9
    assert not np.allclose(robot.poses(R @ q)[:, :3], before[:, :3], atol=1e-3)  # not so without the mirror
    assert len({link["name"] for link in robot.links}) == len(robot.links) > 12


def test_urdf_geometry_is_drawn_where_the_urdf_has_it(tmp_path):
    """A link's URDF collision box (or a visual cylinder, without collision) replaces its capsules; a mesh, or a
    number that is none, leaves the capsules."""
    from hybridc.model.multibody import load_multibody
    from hybridc.report.viewer import Robot
    with open(os.path.join(ROOT, "specs", "robots", "rabbit.urdf"), encoding="utf-8") as fh:
        text = fh.read()
    box = ("<collision><origin xyz='0 0 0.24' rpy='0 0 1.5707963'/><geometry><box size='0.1 0.2 0.48'/>"
           "</geometry></collision><visual><geometry><sphere radius='0.1'/></geometry></visual>")
    cylinder = "<visual><origin xyz='0 0 -0.2'/><geometry><cylinder radius='0.03' length='0.4'/></geometry></visual>"
    text = text.replace("<link name=\"torso\">", "<link name=\"torso\">" + box, 1)
    text = text.replace("<link name=\"left_thigh\">", "<link name=\"left_thigh\">" + cylinder, 1)
    text = text.replace("<link name=\"right_thigh\">", "<link name=\"right_thigh\"><visual><geometry>"
                        "<mesh filename='thigh.stl'/></geometry></visual>", 1)
    text = text.replace("<link name=\"left_shin\">", "<link name=\"left_shin\"><visual><geometry>"
                        "<sphere radius='wide'/></geometry></visual>", 1)
    urdf = tmp_path / "rabbit.urdf"
    urdf.write_text(text, encoding="utf-8")
    mb = load_multibody(os.path.join(ROOT, "specs", "robots", "rabbit.urdf"), "planar")  # the same tree
    robot = Robot(mb, {}, np.zeros(mb.n), str(urdf))
    shapes = {link["name"]: link["shapes"] for link in robot.links}
    (torso,) = shapes["torso"]
    assert torso["type"] == "box" and torso["size"] == [0.1, 0.2, 0.48] and torso["p"] == [0.0, 0.0, 0.24]
    assert np.allclose(torso["q"], [0, 0, np.sqrt(0.5), np.sqrt(0.5)], atol=1e-4)
    assert shapes["left_thigh"] == [{"type": "cylinder", "r": 0.03, "l": 0.4, "p": [0.0, 0.0, -0.2],
                                     "q": [0.0, 0.0, 0.0, 1.0]}]
    assert [s["type"] for s in shapes["right_thigh"]] == [s["type"] for s in shapes["left_shin"]] == \
        ["capsule", "sphere"]


def _screenshot(chromium: str, page: str, fragment: str, out: str) -> np.ndarray:
    from PIL import Image
    subprocess.run([chromium, "--headless", "--no-sandbox", "--enable-unsafe-swiftshader", "--hide-scrollbars",
                    "--window-size=1000,760", "--virtual-time-budget=3000", f"--screenshot={out}",
                    f"file://{page}#{fragment}"], check=True, capture_output=True, timeout=120)
    return np.asarray(Image.open(out).convert("RGB")).astype(int)


@pytest.mark.skipif(shutil.which("chromium") is None, reason="no chromium on PATH")
def test_the_viewer_draws_and_the_slider_moves_the_robot(data, tmp_path):
    """Headless Chromium (software WebGL) on the section: at 0.05 s and at 0.3 s from the side, the robot's
    legs and the contact force are on the canvas, and the legs are elsewhere in the two pictures."""
    from hybridc.report.html import _ENV, _viewer_section
    page = tmp_path / "viewer.html"
    body = _ENV.get_template("report_viewer.html.j2").render(viewer=_viewer_section(data))
    page.write_text(f"<!DOCTYPE html><html><head><meta charset='utf-8'></head><body>{body}</body></html>",
                    encoding="utf-8")
    chromium = shutil.which("chromium")
    shots = [_screenshot(chromium, str(page), f"t={t}&view=side", str(tmp_path / f"t{t}.png")) for t in (0.05, 0.3)]
    legs = []
    for img in shots:
        r, g, b = img[..., 0], img[..., 1], img[..., 2]
        red = r - np.maximum(g, b) > 50  # the right leg
        blue = b - np.maximum(r, g) > 40  # the left leg
        green = g - np.maximum(r, b) > 30  # the contact force
        assert red.sum() > 300 and blue.sum() > 300 and green.sum() > 100
        legs.append(red | blue)
    assert (legs[0] ^ legs[1]).sum() > 1000  # the legs moved
