"""Tests of the spec language v1: hybridc.spec.loader.load_spec and hybridc.spec.checks.

Broken specs are made from tests/specs/walker.yaml (two domains, right and left stance) by text edits, written to
tmp_path/spec.yaml and loaded from inside tmp_path, so that every message starts with `spec.yaml:<line>:`.
"""
from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

from hybridc.errors import SpecError
from hybridc.model.urdf import urdf_problem
from hybridc.spec.checks import check_cycle, check_names
from hybridc.spec.loader import load_spec
from hybridc.spec.types import Loc

FIXTURES = Path(__file__).resolve().parent / "specs"
RABBIT = ROOT / "specs" / "rabbit.yaml"
WALKER = (FIXTURES / "walker.yaml").read_text()

COORDINATES = ["BasePosX", "BasePosZ", "BaseRotY", "right_hip", "right_knee", "left_hip", "left_knee"]
JOINTS = COORDINATES[3:]
LINKS = ["torso", "right_thigh", "right_shin", "left_thigh", "left_shin", "right_foot", "left_foot"]

ADDED_MASS = """\
  added_masses:
    - {{name: boom, point: hip, mass: 5.0, axes: [x]}}
    - {{name: {name}, point: left_foot, mass: 1.0, axes: {axes}}}
"""
SECOND_EDGE = """\
  - source: left_stance
    target: right_stance
    guard: {point: right_foot, axis: z, direction: falling, min_speed: 0.1}
    reset: {impact: plastic, free: [BasePosX]}
"""


@pytest.fixture
def workdir(tmp_path, monkeypatch):
    """tmp_path with the RABBIT URDF at robots/rabbit.urdf, as the current directory."""
    (tmp_path / "robots").mkdir()
    shutil.copy(ROOT / "specs" / "robots" / "rabbit.urdf", tmp_path / "robots" / "rabbit.urdf")
    monkeypatch.chdir(tmp_path)
    return tmp_path


def edited(edits, text=WALKER) -> str:
    """Apply (old, new) edits, each to the first occurrence of `old`; old=None replaces the whole text."""
    for old, new in edits:
        if old is None:
            text = new
            continue
        assert old in text, f"fixture has no {old!r}"
        text = text.replace(old, new, 1)
    return text


def write(workdir, text: str) -> str:
    (workdir / "spec.yaml").write_text(text)
    return "spec.yaml"


def load_error(workdir, edits) -> str:
    with pytest.raises(SpecError) as info:
        load_spec(write(workdir, edited(edits)))
    return str(info.value)


# ----------------------------------------------------------------------------------------------------------------
# Specs that load


def test_rabbit_loads():
    spec = load_spec(RABBIT)
    assert spec.version == 1 and spec.name == "rabbit"
    assert spec.file == str(RABBIT)
    assert spec.robot.urdf == str(ROOT / "specs" / "robots" / "rabbit.urdf")
    assert spec.robot.base == "planar" and spec.robot.gravity == 9.81 and spec.robot.springs == []
    assert list(spec.robot.points) == ["right_foot", "left_foot", "hip"]
    assert spec.robot.points["right_foot"].offset == (0.0, 0.0, -0.4)
    assert spec.robot.points["right_foot"].link == "right_shin"

    (domain,) = spec.domains.values()
    assert domain.name == "right_stance" and domain.cardinal_nodes == 13
    assert domain.actuated == ["right_hip", "right_knee", "left_hip", "left_knee"]
    (contact,) = domain.contacts
    assert (contact.name, contact.point, contact.type, contact.friction, contact.friction_model) == (
        "stance_foot", "right_foot", "point", 0.6, "pyramid")
    assert domain.holonomic == []
    assert domain.unilateral[0].axis == "z" and domain.unilateral[0].min == 0.0
    assert domain.phase_variable.linear == {"BaseRotY": 1.0, "right_hip": 1.0, "right_knee": 0.5}
    assert domain.phase_variable.direction == "increasing"
    assert domain.outputs.epsilon == 10.0 and domain.outputs.bezier_order == 5
    assert [o.name for o in domain.outputs.position] == ["stance_hip", "stance_knee", "swing_hip", "swing_knee"]

    (edge,) = spec.edges
    assert (edge.name, edge.source, edge.target) == ("left_strike", "right_stance", "right_stance")
    assert (edge.guard.point, edge.guard.axis, edge.guard.direction) == ("left_foot", "z", "falling")
    assert edge.reset.impact == "plastic"
    assert edge.reset.relabel.swap == [("right_hip", "left_hip"), ("right_knee", "left_knee")]
    assert edge.reset.relabel.negate == [] and edge.reset.free == ["BasePosX"]

    assert spec.cost[0].type == "torque_squared" and spec.cost[0].weight == 1.0
    assert (spec.constraints[0].point, spec.constraints[0].axis, spec.constraints[0].value) == ("hip", "x", 0.75)
    assert spec.bounds.torque["all"].lower == -100.0 and spec.bounds.torque["all"].upper == 100.0
    assert isinstance(spec.bounds.torque["all"].lower, float)
    assert spec.bounds.coordinates["right_knee"].lower == 0.0
    assert spec.solver.tol == 1e-8 and spec.solver.constr_viol_tol == 1e-9 and spec.solver.max_iter == 1000
    assert spec.initial_guess.type == "nominal" and spec.initial_guess.seed == 0
    assert spec.verify_tolerance == 1e-6

    # Loc: file as given, 1-based line of the key, dotted path.
    text = RABBIT.read_text().splitlines()
    loc = domain.outputs.position[2].loc
    assert loc.file == str(RABBIT) and loc.path == "domains.right_stance.outputs.position[2]"
    assert "swing_hip" in text[loc.line - 1]
    assert "cardinal_nodes: 13" in text[domain.loc.line]  # the line after 'right_stance:'
    assert text[domain.loc.line - 1].strip() == "right_stance:"


