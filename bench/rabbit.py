#!/usr/bin/env python3
"""Benchmark of `hybridc build specs/rabbit.yaml`: cold and cached builds, per-stage times, the solve, and
an L-BFGS variant; compared with the hand-written CasADi formulation in bench/casadi_rabbit.py.

    python bench/rabbit.py [--runs 5] [--jit] [--no-casadi] [--out bench/results/rabbit.json]

Every build is a separate `hybridc build` process in a temporary directory:

* cold:   a fresh, empty --build-dir for every run (symbolic, generate and compile all run);
* cached: the same --build-dir again and again (an unchanged spec skips symbolic, generate, compile);
* lbfgs:  a copy of the spec with `hessian: limited-memory` (robots/ copied beside it), cached build dir;
* casadi: `bench/casadi_rabbit.py --json` (free trajectory optimisation written by hand), one process a run.

The process wall time is time.perf_counter() around subprocess.run; everything else comes from each build's
summary.json. Rounds interleave the variants so that load on a shared machine affects them alike; the
report gives medians with min–max.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SPEC = os.path.join(ROOT, "specs", "rabbit.yaml")
STAGES = ["parse", "model", "symbolic", "generate", "compile", "solve", "verify", "write"]
PIPELINE = STAGES[:-1]  # parse -> verified gait; stages that summary.json has beyond these are listed too
HYBRIDC = os.path.join(os.path.dirname(sys.executable), "hybridc")
CASADI_SCRIPT = os.path.join(ROOT, "bench", "casadi_rabbit.py")


# set by --snapshot: run a copy of hybridc's code taken when the benchmark starts
SNAPSHOT = {"command": None, "env": None}


def take_snapshot(tmp: str) -> str:
    """Copy hybridc/ and templates/ to tmp/src and make build() run that copy (`python -m hybridc.cli` with it
    first on PYTHONPATH), so that edits to the working tree during a long benchmark neither mix two versions
    in one build nor change the code between builds. Returns the copy's root."""
    code_root = os.path.join(tmp, "src")
    for top in ("hybridc", "templates"):
        shutil.copytree(os.path.join(ROOT, top), os.path.join(code_root, top),
                        ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
    env = dict(os.environ)
    env["PYTHONPATH"] = code_root + os.pathsep + env.get("PYTHONPATH", "")
    SNAPSHOT.update(command=[sys.executable, "-m", "hybridc.cli"], env=env)
    return code_root


def hybridc_command() -> list:
    if SNAPSHOT["command"]:
        return SNAPSHOT["command"]
    if os.path.exists(HYBRIDC):
        return [HYBRIDC]
    found = shutil.which("hybridc")
    return [found] if found else [sys.executable, "-m", "hybridc.cli"]


def lbfgs_spec(tmp: str) -> str:
    """specs/rabbit.yaml with `hessian: limited-memory`, next to a copy of specs/robots (the URDF path in the
    spec is relative to the spec file)."""
    text = open(SPEC).read()
    new, n = re.subn(r"(?m)^(\s*hessian:\s*)exact\b", r"\1limited-memory", text)
    if n != 1:
        raise SystemExit("bench: could not find 'hessian: exact' in specs/rabbit.yaml")
    spec_dir = os.path.join(tmp, "specs")
    os.makedirs(spec_dir, exist_ok=True)
    shutil.copytree(os.path.join(ROOT, "specs", "robots"), os.path.join(spec_dir, "robots"), dirs_exist_ok=True)
    path = os.path.join(spec_dir, "rabbit_lbfgs.yaml")
    with open(path, "w") as fh:
        fh.write(new)
    return path


def build(spec: str, out: str, build_dir: str, report: bool = True) -> dict:
    cmd = hybridc_command() + ["build", spec, "--out", out, "--build-dir", build_dir, "--quiet"]
    if not report:
        cmd.append("--no-report")
    t0 = time.perf_counter()
    # cwd: a directory without a hybridc/ in it, so `python -m` imports the snapshot when there is one
    proc = subprocess.run(cmd, cwd=os.path.dirname(out), capture_output=True, text=True, env=SNAPSHOT["env"])
    wall = time.perf_counter() - t0
    summary_path = os.path.join(out, "summary.json")
    if proc.returncode != 0 and os.path.exists(out + ".failed"):
        summary_path = os.path.join(out + ".failed", "summary.json")
    if not os.path.exists(summary_path):
        raise SystemExit(f"bench: hybridc build failed (exit {proc.returncode}):\n{proc.stderr.strip()}")
    with open(summary_path) as fh:
        s = json.load(fh)
    shutil.rmtree(out, ignore_errors=True)
    shutil.rmtree(out + ".failed", ignore_errors=True)
    solve = s.get("solve", {})
    stages = s.get("stage_times_s") or {}
    return {
        "exit_code": proc.returncode,
        "process_wall_s": wall,
        "wall_time_s": s.get("wall_time_s"),
        "pipeline_s": sum(stages.get(k, 0.0) for k in PIPELINE),
        "all_stages_s": sum(stages.values()),
        "stage_times_s": stages,
        "status": s.get("status"),
        "success": s.get("success"),
        "iterations": s.get("iterations"),
        "objective": s.get("objective"),
        "solve_wall_time_s": solve.get("wall_time_s"),
        "function_time_s": solve.get("function_time_s"),
        "function_share": solve.get("function_share"),
        "solve_over_function": (solve["wall_time_s"] / solve["function_time_s"]
                                if solve.get("function_time_s") else None),
        "max_constraint_violation": s.get("verification", {}).get("max_constraint_violation"),
        "nlp": s.get("nlp"),
        "gait": s.get("gait"),
        # an unchanged spec skips these three stages; if hybridc's own code changed between two runs, the key
        # of the cache changes and a 'cached' run is in fact cold
        "cache_hit": sum(stages.get(k, 0.0) for k in ("symbolic", "generate", "compile")) < 0.05,
    }


def source_digest(root: str = ROOT) -> str:
    """Hash of hybridc's sources and templates, to tell whether the code changed during the benchmark."""
    h = hashlib.sha256()
    for top in ("hybridc", "templates"):
        for base, dirs, names in os.walk(os.path.join(root, top)):
            dirs.sort()
            for name in sorted(names):
                if name.endswith((".py", ".j2")):
                    with open(os.path.join(base, name), "rb") as fh:
                        h.update(name.encode() + fh.read())
    return h.hexdigest()[:16]


def casadi_run(jit: bool) -> dict:
    cmd = [sys.executable, CASADI_SCRIPT, "--json"] + (["--jit"] if jit else [])
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"bench: casadi_rabbit.py failed (exit {proc.returncode}):\n{proc.stderr.strip()}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["process_wall_s"] = wall  # includes the JIT child when --jit
    return out


# ---------------------------------------------------------------------------------------------------------
def stats(values) -> dict | None:
    values = [v for v in values if v is not None]
    if not values:
        return None
    return {"median": statistics.median(values), "min": min(values), "max": max(values), "n": len(values)}


def fmt(st, unit="s", digits=3) -> str:
    if st is None:
        return "—"
    if unit == "x":
        return f"{st['median']:.{digits}g} ({st['min']:.{digits}g}–{st['max']:.{digits}g})"
    return f"{st['median']:.{digits}f} ({st['min']:.{digits}f}–{st['max']:.{digits}f})"


def stage_names(runs: list) -> list:
    names = list(STAGES)
    for r in runs:
        for k in r["stage_times_s"]:
            if k not in names:
                names.append(k)
    return names


def summarise(runs: list) -> dict:
    out = {
        "process_wall_s": stats([r["process_wall_s"] for r in runs]),
        "wall_time_s": stats([r["wall_time_s"] for r in runs]),
        "pipeline_s": stats([r["pipeline_s"] for r in runs]),
        "all_stages_s": stats([r["all_stages_s"] for r in runs]),
        "outside_stages_s": stats([r["process_wall_s"] - r["all_stages_s"] for r in runs]),
        "stages": {k: stats([r["stage_times_s"].get(k) for r in runs]) for k in stage_names(runs)},
        "iterations": stats([r["iterations"] for r in runs]),
        "solve_wall_time_s": stats([r["solve_wall_time_s"] for r in runs]),
        "function_time_s": stats([r["function_time_s"] for r in runs]),
        "function_share": stats([r["function_share"] for r in runs]),
        "solve_over_function": stats([r["solve_over_function"] for r in runs]),
        "status": sorted({r["status"] for r in runs}),
        "objective": stats([r["objective"] for r in runs]),
        "max_constraint_violation": stats([r["max_constraint_violation"] for r in runs]),
        "cache_hits": sum(bool(r["cache_hit"]) for r in runs),
    }
    return out


def summarise_casadi(runs: list, jit_runs: list) -> dict:
    interp = [r["interpreted"] for r in runs]
    out = {
        "process_wall_s": stats([r["process_wall_s"] for r in runs]),
        **{k: stats([i["times_s"][k] for i in interp])
           for k in ("import", "symbolic", "nlpsol", "build", "solve", "build_plus_solve", "ipopt_function_time")},
        "iterations": stats([i["iterations"] for i in interp]),
        "objective": stats([i["objective"] for i in interp]),
        "max_constraint_violation": stats([i["max_constraint_violation"] for i in interp]),
        "status": sorted({i["status"] for i in interp}),
        "nlp": interp[0]["nlp"],
        "gait": interp[0]["gait"],
    }
    if jit_runs:
        out["jit"] = jit_runs[0].get("jit")
    return out


def ratio(a, b):
    if a is None or b is None or not b["median"]:
        return None
    return a["median"] / b["median"]


def report(res: dict) -> str:
    cold, cached, lbfgs = res["hybridc"]["cold"], res["hybridc"]["cached"], res["hybridc"]["lbfgs"]
    n = res["runs"]
    lines = [f"hybridc build specs/rabbit.yaml — medians of {n} runs (min–max), seconds",
             f"NLP: {res['hybridc']['nlp']['variables']} variables, {res['hybridc']['nlp']['constraints']} "
             f"constraints, {res['hybridc']['nlp']['jacobian_nnz']} Jacobian / "
             f"{res['hybridc']['nlp']['hessian_nnz']} Hessian non-zeros", ""]
    w = 27
    lines.append(f"{'':<{w}} {'cold':>24} {'cached':>24}")
    for k in list(dict.fromkeys([*cold["stages"], *cached["stages"]])):
        extra = "" if k in STAGES else " *"
        lines.append(f"{'  ' + k + extra:<{w}} {fmt(cold['stages'].get(k)):>24} {fmt(cached['stages'].get(k)):>24}")
    rows = [("parse→verify (in process)", "pipeline_s"), ("all stages", "all_stages_s"),
            ("summary wall_time_s", "wall_time_s"), ("process wall time", "process_wall_s"),
            ("  outside the stages", "outside_stages_s"),
            ("IPOPT solve call", "solve_wall_time_s"), ("  IPOPT function time", "function_time_s")]
    if any(k not in STAGES for k in [*cold["stages"], *cached["stages"]]):
        lines.append("  * a stage after verify, not part of 'parse→verify'")
    for label, key in rows:
        lines.append(f"{label:<{w}} {fmt(cold[key]):>24} {fmt(cached[key]):>24}")
    lines.append(f"{'function share of solve':<{w}} {fmt(cold['function_share'], 'x', 2):>24} "
                 f"{fmt(cached['function_share'], 'x', 2):>24}")
    lines.append(f"{'solve wall / function time':<{w}} {fmt(cold['solve_over_function'], 'x', 3):>24} "
                 f"{fmt(cached['solve_over_function'], 'x', 3):>24}")
    lines.append(f"{'iterations':<{w}} {fmt(cold['iterations'], 'x', 3):>24} {fmt(cached['iterations'], 'x', 3):>24}")
    ex = res["hybridc"]["exact_solve"]
    lines.append(f"{'IPOPT solve call, all runs':<{w}} {fmt(ex['solve_wall_time_s']):>24}   (cold + cached pooled, "
                 f"{ex['solve_wall_time_s']['n']} solves)")
    lines += ["", "Hessian: exact vs L-BFGS (limited-memory), cached builds"]
    lines.append(f"{'':<{w}} {'exact':>24} {'L-BFGS':>24}")
    for label, key, unit in [("iterations", "iterations", "x"), ("IPOPT solve call", "solve_wall_time_s", "s"),
                             ("  IPOPT function time", "function_time_s", "s"),
                             ("solve stage", None, "s"), ("objective", "objective", "x"),
                             ("max constraint violation", "max_constraint_violation", "e")]:
        a = cached["stages"]["solve"] if key is None else cached[key]
        b = lbfgs["stages"]["solve"] if key is None else lbfgs[key]
        d = 3 if unit == "s" else 4
        if unit == "e":
            lines.append(f"{label:<{w}} {a['median']:>24.1e} {b['median']:>24.1e}")
            continue
        lines.append(f"{label:<{w}} {fmt(a, unit, d):>24} {fmt(b, unit, d):>24}")
    lc = res["hybridc"].get("lbfgs_cold")
    if lc:
        lines.append(f"{'L-BFGS cold process wall':<{w}} {lc['process_wall_s']:>24.3f}   (compile "
                     f"{lc['stage_times_s'].get('compile', 0):.3f} s, no Hessian kernels)")
    ca = res.get("casadi")
    if ca:
        lines += ["", "Hand-written CasADi (bench/casadi_rabbit.py: free trajectory optimisation, 25 Hermite–"
                      "Simpson segments, SX, exact Hessian, MUMPS)",
                  f"NLP: {ca['nlp']['variables']} variables, {ca['nlp']['constraints']} constraints, "
                  f"{ca['nlp']['jacobian_nnz']} Jacobian / {ca['nlp']['hessian_nnz']} Hessian non-zeros; "
                  f"{'/'.join(ca['status'])}"]
        for label, key in [("import casadi", "import"), ("build: symbolic", "symbolic"),
                           ("build: nlpsol creation", "nlpsol"), ("build", "build"), ("solve", "solve"),
                           ("  IPOPT function time", "ipopt_function_time"),
                           ("build + solve (in process)", "build_plus_solve"), ("process wall time", "process_wall_s")]:
            lines.append(f"{label:<{w}} {fmt(ca[key]):>24}")
        lines.append(f"{'iterations':<{w}} {fmt(ca['iterations'], 'x', 3):>24}")
        lines.append(f"{'objective':<{w}} {fmt(ca['objective'], 'x', 6):>24}")
        jit = ca.get("jit")
        if jit:
            if "error" in jit:
                lines.append(f"{'JIT (gcc -O1)':<{w}} {jit['error']}")
            else:
                t = jit["times_s"]
                lines.append(f"{'JIT build (1 run)':<{w}} {t['build']:>24.1f}   (nlpsol with jit: gcc -O1 of the "
                             "generated C)")
                lines.append(f"{'JIT solve (1 run)':<{w}} {t['solve']:>24.3f}   ({jit['iterations']} iterations, "
                             f"functions {t['ipopt_function_time']:.3f} s)")
        r = res["ratios"]
        rr = res.get("round_ratios", {})
        lines += ["", "hybridc / CasADi (< 1 means hybridc is faster)      ratio of medians  median of per-round ratios"]
        for label, key in [("cold build: parse→verified gait / build+solve", "cold_pipeline_vs_casadi_build_solve"),
                           ("cold build: process / process", "cold_process_vs_casadi_process"),
                           ("unchanged-spec rebuild: process / process", "cached_process_vs_casadi_process"),
                           ("solve vs solve (IPOPT call)", "solve_vs_solve"),
                           ("solve per iteration", "solve_per_iteration")]:
            v, v2 = r.get(key), rr.get(key)
            lines.append(f"  {label:<50} {('—' if v is None else f'{v:.2f}'):>8} "
                         f"{('—' if v2 is None else f'{v2:.2f}'):>14}")
    warn = []
    if cached["cache_hits"] < n:
        warn.append(f"{n - cached['cache_hits']} of {n} 'cached' runs missed the cache (hybridc's code changed?)")
    if cold["cache_hits"]:
        warn.append(f"{cold['cache_hits']} 'cold' runs hit a cache")
    dg = res["hybridc"]["source_digest"]
    if dg["before"] != dg["after"]:
        warn.append("hybridc's sources changed while the benchmark ran: the runs may mix two versions")
    if warn:
        lines += [""] + [f"WARNING: {w_}" for w_ in warn]
    g = res["goals"]
    lines += ["", "Goals (medians)"]
    for key, item in g.items():
        lines.append(f"  {item['what']:<50} {item['measured']:>7.3f} s  <= {item['goal']:g} s  "
                     f"{'met' if item['met'] else 'NOT met'}")
    return "\n".join(lines)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=5, help="runs of each variant (default 5)")
    ap.add_argument("--jit", action="store_true", help="also time CasADi's JIT once (about 100 s)")
    ap.add_argument("--no-casadi", action="store_true", help="skip the CasADi reference")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results", "rabbit.json"))
    ap.add_argument("--snapshot", action="store_true",
                    help="benchmark a copy of hybridc/ and templates/ taken at the start, so that edits to the "
                         "working tree during the benchmark neither mix versions nor invalidate the cache")
    args = ap.parse_args()
    if args.runs < 1:
        ap.error("--runs must be >= 1")

    started = time.strftime("%Y-%m-%dT%H:%M:%S%z")
    digest_before = source_digest()
    load_before = os.getloadavg()
    runs = {"cold": [], "cached": [], "lbfgs": [], "casadi": [], "casadi_jit": []}
    lbfgs_cold = None
    tmp = tempfile.mkdtemp(prefix="hybridc-bench-")
    try:
        code_root = ROOT
        if args.snapshot:
            code_root = take_snapshot(tmp)
            digest_before = source_digest(code_root)
        spec_lbfgs = lbfgs_spec(tmp)
        cached_dir = os.path.join(tmp, "build-cached")
        lbfgs_dir = os.path.join(tmp, "build-lbfgs")
        out = os.path.join(tmp, "out")
        # prime the caches (not counted)
        build(SPEC, out, cached_dir)
        lbfgs_cold = build(spec_lbfgs, out, lbfgs_dir)
        for i in range(args.runs):
            cold_dir = os.path.join(tmp, f"build-cold-{i}")
            runs["cold"].append(build(SPEC, out, cold_dir))
            shutil.rmtree(cold_dir, ignore_errors=True)
            runs["cached"].append(build(SPEC, out, cached_dir))
            runs["lbfgs"].append(build(spec_lbfgs, out, lbfgs_dir))
            if not args.no_casadi:
                runs["casadi"].append(casadi_run(jit=False))
            print(f"round {i + 1}/{args.runs}: cold {runs['cold'][-1]['process_wall_s']:.2f} s, "
                  f"cached {runs['cached'][-1]['process_wall_s']:.2f} s, "
                  f"lbfgs {runs['lbfgs'][-1]['process_wall_s']:.2f} s"
                  + ("" if args.no_casadi else f", casadi {runs['casadi'][-1]['process_wall_s']:.2f} s"),
                  file=sys.stderr, flush=True)
        if args.jit and not args.no_casadi:
            print("CasADi JIT (one run)...", file=sys.stderr, flush=True)
            runs["casadi_jit"].append(casadi_run(jit=True))
        digest_after = source_digest(code_root)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    bad = [(k, r["status"]) for k in ("cold", "cached", "lbfgs") for r in runs[k] if not r["success"]]
    cold, cached, lbfgs = summarise(runs["cold"]), summarise(runs["cached"]), summarise(runs["lbfgs"])
    res = {
        "benchmark": "hybridc build specs/rabbit.yaml",
        "started": started,
        "runs": args.runs,
        "code": "snapshot of the working tree at the start" if args.snapshot else "working tree",
        "machine": {"platform": platform.platform(), "python": platform.python_version(),
                    "cpus": os.cpu_count(), "processor": _cpu_model(),
                    "load_average_before": load_before, "load_average_after": os.getloadavg()},
        "hybridc": {"cold": cold, "cached": cached, "lbfgs": lbfgs, "lbfgs_cold": lbfgs_cold,
                    "exact_solve": {k: stats([r[k] for r in runs["cold"] + runs["cached"]])
                                    for k in ("solve_wall_time_s", "function_time_s", "iterations")},
                    "nlp": runs["cold"][0]["nlp"], "failed_runs": bad,
                    "source_digest": {"before": digest_before, "after": digest_after}},
        "raw": runs,
    }
    if runs["casadi"]:
        ca = summarise_casadi(runs["casadi"], runs["casadi_jit"])
        res["casadi"] = ca
        try:
            import casadi
            res["machine"]["casadi"] = casadi.__version__
        except ImportError:
            pass
        exact = res["hybridc"]["exact_solve"]
        per_it_h = exact["solve_wall_time_s"]["median"] / exact["iterations"]["median"]
        per_it_c = ca["solve"]["median"] / ca["iterations"]["median"]
        res["ratios"] = {
            "cold_pipeline_vs_casadi_build_solve": ratio(cold["pipeline_s"], ca["build_plus_solve"]),
            "cold_process_vs_casadi_process": ratio(cold["process_wall_s"], ca["process_wall_s"]),
            "cached_process_vs_casadi_process": ratio(cached["process_wall_s"], ca["process_wall_s"]),
            "solve_vs_solve": ratio(exact["solve_wall_time_s"], ca["solve"]),
            "solve_per_iteration": per_it_h / per_it_c,
        }
        # the variants run interleaved, one of each per round: ratios within a round share the machine's load
        pairs = list(zip(runs["cold"], runs["cached"], runs["casadi"]))
        med = statistics.median
        res["round_ratios"] = {
            "cold_pipeline_vs_casadi_build_solve": med(
                c["pipeline_s"] / k["interpreted"]["times_s"]["build_plus_solve"] for c, _, k in pairs),
            "cold_process_vs_casadi_process": med(c["process_wall_s"] / k["process_wall_s"] for c, _, k in pairs),
            "cached_process_vs_casadi_process": med(h["process_wall_s"] / k["process_wall_s"] for _, h, k in pairs),
            "solve_vs_solve": med(h["solve_wall_time_s"] / k["interpreted"]["times_s"]["solve"] for _, h, k in pairs),
            "solve_per_iteration": med((h["solve_wall_time_s"] / h["iterations"])
                                       / (k["interpreted"]["times_s"]["solve"] / k["interpreted"]["iterations"])
                                       for _, h, k in pairs),
        }
    res["goals"] = {
        "cold_build": {"what": "cold build, whole process", "goal": 3.0,
                       "measured": cold["process_wall_s"]["median"]},
        "cold_build_pipeline": {"what": "cold build, parse→verify in process", "goal": 3.0,
                                "measured": cold["pipeline_s"]["median"]},
        "rebuild": {"what": "unchanged-spec rebuild, whole process", "goal": 1.0,
                    "measured": cached["process_wall_s"]["median"]},
        "solve": {"what": "solve (IPOPT call)", "goal": 0.2,
                  "measured": res["hybridc"]["exact_solve"]["solve_wall_time_s"]["median"]},
        "solve_stage": {"what": "solve stage (incl. loading the libraries)", "goal": 0.2,
                        "measured": cached["stages"]["solve"]["median"]},
    }
    for item in res["goals"].values():
        item["met"] = item["measured"] <= item["goal"]
    text = report(res)
    res["report"] = text
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w") as fh:
        json.dump(res, fh, indent=2)
        fh.write("\n")
    print(text)
    print(f"\nwrote {os.path.relpath(args.out)}")
    if bad:
        print(f"bench: {len(bad)} build(s) did not produce a verified gait: {bad}", file=sys.stderr)
        return 1
    return 0


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


if __name__ == "__main__":
    sys.exit(main())
