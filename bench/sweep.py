"""A gait library: every point cold, warm-started chains in one process (with and without the neighbour's
multipliers), and the same chains on a two-worker Dask LocalCluster.

Compiles the spec once (a fresh build directory), then:
  cold     every point from the spec's initial guess, one after another: iterations and solve time
  primal   `hybridc sweep` in this process (workers=0), each point from its neighbour's x alone
  dual     the same with the neighbour's multipliers too (the default)
  dask     the same as `dual` on a LocalCluster of two single-threaded workers; its overhead per point is the
           time from submitting a point to its result less the time the task took on the worker

No closed-loop analysis (--no-stability): this measures the solves. `--runs` picks some of the four (a DURUS
sweep takes minutes a point, so one run of it is enough: `dual`, whose seed is the cold start from the spec's
initial guess). `--library DIR` reads a library that `hybridc sweep` wrote instead of solving anything: per point
how it started, its iterations and solve time (IPOPT's own, as the sweep recorded it) and its figures, the seed's
cold start against the warm-started points.

    python bench/sweep.py                                                    # RABBIT, 0.5 ... 1.0 m/s, 21 points
    python bench/sweep.py --spec specs/durus_flat.yaml --vary bounds.desired_velocity=0.1:0.4:7 --runs dual \
        --out bench/results/sweep_durus.json
    hybridc sweep specs/durus_flat.yaml --vary bounds.desired_velocity=0.1:0.4:7 --out /tmp/durus-sweep
    python bench/sweep.py --library /tmp/durus-sweep --out bench/results/sweep_durus.json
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
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):  # as the command line does (hybridc/cli.py)
    os.environ.setdefault(var, "1")


def _row(name: str, rows: list, wall: float) -> dict:
    its = [r["iterations"] for r in rows]
    times = [r["solve_time_s"] for r in rows]
    return {"run": name, "points": len(rows), "solved": sum(r["status"] == "solved" for r in rows),
            "iterations_total": sum(its), "iterations_median": statistics.median(its),
            "solve_s_total": sum(times), "solve_s_median": statistics.median(times), "wall_s": wall}


# what the per-point table shows of a library entry
POINT_FIGURES = ("status", "start", "iterations", "solve_time_s", "cost_of_transport", "period_s", "step_length_m",
                 "step_width_m", "speed_mps", "max_eigenvalue")


def from_library(directory: str, out_path: str) -> int:
    """The table of a library `hybridc sweep` wrote: per point its start and figures, the seed against the warm
    points."""
    import yaml
    with open(os.path.join(directory, "library.yaml")) as fh:
        doc = yaml.safe_load(fh)
    keys = [v["key"] for v in doc["vary"]]
    points = [{"index": e["index"], **e["values"], **{k: e.get(k) for k in POINT_FIGURES}} for e in doc["points"]]
    seed = next(p for p in points if p["index"] == doc["seed"])
    warm = [p for p in points if p["index"] != doc["seed"] and p["status"] == "solved"]
    summary = {"seed": {k: seed[k] for k in ("index", "iterations", "solve_time_s")}}
    if warm:
        its, times = [p["iterations"] for p in warm], [p["solve_time_s"] for p in warm]
        summary["warm"] = {"points": len(warm), "iterations_median": statistics.median(its),
                           "iterations_max": max(its), "solve_s_median": statistics.median(times),
                           "solve_s_max": max(times),
                           "iterations_share_of_seed": statistics.median(its) / seed["iterations"],
                           "solve_share_of_seed": statistics.median(times) / seed["solve_time_s"]}
    out = {"spec": doc["spec"], "vary": [f"{v['key']}={v['start']:g}:{v['stop']:g}:{v['count']}" for v in doc["vary"]],
           "ran": doc["ran"], "times_s": doc["times_s"], "summary": summary, "points": points,
           "load_average_when_read": os.getloadavg()}
    print(f"{doc['name']} over {', '.join(out['vary'])} ({doc['ran']}; seed {doc['seed']})")
    head = [*keys, "status", "start", "iter", "solve s", "CoT", "period s", "step m", "width m", "max|eig|"]
    print("  ".join(f"{h:>10}" for h in head))
    fmt = lambda v, f="{:10.4g}": f"{'–':>10}" if v is None else f.format(v)  # noqa: E731
    for p in points:
        print("  ".join([*(fmt(p[k]) for k in keys), f"{p['status']:>10}", f"{_start(p['start']):>10}",
                         fmt(p["iterations"], "{:10d}"), fmt(p["solve_time_s"], "{:10.1f}"),
                         *(fmt(p[k]) for k in ("cost_of_transport", "period_s", "step_length_m", "step_width_m",
                                               "max_eigenvalue"))]))
    _write(out, out_path)
    return 0 if doc["failed"] == 0 else 1


def _start(start: str) -> str:
    """'cold' for the spec's initial guess, the point's index for a warm start, 'kept' for an earlier run's."""
    return ("cold" if "initial guess" in start else "kept" if start.startswith("kept") else start.split()[-1]
            if start else "–")


