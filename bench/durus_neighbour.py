"""One neighbour of a DURUS gait: the gait solved at another desired velocity from a solved one's x alone (IPOPT's
default barrier, `duals=False`), the warm start that `hybridc sweep` uses with the multipliers too. Prints the
solve's progress every 10 s and its iterations and time.

    python bench/durus_neighbour.py /tmp/durus-sweep/points/000 0.15 --max-time 1200
"""
from __future__ import annotations

import argparse
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, ROOT)
for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS"):  # as the command line does (hybridc/cli.py)
    os.environ.setdefault(var, "1")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("gait", help="a solved result directory of the spec (a sweep's point)")
    ap.add_argument("velocity", type=float, help="the neighbour's desired velocity (m/s)")
    ap.add_argument("--spec", default=os.path.join(ROOT, "specs", "durus_flat.yaml"))
    ap.add_argument("--build-dir", default=".hybridc-build")
    ap.add_argument("--max-time", type=float, default=1200.0, help="seconds before IPOPT stops")
    ap.add_argument("--out", help="write the result as JSON here")
    args = ap.parse_args(argv)

    import hybridc
    compiled = hybridc.compile(args.spec, build_dir=args.build_dir)
    v = args.velocity
    r = compiled.solve([f"bounds.desired_velocity=[{v}, {v}]"], guess=args.gait, duals=False,
                       max_time=args.max_time,
                       progress=lambda it, obj, viol, s: print(f"  {it:5d} {obj:.6g} {viol:.3g} {s:.0f} s", flush=True))
    s = r.solution
    out = {"from": args.gait, "to": v, "warm_start": "primal, default barrier", "status": s.status,
           "success": bool(r.success), "iterations": s.iterations, "solve_s": s.wall_time_s, "objective": s.objective}
    print(json.dumps(out))
    if args.out:
        with open(args.out, "w") as fh:
            json.dump(out, fh, indent=2)
            fh.write("\n")
    return 0 if r.success else 1


if __name__ == "__main__":
    sys.exit(main())
