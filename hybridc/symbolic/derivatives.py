"""Exact first and second derivatives of a kernel, from its symbolic expressions.

The Jacobian keeps only structurally non-zero entries. The Hessian is that of the kernel's share of the
Lagrangian, Σ_k λ_k ∇² c_k (or σ ∇² f for a cost term), upper triangle in the kernel's input order.
"""
from __future__ import annotations

from dataclasses import dataclass

import symengine as se

from .kernels import Kernel


@dataclass
class DerivedKernel:
    kernel: Kernel
    jac: list  # [(output k, input j, expr)]
    hess: list  # [(input i, input j, expr)] with i <= j, in terms of `multipliers`
    multipliers: list  # [Symbol], one per output


def derive(kernel: Kernel, hessian: bool = True) -> DerivedKernel:
    syms = kernel.input_symbols
    index = {s: j for j, s in enumerate(syms)}
    tape = kernel.tape
    jac = []
    for k, e in enumerate(kernel.outputs):
        if tape is not None:  # forward mode along the tape
            g = tape.gradient(e)
            jac += [(k, index[s], g[s]) for s in sorted(g, key=lambda s: index.get(s, -1)) if s in index]
            continue
        free = sorted((index[s] for s in e.free_symbols if s in index))
        for j in free:
            d = se.diff(e, syms[j])
            if d != 0:
                jac.append((k, j, d))
    lam = [se.Symbol(f"multiplier__{k}") for k in range(len(kernel.outputs))]
    hess = []
    if hessian:
        acc: dict = {}
        for k, j, d in jac:
            if tape is not None:
                g = tape.gradient(d)
                for s in sorted(g, key=str):
                    i = index.get(s)
                    if i is not None and i <= j:
                        acc[(i, j)] = acc.get((i, j), se.Integer(0)) + lam[k] * g[s]
                continue
            for s in d.free_symbols:
                i = index.get(s)
                if i is None or i > j:
                    continue
                dd = se.diff(d, syms[i])
                if dd != 0:
                    acc[(i, j)] = acc.get((i, j), se.Integer(0)) + lam[k] * dd
        hess = [(i, j, acc[(i, j)]) for (i, j) in sorted(acc)]
    return DerivedKernel(kernel, jac, hess, lam)
