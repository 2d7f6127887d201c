"""What a kernel says about itself: its description and equations (symbolic/families.py), the names of its
inputs in the generated C, and the layout binding its input blocks by name."""
from __future__ import annotations

import os
import re

import pytest

from hybridc.symbolic.info import KernelInfo

from hybridc.nlp.problem import _bind
from hybridc.pipeline import Pipeline
from hybridc.symbolic.build import build_kernels
from hybridc.symbolic.families import FAMILIES

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture(scope="module")
def springfoot_kernels():
    p = Pipeline(os.path.join(ROOT, "tests", "specs", "springfoot.yaml"), quiet=True)
    return build_kernels(p.system(*p.front()))


def test_every_kernel_has_its_family(rabbit, springfoot_kernels):
    kernels = {**{n: dk.kernel for n, dk in rabbit.derived.items()}, **springfoot_kernels}
    equations = {f.equations for f in FAMILIES.values()}
    for name, k in kernels.items():
        assert k.description and k.description != name, name
        if name != "average_velocity_hip_x":
            assert k.equations in equations, (name, k.equations)
    assert springfoot_kernels["cost_transport_single_support"].equations == "49 (35)"
    assert rabbit.derived["cost_torque_right_stance"].kernel.equations == "35-36"
    assert "no equation in the paper" in rabbit.derived["average_velocity_hip_x"].kernel.description


def test_reset_and_guard_say_which_kind(springfoot_kernels):
    strike, lift_off = springfoot_kernels["reset_strike"], springfoot_kernels["reset_lift_off"]
    assert strike.equations == "34g (37-38)" and "plastic impact" in strike.description
    assert lift_off.equations == "34g (14-15)" and "without impact" in lift_off.description
    assert springfoot_kernels["terminal_double_support"].equations == "34e-f (12, 46)"
    assert springfoot_kernels["terminal_single_support"].equations == "34e-f (12, 47)"


def test_ties_say_what_they_tie(rabbit, rabbit_per_node, springfoot_kernels):
    assert not [n for n in rabbit.derived if n.startswith("tie")]  # one domain, one block: nothing to tie
    kinds = {k.equations for n, k in rabbit_per_node.kernel_info.items() if n.startswith("tie")}
    assert kinds == {"44-45"}  # one domain: node-to-node copies only
    kinds = {k.equations for n, k in springfoot_kernels.items() if n.startswith("tie")}
    assert kinds == {"39-40"}  # two domains, one block each: the ties between domains


def test_generated_c_names_every_input(rabbit):
    coords = rabbit.system.model.coordinates
    src = rabbit.files["kernels/dynamics_right_stance_eval.c"]
    assert f"/* q[{coords[3]}] */" in src and "/* P[alpha[" in src
    assert "Hereid et al. 2018, eqs. 34c (26, 32)" in src.split("*/", 1)[0]
    loads = [m for text in rabbit.files.values() for m in re.findall(r"= x\[ix\[\d+\]\]; /\* (.*?) \*/", text)]
    assert loads and all(re.fullmatch(r"\w+(\[.+\])?", x) for x in loads)
    assert not [x for x in loads if re.fullmatch(r"\w+_\d+", x)], "an input named by its symbol"


def test_layout_binds_blocks_by_name(rabbit):
    k = KernelInfo.of(rabbit.derived["cost_torque_right_stance"])
    n_u = dict(k.inputs)["u"]
    assert list(_bind(k, {"T": 100, "u": slice(10, 10 + n_u)})) == list(range(10, 10 + n_u)) + [100]
    with pytest.raises(ValueError, match=r"\['T'\] not given"):
        _bind(k, {"u": slice(10, 10 + n_u)})
    with pytest.raises(ValueError, match=r"not \['dq'\]"):
        _bind(k, {"u": slice(10, 10 + n_u), "T": 100, "dq": 3})
    with pytest.raises(ValueError, match="block u has"):
        _bind(k, {"u": slice(10, 11), "T": 100})
