"""`hybridc` command line: build (the whole pipeline), check (spec and NLP size only), new (a starting spec
from a URDF), generate (C only), simulate and report (of a solved gait).

Exit codes: 0 success, 1 a failure that is not the user's typo (solver, compiler, verification), 2 a mistake
in the spec, 130 interrupted.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

from .errors import BuildError, HybridcError


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="hybridc", description="HZD gait optimisation compiler (Hereid et al. 2018).")
    sub = ap.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="parse, check, generate, compile, solve and verify; write the gait")
    b.add_argument("spec")
    b.add_argument("--out", help="result directory (default: results/<name>)")
    b.add_argument("--build-dir", default=".hybridc-build", help="where objects and libraries are cached")
    b.add_argument("--quiet", action="store_true", help="no progress lines")
    b.add_argument("--no-report", action="store_true", help="skip the closed-loop simulation and the report")
    c = sub.add_parser("check", help="run every check of a spec and print the NLP's size; nothing is written")
    c.add_argument("spec")
    n = sub.add_parser("new", help="write a commented starting spec for a robot from its URDF")
    n.add_argument("--urdf", required=True, help="the robot's URDF")
    n.add_argument("--base", choices=("planar", "floating", "fixed"), default="planar",
                   help="the base coordinates (default planar: x, z and pitch in the sagittal plane)")
    n.add_argument("--out", help="the spec file to write (default: print the spec)")
    g = sub.add_parser("generate", help="write the generated C of a spec")
    g.add_argument("spec")
    g.add_argument("--out", help="directory to write (default: generated/<name>, the golden copy)")
    for name, helptext, steps in (
            ("simulate", "closed-loop simulation of a solved gait: first step vs the optimisation, Poincaré "
                         "stability, steps from a perturbed start; updates summary.json, writes simulation.npz", 20),
            ("report", "simulate and write RESULT_DIR/report.html (figures, plots, animation, solver summary)", 10)):
        s = sub.add_parser(name, help=helptext)
        s.add_argument("result", metavar="RESULT_DIR", help="a directory written by `hybridc build`")
        s.add_argument("--steps", type=int, default=steps, help=f"steps from the perturbed start (default {steps})")
        s.add_argument("--perturb", type=float, default=0.01,
                       help="relative size of the perturbation of the fixed point (default 0.01)")
        s.add_argument("--seed", type=int, default=0, help="seed of the perturbation (default 0)")
        s.add_argument("--build-dir", default=".hybridc-build", help="where objects and libraries are cached")
    sub.choices["simulate"].add_argument(
        "--epsilon", type=float, help="simulate with this output gain ε instead of the gait's (summary.json is "
                                      "then left as it is)")
    sub.choices["report"].add_argument("--no-animation", action="store_true", help="leave the GIF out")
    return ap


def main(argv=None) -> int:
    # one BLAS thread unless the user says otherwise: MUMPS's OpenBLAS threads spin on 2 cores (DURUS, 150
    # iterations: 63 s of system time and 83 s wall with them, 3 s and 73 s without); set before numpy and
    # CasADi load their BLAS
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    args = _parser().parse_args(argv)
    try:
        return {"build": cmd_build, "check": cmd_check, "new": cmd_new, "generate": cmd_generate,
                "simulate": cmd_simulate, "report": cmd_report}[args.command](args)
    except HybridcError as exc:
        print(f"hybridc: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("hybridc: interrupted; earlier results are untouched", file=sys.stderr)
        return 130


def _parse_first(path: str) -> None:
    """Report a mistake in the spec's text before the numerical libraries load (they take a quarter second)."""
    from .spec.loader import load_spec
    load_spec(path)


def cmd_check(args) -> int:
    _parse_first(args.spec)
    from .nlp.initial_guess import initial_guess
    from .pipeline import Pipeline

    p = Pipeline(args.spec)
    system, _, _, problem = p.problem(hessian=False)
    initial_guess(system, problem)  # a 'file' guess must match the problem
    print(f"{system.name}: spec OK; NLP {problem.n_x} variables, {problem.n_g} constraints, "
          f"{problem.jacobian_nnz} Jacobian non-zeros "
          f"(density {100.0 * problem.jacobian_nnz / max(problem.n_x * problem.n_g, 1):.3f} %)")
    return 0


def cmd_new(args) -> int:
    from .errors import SpecError
    from .fileio import atomic_write
    from .new import new_spec

    if args.out and os.path.exists(args.out):
        raise SpecError(None, f"'{args.out}' exists; hybridc new does not overwrite a spec, choose another --out")
    text = new_spec(args.urdf, args.base, args.out)
    if not args.out:
        sys.stdout.write(text)
        return 0
    atomic_write(args.out, text)
    print(f"wrote {args.out}: a starting spec for {args.urdf} with a {args.base} base; fill in its TODOs, then "
          f"run hybridc check {args.out}")
    return 0


