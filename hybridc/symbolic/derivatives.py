"""Exact first and second derivatives of a kernel, from its symbolic expressions.

The Jacobian keeps only structurally non-zero entries. The Hessian is that of the kernel's share of the
Lagrangian, Σ_k λ_k ∇² c_k (or σ ∇² f for a cost term), upper triangle in the kernel's input order.

Kernels on a tape (large robots) get their Hessian forward-over-reverse: one reverse sweep gives the gradient
of the Lagrangian term, whose forward-mode gradient is the Hessian. Differentiating every Jacobian entry once
more instead (forward over forward) gives each tape quantity a full second derivative of its own: for DURUS's
dynamics that needs 11 times the statements (82,650 against 7,484).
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
    if hessian and tape is not None:
        tape.passive.update(lam)  # the multipliers are constants of the Hessian
        grad = tape.adjoint(kernel.outputs, lam)
        acc = {}
        for x in sorted((x for x in grad if x in index), key=index.get):
            j = index[x]
            for s, h in tape.gradient(grad[x]).items():
                i = index.get(s)
                if i is not None and i <= j:
                    acc[(i, j)] = h
        hess = [(i, j, acc[(i, j)]) for (i, j) in sorted(acc)]
    elif hessian:
        acc: dict = {}
        for k, j, d in jac:
            for s in d.free_symbols:
                i = index.get(s)
                if i is None or i > j:
                    continue
                dd = se.diff(d, syms[i])
                if dd != 0:
                    acc[(i, j)] = acc.get((i, j), se.Integer(0)) + lam[k] * dd
        hess = [(i, j, acc[(i, j)]) for (i, j) in sorted(acc)]
    return DerivedKernel(kernel, jac, hess, lam)
