"""The C runner (templates/ipopt_runner.c): IPOPT's own C interface, linked against the libipopt that CasADi's
wheel ships, calling the generated library's entry points directly. It is compiled once per build directory
and serves every spec; Python is entered once per iteration, for the progress report and for Ctrl-C."""
from __future__ import annotations

import ctypes
import os

import casadi as ca
import numpy as np

from ..codegen.emit import TEMPLATES
from ..compiler.build import _digest, _remove, _run, _temporary, compiler
from ..errors import BuildError
from ..fileio import captured_output

_D = ctypes.POINTER(ctypes.c_double)
_REPORT = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_int, ctypes.c_double, ctypes.c_double, ctypes.c_double,
                           ctypes.c_double, ctypes.c_double, ctypes.c_double, ctypes.c_int)
_FN = ctypes.c_void_p


class _Problem(ctypes.Structure):
    """hc_problem of ipopt_runner.c, field for field."""
    _fields_ = [("n_x", ctypes.c_int), ("n_g", ctypes.c_int),
                ("f", _FN), ("g", _FN), ("grad_f", _FN), ("jac_g", _FN), ("hess_l", _FN),
                ("jac_sp", ctypes.c_void_p), ("hess_sp", ctypes.c_void_p), ("p", _D),
                ("g_lb", _D), ("g_ub", _D), ("arg", ctypes.c_void_p), ("res", ctypes.c_void_p),
                ("iw", ctypes.c_void_p), ("w", _D), ("g_buf", _D),
                ("shift_decrease", ctypes.c_double), ("shift_max", ctypes.c_double), ("report", _REPORT),
                ("sigma", ctypes.c_double), ("function_time_s", ctypes.c_double),
                ("evaluations", ctypes.c_int * 5), ("iterations", ctypes.c_int),
                ("shifted_iterations", ctypes.c_int), ("ipopt", ctypes.c_void_p)]


# IPOPT's ApplicationReturnStatus, by the names CasADi gives them
STATUS = {0: "Solve_Succeeded", 1: "Solved_To_Acceptable_Level", 2: "Infeasible_Problem_Detected",
          3: "Search_Direction_Becomes_Too_Small", 4: "Diverging_Iterates", 5: "User_Requested_Stop",
          6: "Feasible_Point_Found", -1: "Maximum_Iterations_Exceeded", -2: "Restoration_Failed",
          -3: "Error_In_Step_Computation", -4: "Maximum_CpuTime_Exceeded", -5: "Maximum_WallTime_Exceeded",
          -10: "Not_Enough_Degrees_Of_Freedom", -11: "Invalid_Problem_Definition", -12: "Invalid_Option",
          -13: "Invalid_Number_Detected", -100: "Unrecoverable_Exception", -101: "NonIpopt_Exception_Thrown",
          -102: "Insufficient_Memory", -199: "Internal_Error"}
SUCCESS = (0, 1)
# the largest shift the runner carries over (in IPOPT's scaled problem): DURUS's and the test walkers' steps need
# delta_w <= 0.1; beyond 1 IPOPT is fighting a degenerate Jacobian, and a shift carried from there stalled a
# test-walker seed (bench/README.md, "The Hessian shift")
SHIFT_MAX = 1.0
# the entry points of a generated library that IPOPT needs, in the runner's order
FUNCTIONS = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")


def _ipopt_dir() -> str:
    return os.path.dirname(ca.__file__)