def test_rabbit_names_check():
    check_names(load_spec(RABBIT), COORDINATES, JOINTS, LINKS)


def test_loc_file_is_the_path_as_given(workdir):
    spec = load_spec(write(workdir, WALKER))
    assert spec.file == str(workdir / "spec.yaml")
    assert spec.loc.file == "spec.yaml"
    assert spec.domains["left_stance"].loc == Loc("spec.yaml", 30, "domains.left_stance")
    # Names remember where they were written.
    assert str(spec.domains["right_stance"].actuated[1].loc) == "spec.yaml:14: domains.right_stance.actuated[1]"
    assert str(spec.edges[0].target.loc) == "spec.yaml:51: edges[0].target"


def test_defaults(workdir):
    spec = load_spec(write(workdir, WALKER))
    assert spec.robot.gravity == 9.81 and spec.robot.springs == []
    right, left = spec.domains.values()
    assert list(spec.domains) == ["right_stance", "left_stance"]
    assert right.contacts[0].friction == 1.0 and isinstance(right.contacts[0].friction, float)
    assert right.contacts[0].friction_model == "pyramid" and left.contacts[0].friction_model == "cone"
    assert right.holonomic == [] and right.unilateral[0].min == 0.0 and left.unilateral[0].min == 0.01
    first, second = spec.edges
    assert first.name == "left_strike" and second.name == "left_stance_to_right_stance"
    assert first.guard.min_speed == 0.0 and second.guard.min_speed == 0.1
    assert first.reset.relabel.swap == [] and first.reset.relabel.negate == []
    solver = spec.solver
    assert (solver.max_iter, solver.tol, solver.constr_viol_tol, solver.linear_solver, solver.hessian,
            solver.print_level, solver.options) == (1000, 1e-8, 1e-9, "mumps", "exact", 0, {})
    guess = spec.initial_guess
    assert (guess.type, guess.seed, guess.path) == ("nominal", 0, None)
    assert spec.verify_tolerance == 1e-6


def test_minimal_defaults(workdir):
    spec = load_spec(write(workdir, WALKER[: WALKER.index("cost:\n")]))  # no cost, constraints, bounds
    assert spec.cost == [] and spec.constraints == []
    assert (spec.bounds.torque, spec.bounds.duration, spec.bounds.coordinates, spec.bounds.velocities) == (
        {}, {}, {}, {})


