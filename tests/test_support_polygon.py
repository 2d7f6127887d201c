"""Support polygons of flat contacts (eq. 8): a ZMP region given as the corners of a convex polygon, or as the
convex hull of sole points of the contact's link, instead of the box `{x, y}`. The rows are those of the
generated kernels (symbolic) and of the independent verification (numeric), which must agree; a rectangle gives
the box's rows. The mistakes are in tests/bad_specs/ (zmp_*)."""
from __future__ import annotations

import os
import re

import numpy as np
import symengine as se

from hybridc.gait import verify
from hybridc.hybrid.system import build_hybrid_system
from hybridc.pipeline import Pipeline
from hybridc.symbolic import kernels

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BOX = "zmp: {x: [-0.1, 0.2], y: [-0.2, 0.1]}"


def _stance_foot(tmp_path, zmp: str, points: str = ""):
    """The stance foot's contact model of DURUS (a flat foot, 6 wrench components) with `zmp` in place of the
    box, and `points` added to the robot."""
    text = open(os.path.join(ROOT, "specs", "durus_flat.yaml")).read()
    text = text.replace("urdf: robots/durus.urdf", f"urdf: {os.path.join(ROOT, 'specs', 'robots', 'durus.urdf')}")
    assert text.count(BOX) == 1
    text = text.replace(BOX, zmp).replace("  points:\n", "  points:\n" + points, 1)
    path = tmp_path / f"durus{len(os.listdir(tmp_path))}.yaml"
    path.write_text(text)
    spec, mb = Pipeline(str(path), quiet=True).front()
    system = build_hybrid_system(spec, mb)
    contact = system.domains[0].contacts[0]
    assert contact.name == "stance_foot" and contact.size == 6
    return contact


def _rows(contact, lam) -> tuple:
    """(names, the admissibility rows at the wrench `lam`) by the verification, checked against the generated
    kernels' symbolic rows at the same wrench."""
    names, values = verify.wrench_admissibility(contact, lam)[::-1]
    sym = se.symbols(f"l0:{contact.size}")
    rows, sym_names = kernels.wrench_admissibility(contact, list(sym))
    assert sym_names == names
    at = dict(zip(sym, lam))
    np.testing.assert_allclose([float(r.subs(at)) for r in rows], values, rtol=1e-12, atol=1e-12)
    return names, np.asarray(values, dtype=float)


def _wrench(fz, cop, rng) -> np.ndarray:
    """(f_x, f_y, f_z, m_x, m_y, m_z) with the centre of pressure (x, y) = (-m_y, m_x) / f_z at `cop`."""
    return np.array([rng.normal(0, 5), rng.normal(0, 5), fz, cop[1] * fz, -cop[0] * fz, rng.normal(0, 1)])


def _zmp_rows(names, values) -> np.ndarray:
    return np.sort([v for n, v in zip(names, values) if ".zmp" in n])


def test_a_rectangle_gives_the_box_constraints(tmp_path):
    box = _stance_foot(tmp_path, BOX)
    # the same rectangle, clockwise and from another corner: the polygon is the corners' hull
    polygon = _stance_foot(tmp_path, "zmp: {polygon: [[0.2, 0.1], [0.2, -0.2], [-0.1, -0.2], [-0.1, 0.1]]}")
    assert polygon.zmp == box.zmp  # the bounding box, which a planar base's row uses
    rng = np.random.default_rng(3)
    for _ in range(50):
        lam = rng.normal(0, [20, 20, 200, 30, 30, 5])  # any wrench, inside the sole or not, f_z of either sign
        box_names, box_rows = _rows(box, lam)
        polygon_names, polygon_rows = _rows(polygon, lam)
        # the same rows, only named by edge: the same feasible set
        np.testing.assert_allclose(_zmp_rows(polygon_names, polygon_rows), _zmp_rows(box_names, box_rows),
                                   rtol=1e-12, atol=1e-12)
        others = [v for n, v in zip(box_names, box_rows) if ".zmp" not in n]
        assert others == [v for n, v in zip(polygon_names, polygon_rows) if ".zmp" not in n]
    assert [n for n in polygon_names if ".zmp" in n] == [f"stance_foot.zmp[{k}]" for k in range(4)]


def test_a_trapezoid_from_the_corners_of_a_polygon(tmp_path):
    # a sole 0.2 m wide at the toe and 0.1 m at the heel
    c = _stance_foot(tmp_path, "zmp: {polygon: [[-0.1, -0.05], [0.2, -0.1], [0.2, 0.1], [-0.1, 0.05]]}")
    assert c.sole == [(-0.1, -0.05), (0.2, -0.1), (0.2, 0.1), (-0.1, 0.05)]
    rng = np.random.default_rng(4)
    inside = [(0.19, 0.095), (0.19, -0.095), (-0.09, 0.04), (0.0, 0.0), (0.05, 0.07)]
    outside = [(-0.09, 0.06), (0.05, 0.09), (0.21, 0.0), (-0.11, 0.0), (0.19, -0.11)]
    for cop in inside:
        names, rows = _rows(c, _wrench(150.0, cop, rng))
        assert min(_zmp_rows(names, rows)) > 0, cop
    for cop in outside:
        names, rows = _rows(c, _wrench(150.0, cop, rng))
        assert min(_zmp_rows(names, rows)) < 0, cop
    # the box of the heel's width would have refused the toe's corners
    assert c.zmp == {"x": (-0.1, 0.2), "y": (-0.1, 0.1)}


def test_a_sole_from_the_contact_links_points(tmp_path):
    points = "".join(f"    {name}: {{link: RightFootContact, offset: [{x}, {y}, 0]}}\n" for name, x, y in (
        ("toe_out", 0.2, -0.1), ("toe_in", 0.2, 0.1), ("heel_in", -0.1, 0.05), ("heel_out", -0.1, -0.05),
        ("mid", 0.05, 0.0)))  # inside the hull: no corner
    from_points = _stance_foot(tmp_path, "zmp: {points: [toe_out, toe_in, heel_in, heel_out, mid]}", points)
    corners = _stance_foot(tmp_path, "zmp: {polygon: [[-0.1, -0.05], [0.2, -0.1], [0.2, 0.1], [-0.1, 0.05]]}")
    assert from_points.sole == corners.sole
    rng = np.random.default_rng(5)
    for _ in range(20):
        lam = rng.normal(0, [20, 20, 200, 30, 30, 5])
        np.testing.assert_array_equal(_rows(from_points, lam)[1], _rows(corners, lam)[1])