def runner_library(build_dir: str) -> str:
    """The compiled runner in `build_dir`, compiled now if it is not there (by its source, the compiler and the
    IPOPT it links against)."""
    src = os.path.join(TEMPLATES, "ipopt_runner.c")
    with open(src) as fh:
        text = fh.read()
    lib_dir = _ipopt_dir()
    include = os.path.join(lib_dir, "include", "coin-or")
    cc = compiler()
    lib = os.path.join(build_dir, f"ipopt-runner-{_digest(cc, text, os.path.realpath(lib_dir))}.so")
    if os.path.exists(lib):
        return lib
    if not os.path.exists(os.path.join(include, "IpStdCInterface.h")):
        raise BuildError(f"IPOPT's C headers are not in {include}: the installed casadi wheel does not ship them")
    os.makedirs(build_dir, exist_ok=True)
    tmp = _temporary(lib)
    try:
        _run([cc, "-O2", "-fPIC", "-shared", "-std=c99", "-I", include, src, "-o", tmp, "-L", lib_dir,
              "-lipopt", f"-Wl,-rpath,{lib_dir}", "-lm"], "the IPOPT runner")
        os.replace(tmp, lib)
    finally:
        _remove(tmp)
    return lib


# IPOPT's log line (file_print_level 7 or more) for each numerical factorisation of the KKT matrix by MUMPS
FACTORISATION = "Calling MUMPS-2 for numerical factorization"


def factorisations(log: str) -> int:
    """The MUMPS factorisations in an IPOPT output file written at file_print_level 7 or more."""
    with open(log, errors="replace") as fh:
        return sum(1 for line in fh if line.startswith(FACTORISATION))


def _option(value):
    """(kind, string, number) of an option's value for the runner: 0 a string, 1 an integer, 2 a number."""
    if isinstance(value, bool):
        return 0, b"yes" if value else b"no", 0.0
    if isinstance(value, (int, np.integer)):
        return 1, None, float(value)
    if isinstance(value, (float, np.floating)):
        return 2, None, float(value)
    return 0, str(value).encode(), 0.0


