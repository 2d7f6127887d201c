"""MuJoCo walking time: wall time per simulated second, split into MuJoCo's steps and the controller, and the QP's
time per control step, for solved gaits (result directories of `hybridc build`).

    python bench/mujoco_walk.py results/rabbit results/durus_flat [--steps 20] [--controller qp|io] [--out FILE]

Each gait walks `--steps` steps in MuJoCo from its orbit's start (hybridc/simulate/mujoco_run.py); the table and
bench/results/mujoco.json (or --out) report the outcome per gait with the times. Set OPENBLAS_NUM_THREADS=1 on a
small machine: the controller's small dense solves only lose from BLAS threads.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)


def bench(directory: str, steps: int, controller, build_dir: str) -> dict:
    from hybridc import api

    t0 = time.perf_counter()
    result = api.load(directory, build_dir=build_dir)
    load_s = time.perf_counter() - t0
    run = result.simulate_mujoco(steps, controller)
    sim = max(run.simulated_s, 1e-12)
    return {
        "gait": directory, "name": result.system.name, "steps": steps, "steps_completed": run.steps_completed,
        "status": run.status, "controller": run.controller, "simulated_s": run.simulated_s,
        "wall_s": run.wall_s, "wall_per_simulated_s": run.wall_s / sim,
        "mujoco_per_simulated_s": run.physics_s / sim, "controller_per_simulated_s": run.controller_s / sim,
        "qp": run.qp, "load_s": load_s,
        "periods_s": [r.period_s for r in run.records], "step_lengths_m": [r.step_length_m for r in run.records],
        "optimised": run.optimised, "mujoco_version": run.mujoco_version,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="+", help="result directories of `hybridc build`")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--controller", choices=("qp", "io"))
    ap.add_argument("--build-dir", default=".hybridc-build")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results", "mujoco.json"))
    args = ap.parse_args(argv)
    rows = [bench(d, args.steps, args.controller, args.build_dir) for d in args.results]
    print(f"{'gait':<14} {'steps':>7} {'simulated':>10} {'wall':>8} {'wall/sim s':>10} {'MuJoCo/sim s':>12} "
          f"{'control/sim s':>13}  QP ms per control step")
    for r in rows:
        qp = ", ".join(f"{k} {v['ms_per_step']:.3f}" for k, v in r["qp"].items()) or "–"
        print(f"{r['name']:<14} {r['steps_completed']:>3}/{r['steps']:<3} {r['simulated_s']:>9.2f}s "
              f"{r['wall_s']:>7.1f}s {r['wall_per_simulated_s']:>10.2f} {r['mujoco_per_simulated_s']:>12.3f} "
              f"{r['controller_per_simulated_s']:>13.2f}  {qp}   {r['status']}")
    data = {"machine": {"cpus": os.cpu_count(), "python": platform.python_version(),
                        "load_average": os.getloadavg() if hasattr(os, "getloadavg") else None},
            "gaits": rows}
    tmp = args.out + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(data, fh, indent=2)
    os.replace(tmp, args.out)
    print(f"wrote {os.path.relpath(args.out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
