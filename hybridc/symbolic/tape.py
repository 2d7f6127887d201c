"""A tape of symbolic assignments, and forward-mode differentiation over it.

Nested expressions of a 23-DOF recursive Newton–Euler pass grow without bound once differentiated; a tape
keeps them small. Each recursive step stores its results as tape symbols (w = small expression of inputs and
earlier tape symbols), so the model stays O(n) expressions. Derivatives follow the chain rule along the tape:
the gradient of a tape symbol is Σ_a ∂f/∂a ∇a over the arguments of its own small expression, and every
non-trivial gradient entry is itself recorded on the tape. Generated code then writes the tape out in order
(only what an output needs), and the common subexpressions are shared by construction.
"""
from __future__ import annotations

import symengine as se

_ZERO = se.Integer(0)
_ONE = se.Integer(1)


class Tape:
    def __init__(self, prefix: str = "t"):
        self.prefix = prefix
        self.definitions: list = []  # [(symbol, expression)] in evaluation order
        self.expr: dict = {}  # symbol -> expression
        self._grad: dict = {}  # symbol -> {input symbol: expression}
        self.passive: set = set()  # leaves treated as constants by `gradient` (Lagrange multipliers)

    def __len__(self) -> int:
        return len(self.definitions)

    def let(self, expr):
        """Record `expr` and return a symbol standing for it (numbers and single symbols are returned as is)."""
        expr = se.sympify(expr)
        if expr.is_Number or isinstance(expr, se.Symbol):
            return expr
        sym = se.Symbol(f"{self.prefix}{len(self.definitions)}__")
        self.definitions.append((sym, expr))
        self.expr[sym] = expr
        return sym

    def lets(self, exprs) -> list:
        return [self.let(e) for e in exprs]

    def _partials(self, expr):
        """(a, ∂expr/∂a) for the symbols a that expr uses directly, passive ones and zeros left out, in a fixed
        order (which keeps the tape deterministic)."""
        for a in sorted(expr.free_symbols, key=str):
            if a in self.passive:
                continue
            da = se.diff(expr, a)
            if da != 0:
                yield a, da

    def gradient(self, expr) -> dict:
        """∂expr/∂x for every leaf symbol x (a symbol not on the tape) it depends on, through the tape."""
        out: dict = {}
        for a, da in self._partials(se.sympify(expr)):
            if a not in self.expr:
                out[a] = out.get(a, _ZERO) + da
                continue
            for x, g in self._symbol_gradient(a).items():
                out[x] = out.get(x, _ZERO) + (g if da == 1 else da * g)
        return {x: v for x, v in out.items() if v != 0}

    def adjoint(self, exprs, weights) -> dict:
        """∂(Σ_k w_k e_k)/∂x for every leaf x, by a reverse sweep over the tape: each tape symbol's adjoint
        (Σ over its users u of ū ∂u/∂s) is itself recorded on the tape. Its users all come later on the tape,
        so one pass in reverse order completes every adjoint before it is used."""
        bar: dict = {}

        def push(expr, weight):
            for a, da in self._partials(expr):
                bar.setdefault(a, []).append(weight if da == 1 else weight * da)

        for e, w in zip(exprs, weights):
            push(se.sympify(e), w)
        for sym, expr in reversed(self.needed(exprs)):
            if sym in bar:
                push(expr, self.let(se.Add(*bar.pop(sym))))
        return {x: se.Add(*terms) for x, terms in bar.items()}

    def _symbol_gradient(self, sym) -> dict:
        if sym not in self._grad:
            raw = self.gradient(self.expr[sym])
            self._grad[sym] = {x: self.let(v) for x, v in raw.items()}
        return self._grad[sym]

    def needed(self, exprs) -> list:
        """The definitions the given expressions depend on, in tape order (dead code removed)."""
        need = set()
        stack = [s for e in exprs for s in se.sympify(e).free_symbols if s in self.expr]
        while stack:
            s = stack.pop()
            if s in need:
                continue
            need.add(s)
            stack.extend(a for a in self.expr[s].free_symbols if a in self.expr and a not in need)
        return [(s, e) for s, e in self.definitions if s in need]
