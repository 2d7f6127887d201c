"""The options handed to IPOPT: hybridc's defaults with the spec's `solver.options` on top, and the check that
IPOPT accepts the spec's options, made with the other checks of the spec, before any symbolic work (on a
one-variable problem through CasADi's nlpsol, which drives the same IPOPT)."""
from __future__ import annotations

import dataclasses
import re

import casadi as ca

from ..errors import SpecError
from ..fileio import captured_output
from ..spec.types import loc_of


def ipopt_options(solver) -> dict:
    """IPOPT's options for a spec's `solver`, as {'ipopt.name': value}: hybridc's defaults, then the spec's own."""
    opts = {
        "ipopt.max_iter": solver.max_iter,
        "ipopt.tol": solver.tol,
        "ipopt.constr_viol_tol": solver.constr_viol_tol,
        "ipopt.linear_solver": solver.linear_solver,
        "ipopt.print_level": solver.print_level,
        "ipopt.sb": "yes",
        # IPOPT relaxes bounds by 1e-8 (relative) by default, and the final point may then lie outside them;
        # projecting it back (honor_original_bounds) costs constraint accuracy, so do not relax at all
        "ipopt.bound_relax_factor": 0.0,
        # MUMPS with METIS ordering and without its own scaling: on the banded KKT systems of collocation this
        # halves the linear-algebra time per iteration (RABBIT: 0.41 s -> 0.21 s over the solve, measured)
        "ipopt.mumps_pivot_order": 5,
        "ipopt.mumps_permuting_scaling": 0,
        "ipopt.mumps_scaling": 0,
    }
    if solver.linear_solver != "mumps":
        for key in [k for k in opts if k.startswith("ipopt.mumps_")]:
            del opts[key]
    if solver.hessian == "limited-memory":
        opts["ipopt.hessian_approximation"] = "limited-memory"
    for key, value in solver.options.items():
        opts[f"ipopt.{key}"] = value
    return opts


def _option_problem(opts: dict, key: str, value) -> str | None:
    """Why IPOPT (or CasADi's nlpsol) refuses `opts`, which set option `key` to `value`, on a one-variable
    problem; None if it takes them."""
    x = ca.MX.sym("x")
    error = None
    with captured_output(1, 2) as console:  # IPOPT prints the option's documentation on stdout
        try:
            s = ca.nlpsol("options", "ipopt", {"x": x, "f": x * x}, {"print_time": False, **opts})
            s(x0=1.0)
            if s.stats().get("return_status") == "Invalid_Option":
                error = "Invalid options were detected by Ipopt."
        except RuntimeError as exc:
            error = str(exc)
    if error is None:
        return None
    name = key.split(".", 1)[1] if key.startswith("ipopt.") else key
    if "No such IPOPT option" in error:
        return f"unknown IPOPT option '{name}'"
    if "Invalid options were detected by Ipopt" in error:
        lines = [ln.strip() for ln in console.text.splitlines()]
        if "Valid Settings:" in lines:
            settings = []
            for ln in lines[lines.index("Valid Settings:") + 1:]:
                if not ln or ln.startswith("Default"):
                    break
                settings.append(ln.split()[0])
            return f"'{value}' is not a valid setting of IPOPT option '{name}'; expected {', '.join(settings)}"
        ranges = [ln for ln in lines if re.fullmatch(r"\S+ <=? \(.*\) <=? \S+", ln)]
        if ranges:
            low, high = re.fullmatch(r"(\S+ <=?) \(.*\) (<=? \S+)", ranges[0]).groups()
            return f"{value} is not a valid setting of IPOPT option '{name}'; expected {low} {name} {high}"
        return f"{value!r} is not a valid setting of IPOPT option '{name}'"
    return f"IPOPT refuses option '{name}': {error.strip().splitlines()[-1]}"


def check_solver_options(solver) -> None:
    """Every entry of solver.options is an option IPOPT (or nlpsol) knows, with a value it accepts."""
    if not solver.options:
        return
    base = ipopt_options(dataclasses.replace(solver, options={}))
    for key, value in solver.options.items():
        if "." in key:
            raise SpecError(loc_of(key, solver.loc), f"'{key}' is not an IPOPT option: hybridc calls IPOPT "
                                                     "directly, so CasADi's nlpsol options do not apply")
        full = f"ipopt.{key}"
        problem = _option_problem({**base, full: value}, full, value)
        if problem is not None:
            raise SpecError(loc_of(key, solver.loc), problem)
