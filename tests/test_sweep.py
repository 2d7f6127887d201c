"""`hybridc sweep`: mistakes in --vary as one line, the continuation's order, sweeps on a real two-worker Dask
LocalCluster (the library, the report, a rerun that keeps verified points, Ctrl-C), a failed point retried and
recorded, a grid, and the primal-dual warm start.

RABBIT with five cardinal nodes, compiled once for the module; the sweeps on a cluster share one LocalCluster
(`--scheduler`), except the one that starts its own, as the command does by default."""
from __future__ import annotations

import io
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import types

import numpy as np
import pytest
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RABBIT = os.path.join(ROOT, "specs", "rabbit.yaml")


@pytest.fixture(scope="module")
def work(tmp_path_factory):
    """A small RABBIT spec beside its URDF, compiled into a build directory every test here shares."""
    import hybridc
    root = tmp_path_factory.mktemp("sweep")
    shutil.copytree(os.path.join(ROOT, "specs", "robots"), root / "robots")
    text = open(RABBIT).read()
    assert "cardinal_nodes: 13" in text
    spec = root / "small.yaml"
    spec.write_text(text.replace("cardinal_nodes: 13", "cardinal_nodes: 5").replace("name: rabbit", "name: small"))
    build = root / "build"
    compiled = hybridc.compile(str(spec), build_dir=str(build))
    return types.SimpleNamespace(root=root, spec=str(spec), build=str(build), compiled=compiled)


@pytest.fixture(scope="module")
def scheduler():
    """The address of a LocalCluster of two single-threaded worker processes."""
    from distributed import LocalCluster
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0") as cluster:
        yield cluster.scheduler_address


def _sweep(capsys, *args):
    """`hybridc sweep` in this process: (exit code, stdout lines, stderr)."""
    from hybridc.cli import main
    code = main(["sweep", *args])
    captured = capsys.readouterr()
    return code, captured.out.splitlines(), captured.err


def test_vary_mistakes_are_one_line(capsys):
    cases = [
        ("constraints[0].valu=0.6:0.9:5", "unknown key 'valu' in constraints[0]; set by --vary "
                                          "constraints[0].valu=0.6:0.9:5; did you mean 'value'?"),
        ("bounds.desired_velocty=0.1:0.3:3", "did you mean 'desired_velocity'?"),
        ("domains.right_stnce.outputs.epsilon=5:9:3", "--vary domains.right_stnce.outputs.epsilon: domains has no "
                                                      "'right_stnce'; did you mean 'right_stance'?"),
        ("constraints[1].value=0.6:0.9:5", "--vary constraints[1].value: constraints has 1 entry, there is no [1]"),
        ("constraints[0].value=0.6:0.9", "--vary constraints[0].value=0.6:0.9: expected START:STOP:COUNT"),
        ("constraints[0].value=fast:0.9:3", "START and STOP must be numbers, got 'fast' and '0.9'"),
        ("constraints[0].value=0.6:0.9:1", "COUNT must be at least 2 for a range"),
        ("constraints[0].value=0.6:0.9:x", "COUNT must be a whole number of points, got 'x'"),
        ("solver.max_iter=10:20:4", "solver.max_iter is a whole number"),
        ("name=1:2:2", "--vary name=1:2:2: name is not a number or a [lower, upper] bound"),
        ("solver.tol=-1:1e-6:3", "rabbit.yaml:81: solver.tol: expected a number > 0, got -1.0; set by --vary "
                                 "solver.tol=-1:1e-6:3"),
    ]
    for vary, expected in cases:
        code, out, err = _sweep(capsys, RABBIT, "--vary", vary)
        assert code == 2 and not out, (vary, out)
        assert err.count("\n") == 1 and err.startswith("hybridc: error: ") and "Traceback" not in err, err
        assert expected in err, (vary, err)
    code, _, err = _sweep(capsys, RABBIT, "--vary", "constraints[0].value=0.6:0.9:3",
                          "--vary", "constraints[0].value=0.5:0.9:3")
    assert code == 2 and "--vary constraints[0].value: given twice" in err