def cmd_generate(args) -> int:
    from .fileio import write_tree
    from .pipeline import Pipeline

    p = Pipeline(args.spec)
    system, derived, model, problem = p.problem()
    files = p.generate(system, derived, model, problem)
    out = args.out or os.path.join("generated", system.name)
    if args.out is None and os.path.exists(os.path.join(out, "SHA256SUMS")):
        # a golden copy kept as hashes (the code is too large to keep): rewrite the hashes
        import hashlib
        sums = "".join(f"{hashlib.sha256(text.encode()).hexdigest()}  {rel}\n" for rel, text in sorted(files.items()))
        write_tree(out, {"SHA256SUMS": sums})
        print(f"wrote the SHA-256 of {len(files)} files to {out}/SHA256SUMS (--out DIR writes the code)")
        return 0
    write_tree(out, files)
    print(f"wrote {len(files)} files to {out}")
    return 0


def cmd_build(args) -> int:
    _parse_first(args.spec)
    from .gait.results import gait_description, write_results
    from .gait.verify import verify
    from .nlp.initial_guess import initial_guess
    from .pipeline import Pipeline
    from .report.html import post_build
    from .solve.ipopt import solve

    t0 = time.perf_counter()
    p = Pipeline(args.spec, build_root=args.build_dir, quiet=args.quiet)
    system, problem, lib = p.build()
    spec_solver = system.spec.solver
    x0 = initial_guess(system, problem)

    def progress(iteration, objective, violation, seconds):  # a long solve (DURUS: minutes) shows it moves
        p.say("solve", seconds, f"iteration {iteration}, objective {objective:.6g}, "
                                f"largest constraint violation {violation:.1e}", decimals=0)

    sol = p.stage("solve", solve, problem, lib, spec_solver, x0, system.spec.initial_guess.type == "file",
                  None if args.quiet else progress,
                  note=lambda s: f"{s.status} after {s.iterations} iterations, objective {s.objective:.6g} "
                                 f"(IPOPT + {spec_solver.linear_solver.upper()}, "
                                 f"{'exact Hessian' if spec_solver.hessian == 'exact' else 'L-BFGS'})")
    tol = system.spec.verify_tolerance
    report = p.stage("verify", verify, system, problem, sol.x,
                     note=lambda r: f"largest constraint violation {r.max_violation:.2e} "
                                    f"({'within' if r.max_violation <= tol else 'EXCEEDS'} {tol:g}), "
                                    "re-evaluated with pinocchio + numpy")
    failed = not sol.success or report.max_violation > tol
    gait = gait_description(system, problem, sol.x)
    summary = {
        "spec": system.spec.file,
        "status": sol.status,
        "success": not failed,
        "iterations": sol.iterations,
        "objective": sol.objective,
        "wall_time_s": None,
        "stage_times_s": None,
        "nlp": {"variables": problem.n_x, "constraints": problem.n_g, "jacobian_nnz": problem.jacobian_nnz,
                "jacobian_density": problem.jacobian_nnz / max(problem.n_x * problem.n_g, 1),
                "hessian_nnz": int(len(problem.hess_rows)), "hessian": spec_solver.hessian},
        "solve": {"wall_time_s": sol.wall_time_s, "function_time_s": sol.function_time_s,
                  "function_share": sol.function_time_s / sol.wall_time_s if sol.wall_time_s else 0.0},
        "gait": {k: gait[k] for k in ("period_s", "step_length_m", "speed_mps", "step_width_m",
                                      "desired_velocity_mps", "mechanical_cot")},
        "verification": {"max_constraint_violation": report.max_violation, "tolerance": tol,
                         **report.to_dict()},
    }
    if failed:
        summary["failure"] = _failure(sol, report, tol)
    out = args.out or os.path.join("results", system.name)
    kept = None if failed else _previous_analysis(out, problem, sol.x)

    def write():
        summary["stage_times_s"] = dict(p.stage_times)
        summary["wall_time_s"] = time.perf_counter() - t0
        return write_results(out, system, problem, sol, summary, failed)

    written = p.stage("write", write, note=lambda d: os.path.relpath(d))
    if failed:
        raise BuildError(f"no gait: {summary['failure']['message']}; last iterate saved in "
                         f"{os.path.relpath(written)} (not converged; earlier results untouched)")
    if kept is not None:  # the same gait as the previous build: its simulation and report still hold
        _restore_analysis(written, kept)
        for name in ("simulate", "report"):
            p.stage(name, lambda: None, note=lambda _: "unchanged gait, kept from the previous build")
    elif not args.no_report:
        post_build(p, system, problem, lib, sol.x, written)
    width = f", width {gait['step_width_m']:.3f} m" if gait["step_width_m"] is not None else ""
    cot = f", mechanical CoT {gait['mechanical_cot']:.3f}" if gait["mechanical_cot"] is not None else ""
    print(f"gait: period {gait['period_s']:.3f} s, step {gait['step_length_m']:.3f} m{width}, "
          f"speed {gait['speed_mps']:.3f} m/s{cot}, cost {sol.objective:.4g}; total {time.perf_counter() - t0:.2f} s")
    return 0