def _write(out: dict, path: str) -> None:
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    with open(path, "w") as fh:
        json.dump(out, fh, indent=2)
        fh.write("\n")
    print(f"wrote {os.path.relpath(path, ROOT)}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spec", default=os.path.join(ROOT, "specs", "rabbit.yaml"))
    ap.add_argument("--vary", default="constraints[0].value=0.5:1.0:21")
    ap.add_argument("--skip-cold", action="store_true", help="leave out the cold start of every point")
    ap.add_argument("--runs", default="cold,primal,dual,dask", help="which runs, comma-separated")
    ap.add_argument("--library", metavar="DIR", help="read the library `hybridc sweep` wrote there; solve nothing")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results", "sweep.json"))
    args = ap.parse_args(argv)
    if args.library:
        return from_library(args.library, args.out)
    runs_wanted = set(args.runs.split(",")) - ({"cold"} if args.skip_cold else set())

    import hybridc
    from hybridc.sweep.grid import Grid
    from hybridc.sweep.run import read_varies, sweep

    grid = Grid(read_varies(args.spec, [], [args.vary]))
    with tempfile.TemporaryDirectory() as tmp:
        build = os.path.join(tmp, "build")
        t0 = time.perf_counter()
        compiled = hybridc.compile(args.spec, build_dir=build)
        compile_s = time.perf_counter() - t0
        runs, detail = [], {}
        if "cold" in runs_wanted:
            rows, t0 = [], time.perf_counter()
            for point in grid.points:
                r = compiled.solve(grid.overrides(point))
                rows.append({"status": "solved" if r.success else "failed", "iterations": r.solution.iterations,
                             "solve_time_s": r.solution.wall_time_s})
            runs.append(_row("cold", rows, time.perf_counter() - t0))
            detail["cold"] = rows
        for name, kwargs in (("primal", {"workers": 0, "duals": False}), ("dual", {"workers": 0}),
                             ("dask", {"workers": 2})):
            if name not in runs_wanted:
                continue
            t0 = time.perf_counter()
            library = sweep(args.spec, args.vary, out=os.path.join(tmp, name), build_dir=build, stability=False,
                            **kwargs)
            wall = time.perf_counter() - t0
            rows = [library.rows[p] for p in grid.points]
            run = _row(name, rows, wall)
            run["points_s"] = library.times["points_s"]
            run["start_workers_s"] = library.times.get("start_workers_s", 0.0)
            overhead = [trip - task for task, trip in library.tasks]
            run["overhead_s_median"] = statistics.median(overhead)
            run["overhead_share_of_solve"] = run["overhead_s_median"] / run["solve_s_median"]
            runs.append(run)
            detail[name] = [{"values": grid.values(p), **{k: r.get(k) for k in POINT_FIGURES}}
                            for p, r in zip(grid.points, rows)]

    out = {"spec": os.path.relpath(args.spec, ROOT), "vary": args.vary, "compile_s": compile_s, "runs": runs,
           "points": detail, "load_average": os.getloadavg()}
    print(f"{out['spec']} over {args.vary}: compile {compile_s:.1f} s (load average "
          f"{out['load_average'][0]:.1f} on {os.cpu_count()} cores)")
    print(f"{'run':>7} {'solved':>7} {'iter':>5} {'median':>7} {'solve s':>8} {'median s':>9} {'points s':>9} "
          f"{'workers s':>10} {'overhead':>9}")
    for r in runs:
        print(f"{r['run']:>7} {r['solved']:>3}/{r['points']:<3} {r['iterations_total']:5d} "
              f"{r['iterations_median']:7.1f} {r['solve_s_total']:8.2f} {r['solve_s_median']:9.3f} "
              f"{r.get('points_s', r['wall_s']):9.2f} {r.get('start_workers_s', 0.0):10.2f} "
              f"{100 * r.get('overhead_share_of_solve', 0.0):8.1f}%")
    _write(out, args.out)
    return 0 if all(r["solved"] == r["points"] for r in runs) else 1


if __name__ == "__main__":
    sys.exit(main())
