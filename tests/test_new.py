"""`hybridc new`: a commented starting spec from a URDF, whose only gap is the outputs; with the suggested outputs
uncommented it passes `hybridc check`."""
from __future__ import annotations

import os
import re

import pytest

from hybridc.cli import main
from test_mirror import with_world

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
ROBOTS = os.path.join(ROOT, "specs", "robots")
STRIDER = os.path.join(ROOT, "docs", "tutorial", "strider.urdf")


def fill_outputs(text: str) -> str:
    """What the spec's TODO asks: delete the [] and uncomment the suggested outputs."""
    assert "      position: []\n" in text
    return text.replace("      position: []\n", "      position:\n").replace("      # - {name:", "        - {name:")


@pytest.mark.parametrize("urdf, base, outputs", [
    (os.path.join(ROBOTS, "rabbit.urdf"), "planar", 4),
    (STRIDER, "planar", 4),
    (os.path.join(ROBOTS, "rabbit.urdf"), "fixed", 3),  # fully actuated: a velocity output, 3 position outputs
    (os.path.join(ROBOTS, "durus.urdf"), "floating", 17),
], ids=["rabbit-planar", "strider-planar", "rabbit-fixed", "durus-floating"])
def test_the_starting_spec_checks_once_the_outputs_are_filled(tmp_path, capsys, urdf, base, outputs):
    spec = tmp_path / "walk.yaml"
    assert main(["new", "--urdf", urdf, "--base", base, "--out", str(spec)]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {spec}: a starting spec for {urdf} with a {base} base")
    text = spec.read_text()
    assert "TODO" in text and f"urdf: {os.path.relpath(urdf, tmp_path)}" in text and f"base: {base}" in text
    assert f"Eq. (16) asks for exactly {outputs} position" in text

    assert main(["check", str(spec)]) == 2  # the outputs are empty
    err = capsys.readouterr().err
    assert re.search(rf"has 0 position outputs but eq\. \(16\) requires {outputs} ", err), err

    spec.write_text(fill_outputs(text))
    assert main(["check", str(spec)]) == 0, capsys.readouterr().err
    assert ": spec OK; NLP " in capsys.readouterr().out


def test_the_strider_spec(tmp_path, capsys):
    """Feet at the chain ends, the right foot in contact, the left one swinging and striking, the legs swapped at
    the impact, the stance leg's angle as phase variable, a hip height from the leg length."""
    assert main(["new", "--urdf", STRIDER, "--out", str(tmp_path / "s.yaml")]) == 0
    text = (tmp_path / "s.yaml").read_text()
    for line in ("right_foot: {link: right_foot, offset: [0, 0, 0]}", "hip: {link: torso, offset: [0, 0, 0]}",
                 "- {name: stance_foot, point: right_foot, type: point, friction: 0.6}",
                 "guard: {point: left_foot, axis: z, direction: falling, min_speed: 0.1}",
                 "swap: [[right_hip, left_hip], [right_knee, left_knee]]",
                 "linear: {BaseRotY: 1.0, right_hip: 1.0, right_knee: 0.5}",
                 "BasePosZ: [0.45, 0.95]", "torque: {all: [-60, 60]}", "domain_parameters: per_domain"):
        assert line in text, line


def test_without_out_the_spec_goes_to_stdout(capsys):
    assert main(["new", "--urdf", STRIDER]) == 0
    out = capsys.readouterr().out
    assert out.startswith("# strider: a starting spec") and "hybridc: 1\n" in out


def test_new_does_not_overwrite(tmp_path, capsys):
    spec = tmp_path / "walk.yaml"
    spec.write_text("mine\n")
    assert main(["new", "--urdf", STRIDER, "--out", str(spec)]) == 2
    assert capsys.readouterr().err == (f"hybridc: error: '{spec}' exists; hybridc new does not overwrite a spec, "
                                       "choose another --out\n")
    assert spec.read_text() == "mine\n"


def test_a_broken_urdf_is_one_line(tmp_path, capsys):
    urdf = tmp_path / "broken.urdf"
    urdf.write_text(open(STRIDER).read().replace('<child link="left_shin"/>', '<child link="left_shinn"/>'))
    assert main(["new", "--urdf", str(urdf), "--out", str(tmp_path / "walk.yaml")]) == 2
    err = capsys.readouterr().err
    assert err == (f"hybridc: error: cannot read URDF '{urdf}': line 86: joint 'left_knee' names child link "
                   "'left_shinn', which is not a link of the URDF; did you mean 'left_shin'?\n")
    assert not (tmp_path / "walk.yaml").exists()
    assert main(["new", "--urdf", str(tmp_path / "none.urdf")]) == 2
    assert capsys.readouterr().err == f"hybridc: error: URDF file '{tmp_path / 'none.urdf'}' not found\n"


def test_a_humanoid_as_published(tmp_path, capsys):
    """DURUS with a world link: a floating base, the feet as the only points, the mirror's relabelling, a
    torque bound per joint from the efforts, and with the outputs filled in, a spec that checks."""
    urdf = with_world(tmp_path, os.path.join(ROBOTS, "durus.urdf"), "BaseRotZLink", "floating")
    spec = tmp_path / "walk.yaml"
    assert main(["new", "--urdf", urdf, "--out", str(spec)]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {spec}: a starting spec for {urdf} with a floating base "
                                              "(the URDF's root joint 'world_joint' is floating); ")
    text = spec.read_text()
    points = re.findall(r"^    (\w+): \{link: (\w+), offset: \[([^]]*)\]\}", text, flags=re.M)
    assert points == [("RightFootContact", "RightFootContact", "0, 0, 0"),
                      ("LeftFootContact", "LeftFootContact", "0, 0, 0"), ("hip", "BaseRotZLink", "0, 0, 0")]
    assert "negate: [BasePosY, BaseRotZ, BaseRotX, LeftHipYaw, LeftHipRoll, LeftAnkleRoll, RightHipYaw" in text
    bounds = text[text.index("  torque:"):text.index("  duration:")]
    assert re.findall(r"^    (\w+): \[(-?\d+), (\d+)\]", bounds, flags=re.M) == [
        ("all", "-400", "400")] + [(f"{side}{joint}", "-450", "450") for side in ("Left", "Right")
                                   for joint in ("HipRoll", "HipPitch", "KneePitch")]
    assert "also LeftFootSpring, RightFootSpring: effort 0 or none in the URDF" in bounds
    spec.write_text(fill_outputs(text))
    assert main(["check", str(spec)]) == 0, capsys.readouterr().err

    assert main(["new", "--urdf", urdf, "--base", "planar"]) == 2
    assert capsys.readouterr().err == (
        f"hybridc: error: expected --base floating, got 'planar': the URDF's root joint 'world_joint' (line "
        f"112 of '{urdf}') is floating; --base floating is the way (hybridc's own base then replaces the joint and "
        "the link 'world')\n")


def test_the_feet_sit_on_their_soles(tmp_path, capsys):
    """A foot with a collision box: the point at the bottom of the box, the leg length to there."""
    text = open(STRIDER).read()
    for side in ("right", "left"):
        text = text.replace(f'<link name="{side}_foot"/>', f'<link name="{side}_foot">\n    <collision>\n'
                            '      <origin xyz="0.03 0 -0.02" rpy="0 0 0"/>\n'
                            '      <geometry><box size="0.12 0.06 0.04"/></geometry>\n    </collision>\n'
                            '    <visual><geometry><sphere radius="0.5"/></geometry></visual>\n  </link>')
    urdf = tmp_path / "soles.urdf"
    urdf.write_text(text)
    assert main(["new", "--urdf", str(urdf)]) == 0
    out = capsys.readouterr().out
    assert "right_foot: {link: right_foot, offset: [0.03, 0, -0.04]}" in out  # the collision shape, not the visual
    assert "BasePosZ: [0.47, 0.99]" in out and "the legs are 0.94 m long when straight" in out