def test_springs_solver_and_initial_guess(workdir):
    (workdir / "guess.json").write_text("{}")
    text = edited([("    hip: {link: torso, offset: [0, 0, 0]}\n",
                    "    hip: {link: torso, offset: [0, 0, 0]}\n"
                    "  springs:\n    - {joint: left_knee, stiffness: 100, damping: 1.5}\n")])
    text += ("solver:\n  tol: 1e-10\n  hessian: limited-memory\n  linear_solver: spral\n  print_level: 5\n"
             "  options: {mu_strategy: adaptive, acceptable_iter: 10, bound_push: 1.0e-3}\n"
             "initial_guess: {type: file, path: guess.json, seed: 3}\nverify_tolerance: 1E-5\n")
    spec = load_spec(write(workdir, text))
    (spring,) = spec.robot.springs
    assert (spring.joint, spring.stiffness, spring.damping, spring.rest) == ("left_knee", 100.0, 1.5, 0.0)
    assert spec.solver.tol == 1e-10 and spec.solver.hessian == "limited-memory"
    assert spec.solver.linear_solver == "spral" and spec.solver.print_level == 5
    assert spec.solver.options == {"mu_strategy": "adaptive", "acceptable_iter": 10, "bound_push": 1e-3}
    assert spec.initial_guess.type == "file" and spec.initial_guess.seed == 3
    assert spec.initial_guess.path == str(workdir / "guess.json")
    assert spec.verify_tolerance == 1e-5


def test_anchors_aliases_and_merge_keys(workdir):
    shutil.copy(FIXTURES / "anchors.yaml", workdir / "anchors.yaml")
    spec = load_spec("anchors.yaml")
    right, left = spec.domains.values()
    # merge key: left_stance takes right_stance's keys, its own keys win
    assert right.cardinal_nodes == 7 and left.cardinal_nodes == 11
    assert left.actuated == right.actuated == ["right_hip", "right_knee", "left_hip", "left_knee"]
    assert left.phase_variable.linear == right.phase_variable.linear
    assert left.contacts[0].point == "left_foot" and left.contacts[0].friction == 0.6
    assert left.contacts[0].name == "stance_foot" and right.contacts[0].point == "right_foot"
    # alias: both domains use the same outputs, with their own key paths
    assert [o.name for o in left.outputs.position] == ["right_hip", "right_knee", "left_hip", "left_knee"]
    assert left.outputs.bezier_order == 4
    assert left.outputs.loc.path == "domains.left_stance.outputs" and left.outputs.loc.line == 34
    assert left.outputs.position[0].loc.path == "domains.left_stance.outputs.position[0]"
    assert spec.robot.points["left_foot"].offset == (0.0, 0.0, -0.4)
    assert spec.edges[1].guard.point == "right_foot" and spec.edges[1].guard.direction == "falling"
    assert spec.edges[1].reset.free == ["BasePosX"]
    assert [e.name for e in spec.edges] == ["right_stance_to_left_stance", "left_stance_to_right_stance"]
    check_names(spec, COORDINATES, JOINTS, LINKS)


def test_merge_key_list_and_duplicate_after_merge(workdir):
    text = edited([("    hip: {link: torso, offset: [0, 0, 0]}\n",
                    "    hip: {link: torso, offset: [0, 0, 0]}\n"
                    "  springs:\n"
                    "    - &k {joint: left_knee, stiffness: 100, damping: 1}\n"
                    "    - {<<: [{rest: 0.2}, *k], joint: right_knee}\n")])
    spec = load_spec(write(workdir, text))
    second = spec.robot.springs[1]
    assert (second.joint, second.stiffness, second.damping, second.rest) == ("right_knee", 100.0, 1.0, 0.2)


def test_check_cycle_accepts_a_hand_made_cycle(workdir):
    spec = load_spec(write(workdir, WALKER))
    check_cycle(spec)
    spec.edges.reverse()  # the order of the edges does not matter
    check_cycle(spec)


def test_missing_spec_file(workdir):
    with pytest.raises(SpecError) as info:
        load_spec("nope.yaml")
    assert str(info.value) == "spec file 'nope.yaml' not found"


def _spec_file_error(path) -> str:
    with pytest.raises(SpecError) as info:
        load_spec(str(path))
    return str(info.value)


def test_spec_file_that_is_not_a_regular_file(workdir):
    (workdir / "specs").mkdir()
    assert _spec_file_error("specs") == "spec file 'specs' is a directory, not a file"
    assert _spec_file_error("/dev/zero") == "spec file '/dev/zero' is a character device, not a regular file"
    os.mkfifo(workdir / "pipe.yaml")  # opening it would wait for a writer
    assert _spec_file_error("pipe.yaml") == "spec file 'pipe.yaml' is a FIFO (named pipe), not a regular file"


