"""The ground: a plane through (0, 0, height) that climbs along +x at the angle `slope` (spec: `ground`).

Its frame G has the columns t = (cos s, 0, sin s) (up the slope), y and the normal n = (-sin s, 0, cos s). A
contact's position rows are the contact point's ground coordinates Gᵀ(p - o), o = (0, 0, height), so that its
normal row is the point's height above the plane and is held at 0; its orientation rows are those of Gᵀ R, so
that a foot flat on the slope holds (0, 0, 0); its wrench is a force along (t, y, n) and moments about the link's
axes. Every function takes numbers or SymEngine expressions, and a flat ground at height 0 leaves them as they
are (no factor 1.0 in the generated code).
"""
from __future__ import annotations

import math
from dataclasses import dataclass


@dataclass(frozen=True)
class GroundModel:
    height: float = 0.0
    slope: float = 0.0

    @property
    def frame(self) -> list:
        """G by rows: its columns are t, y and the normal n."""
        c, s = math.cos(self.slope), math.sin(self.slope)
        return [[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]]

    def _cs(self, num):
        return num(math.cos(self.slope)), num(math.sin(self.slope))

    def direction(self, v, num=float) -> list:
        """Gᵀ v: a world vector (a velocity, an acceleration, a column of a rotation) in ground axes."""
        if not self.slope:
            return list(v)
        c, s = self._cs(num)
        return [c * v[0] + s * v[2], v[1], c * v[2] - s * v[0]]

    def position(self, p, num=float) -> list:
        """Gᵀ (p - o): a world point in ground coordinates; its z is the height above the plane."""
        return self.direction([p[0], p[1], p[2] - num(self.height) if self.height else p[2]], num)

    def height_of(self, p, num=float):
        """The height of a world point above the plane, along its normal."""
        return self.position(p, num)[2]

    def rotation(self, R, num=float) -> list:
        """Gᵀ R as rows, R given by rows (lists or an array)."""
        if not self.slope:
            return [list(r) for r in R]
        columns = [self.direction([R[0][j], R[1][j], R[2][j]], num) for j in range(3)]
        return [[columns[j][i] for j in range(3)] for i in range(3)]

    def world_force(self, f, num=float) -> list:
        """G f: a force given along the ground axes (t, y, n), in world axes."""
        if not self.slope:
            return list(f)
        c, s = self._cs(num)
        return [c * f[0] - s * f[2], f[1], s * f[0] + c * f[2]]
