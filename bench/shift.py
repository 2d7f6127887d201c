#!/usr/bin/env python3
"""The runner's Hessian shift, measured: per spec and seed, one solve with the shift off (`hessian_shift: 0`,
IPOPT's own inertia correction alone) and one with each given factor, in the same process, alternating, so that
a change of load hits both alike.

    python bench/shift.py [--spec specs/durus_flat.yaml] [--seeds 1 2 3] [--shifts 0 0.7] [--out FILE]

Per solve: IPOPT's status, iterations, MUMPS factorisations (counted in IPOPT's own output file, written at
file_print_level 7: one "numerical factorization" line per factorisation), the IPOPT call's wall time and the time
in the generated functions, the objective and the independent verification's largest violation. Writes
bench/results/shift_<spec>.json after every solve.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, ROOT)
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):  # as the command line does (hybridc/cli.py)
    os.environ.setdefault(var, "1")
import hybridc  # noqa: E402
from hybridc.solve.runner import factorisations  # noqa: E402

def one(compiled, seed: int | None, shift: float, log: str) -> dict:
    spec = compiled.system.spec
    options = {**{str(k): v for k, v in spec.solver.options.items()}, "output_file": log, "file_print_level": 7}
    overrides = {"solver.hessian_shift": shift, "solver.options": options}
    if seed is not None:
        overrides.update({"initial_guess.type": "random", "initial_guess.seed": seed})
    result = compiled.solve(overrides=overrides)
    sol = result.solution
    n_fact = factorisations(log)
    os.unlink(log)
    return {"seed": seed, "hessian_shift": shift, "status": sol.status, "success": sol.success,
            "iterations": sol.iterations, "factorisations": n_fact,
            "factorisations_per_iteration": n_fact / max(sol.iterations, 1),
            "shifted_iterations": sol.stats.get("shifted_iterations"), "solve_s": sol.wall_time_s,
            "s_per_iteration": sol.wall_time_s / max(sol.iterations, 1), "function_s": sol.function_time_s,
            "objective": sol.objective, "verified": result.verify().max_violation}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=os.path.join(ROOT, "specs", "durus_flat.yaml"))
    ap.add_argument("--seeds", type=int, nargs="*", default=None,
                    help="random initial guesses (default: the spec's own guess)")
    ap.add_argument("--shifts", type=float, nargs="+", default=[0.0, 0.7])
    ap.add_argument("--build-dir", default=os.path.join(tempfile.gettempdir(), "hybridc-bench-build"))
    ap.add_argument("--out")
    args = ap.parse_args()
    name = os.path.splitext(os.path.basename(args.spec))[0]
    out = args.out or os.path.join(HERE, "results", f"shift_{name}.json")
    compiled = hybridc.compile(args.spec, build_dir=args.build_dir)
    p = compiled.problem
    runs = []
    for seed in args.seeds or [None]:
        for shift in args.shifts:
            log = os.path.join(tempfile.gettempdir(), f"hybridc-shift-{os.getpid()}.out")
            r = one(compiled, seed, shift, log)
            runs.append(r)
            print(f"seed {seed} shift {shift:g}: {r['status']} {r['iterations']} its, "
                  f"{r['factorisations_per_iteration']:.2f} fact/it, {r['solve_s']:.1f} s "
                  f"({r['s_per_iteration'] * 1e3:.1f} ms/it), objective {r['objective']:.6g}, "
                  f"verified {r['verified']:.1e}", flush=True)
            summary = {}
            for s in args.shifts:
                ok = [x for x in runs if x["hessian_shift"] == s and x["success"]]
                mine = [x for x in runs if x["hessian_shift"] == s]
                summary[str(s)] = {"converged": f"{len(ok)} of {len(mine)}", **({k: statistics.median(
                    x[k] for x in ok) for k in ("iterations", "factorisations_per_iteration", "solve_s",
                                                "s_per_iteration")} if ok else {})}
            report = {"spec": os.path.relpath(args.spec, ROOT), "n_x": p.n_x, "n_g": p.n_g,
                      "load_average": os.getloadavg(), "runs": runs, "medians": summary}
            os.makedirs(os.path.dirname(out), exist_ok=True)
            tmp = out + ".tmp"
            with open(tmp, "w") as fh:
                json.dump(report, fh, indent=1)
            os.replace(tmp, out)
    for s, m in summary.items():
        print(f"shift {s}: {m}")
    return 0 if all(r["success"] for r in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