def test_unreadable_spec_file(workdir, monkeypatch):
    write(workdir, WALKER)
    if os.geteuid() != 0:  # root reads a file of mode 000
        (workdir / "spec.yaml").chmod(0)
        assert _spec_file_error("spec.yaml") == "spec file 'spec.yaml' cannot be read: permission denied"
        (workdir / "spec.yaml").chmod(0o644)
    monkeypatch.setattr(os, "access", lambda path, mode: False)
    assert _spec_file_error("spec.yaml") == "spec file 'spec.yaml' cannot be read: permission denied"


def test_urdf_that_is_a_fifo(workdir):
    os.mkfifo(workdir / "robots" / "pipe.urdf")
    message = load_error(workdir, [("robots/rabbit.urdf", "robots/pipe.urdf")])
    assert message == "spec.yaml:5: robot.urdf: URDF file 'robots/pipe.urdf' is a FIFO (named pipe), not a regular file"


# ----------------------------------------------------------------------------------------------------------------
# Broken specs: load_spec


LOAD_ERRORS = [
    ("yaml_syntax", [("  base: planar\n", "  base: planar: yes\n")],
     "spec.yaml:6: YAML syntax error: mapping values are not allowed here; check this line's indentation, "
     "or quote a value that contains ': '"),
    ("yaml_unclosed_flow", [("offset: [0, 0, -0.4]}", "offset: [0, 0, -0.4}")],
     "spec.yaml:8: YAML syntax error: expected ',' or ']', but got '}'; while parsing a flow sequence"),
    ("yaml_undefined_alias", [("reset: {impact: plastic, free: [BasePosX]}", "reset: *nope")],
     "spec.yaml:53: YAML syntax error: found undefined alias 'nope'"),
    ("empty_spec", [(None, "# nothing here\n")],
     "spec.yaml:1: (top level): the spec is empty; start it with 'hybridc: 1'"),
    ("unknown_key", [("    cardinal_nodes: 9\n", "    cardinal_node: 9\n")],
     "spec.yaml:13: domains.right_stance.cardinal_node: unknown key 'cardinal_node' in domains.right_stance; "
     "did you mean 'cardinal_nodes'?"),
    ("unknown_top_level_key", [("constraints:\n", "constraint:\n")],
     "spec.yaml:60: constraint: unknown key 'constraint' at the top level; did you mean 'constraints'?"),
    ("missing_key", [("      bezier_order: 5\n", "")],
     "spec.yaml:22: domains.right_stance.outputs: missing required key 'bezier_order'"),
    ("missing_version", [("hybridc: 1\n", "")],
     "spec.yaml:2: (top level): missing required key 'hybridc'; "
     "start the spec with 'hybridc: 1' (the language version)"),
    ("version_2", [("hybridc: 1\n", "hybridc: 2\n")],
     "spec.yaml:2: hybridc: unsupported language version 2; this hybridc reads version 1"),
    ("wrong_type_number", [("  base: planar\n", "  base: planar\n  gravity: abc\n")],
     "spec.yaml:7: robot.gravity: expected a number, got 'abc'"),
    ("bool_is_not_a_number", [("      epsilon: 10.0\n", "      epsilon: true\n")],
     "spec.yaml:23: domains.right_stance.outputs.epsilon: expected a number, got the boolean true"),
    ("float_is_not_an_int", [("    cardinal_nodes: 9\n", "    cardinal_nodes: 9.0\n")],
     "spec.yaml:13: domains.right_stance.cardinal_nodes: expected an integer, got 9.0"),
    ("wrong_type_list", [("actuated: [right_hip, right_knee, left_hip, left_knee]", "actuated: right_hip")],
     "spec.yaml:14: domains.right_stance.actuated: expected a list, got 'right_hip'"),
    ("wrong_type_mapping", [("    phase_variable:\n      linear: {BaseRotY: 1.0, right_hip: 1.0, right_knee: 0.5}\n"
                             "      direction: increasing\n", "    phase_variable: [BaseRotY]\n")],
     "spec.yaml:19: domains.right_stance.phase_variable: expected a mapping, got a list of 1"),
    ("bad_enum_base", [("base: planar", "base: planer")],
     "spec.yaml:6: robot.base: expected 'fixed', 'planar' or 'floating', got 'planer'; did you mean 'planar'?"),
    ("contact_zmp_on_point", [("type: point, friction: 1}",
                               "type: point, friction: 1, zmp: {x: [-0.1, 0.2], y: [-0.1, 0.1]}}")],
     "spec.yaml:16: domains.right_stance.contacts[0].zmp: 'zmp' applies to planar contacts (a sole), not to a "
     "point contact"),
    ("bad_enum_friction_model", [("friction_model: cone", "friction_model: cones")],
     "spec.yaml:34: domains.left_stance.contacts[0].friction_model: expected 'pyramid' or 'cone', got 'cones'; "
     "did you mean 'cone'?"),
    ("bad_enum_axis", [("axis: z}", "axis: w}")],
     "spec.yaml:18: domains.right_stance.unilateral[0].axis: expected 'x', 'y' or 'z', got 'w'"),
    ("bad_enum_guard_direction", [("direction: falling}", "direction: down}")],
     "spec.yaml:52: edges[0].guard.direction: expected 'falling' or 'rising', got 'down'"),
    ("bad_enum_phase_direction", [("direction: increasing", "direction: rising")],
     "spec.yaml:21: domains.right_stance.phase_variable.direction: expected 'increasing' or 'decreasing', "
     "got 'rising'; did you mean 'increasing'?"),
    ("bad_enum_impact", [("impact: plastic", "impact: elastic")],
     "spec.yaml:53: edges[0].reset.impact: expected 'plastic' or 'none', got 'elastic'; did you mean 'plastic'?"),
    ("bad_enum_hessian", [(None, WALKER + "solver: {hessian: bfgs}\n")],
     "spec.yaml:67: solver.hessian: expected 'exact' or 'limited-memory', got 'bfgs'"),
    ("lower_above_upper", [("torque: {all: [-100, 100]}", "torque: {all: [100, -100]}")],
     "spec.yaml:63: bounds.torque.all: lower bound 100 is greater than upper bound -100"),
    ("bound_not_a_pair", [("velocities: {all: [-20, 20]}", "velocities: {all: 20}")],
     "spec.yaml:66: bounds.velocities.all: expected [lower, upper], got 20"),
    ("cardinal_nodes_1", [("    cardinal_nodes: 9\n", "    cardinal_nodes: 1\n")],
     "spec.yaml:13: domains.right_stance.cardinal_nodes: expected an integer >= 2, got 1"),
    ("cardinal_nodes_negative", [("    cardinal_nodes: 9\n", "    cardinal_nodes: -3\n")],
     "spec.yaml:13: domains.right_stance.cardinal_nodes: expected an integer >= 2, got -3"),
    ("bezier_order_0", [("      bezier_order: 5\n", "      bezier_order: 0\n")],
     "spec.yaml:24: domains.right_stance.outputs.bezier_order: expected an integer >= 1, got 0"),
    ("epsilon_0", [("      epsilon: 10.0\n", "      epsilon: 0\n")],
     "spec.yaml:23: domains.right_stance.outputs.epsilon: expected a number > 0, got 0"),
    ("friction_negative", [("friction: 1}", "friction: -0.1}")],
     "spec.yaml:16: domains.right_stance.contacts[0].friction: expected a number >= 0, got -0.1"),
    ("offset_of_2", [("offset: [0, 0, -0.4]}", "offset: [0, -0.4]}")],
     "spec.yaml:8: robot.points.right_foot.offset: expected a list of 3 numbers [x, y, z], got a list of 2"),
    ("empty_linear", [("linear: {right_hip: 1.0}}", "linear: {}}")],
     "spec.yaml:26: domains.right_stance.outputs.position[0].linear: "
     "expected at least one {coordinate: coefficient} entry"),
    ("duplicate_key", [("    cardinal_nodes: 9\n", "    cardinal_nodes: 9\n    cardinal_nodes: 7\n")],
     "spec.yaml:14: domains.right_stance.cardinal_nodes: duplicate key 'cardinal_nodes' (first at line 13)"),
    ("duplicate_domain", [("  left_stance:\n", "  right_stance:\n")],
     "spec.yaml:30: domains.right_stance: duplicate key 'right_stance' (first at line 12)"),
    ("duplicate_constraint_name", [("name: swing_height", "name: stance_foot")],
     "spec.yaml:18: domains.right_stance.unilateral[0].name: duplicate constraint name 'stance_foot'; "
     "domains.right_stance.contacts[0] already uses it"),
    ("invalid_domain_name", [("  left_stance:\n", "  left stance:\n")],
     "spec.yaml:30: domains.left stance: invalid name 'left stance': use letters, digits and '_', "
     "not starting with a digit"),
    ("merge_of_a_number", [("  left_stance:\n", "  left_stance:\n    <<: 3\n")],
     "spec.yaml:31: domains.left_stance: '<<' merges a mapping or a list of mappings, got 3"),
    ("missing_urdf", [("robots/rabbit.urdf", "robots/rabit.urdf")],
     "spec.yaml:5: robot.urdf: URDF file 'robots/rabit.urdf' not found (resolved to {dir}/robots/rabit.urdf)"),
    ("file_guess_without_path", [(None, WALKER + "initial_guess: {type: file}\n")],
     "spec.yaml:67: initial_guess: missing required key 'path' (initial_guess type 'file' reads the guess from it)"),
    ("ipopt_option_bool", [(None, WALKER + "solver:\n  options: {warm_start_init_point: yes}\n")],
     "spec.yaml:68: solver.options.warm_start_init_point: expected a string or a number, got the boolean yes; "
     "IPOPT takes 'yes'/'no' as strings: quote it"),
    ("ipopt_option_with_own_key", [(None, WALKER + "solver:\n  options: {tol: 1e-3}\n")],
     "spec.yaml:68: solver.options.tol: 'tol' has its own solver key; set solver.tol instead"),
    ("no_edges", [(None, WALKER[: WALKER.index("edges:\n")] + "edges: []\n" + WALKER[WALKER.index("cost:\n"):])],
     "spec.yaml:48: edges: expected at least one entry, got an empty list"),
    # check_cycle, run at the end of load_spec
    ("edge_to_unknown_domain", [("    target: left_stance\n", "    target: left_stanc\n")],
     "spec.yaml:51: edges[0].target: unknown domain 'left_stanc'; did you mean 'left_stance'?"),
    ("domain_source_of_two_edges", [("  - source: left_stance\n", "  - source: right_stance\n")],
     "spec.yaml:54: edges[1]: domain 'right_stance' is the source of 2 edges (edges[0], edges[1]); "
     "a directed cycle needs exactly one"),
    ("domain_target_of_two_edges", [("    target: right_stance\n", "    target: left_stance\n")],
     "spec.yaml:54: edges[1]: domain 'left_stance' is the target of 2 edges (edges[0], edges[1]); "
     "a directed cycle needs exactly one"),
    ("two_disjoint_cycles", [("    target: right_stance\n", "    target: LEFT\n"),
                             ("    target: left_stance\n", "    target: right_stance\n"),
                             ("    target: LEFT\n", "    target: left_stance\n")],
     "spec.yaml:54: edges[1]: the edges form 2 disjoint cycles (right_stance -> right_stance, "
     "left_stance -> left_stance); a hybrid system needs a single directed cycle through all domains"),
    ("domain_with_no_incoming_edge", [(SECOND_EDGE, "")],
     "spec.yaml:12: domains.right_stance: domain 'right_stance' is the target of no edge; "
     "a directed cycle needs exactly one"),
    ("added_mass_axis_twice", [("domains:\n", ADDED_MASS.format(axes="[x, z, x]", name="sled") + "domains:\n")],
     "spec.yaml:13: robot.added_masses[1].axes[2]: axis 'x' is given twice"),
    ("added_mass_weight_not_a_boolean", [("domains:\n", ADDED_MASS.format(axes="[z], weight: 1", name="sled")
                                          + "domains:\n")],
     "spec.yaml:13: robot.added_masses[1].weight: expected true or false, got 1"),
    ("added_mass_name_twice", [("domains:\n", ADDED_MASS.format(axes="[z]", name="boom") + "domains:\n")],
     "spec.yaml:13: robot.added_masses[1].name: duplicate added mass name 'boom'; "
     "robot.added_masses[0] already uses it"),
]


