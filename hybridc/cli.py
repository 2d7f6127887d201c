"""`hybridc` command line: build (the whole pipeline), check (spec and NLP size only), new (a starting spec
from a URDF), generate (C only), simulate and report (of a solved gait), sweep (a library of gaits) and export
(a library as C for a controller).

Exit codes: 0 success, 1 a failure that is not the user's typo (solver, compiler, verification, a full disk; a
solve stopped by --max-time or SIGTERM), 2 a mistake in the spec or in an argument (a result directory that
cannot be written), 130 interrupted.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

from .errors import BuildError, HybridcError

# The commands import the pipeline inside their functions: numpy, SymEngine, CasADi and pinocchio take about
# 0.5 s to load, and a typo in a spec is reported before that (`hybridc check` on a bad key: 0.17 s against
# 0.68 s with the pipeline loaded first).


def _memory_size(text: str) -> int:
    """'8G', '500M', '64k' or a number of bytes."""
    units = {"k": 1e3, "m": 1e6, "g": 1e9, "t": 1e12}
    t = text.strip().lower().removesuffix("b")
    try:
        value = float(t[:-1]) * units[t[-1]] if t and t[-1] in units else float(t)
    except ValueError:
        value = -1.0
    if not value > 0:
        raise argparse.ArgumentTypeError(f"'{text}' is not a memory size; write e.g. 8G, 500M or a number of bytes")
    return int(value)


def _seconds(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"'{text}' is not a number of seconds > 0")
    return value


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="hybridc", description="HZD gait optimisation compiler (Hereid et al. 2018).")
    sub = ap.add_subparsers(dest="command", required=True)
    b = sub.add_parser("build", help="parse, check, generate, compile, solve and verify; write the gait")
    b.add_argument("spec")
    b.add_argument("--out", help="result directory (default: results/<name>)")
    b.add_argument("--build-dir", default=".hybridc-build", help="where objects and libraries are cached")
    b.add_argument("--quiet", action="store_true", help="no progress lines")
    b.add_argument("--no-report", action="store_true", help="skip the closed-loop simulation and the report")
    b.add_argument("--max-time", type=_seconds, metavar="S",
                   help="stop the solve after S seconds and write its last iterate to OUT.failed/ (IPOPT's "
                        "max_wall_time); SIGTERM stops it the same way")
    c = sub.add_parser("check", help="run every check of a spec and print the NLP's size; nothing is written")
    c.add_argument("spec")
    n = sub.add_parser("new", help="write a commented starting spec for a robot from its URDF")
    n.add_argument("--urdf", required=True, help="the robot's URDF")
    n.add_argument("--base", choices=("planar", "floating", "fixed"),
                   help="the base coordinates (default: what the URDF's root joint from a world link says, else "
                        "planar: x, z and pitch in the sagittal plane)")
    n.add_argument("--out", help="the spec file to write (default: print the spec)")
    g = sub.add_parser("generate", help="write the generated C of a spec")
    g.add_argument("spec")
    g.add_argument("--out", help="directory to write (default: generated/<name>, the golden copy)")
    w = sub.add_parser("sweep", help="a library of gaits: compile once, solve at every value of one or two keys, "
                                     "warm-started from solved neighbours, on Dask workers (docs/sweep.md)")
    w.add_argument("spec")
    w.add_argument("--vary", action="append", required=True, metavar="KEY=START:STOP:COUNT",
                   help="a runtime key and its values, e.g. constraints[0].value=0.5:1.0:21 (twice for a grid)")
    w.add_argument("--out", help="library directory (default: results/<name>-sweep)")
    w.add_argument("--build-dir", default=".hybridc-build", help="where objects and libraries are cached")
    w.add_argument("--quiet", action="store_true", help="no progress bar or lines")
    w.add_argument("--scheduler", metavar="ADDRESS", help="an existing Dask scheduler, e.g. tcp://10.0.0.1:8786 "
                                                          "(default: a LocalCluster of one worker per core)")
    w.add_argument("--workers", type=int, metavar="N", help="workers of the LocalCluster (default: one per core)")
    w.add_argument("--no-stability", action="store_true", help="skip each gait's closed-loop analysis (no max "
                                                              "|eigenvalue| in the library)")
    x = sub.add_parser("export", help="a line or grid of gaits from `hybridc sweep` as dependency-free C99 for a "
                                      "controller")
    x.add_argument("library", metavar="LIBRARY", help="a directory written by `hybridc sweep`")
    x.add_argument("--c", required=True, metavar="DIR", help="where to write the header and source")
    for p in (b, c, g, w):
        p.add_argument("--max-memory", type=_memory_size, metavar="SIZE",
                       help="memory the NLP's layout may take, e.g. 8G or 500M (default: half the machine's); a "
                            "larger NLP is refused before it is laid out")
        p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                       help="replace a spec entry, e.g. bounds.desired_velocity=[0.3,0.3] or constraints[0].value=0.8 "
                            "(dotted keys, [i] for list entries, the value in YAML; repeatable)")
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
        s.add_argument("--controller", choices=("qp", "io"),
                       help="qp: the QP with admissible contact wrenches in every domain; io: eq. (19) in every "
                            "domain (default: the QP where a domain has more actuators than outputs)")
        s.add_argument("--no-event-law", action="store_true",
                       help="leave out the spec's event-based law (stabilize): eq. (19) alone (summary.json is then "
                            "left as it is)")
        s.add_argument("--engine", choices=("hybridc", "mujoco"), default="hybridc",
                       help="mujoco: walk the gait in MuJoCo from the orbit's start (writes mujoco.npz and the "
                            "summary's mujoco block; for report, in addition to hybridc's simulation)")
        s.add_argument("--robustness", action="store_true",
                       help="with --engine mujoco: the largest push, ground step, torso mass error and the smallest "
                            "μ survived for --steps steps, by bisection (many runs; the summary's robustness block)")
        s.add_argument("--bisections", type=int, default=5, metavar="N",
                       help="halvings of each robustness bracket after its two ends (default 5)")
    sub.choices["simulate"].add_argument(
        "--epsilon", type=float, help="simulate with this output gain ε instead of the gait's (summary.json is "
                                      "then left as it is)")
    sub.choices["report"].add_argument("--no-animation", action="store_true", help="leave the GIF and the 3-D viewer out")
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
                "simulate": cmd_simulate, "report": cmd_report, "sweep": cmd_sweep,
                "export": cmd_export}[args.command](args)
    except HybridcError as exc:
        print(f"hybridc: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt as exc:
        saved = getattr(exc, "saved", None)  # the last iterate of an interrupted solve (cmd_build)
        kept = f"; last iterate saved in {os.path.relpath(saved)}" if saved else ""
        print(f"hybridc: interrupted; earlier results are untouched{kept}", file=sys.stderr)
        return 130
    except OSError as exc:  # a file that no check foresaw: still one line
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"hybridc: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1


def _parse_first(path: str, overrides=()):
    """Report a mistake in the spec's text before the numerical libraries load (they take a quarter second)."""
    from .spec.loader import load_spec
    return load_spec(path, overrides)