class Runner:
    """The runner bound to one generated library."""

    def __init__(self, library: str, build_dir: str):
        self.lib = ctypes.CDLL(library)
        self.run = ctypes.CDLL(runner_library(build_dir))
        self.run.hc_ipopt_option.argtypes = [ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p,
                                             ctypes.c_double]
        for name in ("nlp_jac_g", "nlp_hess_l"):
            getattr(self.lib, f"{name}_sparsity_out").restype = ctypes.c_void_p
        # the work arrays of the calling convention, as large as the most any entry point asks for
        sizes = np.zeros((len(FUNCTIONS), 4), dtype=np.int64)
        for row, name in zip(sizes, FUNCTIONS):
            v = [ctypes.c_longlong(0) for _ in range(4)]
            getattr(self.lib, f"{name}_work")(*(ctypes.byref(c) for c in v))
            row[:] = [c.value for c in v]
        self.sz_arg, self.sz_res, self.sz_iw, self.sz_w = np.maximum(sizes.max(axis=0), [4, 2, 1, 1])

    def _set(self, pb, name: str, value) -> None:
        kind, text, number = _option(value)
        with captured_output(1, 2) as console:  # IPOPT prints an option's documentation when it refuses it
            ok = self.run.hc_ipopt_option(ctypes.byref(pb), name.encode(), kind, text, number)
            if not ok and kind == 1:  # an integer given for a number option (`tol: 1`)
                ok = self.run.hc_ipopt_option(ctypes.byref(pb), name.encode(), 2, None, number)
        if not ok:
            said = console.text.strip().splitlines()
            raise BuildError(f"IPOPT refuses option '{name}' = {value!r}" + (f": {said[0]}" if said else ""))

    def fn(self, name: str) -> int:
        return ctypes.cast(getattr(self.lib, name), ctypes.c_void_p).value

    def solve(self, problem, opts: dict, x0, duals=None, report=None, hessian: bool = True,
              shift: float = 0.0) -> dict:
        """One IPOPT solve from x0 with `opts` ({'ipopt.name': value}). `duals`: (lam_x, lam_g) to start from.
        `report(iteration, objective, violation, inf_du, mu, regularization, shift, restoration)` returns
        non-zero to stop. `hessian`: the generated exact Hessian (else `opts` choose L-BFGS); `shift`: the
        Hessian shift's decrease factor (0: off; ipopt_runner.c)."""
        lbx, ubx = problem.x_lb, problem.x_ub
        n_x, n_g = problem.n_x, problem.n_g
        keep = {}  # arrays the C side points into, alive until the solve returns

        def ptr(name, a):
            keep[name] = a = np.ascontiguousarray(a, dtype=float)
            return a.ctypes.data_as(_D)

        pb = _Problem()
        pb.n_x, pb.n_g = n_x, n_g
        pb.f, pb.g, pb.grad_f, pb.jac_g, pb.hess_l = (self.fn(n) for n in FUNCTIONS)
        pb.jac_sp = self.lib.nlp_jac_g_sparsity_out(1)
        pb.hess_sp = self.lib.nlp_hess_l_sparsity_out(0)
        pb.p = ptr("p", problem.params if len(problem.params) else [0.0])
        pb.g_lb, pb.g_ub = ptr("g_lb", problem.g_lb), ptr("g_ub", problem.g_ub)
        keep["arg"], keep["res"] = (ctypes.c_void_p * int(self.sz_arg))(), (ctypes.c_void_p * int(self.sz_res))()
        keep["iw"] = np.zeros(int(self.sz_iw), dtype=np.int64)
        pb.arg, pb.res = ctypes.addressof(keep["arg"]), ctypes.addressof(keep["res"])
        pb.iw = keep["iw"].ctypes.data
        pb.w, pb.g_buf = ptr("w", np.zeros(int(self.sz_w))), ptr("g_buf", np.zeros(max(n_g, 1)))
        pb.shift_decrease = shift if hessian else 0.0
        pb.shift_max = SHIFT_MAX

        raised = []

        def callback(*args):
            try:
                return int(report(*args)) if report is not None else 0
            except BaseException as exc:  # noqa: BLE001 - it must not unwind through IPOPT's C frames: stop
                raised.append(exc)  # IPOPT, and raise it once the solve has returned
                return 1

        pb.report = _REPORT(callback)
        x = np.clip(np.asarray(x0, dtype=float), lbx, ubx)  # a new array, which IPOPT overwrites
        g = np.zeros(max(n_g, 1))
        obj = ctypes.c_double(np.nan)
        if duals is not None:
            lam_x, lam_g = (np.asarray(v, dtype=float) for v in duals)
            mult_g, z_l, z_u = lam_g.copy(), np.maximum(0.0, -lam_x), np.maximum(0.0, lam_x)
        else:
            mult_g, z_l, z_u = np.zeros(max(n_g, 1)), np.zeros(n_x), np.zeros(n_x)
        lb, ub = ptr("lbx", lbx), ptr("ubx", ubx)
        if not self.run.hc_ipopt_create(ctypes.byref(pb), lb, ub):
            raise BuildError("IPOPT could not create the problem")
        try:
            for key, value in opts.items():
                self._set(pb, key.split(".", 1)[1], value)
        except BaseException:
            self.run.hc_ipopt_free(ctypes.byref(pb))
            raise
        status = self.run.hc_ipopt_run(ctypes.byref(pb), x.ctypes.data_as(_D), g.ctypes.data_as(_D),
                                       ctypes.byref(obj), mult_g.ctypes.data_as(_D), z_l.ctypes.data_as(_D),
                                       z_u.ctypes.data_as(_D))
        if raised:
            raise raised[0]
        return {"x": x, "g": g[:n_g], "f": obj.value, "lam_g": mult_g[:n_g], "lam_x": z_u - z_l,
                "status": STATUS.get(status, f"status {status}"), "success": status in SUCCESS,
                "iterations": pb.iterations, "function_time_s": pb.function_time_s,
                "evaluations": dict(zip(FUNCTIONS, pb.evaluations)), "shifted_iterations": pb.shifted_iterations}
