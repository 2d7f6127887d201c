"""Outputs declared once under the top-level `outputs` and referenced by name in the domains, and posture outputs
(joints held at constant desired values). Both are written forms of what the per-domain outputs and fixed
`bounds.alpha` already say: the tests check that the spec each form loads to is the one of the long form, so the
generated code, the shared α of eq. (39) and the fixed-α rows are the same. The mistakes are in
tests/bad_specs/ (output_*, posture_*)."""
from __future__ import annotations

import os
import re
import shutil

import numpy as np

from hybridc.pipeline import _canonical
from hybridc.spec.loader import load_spec

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _durus_text() -> str:
    text = open(os.path.join(ROOT, "specs", "durus_flat.yaml")).read()
    return text.replace("urdf: robots/durus.urdf", f"urdf: {os.path.join(ROOT, 'specs', 'robots', 'durus.urdf')}")


def test_outputs_declared_once_load_as_the_per_domain_outputs(tmp_path):
    """DURUS's outputs that both domains have, declared once and referenced by name: the same domains (names,
    maps, order), hence the same generated code and the same α shared across the edge."""
    text = _durus_text()
    entry = re.compile(r"^        - \{name: (\w+), (linear: \{[^}\n]*\})\}\n", re.M)
    per_domain = [dict((m.group(1), m.group(2)) for m in entry.finditer(block))
                  for block in text.split("\n  single_support:\n")]
    shared = {name: linear for name, linear in per_domain[0].items() if per_domain[1].get(name) == linear}
    assert len(shared) >= 8, shared  # the stance leg's, the waist's, the swing knee
    short = entry.sub(lambda m: f"        - {m.group(1)}\n" if m.group(1) in shared else m.group(0), text)
    declared = "".join(f"  {name}: {{{linear}}}\n" for name, linear in shared.items())
    short = short.replace("\ndomains:\n", f"\noutputs:\n{declared}  hip_velocity: "
                                          "{linear: {RightAnklePitch: -0.9295, RightKneePitch: -0.37}}\n\ndomains:\n")
    short, n = re.subn(r"velocity: \*hip_velocity", "velocity: hip_velocity", short)
    assert n == 2
    path = tmp_path / "durus_short.yaml"
    path.write_text(short)
    long_form, short_form = load_spec(os.path.join(ROOT, "specs", "durus_flat.yaml")), load_spec(str(path))
    assert short.count("        - stance_knee\n") == 2
    assert _canonical(short_form) == _canonical(long_form)
    # a domain's output points at its reference in the domain, where the domain's checks report it
    knee = short_form.domains["single_support"].outputs.position[0]
    assert knee.name == "stance_knee" and knee.loc.path == "domains.single_support.outputs.position[0]"


def _rabbit(tmp_path, old: str, new: str, bounds: str = "") -> str:
    os.makedirs(tmp_path / "robots", exist_ok=True)
    shutil.copy(os.path.join(ROOT, "specs", "robots", "rabbit.urdf"), tmp_path / "robots" / "rabbit.urdf")
    text = open(os.path.join(ROOT, "specs", "rabbit.yaml")).read()
    assert old in text
    text = text.replace(old, new)
    if bounds:
        text, n = re.subn(r"^bounds:\n", "bounds:\n" + bounds, text, flags=re.M)
        assert n == 1
    path = tmp_path / f"rabbit{len(os.listdir(tmp_path))}.yaml"
    path.write_text(text)
    return str(path)


KNEES = """        - {name: stance_knee, linear: {right_knee: 1.0}}
        - {name: swing_hip, linear: {left_hip: 1.0}}
        - {name: swing_knee, linear: {left_knee: 1.0}}
"""


def test_a_posture_is_one_output_per_joint_with_its_coefficients_fixed(tmp_path):
    """`posture: {joint: value}` loads as the outputs y = q_joint with every Bézier coefficient fixed to the value
    by `bounds.alpha` (lower = upper): the path whose initial conditions and ties are kept free of dependent rows
    (see nlp/problem.py `_inherited_parameters`, symbolic/kernels.py `implied_outputs`)."""
    posture = _rabbit(tmp_path, KNEES, "        - {name: swing_hip, linear: {left_hip: 1.0}}\n"
                                       "        - {name: knees, posture: {right_knee: 0.3, left_knee: 0.25}}\n")
    written_out = _rabbit(tmp_path, KNEES, "        - {name: swing_hip, linear: {left_hip: 1.0}}\n"
                                           "        - {name: knees_right_knee, linear: {right_knee: 1.0}}\n"
                                           "        - {name: knees_left_knee, linear: {left_knee: 1.0}}\n",
                          bounds="  alpha:\n    knees_right_knee: [0.3, 0.3]\n    knees_left_knee: [0.25, 0.25]\n")
    a, b = load_spec(posture), load_spec(written_out)
    assert [o.name for o in a.domains["right_stance"].outputs.position] == [
        "stance_hip", "swing_hip", "knees_right_knee", "knees_left_knee"]
    assert _canonical(a, runtime=True) == _canonical(b, runtime=True)


def test_a_declared_posture_without_values_holds_its_joints_at_zero(tmp_path):
    path = _rabbit(tmp_path, KNEES, "        - {name: swing_hip, linear: {left_hip: 1.0}}\n        - knees\n")
    # a declared posture that no domain uses fixes nothing
    text = open(path).read().replace("\ndomains:\n", "\noutputs:\n  knees: {posture: [right_knee, left_knee]}\n"
                                                     "  hips: {posture: {right_hip: 0.1}}\n\ndomains:\n")
    open(path, "w").write(text)
    spec = load_spec(path)
    held = {name: (b.lower, b.upper) for name, b in spec.bounds.alpha.items()}
    assert held == {"knees_right_knee": (0.0, 0.0), "knees_left_knee": (0.0, 0.0)}
    out = spec.domains["right_stance"].outputs.position[3]
    assert out.linear == {"left_knee": 1.0} and out.loc.path == "domains.right_stance.outputs.position[2]"


def test_a_gait_with_a_posture_converges_and_holds_the_joint(build_spec):
    """RABBIT (5 cardinal nodes, L-BFGS) with a stiff stance knee, held by a posture: IPOPT converges (no dependent rows
    from the fixed coefficients), and the knee stays at its value at every node of the solution."""
    from hybridc.solve.ipopt import solve

    text = open(os.path.join(ROOT, "specs", "rabbit.yaml")).read()
    for old, new in (("urdf: robots/rabbit.urdf", f"urdf: {os.path.join(ROOT, 'specs', 'robots', 'rabbit.urdf')}"),
                     ("cardinal_nodes: 13", "cardinal_nodes: 5"),
                     ("hessian: exact", "hessian: limited-memory"),  # no Hessians to generate and compile
                     ("        - {name: stance_knee, linear: {right_knee: 1.0}}\n",
                      "        - {name: stiff, posture: {right_knee: 0.3}}\n")):
        assert old in text
        text = text.replace(old, new)
    built = build_spec("rabbit_posture", text)
    assert "stiff_right_knee" in built.system.spec.bounds.alpha
    sol = solve(built.problem, built.library, built.system.spec.solver, built.x0)
    assert sol.success, sol.status
    knee = [k for k, name in enumerate(built.problem.x_names) if re.fullmatch(r"right_stance\[\d+\]\.q\[right_knee\]",
                                                                                name)]
    assert len(knee) >= 5
    np.testing.assert_allclose(sol.x[knee], 0.3, atol=1e-6)