def test_the_seed_is_the_specs_own_value_else_the_middle():
    from hybridc.spec.loader import load_spec
    from hybridc.sweep.grid import parse_vary, with_spec_values

    rabbit, durus = load_spec(RABBIT), load_spec(os.path.join(ROOT, "specs", "durus_flat.yaml"))
    assert with_spec_values(parse_vary("constraints[0].value=0.5:1.0:21"), rabbit).seed() == 10  # 0.75
    assert with_spec_values(parse_vary("constraints[0].value=0.8:1.0:3"), rabbit).seed() == 1  # the middle
    v = with_spec_values(parse_vary("bounds.desired_velocity=0.1:0.4:7"), durus)  # [0.1, 0.6]: its lower end
    assert v.bound and v.seed() == 0 and v.override(0.25) == "bounds.desired_velocity=[0.25, 0.25]"
    assert with_spec_values(parse_vary("bounds.duration.all=1.0:2.0:3"), rabbit).seed() == 1  # [0.2, 1.5]: 1.5
    assert with_spec_values(parse_vary("solver.max_iter=100:300:3"), rabbit).override(200) == "solver.max_iter=200"


def test_the_plan_runs_chains_outward_and_retries_once():
    from hybridc.sweep.grid import Grid, parse_vary
    from hybridc.sweep.plan import COLD, Plan

    grid = Grid([parse_vary("constraints[0].value=0.5:1.0:6")])  # no spec value: the middle, (2,)
    plan = Plan(grid)
    assert grid.seed == (2,) and plan.ready() == [(2,)] and plan.source((2,)) is COLD
    plan.start((2,), COLD)
    assert plan.ready() == []  # nothing starts before the seed is solved
    assert plan.finish((2,), True) is False
    assert plan.ready() == [(1,), (3,)]  # two chains outward
    for p in ((1,), (3,)):
        plan.start(p, plan.source(p))
    assert plan.tried[(1,)] == [(2,)] and plan.tried[(3,)] == [(2,)]
    assert plan.finish((3,), False) is COLD  # its other neighbour is not solved: retried from a cold start
    plan.start((3,), COLD)
    assert plan.finish((3,), False) is False and plan.state[(3,)] == "failed"
    assert (4,) in plan.ready() and plan.source((4,)) == (2,)  # past the failed point, from the nearest solved
    plan.finish((1,), True)
    assert not plan.needed((2,)) and plan.needed((1,))

    grid = Grid([parse_vary("a=0:1:3"), parse_vary("b=0:1:3")])
    plan = Plan(grid, solved=[(1, 1)])  # a resumed sweep: the seed is kept
    assert sorted(plan.ready()) == [(0, 1), (1, 0), (1, 2), (2, 1)]
    for p in ((0, 1), (1, 0)):
        plan.start(p, plan.source(p))
        plan.finish(p, True)
    assert plan.tried[(0, 1)] == [(1, 1)]
    source = plan.source((0, 0))
    assert source == (0, 1)  # a solved neighbour, not the seed further away
    plan.start((0, 0), source)
    assert plan.finish((0, 0), False) == (1, 0)  # retried from its other solved neighbour
    plan.start((0, 0), (1, 0))
    assert plan.finish((0, 0), False) is False and plan.state[(0, 0)] == "failed"


@pytest.fixture(scope="module")
def line(work, scheduler):
    """RABBIT at 0.7, 0.75 and 0.8 m/s on the two workers: (directory, the progress lines). Without the
    closed-loop analysis, which the test of failures makes."""
    from hybridc.sweep.run import sweep
    out, lines = work.root / "line", io.StringIO()
    sweep(work.spec, "constraints[0].value=0.7:0.8:3", out=str(out), build_dir=work.build, scheduler=scheduler,
          quiet=False, progress_out=lines, stability=False)
    return out, lines.getvalue().splitlines()


