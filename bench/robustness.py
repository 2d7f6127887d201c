"""Robustness figures in MuJoCo (hybridc/simulate/robustness.py) of solved gaits (result directories of
`hybridc build`), with the time per MuJoCo run.

    python bench/robustness.py /tmp/r-rabbit /tmp/r-durus [--bisections 5] [--steps 20] [--figures a,b] [--out FILE]

Each figure is a bisection of --bisections halvings after its bracket's two ends, every evaluation a MuJoCo run
of --steps steps. bench/results/robustness.json (or --out) is rewritten after every figure, so that a long run
(DURUS: minutes per run) keeps what it finished. Set OPENBLAS_NUM_THREADS=1 on a small machine.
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


def _write(path: str, data: dict) -> None:
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(data, fh, indent=2)
    os.replace(tmp, path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("results", nargs="+", help="result directories of `hybridc build`")
    ap.add_argument("--steps", type=int, default=20)
    ap.add_argument("--bisections", type=int, default=5)
    ap.add_argument("--figures", help="comma-separated figure names (default: all)")
    ap.add_argument("--build-dir", default=".hybridc-build")
    ap.add_argument("--out", default=os.path.join(ROOT, "bench", "results", "robustness.json"))
    args = ap.parse_args(argv)
    from hybridc import api
    from hybridc.simulate.robustness import describe, describe_figure

    names = args.figures.split(",") if args.figures else None
    data = {"machine": {"cpus": os.cpu_count(), "python": platform.python_version()}, "gaits": {}}
    if os.path.exists(args.out):  # keep the other gaits' figures of an earlier run
        with open(args.out) as fh:
            data["gaits"] = json.load(fh).get("gaits", {})
    for directory in args.results:
        result = api.load(directory, build_dir=args.build_dir)
        name = result.system.name
        t0 = time.perf_counter()

        def progress(block, figure, name=name, directory=directory, t0=t0):
            print(f"{name}: {describe_figure(block['figures'][figure])}", flush=True)
            data["gaits"][name] = {**block, "gait": directory, "partial": True,
                                   "bench_wall_s": time.perf_counter() - t0}
            _write(args.out, data)

        block = result.robustness(args.steps, args.bisections, names=names, progress=progress)
        block["gait"], block["bench_wall_s"] = directory, time.perf_counter() - t0
        data["gaits"][name] = block
        data["machine"]["load_average"] = os.getloadavg() if hasattr(os, "getloadavg") else None
        _write(args.out, data)
        for line in describe(block):
            print(f"{name}: {line}")
    print(f"wrote {os.path.relpath(args.out)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