@pytest.mark.parametrize("edits, expected", [c[1:] for c in LOAD_ERRORS], ids=[c[0] for c in LOAD_ERRORS])
def test_load_errors(workdir, edits, expected):
    assert load_error(workdir, edits) == expected.replace("{dir}", str(workdir))


# ----------------------------------------------------------------------------------------------------------------
# Broken specs: check_names

HIP = "    hip: {link: torso, offset: [0, 0, 0]}\n"
SPRING = (HIP, HIP + "  springs:\n    - {joint: left_ankle, stiffness: 100, damping: 1}\n")
RELABEL = "reset: {impact: plastic, free: [BasePosX]}"

NAME_ERRORS = [
    ("unknown_actuated_joint", [("actuated: [right_hip, right_knee,", "actuated: [right_hip, right_kne,")],
     "spec.yaml:14: domains.right_stance.actuated[1]: unknown joint 'right_kne'; did you mean 'right_knee'?"),
    ("actuated_coordinate", [("actuated: [right_hip,", "actuated: [BaseRotY,")],
     "spec.yaml:14: domains.right_stance.actuated[0]: 'BaseRotY' is a coordinate but not an actuable joint"),
    ("actuated_twice", [("actuated: [right_hip, right_knee, left_hip, left_knee]",
                         "actuated: [right_hip, right_knee, left_hip, right_hip]")],
     "spec.yaml:14: domains.right_stance.actuated[3]: 'right_hip' is already actuated at "
     "domains.right_stance.actuated[0]"),
    ("unknown_phase_coordinate", [("linear: {BaseRotY: 1.0, right_hip", "linear: {BaseRotX: 1.0, right_hip")],
     "spec.yaml:20: domains.right_stance.phase_variable.linear.BaseRotX: unknown coordinate 'BaseRotX'; "
     "did you mean 'BaseRotY'?"),
    ("unknown_output_coordinate", [("linear: {right_hip: 1.0}}", "linear: {right_hip: 1.0, torso: 0.5}}")],
     "spec.yaml:26: domains.right_stance.outputs.position[0].linear.torso: unknown coordinate 'torso'"),
    ("unknown_guard_point", [("guard: {point: left_foot", "guard: {point: left_fot")],
     "spec.yaml:52: edges[0].guard.point: unknown point 'left_fot'; did you mean 'left_foot'?"),
    ("unknown_contact_point", [("point: right_foot, type", "point: rightfoot, type")],
     "spec.yaml:16: domains.right_stance.contacts[0].point: unknown point 'rightfoot'; did you mean 'right_foot'?"),
    ("unknown_unilateral_point", [("point: left_foot, axis: z}", "point: swing_foot, axis: z}")],
     "spec.yaml:18: domains.right_stance.unilateral[0].point: unknown point 'swing_foot'; did you mean 'right_foot'?"),
    ("unknown_constraint_point", [("point: hip, axis: x", "point: hips, axis: x")],
     "spec.yaml:61: constraints[0].point: unknown point 'hips'; did you mean 'hip'?"),
    ("unknown_link", [("link: right_shin", "link: right_shn")],
     "spec.yaml:8: robot.points.right_foot.link: unknown link 'right_shn'; did you mean 'right_shin'?"),
    ("unknown_spring_joint", [SPRING],
     "spec.yaml:12: robot.springs[0].joint: unknown coordinate 'left_ankle'; did you mean 'left_knee'?"),
    ("unknown_holonomic_coordinate", [("    cardinal_nodes: 9\n", "    cardinal_nodes: 9\n    holonomic:\n"
                                                                 "      - {name: height, coordinate: BasPosZ}\n")],
     "spec.yaml:15: domains.right_stance.holonomic[0].coordinate: unknown coordinate 'BasPosZ'; "
     "did you mean 'BasePosZ'?"),
    ("unknown_free_coordinate", [("free: [BasePosX]", "free: [BasPosX]")],
     "spec.yaml:53: edges[0].reset.free[0]: unknown coordinate 'BasPosX'; did you mean 'BasePosX'?"),
    ("unknown_negate_coordinate", [(RELABEL, RELABEL[:-1] + ", relabel: {negate: [BaseRotZ]}}")],
     "spec.yaml:53: edges[0].reset.relabel.negate[0]: unknown coordinate 'BaseRotZ'; did you mean 'BaseRotY'?"),
    ("unknown_swap_coordinate", [(RELABEL, RELABEL[:-1] + ", relabel: {swap: [[right_hip, left_hipp]]}}")],
     "spec.yaml:53: edges[0].reset.relabel.swap[0][1]: unknown coordinate 'left_hipp'; did you mean 'left_hip'?"),
    ("swap_with_itself", [(RELABEL, RELABEL[:-1] + ", relabel: {swap: [[right_hip, right_hip]]}}")],
     "spec.yaml:53: edges[0].reset.relabel.swap[0][1]: 'right_hip' is swapped with itself; a swap pair names two "
     "different coordinates"),
    ("swapped_twice",
     [(RELABEL, RELABEL[:-1] + ", relabel: {swap: [[right_hip, left_hip], [right_knee, right_hip]]}}")],
     "spec.yaml:53: edges[0].reset.relabel.swap[1][1]: 'right_hip' is already swapped at "
     "edges[0].reset.relabel.swap[0][0]"),
    ("unknown_torque_joint", [("torque: {all: [-100, 100]}", "torque: {all: [-100, 100], right_hipp: [-50, 50]}")],
     "spec.yaml:63: bounds.torque.right_hipp: unknown joint 'right_hipp'; did you mean 'right_hip'?"),
    ("unknown_duration_domain", [("duration: {right_stance:", "duration: {right_stanse:")],
     "spec.yaml:64: bounds.duration.right_stanse: unknown domain 'right_stanse'; did you mean 'right_stance'?"),
    ("unknown_bound_coordinate", [("coordinates: {BasePosZ:", "coordinates: {BasePoseZ:")],
     "spec.yaml:65: bounds.coordinates.BasePoseZ: unknown coordinate 'BasePoseZ'; did you mean 'BasePosZ'?"),
    ("unknown_velocity_coordinate", [("velocities: {all: [-20, 20]}", "velocities: {all: [-20, 20], knee: [-5, 5]}")],
     "spec.yaml:66: bounds.velocities.knee: unknown coordinate 'knee'; did you mean 'left_knee'?"),
]


