"""URDF limits that look like placeholders (hybridc/model/limits.py): a warning line each from `check`, none once
the spec bounds the joint, and `hybridc new` writes the bound of the rule instead of the effort."""
from __future__ import annotations

import os
import re

from hybridc.cli import main

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RABBIT = os.path.join(ROOT, "specs", "rabbit.yaml")
STRIDER = os.path.join(ROOT, "docs", "tutorial", "strider.urdf")


def _placeholder_rabbit(tmp_path) -> str:
    """RABBIT's URDF with the hips turning all the way round and a left knee of 10 kN m."""
    text = open(os.path.join(ROOT, "specs", "robots", "rabbit.urdf")).read()
    parts = text.split('<joint name="left_knee"')
    parts[1] = parts[1].replace('effort="100"', 'effort="10000"', 1)
    text = '<joint name="left_knee"'.join(parts).replace('lower="-3.14" upper="3.14"', 'lower="-3.1416" upper="3.1416"')
    urdf = tmp_path / "placeholder.urdf"
    urdf.write_text(text)
    return str(urdf)


def test_check_warns_about_each_placeholder_limit_it_uses(tmp_path, capsys):
    urdf = _placeholder_rabbit(tmp_path)
    # the hips and the left knee unbounded by the spec: their URDF limits are the bounds
    bounds = "bounds={coordinates: {BasePosZ: [0.4, 1.0], right_knee: [0, 1.5]}, torque: {right_knee: [-90, 90]}}"
    assert main(["check", RABBIT, "--set", f"robot.urdf={urdf}", "--set", bounds]) == 0
    lines = capsys.readouterr().err.splitlines()
    prefix = rf"hybridc: warning: {re.escape(RABBIT)}:11: robot.urdf: URDF '{re.escape(urdf)}' line \d+: "
    ranges = [ln for ln in lines if "spans a full turn" in ln]
    efforts = [ln for ln in lines if "effort" in ln]
    assert len(lines) == 3 + 1, lines  # the left knee: a range and an effort
    assert sorted(re.match(prefix + r"joint '(\w+)'", ln).group(1) for ln in ranges) == [
        "left_hip", "left_knee", "right_hip"]
    assert re.fullmatch(prefix + r"joint 'left_knee': effort 10000 N m is far above what the robot needs \(at most "
                        r"1256 N m = 5 x 32 kg x 9\.81 m/s² x 0\.80 m\), a placeholder; give the motor's limit in "
                        r"bounds\.torque", efforts[-1]), efforts
    assert len(efforts) == 1  # the hips' 100 N m are plausible


def test_no_warning_once_the_spec_bounds_the_joints(tmp_path, capsys):
    urdf = _placeholder_rabbit(tmp_path)
    assert main(["check", RABBIT, "--set", f"robot.urdf={urdf}"]) == 0  # RABBIT bounds every torque and joint
    assert "warning" not in capsys.readouterr().err


def test_new_writes_the_rule_instead_of_a_placeholder_effort(tmp_path, capsys):
    urdf = tmp_path / "strider.urdf"
    urdf.write_text(open(STRIDER).read().replace('effort="60"', 'effort="10000"'))
    assert main(["new", "--urdf", str(urdf), "--out", str(tmp_path / "s.yaml")]) == 0
    text = (tmp_path / "s.yaml").read_text()
    assert "torque: {all: [-840, 840]}" in text  # 5 x 19 kg x 9.81 m/s² x 0.90 m = 839 N m
    assert ("# TODO: the URDF's effort of left_hip, left_knee, right_hip, right_knee, 10000 N m, looks like a "
            "placeholder; instead, 5 x 19 kg x 9.81 m/s² x 0.90 m (rounded)") in text
    assert "10000" not in text.split("# TODO: the URDF's effort")[0]