def cmd_check(args) -> int:
    _parse_first(args.spec, args.set)
    from .nlp.initial_guess import initial_guess
    from .pipeline import Pipeline

    from .nlp.problem import build_memory, layout_memory

    p = Pipeline(args.spec, overrides=args.set, max_memory=args.max_memory)
    system, _, _, problem = p.problem(hessian=False)
    initial_guess(system, problem)  # a 'file' guess must match the problem
    print(f"{system.name}: spec OK; NLP {problem.n_x} variables, {problem.n_g} constraints, "
          f"{problem.jacobian_nnz} Jacobian non-zeros "
          f"(density {100.0 * problem.jacobian_nnz / max(problem.n_x * problem.n_g, 1):.3f} %); "
          f"about {layout_memory(problem.n_x) / 1e6:.0f} MB to lay out, {build_memory(problem.n_x) / 1e6:.0f} MB "
          "to build")
    return 0


def cmd_new(args) -> int:
    from .errors import SpecError
    from .fileio import atomic_write
    from .new import choose_base, new_spec

    if args.out and os.path.exists(args.out):
        raise SpecError(None, f"'{args.out}' exists; hybridc new does not overwrite a spec, choose another --out")
    text = new_spec(args.urdf, args.base, args.out)
    if not args.out:
        sys.stdout.write(text)
        return 0
    atomic_write(args.out, text)
    base, why = choose_base(args.urdf, args.base)
    print(f"wrote {args.out}: a starting spec for {args.urdf} with a {base} base{f' ({why})' if why else ''}; fill "
          f"in its TODOs, then run hybridc check {args.out}")
    return 0


def cmd_generate(args) -> int:
    from .fileio import write_tree
    from .pipeline import Pipeline

    p = Pipeline(args.spec, overrides=args.set, max_memory=args.max_memory)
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
    out = args.out or os.path.join("results", _parse_first(args.spec, args.set).name)
    from . import api
    from .gait.directory import check_writable
    from .pipeline import finish

    check_writable(out)  # before the compile and the solve, which a read-only --out would waste
    t0 = time.perf_counter()
    compiled = api.compile(args.spec, args.set, build_dir=args.build_dir, quiet=args.quiet,
                           max_memory=args.max_memory)
    p = compiled.pipeline

    def progress(iteration, objective, violation, seconds):  # a long solve (DURUS: minutes) shows it moves
        p.say("solve", seconds, f"iteration {iteration}, objective {objective:.6g}, "
                                f"largest constraint violation {violation:.1e}", decimals=0)

    try:
        result = compiled.solve(progress=None if args.quiet else progress, max_time=args.max_time)
    except api.SolveInterrupted as exc:  # Ctrl-C: still nothing replaced, but the work so far is kept
        exc.saved = exc.result.write(out, dict(p.stage_times), time.perf_counter() - t0)
        raise
    finish(p, result, out, t0, report=not args.no_report)
    gait = result.gait
    width = f", width {gait['step_width_m']:.3f} m" if gait["step_width_m"] is not None else ""
    width += " (the feet cross)" if gait["feet_crossed"] else ""
    cot = f", mechanical CoT {gait['mechanical_cot']:.3f}" if gait["mechanical_cot"] is not None else ""
    print(f"gait: period {gait['period_s']:.3f} s, step {gait['step_length_m']:.3f} m{width}, "
          f"speed {gait['speed_mps']:.3f} m/s{cot}, cost {result.solution.objective:.4g}; "
          f"total {time.perf_counter() - t0:.2f} s")
    return 0