def test_a_line_of_gaits_on_a_two_worker_cluster(work, scheduler, line, capsys):
    out, points = line
    assert len(points) == 3, points  # a pipe gets one line per point
    # the spec's own 0.75 m/s is in the range: it is the seed, from the spec's initial guess, then both ways
    assert "point 001 (constraints[0].value=0.75): solved" in points[0] and "the spec's initial guess" in points[0]
    assert sorted(ln.split("from ")[-1] for ln in points[1:]) == ["point 001", "point 001"]

    library = yaml.safe_load((out / "library.yaml").read_text())
    assert library["seed"] == "001" and library["warm_start"] == "primal-dual" and library["failed"] == 0
    assert library["ran"].startswith("on 2 Dask workers of the cluster at")
    entries = library["points"]
    assert [e["index"] for e in entries] == ["000", "001", "002"]
    for e, v in zip(entries, (0.7, 0.75, 0.8)):
        assert e["status"] == "solved" and abs(e["speed_mps"] - v) < 1e-6
        assert e["max_eigenvalue"] is None and e["cost_of_transport"] > 0 and e["peak_torque_Nm"] > 0
        assert sorted(os.listdir(out / e["directory"])) == ["gait.yaml", "solution.npz", "summary.json",
                                                           "trajectories.npz"]
        assert len(e["domains"]["right_stance"]["alpha"]["swing_knee"]) == 6
    assert max(entries[0]["iterations"], entries[2]["iterations"]) < entries[1]["iterations"]
    arrays = np.load(out / "library.npz")
    assert np.allclose(arrays["value/constraints[0].value"], [0.7, 0.75, 0.8])
    assert arrays["right_stance/alpha"].shape == (3, 4, 6) and list(arrays["status"]) == ["solved"] * 3
    assert np.allclose(arrays["right_stance/alpha"][2, 3], entries[2]["domains"]["right_stance"]["alpha"]["swing_knee"])
    page = (out / "report.html").read_text()
    assert "3 of 3 gaits solved and verified" in page and page.count("data:image/png;base64,") == 2

    # the same command again keeps every verified point and starts no worker
    code, lines, err = _sweep(capsys, work.spec, "--vary", "constraints[0].value=0.7:0.8:3", "--out", str(out),
                              "--build-dir", work.build, "--scheduler", scheduler)
    assert code == 0 and lines == [ln for ln in lines if not ln.startswith("[")], lines
    assert lines[-1].startswith("3 of 3 gaits") and "without workers (every point was kept)" in lines[-1]
    assert all(e["start"] == "kept from an earlier run"
               for e in yaml.safe_load((out / "library.yaml").read_text())["points"])


