"""URDFs as published (a massless world link with a floating or planar joint to the robot), the mirror symmetry
that a relabelling claims (found by `propose_relabel`, checked by `mirror_problem`), and the smallest dependent
set of outputs (`dependent_rows`)."""
from __future__ import annotations

import os
import re

import numpy as np
import pytest

from hybridc.errors import SpecError
from hybridc.hybrid.system import dependent_rows
from hybridc.model.mirror import mirror_problem, propose_relabel
from hybridc.model.multibody import load_multibody
from hybridc.model.numeric import PinocchioModel
from hybridc.spec.loader import load_spec

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROBOTS = os.path.join(ROOT, "specs", "robots")
DURUS = os.path.join(ROBOTS, "durus.urdf")
RABBIT = os.path.join(ROBOTS, "rabbit.urdf")


def with_world(tmp_path, urdf: str, root: str, kind: str, axis: str = "") -> str:
    """A copy of `urdf` as URDFs are published: a massless `world` link and a `kind` joint from it to `root`."""
    text = open(urdf).read()
    head = re.search(r"<robot name=\"[^\"]*\">", text)
    joint = (f'\n  <link name="world"/>\n  <joint name="world_joint" type="{kind}">\n    <origin xyz="0 0 1.0"/>'
             f'\n    <parent link="world"/>\n    <child link="{root}"/>{axis}\n  </joint>')
    path = tmp_path / f"{kind}_{os.path.basename(urdf)}"
    path.write_text(text[:head.end()] + joint + text[head.end():])
    return str(path)


@pytest.mark.parametrize("urdf, root, kind, axis, base", [
    (DURUS, "BaseRotZLink", "floating", "", "floating"),
    (RABBIT, "torso", "floating", "", "floating"),
    (RABBIT, "torso", "planar", '\n    <axis xyz="0 1 0"/>', "planar"),
], ids=["durus-floating", "rabbit-floating", "rabbit-planar"])
def test_a_world_link_gives_the_model_without_it(tmp_path, urdf, root, kind, axis, base):
    ours, plain = load_multibody(with_world(tmp_path, urdf, root, kind, axis), base), load_multibody(urdf, base)
    assert ours.coordinates == plain.coordinates and ours.actuable == plain.actuable
    assert sorted(ours.links) == sorted(plain.links)  # no 'world'
    assert [j.mass for j in ours.joints] == [j.mass for j in plain.joints]
    a, b = PinocchioModel(ours), PinocchioModel(plain)
    rng = np.random.default_rng(3)
    for _ in range(3):
        q, dq = rng.uniform(-0.5, 0.5, ours.n), rng.uniform(-1, 1, ours.n)
        assert np.allclose(a.mass_matrix(q), b.mass_matrix(q), rtol=0, atol=1e-12)
        assert np.allclose(a.inverse_dynamics(q, dq, 0 * dq), b.inverse_dynamics(q, dq, 0 * dq), atol=1e-10)


def test_a_world_link_on_a_fixed_joint_holds_the_robot(tmp_path):
    held = load_multibody(with_world(tmp_path, DURUS, "BaseRotZLink", "fixed"), "fixed")
    assert held.coordinates == load_multibody(DURUS, "fixed").coordinates


def test_a_floating_root_joint_with_another_base_is_one_line(tmp_path):
    urdf = with_world(tmp_path, DURUS, "BaseRotZLink", "floating")
    with pytest.raises(SpecError) as exc:
        load_multibody(urdf, "planar")
    assert str(exc.value) == (f"expected base: floating, got 'planar': the URDF's root joint 'world_joint' (line "
                              f"112 of '{urdf}') is floating; base: floating is the way (hybridc's own base then "
                              "replaces the joint and the link 'world')")


def test_a_floating_joint_inside_the_tree_names_its_urdf_type(tmp_path):
    urdf = tmp_path / "inner.urdf"
    urdf.write_text(open(RABBIT).read().replace('<joint name="left_knee" type="revolute">',
                                                '<joint name="left_knee" type="floating">'))
    with pytest.raises(SpecError, match=r"joint 'left_knee' of '.*' is floating, which hybridc supports only as "
                                        r"the joint from a massless root link"):
        load_multibody(str(urdf), "planar")