def _failure(sol, report, tol: float) -> dict:
    """Why a build produced no gait: the solver's status, the final infeasibility (largest constraint violation,
    re-evaluated independently), the constraint families and the places (domain[node], edge) that violate most."""
    families = sorted(((v, f) for f, v in report.families.items() if v > tol), reverse=True)
    worst = [(v, d) for v, d in report.worst if v > tol][:3]
    why = (f"IPOPT returned {sol.status} after {sol.iterations} iterations" if not sol.success else
           f"IPOPT returned {sol.status}, but the verification found violations above {tol:g}")
    text = f"{why}; max constraint violation {report.max_violation:.2e} (tolerance {tol:g})"
    if families:
        text += "; worst families: " + ", ".join(f"{f} {v:.2e}" for v, f in families[:4])
    if worst:
        text += "; largest violations: " + ", ".join(f"{d} {v:.2e}" for v, d in worst)
    return {"status": sol.status, "iterations": sol.iterations, "max_constraint_violation": report.max_violation,
            "tolerance": tol, "families": {f: v for v, f in families}, "worst": [[v, d] for v, d in worst],
            "message": text}


_ANALYSIS_FILES = ("report.html", "animation.gif", "simulation.npz")


def _previous_analysis(out: str, problem, x):
    """The simulation and report of the previous result in `out` if it holds exactly this gait, else None."""
    import json

    import numpy as np

    from .pipeline import source_digest

    try:
        data = np.load(os.path.join(out, "solution.npz"))
        same = (list(map(str, data["x_names"])) == list(problem.x_names) and np.array_equal(data["x"], x))
        if not same or not os.path.exists(os.path.join(out, "report.html")):
            return None
        with open(os.path.join(out, "summary.json")) as fh:
            summary = json.load(fh)
        if summary.get("simulation", {}).get("hybridc_code") != source_digest():
            return None  # simulated by other code
        files = {}
        for name in _ANALYSIS_FILES:
            path = os.path.join(out, name)
            if os.path.exists(path):
                with open(path, "rb") as fh:
                    files[name] = fh.read()
        return {"files": files, "blocks": {k: summary[k] for k in ("stability", "simulation") if k in summary}}
    except (OSError, KeyError, ValueError):
        return None


def _restore_analysis(directory: str, kept: dict) -> None:
    from .fileio import atomic_write
    from .simulate.run import update_summary

    for name, data in kept["files"].items():
        atomic_write(os.path.join(directory, name), data, mode="wb")
    update_summary(directory, kept["blocks"])


def cmd_simulate(args) -> int:
    from .simulate.run import analyse, describe, load_result, save_simulation, summary_blocks, update_summary

    t0 = time.perf_counter()
    result = load_result(args.result, args.build_dir)
    a = analyse(result, args.steps, args.perturb, args.seed, epsilon=args.epsilon)
    for line in describe(a):
        print(line)
    path = os.path.join(args.result, "simulation.npz")
    save_simulation(path, a)
    if args.epsilon is None:
        update_summary(args.result, summary_blocks(a))
        note = "summary.json updated"
    else:
        note = f"simulated with ε = {args.epsilon:g}: summary.json left as it is"
    print(f"wrote {os.path.relpath(path)}; {note}; {time.perf_counter() - t0:.2f} s "
          f"(simulation and Poincaré analysis {a.times['total_s']:.2f} s)")
    return 0


def cmd_report(args) -> int:
    from .report.html import write_report
    from .simulate.run import analyse, load_result, summary_blocks, update_summary

    t0 = time.perf_counter()
    result = load_result(args.result, args.build_dir)
    a = analyse(result, args.steps, args.perturb, args.seed)
    result.summary = update_summary(args.result, summary_blocks(a))
    t1 = time.perf_counter()
    path = write_report(result, a, animate=not args.no_animation)
    print(f"wrote {os.path.relpath(path)}: max |eigenvalue| {a.stability.max_eigenvalue:.4f} "
          f"({'stable' if a.stability.stable else 'NOT stable'}), {a.perturbed.steps_completed}/{args.steps} steps "
          f"{'admissible' if a.perturbed.admissible else 'NOT admissible'}; simulation {t1 - t0:.2f} s, "
          f"figures and animation {time.perf_counter() - t1:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
