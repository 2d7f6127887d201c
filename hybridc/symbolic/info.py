"""A derived kernel without its expressions: what the NLP's layout, the cache and the ctypes caller need."""
from __future__ import annotations

import math
from dataclasses import dataclass, fields


@dataclass
class KernelInfo:
    """A kernel's interface: named input blocks, outputs with their default bounds (NaN where the layout supplies
    a runtime bound), per-instance parameters, and the sparsity of its Jacobian and Hessian."""

    name: str
    inputs: list  # [(block name, size)]
    output_names: list
    n_params: int
    jac: list  # [(output, input)] in the order the generated Jacobian writes them
    hess: list  # [(input i, input j)], i <= j
    input_labels: tuple = ()  # 'q[LeftKneePitch]' per input
    description: str = ""
    equations: str = ""  # of Hereid et al. 2018, as in symbolic/families.py
    lower: list = None  # per output
    upper: list = None
    objective: bool = False  # a cost term, summed into f

    @property
    def n_in(self) -> int:
        return sum(size for _, size in self.inputs)

    @property
    def n_out(self) -> int:
        return len(self.output_names)

    def block(self, name: str) -> slice:
        """Where an input block sits in the kernel's input vector."""
        start = 0
        for block, size in self.inputs:
            if block == name:
                return slice(start, start + size)
            start += size
        raise KeyError(name)

    @classmethod
    def of(cls, dk) -> "KernelInfo":
        k = dk.kernel
        return cls(k.name, [(b, len(syms)) for b, syms in k.inputs], list(k.output_names), len(k.params),
                   [(r, c) for r, c, _ in dk.jac], [(i, j) for i, j, _ in dk.hess], tuple(k.input_labels()),
                   k.description, k.equations, [float(v) for v in k.lower], [float(v) for v in k.upper],
                   bool(k.objective))

    def to_json(self) -> dict:
        """Plain JSON values; ±inf and NaN bounds as strings, which JSON has no numbers for."""
        out = {f.name: getattr(self, f.name) for f in fields(self)}
        for key in ("lower", "upper"):
            out[key] = [v if math.isfinite(v) else repr(v) for v in out[key]]
        out["inputs"] = [list(b) for b in self.inputs]
        out["jac"] = [list(p) for p in self.jac]
        out["hess"] = [list(p) for p in self.hess]
        out["input_labels"] = list(self.input_labels)
        return out

    @classmethod
    def from_json(cls, data: dict) -> "KernelInfo":
        d = dict(data)
        for key in ("lower", "upper"):
            d[key] = [float(v) for v in d[key]]
        d["inputs"] = [(str(b), int(n)) for b, n in d["inputs"]]
        d["jac"] = [(int(a), int(b)) for a, b in d["jac"]]
        d["hess"] = [(int(a), int(b)) for a, b in d["hess"]]
        d["input_labels"] = tuple(d["input_labels"])
        return cls(**d)


def point_position_kernel_name(constraint) -> str:
    """One kernel per point, reference and set of limited axes: constraints that differ only in their limits'
    values share it, and a clearance (z) and a placement (x, y) of one point do not collide."""
    ref = f"_from_{constraint.relative_to}" if constraint.relative_to is not None else ""
    return f"point_position_{constraint.target}{ref}_{''.join('xyz'[k] for k in constraint.bounded)}"