def test_the_c_export_matches_python(work, line, tmp_path):
    """The export of the line, compiled with -Wall -Wextra -Werror, against the Python evaluation at random
    parameters, joint positions and phases."""
    from hybridc.cli import main
    from hybridc.sweep.export import evaluate, read_library

    out, _ = line
    assert main(["export", str(out), "--c", str(tmp_path)]) == 0
    data = read_library(str(out))
    rng = np.random.default_rng(3)
    cases = [(rng.uniform(0.7, 0.8), rng.uniform(-1, 1, len(data["coordinates"])), rng.uniform(0, 1))
             for _ in range(50)] + [(0.7, np.zeros(7), 0.0), (0.8, np.ones(7), 1.0)]
    (tmp_path / "main.c").write_text(r"""#include <stdio.h>
#include "small_gaits.h"
int main(void) {
    double p, q[SMALL_GAITS_N_Q], tau, theta, t, y[4], dy[4], ddy[4], ya[4];
    int i;
    while (scanf("%lf", &p) == 1) {
        for (i = 0; i < SMALL_GAITS_N_Q; ++i) if (scanf("%lf", &q[i]) != 1) return 1;
        if (scanf("%lf", &tau) != 1) return 1;
        if (small_gaits_phase(SMALL_GAITS_DOMAIN_RIGHT_STANCE, p, q, &theta, &t) != 0) return 2;
        if (small_gaits_desired(SMALL_GAITS_DOMAIN_RIGHT_STANCE, p, tau, y, dy, ddy) != 0) return 2;
        if (small_gaits_actual(SMALL_GAITS_DOMAIN_RIGHT_STANCE, q, ya) != 0) return 2;
        printf("%.17g %.17g", theta, t);
        for (i = 0; i < small_gaits_outputs(0); ++i) printf(" %.17g %.17g %.17g %.17g", y[i], dy[i], ddy[i], ya[i]);
        printf("\n");
    }
    return small_gaits_phase(0, 0.9, q, &theta, &t) == -1 && small_gaits_outputs(1) == -1 ? 0 : 3;
}
""")
    exe = tmp_path / "check"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-o", str(exe),
                    str(tmp_path / "main.c"), str(tmp_path / "small_gaits.c"), "-lm"], check=True)
    stdin = "\n".join(" ".join(repr(float(v)) for v in (p, *q, tau)) for p, q, tau in cases)
    proc = subprocess.run([str(exe)], input=stdin, capture_output=True, text=True, check=True)
    for (p, q, tau), row in zip(cases, proc.stdout.splitlines(), strict=True):
        ref = evaluate(data, 0, p, q, tau)
        expected = [ref["theta"], ref["tau"]] + [v for k in range(4) for v in
                                                 (ref["y"][k], ref["dy"][k], ref["ddy"][k], ref["ya"][k])]
        got = np.array(row.split(), dtype=float)
        assert np.allclose(got, expected, rtol=1e-12, atol=1e-12), (p, tau, got - expected)
    # at a library point the desired outputs are that gait's own Bézier polynomials
    gait = yaml.safe_load((out / "points" / "002" / "gait.yaml").read_text())
    own = [sum(o["alpha"][j] * math.comb(5, j) * 0.3 ** j * 0.7 ** (5 - j) for j in range(6))
           for o in gait["domains"]["right_stance"]["outputs"]["position"]]
    assert np.allclose(evaluate(data, 0, 0.8, np.zeros(7), 0.3)["y"], own, rtol=0, atol=1e-14)
    with pytest.raises(ValueError, match="outside the library"):
        evaluate(data, 0, 0.9, np.zeros(7))


def test_a_key_that_changes_the_code_is_refused(work, capsys):
    code, out, err = _sweep(capsys, work.spec, "--vary", "domains.right_stance.outputs.epsilon=5:15:3",
                            "--build-dir", work.build)
    assert code == 2 and err.count("\n") == 1, err
    assert err.startswith("hybridc: error: --vary domains.right_stance.outputs.epsilon: changes the generated code")


def test_a_failed_point_is_retried_then_recorded_and_the_sweep_goes_on(work, scheduler):
    from hybridc.sweep.run import sweep

    # 30 iterations: 0.75 m/s converges from the spec's guess in 26; 1.75 needs 34 cold, 2.75 more
    library = sweep(work.spec, "constraints[0].value=0.75:2.75:3", out=str(work.root / "failing"),
                    sets=["solver.max_iter=30"], build_dir=work.build, scheduler=scheduler)
    rows = {p[0]: r for p, r in library.rows.items()}
    assert rows[0]["status"] == "solved" and rows[0]["start"] == "the spec's initial guess"
    assert 0 < rows[0]["max_eigenvalue"] < 1  # the closed-loop analysis of a solved point, on its worker
    summary = json.loads(open(os.path.join(rows[0]["directory"], "summary.json")).read())
    assert summary["stability"]["max_eigenvalue"] == rows[0]["max_eigenvalue"] and summary["stability"]["stable"]
    for k in (1, 2):
        assert rows[k]["status"] == "failed" and rows[k]["attempts"] == 2
        assert rows[k]["start"] == "the spec's initial guess"  # the retry; the first try was from point 000
        assert os.path.isdir(os.path.join(library.out, "points", f"00{k}.failed"))
    entries = yaml.safe_load(open(os.path.join(library.out, "library.yaml")))["points"]
    assert [e["status"] for e in entries] == ["solved", "failed", "failed"]
    assert "Maximum_Iterations_Exceeded" in entries[1]["failure"]
    arrays = np.load(os.path.join(library.out, "library.npz"))
    assert np.isnan(arrays["period_s"][1:]).all() and np.isnan(arrays["max_eigenvalue"][1:]).all()
    assert "failed" in open(os.path.join(library.out, "report.html")).read()