@pytest.fixture(scope="module")
def shipped():
    """{spec: (model, [relabels of its edges that swap or negate])} of the shipped specs."""
    out = {}
    for name in ("rabbit", "durus_flat", "durus_heeltoe"):
        spec = load_spec(os.path.join(ROOT, "specs", f"{name}.yaml"))
        relabels = [e.reset.relabel for e in spec.edges if e.reset.relabel.swap or e.reset.relabel.negate]
        out[name] = (load_multibody(spec.robot.urdf, spec.robot.base), relabels)
    return out


@pytest.mark.parametrize("name", ["rabbit", "durus_flat", "durus_heeltoe"])
def test_the_proposed_relabelling_is_the_hand_written_one(shipped, name):
    mb, relabels = shipped[name]
    swap, negate = propose_relabel(mb)
    assert relabels
    for r in relabels:
        assert {frozenset(p) for p in swap} == {frozenset(p) for p in r.swap}
        assert sorted(negate) == sorted(r.negate)
        assert mirror_problem(mb, r.swap, r.negate) is None  # and the model is its own mirror image


def test_joints_are_paired_by_position_where_names_do_not_say_the_side(tmp_path, shipped):
    text = open(DURUS).read()
    names = [j.name for j in shipped["durus_flat"][0].joints if j.name.startswith(("Left", "Right"))]
    for k, name in enumerate(names):  # j0 ... j13: no side in the names
        text = re.sub(rf"\b{name}\b", f"j{k}", text)
    path = tmp_path / "anonymous.urdf"
    path.write_text(text)
    swap, negate = propose_relabel(load_multibody(str(path), "floating"))
    rename = {name: f"j{k}" for k, name in enumerate(names)}
    r = shipped["durus_flat"][1][0]
    assert {frozenset(p) for p in swap} == {frozenset(rename[a] for a in p) for p in r.swap}
    assert sorted(negate) == sorted(rename.get(n, n) for n in r.negate)


def test_an_asymmetric_durus_breaks_the_mirror_at_its_link(tmp_path, shipped):
    text = open(DURUS).read()
    at = text.index('<mass value=', text.index('<link name="LeftHipPitchLink">'))
    value = float(re.match(r'<mass value="([^"]+)"', text[at:]).group(1))
    end = text.index("/>", at)
    path = tmp_path / "heavy.urdf"
    path.write_text(text[:at] + f'<mass value="{1.1 * value:.6f}"' + text[end:])
    r = shipped["durus_flat"][1][0]
    problem = mirror_problem(load_multibody(str(path), "floating"), r.swap, r.negate)
    assert problem is not None and problem.startswith("link 'LeftHipPitchLink' has mass ") and \
        "10 % more than its mirror 'RightHipPitchLink'" in problem, problem


def test_a_wrong_sign_or_pair_breaks_the_mirror(shipped):
    mb, relabels = shipped["durus_flat"]
    r = relabels[0]
    assert mirror_problem(mb, r.swap, [n for n in r.negate if n != "BaseRotX"]) == \
        "the mirror changes the sign of joint 'BaseRotX', so 'BaseRotX' must be in the negate list"
    assert mirror_problem(mb, r.swap, r.negate + ["WaistPitch"]) == \
        "the mirror keeps the sign of joint 'WaistPitch', so 'WaistPitch' must not be in the negate list"
    problem = mirror_problem(mb, [p for p in r.swap if "HipYaw" not in p[0]], r.negate)
    assert re.fullmatch(r"joint '(Left|Right)HipYaw' is [0-9.]+ mm off the mid-plane y = 0, but the relabelling "
                        r"maps it onto itself; swap it with the other side's joint", problem), problem


def test_the_smallest_dependent_set_of_rows():
    e = np.eye(4)
    rows = np.array([e[0], e[1], e[0] + e[1] + e[2], e[2] + e[3], e[3], e[3]])
    assert dependent_rows(rows) == [4, 5]  # not the larger circuit {0, 1, 2, 3, 4}
    assert dependent_rows(rows[:5]) == [0, 1, 2, 3, 4]
    assert dependent_rows(rows[:4]) is None
    assert dependent_rows(np.array([e[0] + e[1], e[2]]), given=np.array([e[0], e[1]])) == [0]
