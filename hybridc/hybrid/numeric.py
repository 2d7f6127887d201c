"""Numerical values of a domain's quantities with pinocchio, for decisions taken before the NLP exists: the
initial guess, and the structural checks that ask whether a gradient lies in the span of the holonomic
constraints' gradients. (The independent verification of a solution evaluates these quantities its own way,
from pinocchio's frame kinematics in hybridc/model/mechanics.py.)"""
from __future__ import annotations

import numpy as np


def linear_value(num, expr, q) -> float:
    """A LinearExpr (coordinates and point coordinates) at q; `num` is a PinocchioModel."""
    v = float(expr.coeffs @ q)
    for point, axis, coeff in expr.points:
        v += coeff * num.point(q, point.link, point.offset)[axis]
    return v


def linear_gradient(num, expr, q) -> np.ndarray:
    g = expr.coeffs.copy()
    for point, axis, coeff in expr.points:
        g += coeff * num.point_jacobian(q, point.link, point.offset)[axis]
    return g


def holonomic_values(num, dom, q) -> tuple:
    """(η_v(q), the name of the constraint of each row): contact positions along the held axes, orientation
    components (R21, -R20, R10) of the contact link (a contact's in ground coordinates), then held coordinates."""
    values, owners = [], []
    for c in dom.held_frames:
        p = c.frame_position(num.point(q, c.point.link, c.point.offset))
        values += [p[a] for a in c.axes]
        if c.rotations:
            R = c.frame_rotation(num.link_rotation(q, c.point.link))
            values += [(R[2][1], -R[2][0], R[1][0])[r] for r in c.rotations]
        owners += [f"{'holonomic constraint' if c.type == 'hold' else 'contact'} '{c.name}'"] * c.size
    values += [q[i] for _, i in dom.holonomic_coordinates]
    owners += [f"holonomic constraint '{h}'" for h, _ in dom.holonomic_coordinates]
    return [float(v) for v in values], owners


def holonomic_jacobian(num, dom, q) -> np.ndarray:
    """∂η_v/∂q at q by central differences of `holonomic_values`."""
    return central_jacobian(lambda x: holonomic_values(num, dom, x)[0], q)


def central_jacobian(f, q, h: float = 1e-6) -> np.ndarray:
    """∂f/∂q by central differences (rows: outputs of f)."""
    cols = []
    for k in range(len(q)):
        e = np.zeros(len(q))
        e[k] = h
        cols.append((np.atleast_1d(f(q + e)) - np.atleast_1d(f(q - e))) / (2 * h))
    return np.array(cols).T


def row_space_residual(J: np.ndarray, g: np.ndarray) -> tuple:
    """(relative residual, coefficients) of the least-squares combination of the rows of J closest to g."""
    y = np.linalg.lstsq(J.T, g, rcond=None)[0]
    return float(np.linalg.norm(J.T @ y - g) / max(np.linalg.norm(g), 1e-12)), y


def in_row_space(J: np.ndarray, g: np.ndarray, rtol: float = 1e-6) -> tuple:
    """Whether g is a combination of the rows of J (relative residual <= rtol), and the coefficients."""
    residual, y = row_space_residual(J, g)
    return residual <= rtol, y
