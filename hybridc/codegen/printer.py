"""SymEngine expression -> C expression, with common subexpressions in a work array.

Integer powers are expanded into products (gcc at -O1 would leave pow(x, 3) as a library call), doubles are
printed with 17 significant digits so that output is exact and deterministic.
"""
from __future__ import annotations

import symengine as se

_FUNCS = {"sin": "sin", "cos": "cos", "tan": "tan", "exp": "exp", "log": "log", "Abs": "fabs", "atan2": "atan2",
          "atan": "atan", "asin": "asin", "acos": "acos", "sinh": "sinh", "cosh": "cosh", "tanh": "tanh"}


def number(x: float) -> str:
    s = repr(float(x))
    if "e" not in s and "." not in s and "inf" not in s and "nan" not in s:
        s += ".0"
    return s


class CPrinter:
    def __init__(self, names: dict):
        self.names = names  # Symbol -> C lvalue/rvalue string

    def __call__(self, e) -> str:
        return self.p(e)

    def p(self, e) -> str:
        if e in self.names:
            return self.names[e]
        if isinstance(e, se.Integer):
            return number(int(e))
        if isinstance(e, se.Rational):
            return f"({number(int(e.p))}/{number(int(e.q))})"
        if isinstance(e, (se.RealDouble,)) or e.is_Number:
            return number(float(e))
        if isinstance(e, se.Symbol):
            raise KeyError(f"unbound symbol {e}")
        if isinstance(e, se.Add):
            terms = [self.p(a) for a in _sorted(e.args)]
            out = terms[0]
            for t in terms[1:]:
                out += f" - {t[1:]}" if t.startswith("-") and not t.startswith("-(") else f" + {t}"
            return f"({out})"
        if isinstance(e, se.Mul):
            return self.mul(e)
        if isinstance(e, se.Pow):
            return self.pow(e)
        fname = type(e).__name__
        if fname in _FUNCS:
            return f"{_FUNCS[fname]}({', '.join(self.p(a) for a in e.args)})"
        raise NotImplementedError(f"cannot print {fname}: {e}")

    def mul(self, e) -> str:
        coeff = 1.0
        factors = []
        for a in _sorted(e.args):
            if a.is_Number:
                coeff *= float(a)
            else:
                factors.append(self.p(a))
        body = "*".join(factors) if factors else "1.0"
        if coeff == 1.0:
            return body
        if coeff == -1.0:
            return f"-{body}"
        return f"{number(coeff)}*{body}"

    def pow(self, e) -> str:
        base, ex = e.args
        b = self.p(base)
        if ex.is_Integer:
            k = int(ex)
            if 0 < k <= 8:
                return "(" + "*".join([b] * k) + ")"
            if -8 <= k < 0:
                return "(1.0/(" + "*".join([b] * (-k)) + "))"
        if ex == se.Rational(1, 2):
            return f"sqrt({b})"
        if ex == se.Rational(-1, 2):
            return f"(1.0/sqrt({b}))"
        return f"pow({b}, {self.p(ex)})"


def _sorted(args):
    """A stable order of operands, so generated code does not depend on hashing."""
    return sorted(args, key=lambda a: str(a))


def cse_block(exprs, names: dict, work: str = "w", definitions=()):
    """Tape `definitions` (symbol, expression) in order, then CSE over `exprs`: returns (lines assigning
    temporaries, printed reduced expressions, #temporaries)."""
    printer = CPrinter(dict(names))
    lines = []
    for k, (sym, sub) in enumerate(definitions):
        lines.append(f"{work}[{k}] = {printer(sub)};")
        printer.names[sym] = f"{work}[{k}]"
    if not exprs:
        return lines, [], len(lines)
    repl, reduced = se.cse(list(exprs))
    base = len(lines)
    for k, (sym, sub) in enumerate(repl):
        text = printer(sub)
        printer.names[sym] = f"{work}[{base + k}]"
        lines.append(f"{work}[{base + k}] = {text};")
    return lines, [printer(r) for r in reduced], len(lines)