def _as_in_a_terminal():
    """Ctrl-C's default disposition in the child: a test run in the background of a non-interactive shell
    (nohup, `&`) ignores SIGINT, and an ignored SIGINT is inherited, so the sweep would never see the signal."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_ctrl_c_keeps_finished_points_and_the_rerun_continues(work, scheduler, capsys):
    """On the LocalCluster the command starts itself; interrupted after two points, then run again. Enough points
    that the signal comes while most are still to solve (a warm point takes a fraction of a second)."""
    out = work.root / "interrupted"
    count = 16
    args = [work.spec, "--vary", f"constraints[0].value=0.7:0.85:{count}", "--out", str(out), "--build-dir",
            work.build, "--no-stability"]
    proc = subprocess.Popen([sys.executable, "-m", "hybridc.cli", "sweep", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=_as_in_a_terminal)
    try:
        first = [proc.stdout.readline(), proc.stdout.readline()]
        os.killpg(proc.pid, signal.SIGINT)  # as a terminal sends it: to the workers too
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert all("solved" in ln for ln in first), first
    assert proc.returncode == 130 and err.strip().startswith("hybridc: interrupted; every finished point is kept")
    assert "Traceback" not in err, err
    finished = sorted(n for n in os.listdir(out / "points") if not n.startswith("."))
    assert len(finished) >= 2 and not (out / "library.yaml").exists()

    code, lines, err = _sweep(capsys, *args, "--scheduler", scheduler)
    assert code == 0, err
    entries = yaml.safe_load((out / "library.yaml").read_text())["points"]
    assert sum(e["start"] == "kept from an earlier run" for e in entries) == len(finished)
    assert all(e["status"] == "solved" for e in entries)
    assert len([ln for ln in lines if ln.startswith("[    sweep]")]) == count - len(finished)


def test_a_grid_fills_from_solved_neighbours(work):
    from hybridc.sweep.run import sweep

    library = sweep(work.spec, ["constraints[0].value=0.7:0.8:2", "domains.right_stance.unilateral[0].min=0:0.02:2"],
                    out=str(work.root / "grid"), build_dir=work.build, workers=0, stability=False)
    assert library.grid.seed == (0, 0) and library.where == "in this process"
    starts = {p: r["start"] for p, r in library.rows.items()}
    assert starts[(0, 0)] == "the spec's initial guess"
    assert starts[(0, 1)] == starts[(1, 0)] == "point 000"
    assert starts[(1, 1)] in ("point 001", "point 002")
    arrays = np.load(os.path.join(library.out, "library.npz"))
    assert arrays["grid_index"].tolist() == [[0, 0], [0, 1], [1, 0], [1, 1]]
    assert np.allclose(arrays["speed_mps"], [0.7, 0.7, 0.8, 0.8])


def test_the_duals_of_a_neighbour_save_iterations(work):
    compiled = work.compiled
    first = compiled.solve({"constraints[0].value": 0.75})
    primal = compiled.solve({"constraints[0].value": 0.8}, guess=first)
    both = compiled.solve({"constraints[0].value": 0.8}, guess=first, duals=True)
    assert primal.success and both.success
    assert both.solution.iterations < primal.solution.iterations
    assert abs(both.solution.objective - primal.solution.objective) < 1e-6 * abs(primal.solution.objective)
    assert first.solution.lam_x is not None and np.abs(first.solution.lam_x).max() > 0
