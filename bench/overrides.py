"""One compiled problem, many solves: what a runtime override costs next to the solve it starts.

Compiles a spec once through the Python API (cold, in a fresh build directory, then cached), then solves it at
several values of one runtime key, each warm-started from the previous gait, and times per solve the
re-layout (`CompiledProblem.variant`: the spec read and checked again, the hybrid system, the NLP's layout),
IPOPT and the independent verification. For comparison it times the stages a changed value cost before values
were runtime: the symbolic derivation and the code generation of the same spec.

    python bench/overrides.py                                   # RABBIT, its average velocity 0.6 ... 0.9 m/s
    python bench/overrides.py --spec specs/durus_flat.yaml --key bounds.desired_velocity --values 0.3,0.35 --pair
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)

import hybridc  # noqa: E402
from hybridc.pipeline import Pipeline  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=os.path.join(ROOT, "specs", "rabbit.yaml"))
    ap.add_argument("--key", default="constraints[0].value", help="the runtime key to vary")
    ap.add_argument("--values", default="0.6,0.7,0.8,0.9", help="comma-separated values")
    ap.add_argument("--pair", action="store_true", help="each value as [v, v] (a bound)")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results", "overrides.json"))
    args = ap.parse_args(argv)
    values = [float(v) for v in args.values.split(",")]

    with tempfile.TemporaryDirectory() as build:
        t0 = time.perf_counter()
        problem = hybridc.compile(args.spec, build_dir=build)
        cold = time.perf_counter() - t0
        stages = dict(problem.pipeline.stage_times)
        t0 = time.perf_counter()
        hybridc.compile(args.spec, build_dir=build)
        cached = time.perf_counter() - t0
        # what a changed value cost when it was part of the generated code: derive and generate again
        p = Pipeline(args.spec, build_root=build, quiet=True)
        system, derived, model, nlp = p.problem()
        p.generate(system, derived, model, nlp)
        regenerate = p.stage_times["symbolic"] + p.stage_times["generate"]

        rows, guess = [], None
        for v in values:
            value = [v, v] if args.pair else v
            t0 = time.perf_counter()
            problem.variant({args.key: value})
            layout = time.perf_counter() - t0
            result = problem.solve({args.key: value}, guess=guess)
            t1 = time.perf_counter()
            report = result.verify()
            rows.append({"value": v, "layout_s": layout, "solve_s": result.solution.wall_time_s,
                         "iterations": result.solution.iterations, "verify_s": time.perf_counter() - t1,
                         "success": result.success, "max_violation": report.max_violation,
                         "speed_mps": result.gait["speed_mps"]})
            guess = result if result.success else guess

    out = {"spec": os.path.relpath(args.spec, ROOT), "key": args.key, "compile_cold_s": cold,
           "compile_cached_s": cached, "stages_cold_s": stages, "regenerate_s": regenerate, "solves": rows,
           "median_layout_s": statistics.median(r["layout_s"] for r in rows),
           "median_solve_s": statistics.median(r["solve_s"] for r in rows)}
    print(f"{out['spec']}: compile {cold:.2f} s cold, {cached:.2f} s cached; a value in the code would cost "
          f"{regenerate:.2f} s of symbolic + generate (then a cached compile)")
    print(f"{'value':>8} {'layout s':>9} {'solve s':>8} {'iter':>5} {'verify s':>9} {'ok':>3}")
    for r in rows:
        print(f"{r['value']:8.3f} {r['layout_s']:9.3f} {r['solve_s']:8.3f} {r['iterations']:5d} "
              f"{r['verify_s']:9.3f} {'yes' if r['success'] else 'NO':>3}")
    print(f"median: re-layout {out['median_layout_s']:.3f} s against {out['median_solve_s']:.3f} s of solve; "
          f"{regenerate / out['median_layout_s']:.0f}x less than deriving and generating again")
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as fh:
        json.dump(out, fh, indent=2)
        fh.write("\n")
    return 0 if all(r["success"] for r in rows) else 1


if __name__ == "__main__":
    sys.exit(main())
