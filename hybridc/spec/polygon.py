"""Support polygons of flat contacts (eq. 8 with a sole that is not a box): the convex hull of the sole's corners
and the half-planes that bound it. Plain Python, so that the loader checks a polygon before numpy loads."""
from __future__ import annotations

import math


def _turn(o, a, b) -> float:
    return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])


def convex_hull(points) -> list:
    """The corners of the convex hull of 2-D points, counter-clockwise (Andrew's monotone chain); points inside
    the hull or on one of its edges are not corners."""
    pts = sorted(set((float(x), float(y)) for x, y in points))
    if len(pts) < 3:
        return pts
    lower, upper = [], []
    for chain, seq in ((lower, pts), (upper, reversed(pts))):
        for p in seq:
            while len(chain) >= 2 and _turn(chain[-2], chain[-1], p) <= 0:
                chain.pop()
            chain.append(p)
    return lower[:-1] + upper[:-1]


def half_planes(corners) -> list:
    """(a, b, c) per edge of a counter-clockwise convex polygon, with (a, b) the unit outward normal: a point
    (x, y) is inside when a x + b y <= c for every edge. Unit normals make the rows of a rectangle those of the
    box form."""
    out = []
    for k, (x0, y0) in enumerate(corners):
        x1, y1 = corners[(k + 1) % len(corners)]
        length = math.hypot(x1 - x0, y1 - y0)
        a, b = (y1 - y0) / length, (x0 - x1) / length
        out.append((a, b, a * x0 + b * y0))
    return out


def polygon_problem(corners, given: int) -> str | None:
    """Why `corners` (the hull of `given` points) is no support polygon around the contact point, or None."""
    if len(corners) < 3:
        return f"the {given} points span no area (they lie on one line)"
    if len(corners) < given:
        return (f"only {len(corners)} of the {given} points are corners of their convex hull; a support polygon "
                "is convex, give its corners only")
    if any(c < 0 for _, _, c in half_planes(corners)):
        return "the polygon must contain the contact point (0, 0)"
    return None
