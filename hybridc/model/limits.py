"""URDF limits that look like placeholders: a revolute range of a full turn or more (a joint with no real stop
written as ±π, ±2π or ±1e16), and an effort far above what the robot's weight and size need.

The effort rule: no joint of a walking robot needs more than its whole weight m g held at the full length L of
the robot (the farthest of its joint origins and of the spec's points from the base, at q = 0, which for a
biped is about a leg), and a generous margin for dynamics: an effort above EFFORT_FACTOR · m g L is taken for a
placeholder. RABBIT (32 kg, 0.8 m): 1256 N m against its efforts of 100 N m; DURUS (its knees and hips 400 and
450 N m) has room too.
"""
from __future__ import annotations

import math

import numpy as np

from .mirror import robot_size
from .urdf import parse_xml

EFFORT_FACTOR = 5.0
FULL_TURN = 2 * math.pi


def robot_length(mb, positions=()) -> float:
    """L of the effort rule: the farthest joint origin, or point (world positions at q = 0, where a floating or
    planar base sits at the origin; e.g. the feet), from the base."""
    return max([robot_size(mb)] + [float(np.linalg.norm(p)) for p in positions])


def effort_bound(mass: float, gravity: float, length: float) -> float:
    """The largest effort that is not taken for a placeholder, N m: EFFORT_FACTOR · m g L."""
    return EFFORT_FACTOR * mass * gravity * length


def effort_rule(mass: float, gravity: float, length: float) -> str:
    return f"{EFFORT_FACTOR:g} x {mass:.3g} kg x {gravity:g} m/s² x {length:.2f} m"


def placeholder_limits(urdf: str, mass: float, gravity: float, length: float, skip_range=(), skip_effort=()) -> list:
    """[(line, message)]: one per placeholder limit of the URDF at `urdf`, revolute ranges of 2π or more (but of the
    joints in `skip_range`) and efforts above the `effort_bound` of a robot of `mass` and `length` (but of the
    joints in `skip_effort`)."""
    bound = effort_bound(mass, gravity, length)
    out = []
    for e in parse_xml(urdf).children:
        if e.tag != "joint" or e.attrib.get("type") not in ("revolute", "prismatic"):
            continue
        limit, name = e.find("limit"), e.attrib.get("name", "")
        if limit is None:
            continue
        lower, upper = (float(limit.attrib.get(k, "nan")) for k in ("lower", "upper"))
        if e.attrib["type"] == "revolute" and name not in skip_range and upper - lower >= FULL_TURN - 1e-9:
            out.append((limit.line, f"joint '{name}': range [{lower:g}, {upper:g}] spans a full turn or more, a "
                                    "placeholder rather than the joint's travel; give its travel in bounds.coordinates"))
        effort = float(limit.attrib.get("effort", "nan"))
        if name not in skip_effort and effort > bound:
            unit = "N m" if e.attrib["type"] == "revolute" else "N"
            out.append((limit.line, f"joint '{name}': effort {effort:g} {unit} is far above what the robot needs "
                                    f"(at most {bound:.0f} {unit} = {effort_rule(mass, gravity, length)}), "
                                    "a placeholder; give the motor's limit in bounds.torque"))
    return out