def cmd_sweep(args) -> int:
    from .sweep.run import cmd_sweep as sweep
    return sweep(args)


def cmd_export(args) -> int:
    from .sweep.export import cmd_export as export
    return export(args)


def cmd_simulate(args) -> int:
    from . import api
    from .gait.directory import write_arrays
    from .pipeline import record_analysis
    from .simulate.run import describe, simulation_arrays

    _check_robustness(args)
    t0 = time.perf_counter()
    result = api.load(args.result, build_dir=args.build_dir)
    if args.engine == "mujoco":
        return _mujoco(args, result, t0, args.epsilon)
    a = result.simulate(args.steps, args.perturb, args.seed, epsilon=args.epsilon, controller=args.controller,
                        stabilize=not args.no_event_law)
    for line in describe(a):
        print(line)
    if args.epsilon is None and not args.no_event_law:
        record_analysis(result, a, arrays=True)
        note = "summary.json updated"
    else:
        write_arrays(result.directory, "simulation.npz", simulation_arrays(a))
        how = f"with ε = {args.epsilon:g}" if args.epsilon is not None else "without the event-based law"
        note = f"simulated {how}: summary.json left as it is"
    print(f"wrote {os.path.relpath(os.path.join(result.directory, 'simulation.npz'))}; {note}; "
          f"{time.perf_counter() - t0:.2f} s (simulation and Poincaré analysis {a.times['total_s']:.2f} s)")
    return 0


def _check_robustness(args) -> None:
    from .errors import SpecError
    if args.robustness and args.engine != "mujoco":
        raise SpecError(None, "--robustness measures disturbances in MuJoCo: add --engine mujoco")
    if args.bisections < 0:
        raise SpecError(None, f"--bisections {args.bisections}: expected a number of halvings >= 0")


def _mujoco(args, result, t0, epsilon=None) -> int:
    from .pipeline import record_mujoco
    from .simulate.mujoco_run import describe_mujoco

    run = result.simulate_mujoco(args.steps, args.controller, epsilon, stabilize=not args.no_event_law)
    for line in describe_mujoco(run):
        print(line)
    record_mujoco(result, run, summary=epsilon is None)
    if args.robustness:
        from .pipeline import record_robustness
        from .simulate.robustness import describe, describe_figure
        block = result.robustness(args.steps, args.bisections, args.controller, epsilon,
                                  stabilize=not args.no_event_law,
                                  progress=lambda b, name: print("  " + describe_figure(b["figures"][name])))
        print(describe(block)[0])  # the figures were printed as they finished
        if epsilon is None:
            record_robustness(result, block)
    print(f"wrote {os.path.relpath(os.path.join(result.directory, 'mujoco.npz'))}; "
          f"{'summary.json updated' if epsilon is None else 'summary.json left as it is'}; "
          f"{time.perf_counter() - t0:.2f} s")
    return 0


def cmd_report(args) -> int:
    from . import api
    from .pipeline import record_analysis, write_report

    _check_robustness(args)
    t0 = time.perf_counter()
    result = api.load(args.result, build_dir=args.build_dir)
    if args.engine == "mujoco":
        _mujoco(args, result, t0)
    a = result.simulate(args.steps, args.perturb, args.seed, controller=args.controller,
                        stabilize=not args.no_event_law)
    if not args.no_event_law:
        record_analysis(result, a)
    t1 = time.perf_counter()
    path = write_report(result, a, animate=not args.no_animation)
    law = "" if a.law is None else \
        f", with the event-based law {a.law.max_eigenvalue:.4f} ({'stable' if a.law.stable else 'NOT stable'})"
    print(f"wrote {os.path.relpath(path)}: max |eigenvalue| {a.stability.max_eigenvalue:.4f} "
          f"({'stable' if a.stability.stable else 'NOT stable'}){law}, {a.perturbed.steps_completed}/{args.steps} steps "
          f"{'admissible' if a.perturbed.admissible else 'NOT admissible'}; simulation {t1 - t0:.2f} s, "
          f"figures and animation {time.perf_counter() - t1:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