@pytest.mark.parametrize("edits, expected", [c[1:] for c in NAME_ERRORS], ids=[c[0] for c in NAME_ERRORS])
def test_name_errors(workdir, edits, expected):
    spec = load_spec(write(workdir, edited(edits)))
    with pytest.raises(SpecError) as info:
        check_names(spec, COORDINATES, JOINTS, LINKS)
    assert str(info.value) == expected


def test_walker_names_check(workdir):
    check_names(load_spec(write(workdir, WALKER)), COORDINATES, JOINTS, LINKS)


def test_all_is_allowed_in_bounds(workdir):
    text = edited([("coordinates: {BasePosZ: [0.4, 1.0],", "coordinates: {all: [-10, 10], BasePosZ: [0.4, 1.0],"),
                   ("duration: {right_stance: [0.2, 1.5],", "duration: {all: [0.1, 2], right_stance: [0.2, 1.5],")])
    spec = load_spec(write(workdir, text))
    check_names(spec, COORDINATES, JOINTS, LINKS)
    assert spec.bounds.coordinates["all"].upper == 10.0


def test_errors_have_no_traceback_for_odd_yaml(workdir):
    """A few odd-but-valid YAML documents: each is a SpecError, never another exception."""
    odd = [
        "- just\n- a list\n",
        "hybridc: 1\nname: x\nrobot: null\n",
        "hybridc: 1\n? [a, b]\n: 3\n",
        "hybridc: 1\nname: x\nrobot: &a {<<: *a}\n",
        "hybridc: 1\nname: x\nrobot: &a [*a]\n",
        "hybridc: 1\nname: 'x\x07'\n",
        "hybridc: 1\nname: x\nrobot: {urdf: robots/rabbit.urdf, base: planar, gravity: 1" + "0" * 400 + "}\n",
        "hybridc: !!float 1\n",
        "\t- tab\n",
        "hybridc: 1\n---\nhybridc: 1\n",
    ]
    for text in odd:
        with pytest.raises(SpecError) as info:
            load_spec(write(workdir, text))
        assert str(info.value).startswith("spec.yaml:"), str(info.value)
        assert "\n" not in str(info.value)


SHIPPED_URDFS = sorted(ROOT.glob("specs/robots/*.urdf")) + sorted(ROOT.glob("tests/specs/robots/*.urdf"))


@pytest.mark.parametrize("urdf", SHIPPED_URDFS, ids=[p.name for p in SHIPPED_URDFS])
@pytest.mark.parametrize("base", ["fixed", "planar", "floating"])
def test_shipped_urdfs_are_physical(urdf, base):
    """Their massless frame links hang on fixed joints, so they are part of a body with mass."""
    assert urdf_problem(str(urdf), base) is None


def test_a_body_held_to_the_world_needs_no_mass(tmp_path):
    urdf = tmp_path / "held.urdf"
    urdf.write_text((ROOT / "specs" / "robots" / "rabbit.urdf").read_text()
                    .replace('<mass value="12.0"/>', '<mass value="0"/>'))
    assert urdf_problem(str(urdf), "fixed") is None
    assert urdf_problem(str(urdf), "planar") == \
        "line 21: link 'torso': mass 0 kg; a moving link needs a mass > 0"
