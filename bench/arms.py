#!/usr/bin/env python3
"""Benchmark of the 31-coordinate humanoid, DURUS with arms (bench/specs/durus_arms.yaml): a cold build from its
seeded random start, per stage, then the figures of each solve.

    python bench/arms.py [--staged] [--runs N] [--seed S] [--set KEY=VALUE ...] [--out bench/results/arms.json]

Each build is a separate `hybridc build --no-report` process (the closed-loop analysis and the report are not
part of "converged and verified") in a temporary directory, with a fresh build directory for the first run (the
cold build: symbolic, generate and compile run) and the same one for the later runs. Without `--staged` a run
is one solve of the spec from its seeded start. With `--staged` a run is two solves: the spec on a coarse mesh
(`--coarse-nodes`, cardinal nodes per domain) from the seeded start, then the spec itself from that solution
(`initial_guess: {type: file, path: <the coarse result>}`, resampled onto the full mesh); the coarse mesh has
the same kernels, so it compiles nothing that the full problem does not.

It prints, per run and solve, IPOPT's status and iterations, the solve time, the process's wall time and the
independent verification's largest violation, and writes bench/results/arms.json: per solve the stage times,
iterations, solve time, function share, verified violation, NLP size and gait; per run the total wall time.
Exits non-zero unless every run ends in a verified gait.
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rabbit import ROOT, hybridc_command, stats  # noqa: E402

SPEC = os.path.join(ROOT, "bench", "specs", "durus_arms.yaml")
DOMAINS = ("double_support", "single_support")


def build(spec: str, out: str, build_dir: str, sets: list) -> dict:
    """One `hybridc build` process; its summary's figures. The result directory is kept (a later stage starts
    from it)."""
    cmd = hybridc_command() + ["build", spec, "--out", out, "--build-dir", build_dir, "--no-report", "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=os.path.dirname(out), capture_output=True, text=True)
    wall = time.perf_counter() - t0
    path = out if proc.returncode == 0 else out + ".failed"
    if not os.path.exists(os.path.join(path, "summary.json")):
        raise SystemExit(f"bench: hybridc build failed (exit {proc.returncode}):\n{proc.stderr.strip()}")
    return figures(path, sets, proc.returncode, proc.stderr.strip().splitlines()[-1] if proc.returncode else None,
                   wall)


def figures(path: str, sets: list, exit_code: int, error, wall) -> dict:
    """The figures of the result directory `path` (a build's summary.json)."""
    with open(os.path.join(path, "summary.json")) as fh:
        s = json.load(fh)
    solve = s.get("solve", {})
    return {
        "overrides": sets,
        "exit_code": exit_code,
        "error": error,
        "process_wall_s": wall if wall is not None else s.get("wall_time_s"),
        "stage_times_s": s.get("stage_times_s") or {},
        "status": s.get("status"),
        "success": s.get("success"),
        "iterations": s.get("iterations"),
        "objective": s.get("objective"),
        "solve_wall_time_s": solve.get("wall_time_s"),
        "function_share": solve.get("function_share"),
        "max_constraint_violation": s.get("verification", {}).get("max_constraint_violation"),
        "nlp": s.get("nlp"),
        "gait": s.get("gait"),
        "result": path,
    }


def run(tmp: str, index: int, build_dir: str, args) -> dict:
    base = [f"initial_guess.seed={args.seed}"] + list(args.set)
    solves = []
    t0 = time.perf_counter()
    if args.staged:
        coarse = [f"domains.{d}.cardinal_nodes={n}" for d, n in zip(DOMAINS, args.coarse_nodes)]
        first = build(SPEC, os.path.join(tmp, f"run{index}-coarse"), build_dir,
                      base + coarse + list(args.coarse_set))
        solves.append(dict(first, stage="coarse"))
        if first["exit_code"] == 0 or args.continue_failed:
            guess = f"initial_guess={{type: file, path: {first['result']}}}"
            solves.append(dict(build(SPEC, os.path.join(tmp, f"run{index}-full"), build_dir,
                                     list(args.set) + [guess]), stage="full"))
    else:
        solves.append(dict(build(SPEC, os.path.join(tmp, f"run{index}"), build_dir, base), stage="full"))
    wall = time.perf_counter() - t0
    for s in solves:
        s.pop("result")
    last = solves[-1]
    return {"solves": solves, "total_wall_s": wall,
            "total_solve_s": sum(s["solve_wall_time_s"] or 0.0 for s in solves),
            "total_iterations": sum(s["iterations"] or 0 for s in solves),
            "verified": last["stage"] == "full" and last["exit_code"] == 0 and bool(last["success"]),
            "max_constraint_violation": last["max_constraint_violation"]}


def record(args) -> int:
    solves = []
    for k, path in enumerate(args.record):
        failed = path.rstrip("/").endswith(".failed")
        stage = "full" if k == len(args.record) - 1 else f"stage{k + 1}"
        solves.append(dict(figures(path, [], 1 if failed else 0, None, None), stage=stage))
    for s in solves:
        s.pop("result")
    last = solves[-1]
    r = {"solves": solves, "total_wall_s": sum(s["process_wall_s"] or 0.0 for s in solves),
         "total_solve_s": sum(s["solve_wall_time_s"] or 0.0 for s in solves),
         "total_iterations": sum(s["iterations"] or 0 for s in solves),
         "verified": last["exit_code"] == 0 and bool(last["success"]),
         "max_constraint_violation": last["max_constraint_violation"]}
    report = {"spec": os.path.relpath(SPEC, ROOT), "recorded": True, "note": args.note, "runs": [r],
              "verified_runs": int(r["verified"])}
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as fh:
        json.dump(report, fh, indent=1, default=str)
    print(f"recorded {len(solves)} solve(s): {'verified' if r['verified'] else 'NOT verified'}, "
          f"{r['total_iterations']} iterations, solve {r['total_solve_s']:.1f} s, whole {r['total_wall_s']:.1f} s")
    return 0 if r["verified"] else 1


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1, help="runs; the first is cold, the others use its cache")
    ap.add_argument("--seed", type=int, default=1, help="initial_guess.seed (default: the spec's 1)")
    ap.add_argument("--staged", action="store_true", help="a coarse solve first, then the spec from it")
    ap.add_argument("--coarse-nodes", type=int, nargs=2, default=[4, 7],
                    help="cardinal nodes of double and single support in the coarse solve (default 4 7)")
    ap.add_argument("--coarse-set", action="append", default=[], metavar="KEY=VALUE",
                    help="an override of the coarse solve only (e.g. solver.tol=1e-4)")
    ap.add_argument("--continue-failed", action="store_true",
                    help="start the full solve from the coarse solve's last iterate even if it failed")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="an override of every solve")
    ap.add_argument("--build-dir", default=None, help="reuse this build directory (default: a fresh one)")
    ap.add_argument("--record", nargs="+", default=None, metavar="RESULT",
                    help="instead of building: record the result directories of builds already run (in stage "
                         "order; a failed one as RESULT.failed), as one run; process_wall_s is then the "
                         "summary's wall_time_s")
    ap.add_argument("--note", default=None, help="a note kept in the JSON (how a recorded run was made)")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results", "arms.json"))
    args = ap.parse_args()
    if args.record:
        return record(args)

    tmp = tempfile.mkdtemp(prefix="hybridc-bench-arms-")
    build_dir = args.build_dir or os.path.join(tmp, "build")
    report = {"spec": os.path.relpath(SPEC, ROOT), "seed": args.seed, "staged": args.staged,
              "coarse_nodes": args.coarse_nodes if args.staged else None, "coarse_set": args.coarse_set,
              "set": args.set, "runs": []}
    try:
        for k in range(args.runs):
            r = run(tmp, k, build_dir, args)
            report["runs"].append(r)
            for s in r["solves"]:
                st = s["stage_times_s"]
                print(f"run {k} {s['stage']:6s}: {s['status']}, {s['iterations']} iterations, solve "
                      f"{s['solve_wall_time_s']:.1f} s, process {s['process_wall_s']:.1f} s "
                      f"(symbolic {st.get('symbolic', 0):.1f}, generate {st.get('generate', 0):.1f}, "
                      f"compile {st.get('compile', 0):.1f}), verified max violation "
                      f"{s['max_constraint_violation']:.2e}, NLP {s['nlp']['variables']} variables, "
                      f"{s['nlp']['constraints']} constraints", file=sys.stderr, flush=True)
            print(f"run {k}: {'verified' if r['verified'] else 'NOT verified'}, {r['total_iterations']} iterations, "
                  f"solve {r['total_solve_s']:.1f} s, whole {r['total_wall_s']:.1f} s", file=sys.stderr,
                  flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    ok = [r for r in report["runs"] if r["verified"]]
    report["verified_runs"] = len(ok)
    if ok:
        report["medians"] = {key: stats([r[key] for r in ok])
                             for key in ("total_wall_s", "total_solve_s", "total_iterations")}
        print(f"{len(ok)} of {len(report['runs'])} runs verified; medians: "
              + ", ".join(f"{k} {v['median']:.1f}" for k, v in report["medians"].items()))
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as fh:
        json.dump(report, fh, indent=1, default=str)
    return 0 if len(ok) == len(report["runs"]) else 1


if __name__ == "__main__":
    sys.exit(main())
