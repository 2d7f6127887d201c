#!/usr/bin/env python3
"""Writes bench/robots/durus_arms.urdf: DURUS (specs/robots/durus.urdf: legs, foot springs, waist and torso,
unchanged) with two arms of four revolute joints each on the torso link WaistPitchLink.

    python bench/robots/make_durus_arms.py [--print]

(`--print`: write the URDF to stdout instead.)

Each arm: shoulder pitch (about +y), shoulder roll (about +x), shoulder yaw (about +z), elbow pitch (about +y),
in that order from the torso, with the conventions of durus.urdf (every frame world-aligned at q = 0, pitch
positive = the segment below the joint swings backward, so elbow flexion, forearm forward, is negative). The
left arm is the mirror image of the right one in the sagittal plane: origins and centres of mass mirrored in y,
the roll and yaw limits mirrored (lower <-> -upper), the pitch limits the same. The figures are round numbers of
a humanoid of DURUS's size, not a measured robot:

| link | mass | what |
|---|---|---|
| <Side>ShoulderPitchLink | 0.4 kg | the shoulder's roll motor |
| <Side>ShoulderRollLink | 0.4 kg | the shoulder's yaw motor |
| <Side>ShoulderYawLink | 2.5 kg | the upper arm, 0.28 m, centre of mass 0.12 m below the shoulder |
| <Side>ElbowPitchLink | 1.5 kg | forearm and hand, 0.28 m, centre of mass 0.12 m below the elbow |

The shoulders sit 0.40 m above the waist joints, 0.21 m to each side and 0.07 m behind them (the torso's
centre of mass is 0.079 m behind and 0.205 m above them). The arms add 9.6 kg (89.9 kg in all) and 8
coordinates (31 with the floating base).
"""
from __future__ import annotations

import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
SOURCE = os.path.join(ROOT, "specs", "robots", "durus.urdf")
OUT = os.path.join(HERE, "durus_arms.urdf")

SHOULDER = (-0.07, 0.21, 0.40)          # left shoulder in WaistPitchLink's frame
UPPER_ARM = 0.28                        # shoulder to elbow, m
# (link, mass, centre of mass (left side), (ixx, iyy, izz))
LINKS = {
    "ShoulderPitchLink": (0.4, (0.0, 0.0, 0.0), (4e-4, 4e-4, 4e-4)),
    "ShoulderRollLink": (0.4, (0.0, 0.0, 0.0), (4e-4, 4e-4, 4e-4)),
    # cylinders: m (3 r^2 + L^2) / 12 about the centre of mass, m r^2 / 2 along the axis; r = 0.04 m
    "ShoulderYawLink": (2.5, (0.0, 0.0, -0.12), (0.01733, 0.01733, 0.002)),
    "ElbowPitchLink": (1.5, (0.0, 0.0, -0.12), (0.01040, 0.01040, 0.0012)),
}
# (joint, axis, origin in the parent's frame (left side), left limits, effort N m, what positive means)
JOINTS = [
    ("ShoulderPitch", "0 1 0", SHOULDER, (-1.57079632679, 1.57079632679), 150.0,
     "the arm swings backward"),
    ("ShoulderRoll", "1 0 0", (0.0, 0.0, 0.0), (-0.349065850399, 1.57079632679), 150.0,
     "the left arm moves out to the side"),
    ("ShoulderYaw", "0 0 1", (0.0, 0.0, 0.0), (-1.0471975512, 1.0471975512), 80.0,
     "the upper arm turns about its own axis, its front to the left"),
    ("ElbowPitch", "0 1 0", (0.0, 0.0, -UPPER_ARM), (-2.35619449019, 0.0), 80.0,
     "the forearm swings backward; flexion (forearm forward) is negative"),
]
MIRRORED = {"ShoulderRoll", "ShoulderYaw"}   # axes in the x-z plane: the mirror flips their sign


def fmt(v: float) -> str:
    return f"{v + 0.0:.12g}"   # + 0.0: no "-0"


def arm(side: str) -> str:
    s = 1.0 if side == "Left" else -1.0
    parent = "WaistPitchLink"
    out = [f"  <!-- {side.lower()} arm -->"]
    for (joint, axis, origin, (lo, hi), effort, what), link in zip(JOINTS, LINKS):
        if side == "Right" and joint in MIRRORED:
            lo, hi = -hi, -lo
        x, y, z = origin
        mass, (cx, cy, cz), (ixx, iyy, izz) = LINKS[link]
        out += [
            f"  <!-- {side}{joint}: positive about +{'xyz'[axis.split().index('1')]}: "
            f"{what if side == 'Left' or joint not in MIRRORED else mirrored_text(joint)} -->",
            f'  <joint name="{side}{joint}" type="revolute">',
            f'    <origin xyz="{fmt(x)} {fmt(s * y)} {fmt(z)}" rpy="0 0 0"/>',
            f'    <axis xyz="{axis}"/>',
            f'    <parent link="{parent}"/>',
            f'    <child link="{side}{link}"/>',
            f'    <limit lower="{fmt(lo)}" upper="{fmt(hi)}" effort="{fmt(effort)}" velocity="10.0"/>',
            "  </joint>",
            f'  <link name="{side}{link}">',
            "    <inertial>",
            f'      <origin xyz="{fmt(cx)} {fmt(s * cy)} {fmt(cz)}" rpy="0 0 0"/>',
            f'      <mass value="{fmt(mass)}"/>',
            f'      <inertia ixx="{fmt(ixx)}" ixy="0" ixz="0" iyy="{fmt(iyy)}" iyz="0" izz="{fmt(izz)}"/>',
            "    </inertial>",
            "  </link>",
        ]
        parent = f"{side}{link}"
    return "\n".join(out) + "\n\n"


def mirrored_text(joint: str) -> str:
    return {"ShoulderRoll": "the right arm moves in, toward the torso (out to the side is negative)",
            "ShoulderYaw": "the upper arm turns about its own axis, its front to the left"}[joint]


NOTE = """
  DURUS WITH ARMS (bench/robots/durus_arms.urdf, written by bench/robots/make_durus_arms.py; do not edit by hand)
  The DURUS model below (legs, foot springs, waist, torso: every figure unchanged) with two arms of four
  revolute joints each on the torso link WaistPitchLink: <Side>ShoulderPitch (+y), <Side>ShoulderRoll (+x),
  <Side>ShoulderYaw (+z), <Side>ElbowPitch (+y). The arms are not DURUS's and not from the source below: their
  figures are round numbers of a humanoid of this size (the generator's docstring lists them). Upper arm 2.5 kg,
  forearm 1.5 kg, 0.4 kg at each of the two shoulder links; 89.9 kg in all, 31 coordinates with the floating
  base. The arms are mirror images: roll and yaw change sign under the mirror y -> -y, pitch does not.
"""


def main() -> None:
    text = open(SOURCE).read()
    text = text.replace("<!--\n", "<!--" + NOTE + "\n", 1)
    text = text.replace('<robot name="durus">', '<robot name="durus_arms">', 1)
    anchor = "  <!-- left leg -->"
    assert anchor in text
    text = text.replace(anchor, arm("Left") + arm("Right") + anchor, 1)
    assert re.search(r'<link name="RightElbowPitchLink">', text)
    if "--print" in sys.argv[1:]:
        sys.stdout.write(text)
        return
    with open(OUT, "w") as fh:
        fh.write(text)
    print(f"wrote {os.path.relpath(OUT, ROOT)}")


if __name__ == "__main__":
    main()
