#!/usr/bin/env python3
"""Benchmark of `hybridc build specs/durus_flat.yaml` (paper Sec. VI-B, Table II): one cold build for the stage
times, then one build per random seed (cached library), with the count that converged.

    python bench/durus.py [--seeds 1 2 3 4 5] [--no-cold] [--max-iter N] [--domain-parameters per_domain]
                          [--out bench/results/durus.json]

Each build is a separate `hybridc build` process (bench/rabbit.py's `build`) on a copy of the spec whose
initial guess is `type: random` with the given seed, in a temporary directory beside a copy of specs/robots.
The report gives, per seed, IPOPT's status, iterations, solve wall time, the share of it spent in the
generated functions and the independent verification; then medians, and the gait next to the paper's.

    python bench/durus.py --spec tests/specs/springfoot.yaml --seeds 1 2 3 4 5 6 7 8 9 10

runs the same on another spec (here the small flat-footed test walker; report in bench/results/springfoot.json).
For specs/durus_heeltoe.yaml and tests/specs/heeltoe.yaml the same, with the heel-toe gait of Sec. VI-C as the
paper's figures.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from rabbit import ROOT, build, stats, take_snapshot  # noqa: E402

SPEC = os.path.join(ROOT, "specs", "durus_flat.yaml")
# Sec. V-B / VI-B and Table II of the paper (3-D flat-footed walking, IPOPT + MA57 on a 2.7 GHz laptop)
PAPER = {"step_length_m": 0.13, "step_width_m": 0.24, "period_s": 0.48, "desired_velocity_mps": 0.3,
         "mechanical_cot": 0.16}
PAPER_TABLE_II = "random seed: 856-2811 iterations, 675-2027 s"
# Sec. V-C / VI-C: 2-D heel-toe walking on the boom, 0.35 m/s with 0.36 m steps (no solve times published)
PAPER_HEELTOE = {"step_length_m": 0.36, "speed_mps": 0.35}
PAPERS = {"durus_flat": (PAPER, PAPER_TABLE_II), "durus_heeltoe": (PAPER_HEELTOE, "")}


def seeded_spec(tmp: str, seed: int, max_iter: int | None, nodes=None, noise=None, source: str = SPEC,
                domain_parameters=None) -> str:
    text = open(source).read()
    if domain_parameters:
        text, n = re.subn(r"(?m)^domain_parameters: \w+", f"domain_parameters: {domain_parameters}", text)
        if n == 0:
            text = text.rstrip("\n") + f"\ndomain_parameters: {domain_parameters}\n"
    if nodes:  # a smaller problem: cardinal nodes of the domains, in the spec's order
        counts = iter(nodes)
        text, n = re.subn(r"(?m)^(    cardinal_nodes: )\d+", lambda m: f"{m.group(1)}{next(counts)}", text)
        if n != len(nodes):
            raise SystemExit(f"bench: the spec has {n} domains, --nodes gives {len(nodes)} counts")
    text, n = re.subn(r"(?m)^(initial_guess:\n(?:  .*\n)*?  type: )\w+", r"\g<1>random", text)
    if n != 1:
        raise SystemExit(f"bench: could not find initial_guess.type in {source}")
    text, n = re.subn(r"(?m)^(  seed: )\d+", rf"\g<1>{seed}", text)
    if n != 1:
        raise SystemExit(f"bench: could not find initial_guess.seed in {source}")
    if noise is not None:
        text, n = re.subn(r"(?m)^(  noise: )[0-9.e+-]+", rf"\g<1>{noise}", text)
        if n == 0:
            text = re.sub(r"(?m)^(  seed: \d+\n)", rf"\1  noise: {noise}\n", text, count=1)
    if max_iter is not None:
        text = re.sub(r"(?m)^(  max_iter: )\d+", rf"\g<1>{max_iter}", text)
    spec_dir = os.path.join(tmp, "specs")
    os.makedirs(spec_dir, exist_ok=True)
    shutil.copytree(os.path.join(os.path.dirname(source), "robots"), os.path.join(spec_dir, "robots"),
                    dirs_exist_ok=True)
    path = os.path.join(spec_dir, f"{os.path.splitext(os.path.basename(source))[0]}_seed{seed}.yaml")
    with open(path, "w") as fh:
        fh.write(text)
    return path


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--no-cold", action="store_true", help="skip the cold build (stage times)")
    ap.add_argument("--no-report", action="store_true",
                    help="the seeds without the closed-loop analysis and report (solve and verification only)")
    ap.add_argument("--max-iter", type=int, default=None)
    ap.add_argument("--nodes", type=int, nargs="+", default=None,
                    help="cardinal nodes per domain instead of the spec's (a smaller problem)")
    ap.add_argument("--noise", type=float, default=None, help="initial_guess.noise instead of the spec's")
    ap.add_argument("--domain-parameters", choices=["per_node", "per_domain"], default=None,
                    help="domain_parameters instead of the spec's")
    ap.add_argument("--build-dir", default=None, help="reuse this build directory (default: a fresh one)")
    ap.add_argument("--snapshot", action="store_true",
                    help="run a copy of hybridc/ and templates/ taken at the start (edits to the tree during the "
                         "benchmark then change nothing)")
    ap.add_argument("--spec", default=SPEC, help="another spec with a random initial guess (default: DURUS); "
                                                 "its robots/ folder is copied beside it")
    ap.add_argument("--out", default=None, help="the JSON report (default: bench/results/<spec name>.json)")
    args = ap.parse_args()
    source = os.path.abspath(args.spec)
    paper, paper_times = PAPERS.get(os.path.splitext(os.path.basename(source))[0], ({}, ""))
    name = "durus" if source == SPEC else os.path.splitext(os.path.basename(source))[0]
    args.out = args.out or os.path.join(ROOT, "bench", "results", f"{name}.json")

    tmp = tempfile.mkdtemp(prefix="hybridc-bench-durus-")
    build_dir = args.build_dir or os.path.join(tmp, "build")
    report = {"spec": os.path.relpath(source, ROOT), "seeds": {}, "paper": paper, "nodes": args.nodes,
              "noise": args.noise, "domain_parameters": args.domain_parameters}
    try:
        if args.snapshot:
            take_snapshot(tmp)
        if not args.no_cold:
            spec = seeded_spec(tmp, args.seeds[0], args.max_iter, args.nodes, args.noise, source,
                               args.domain_parameters)
            report["cold"] = build(spec, os.path.join(tmp, "cold"), os.path.join(tmp, "cold-build"))
            report["cached"] = build(spec, os.path.join(tmp, "cached"), os.path.join(tmp, "cold-build"))
            build_dir = os.path.join(tmp, "cold-build")
            report["seeds"][args.seeds[0]] = report["cached"]
        for seed in args.seeds:
            if seed in report["seeds"]:
                continue
            spec = seeded_spec(tmp, seed, args.max_iter, args.nodes, args.noise, source, args.domain_parameters)
            report["seeds"][seed] = build(spec, os.path.join(tmp, f"seed{seed}"), build_dir, not args.no_report)
            r = report["seeds"][seed]
            print(f"seed {seed}: {r['status']}, {r['iterations']} iterations, solve {r['solve_wall_time_s']:.1f} s",
                  file=sys.stderr, flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    size = f", cardinal nodes {args.nodes}" if args.nodes else ""
    print(f"{report['spec']}{size}: {len(report['seeds'])} random seeds")
    for name in ("cold", "cached"):
        if name in report:
            st = report[name]["stage_times_s"]
            print(f"  {name:6s} build: process {report[name]['process_wall_s']:.1f} s; "
                  + ", ".join(f"{k} {v:.2f}" for k, v in st.items()))
    print(f"  {'seed':>4} {'status':28} {'iter':>5} {'solve s':>8} {'s/iter':>7} {'fn share':>8} {'max viol':>9}")
    rows = list(report["seeds"].items())
    for seed, r in rows:
        per = r["solve_wall_time_s"] / max(r["iterations"], 1)
        print(f"  {seed:>4} {r['status']:28} {r['iterations']:>5} {r['solve_wall_time_s']:>8.1f} {per:>7.3f} "
              f"{r['function_share']:>8.2f} {r['max_constraint_violation']:>9.1e}")
    ok = [r for _, r in rows if r["success"] and r["exit_code"] == 0]
    report["converged"] = len(ok)
    print(f"  converged and verified: {len(ok)} of {len(rows)}")
    if ok:
        print(f"  medians over the converged seeds: {stats([r['iterations'] for r in ok])['median']} iterations, "
              f"solve {stats([r['solve_wall_time_s'] for r in ok])['median']:.1f} s, function share "
              f"{stats([r['function_share'] for r in ok])['median']:.2f}"
              + (f"   (paper, Table II: {paper_times})" if paper_times else ""))
        print(f"  {'gait':22} {'median':>8} {'min':>8} {'max':>8}" + (f" {'paper':>8}" if paper else ""))
        for key in paper or PAPER:
            st = stats([(r["gait"] or {}).get(key) for r in ok])
            if st:
                print(f"  {key:22} {st['median']:>8.3f} {st['min']:>8.3f} {st['max']:>8.3f}"
                      + (f" {paper[key]:>8.3f}" if paper else ""))
    os.makedirs(os.path.dirname(args.out), exist_ok=True)
    with open(args.out, "w") as fh:
        json.dump(report, fh, indent=1, default=str)
    return 0 if len(ok) == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
