"""`hybridc sweep`: mistakes in --vary as one line, the continuation's order, sweeps on a real two-worker Dask
LocalCluster (the library, the report, a rerun that keeps verified points, Ctrl-C), a failed point retried and
recorded, a grid, the primal-dual warm start, and the C export of a line (with and without an event-based law)
and of a grid.

RABBIT with five cardinal nodes, compiled once for the module; the sweeps on a cluster share one LocalCluster
(`--scheduler`), except the one that starts its own, as the command does by default."""
from __future__ import annotations

import io
import json
import math
import os
import pathlib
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


# what the export's check program prints for each case: its status, then (status 0) θ, τ, per output y, dy, ddy,
# y^a, and with the event-based law δα and per output y, dy, ddy of α + δα
CHECK_C = r"""#include <stdio.h>
#include "small_gaits.h"
#define NO SMALL_GAITS_N_OUTPUTS_MAX
int main(void) {
    double p[SMALL_GAITS_N_KEYS], q[SMALL_GAITS_N_Q], dq[SMALL_GAITS_N_Q], tau, theta, t, y[NO], dy[NO], ddy[NO],
        ya[NO];
    int i, s, n = small_gaits_outputs(SMALL_GAITS_DOMAIN_RIGHT_STANCE);
    while (scanf("%lf", &p[0]) == 1) {
        for (i = 1; i < SMALL_GAITS_N_KEYS; ++i) if (scanf("%lf", &p[i]) != 1) return 1;
        for (i = 0; i < SMALL_GAITS_N_Q; ++i) if (scanf("%lf", &q[i]) != 1) return 1;
        for (i = 0; i < SMALL_GAITS_N_Q; ++i) if (scanf("%lf", &dq[i]) != 1) return 1;
        if (scanf("%lf", &tau) != 1) return 1;
        s = small_gaits_phase(SMALL_GAITS_DOMAIN_RIGHT_STANCE, PARAMS, q, &theta, &t);
        if (s != small_gaits_desired(SMALL_GAITS_DOMAIN_RIGHT_STANCE, PARAMS, tau, y, dy, ddy)) return 2;
        if (s != 0) { printf("%d\n", s); continue; }
        if (small_gaits_actual(SMALL_GAITS_DOMAIN_RIGHT_STANCE, q, ya) != 0) return 2;
        printf("0 %.17g %.17g", theta, t);
        for (i = 0; i < n; ++i) printf(" %.17g %.17g %.17g %.17g", y[i], dy[i], ddy[i], ya[i]);
#ifdef SMALL_GAITS_N_LAW_PARAMETERS
        {
            double dalpha[SMALL_GAITS_N_LAW_PARAMETERS];
            if (small_gaits_event_law(PARAMS, q, dq, dalpha) != 0) return 2;
            if (small_gaits_desired_law(SMALL_GAITS_DOMAIN_RIGHT_STANCE, PARAMS, dalpha, tau, y, dy, ddy) != 0)
                return 2;
            for (i = 0; i < SMALL_GAITS_N_LAW_PARAMETERS; ++i) printf(" %.17g", dalpha[i]);
            for (i = 0; i < n; ++i) printf(" %.17g %.17g %.17g", y[i], dy[i], ddy[i]);
        }
#endif
        printf("\n");
    }
    return small_gaits_outputs(1) == -1 && small_gaits_actual(-1, q, ya) == -2 ? 0 : 3;
}
"""


def _check_export(library, tmp_path, cases, law: bool) -> dict:
    """`hybridc export` of `library` compiled with -Wall -Wextra -Werror against the Python evaluation at
    `cases` [(parameter values, q, dq, τ)] to 1e-12 (a case outside the range or in a refused cell: the same
    return in C as the error in Python). The export's data."""
    from hybridc.cli import main
    from hybridc.sweep.export import evaluate, event_law, read_library

    out = tmp_path / "c"
    assert main(["export", str(library), "--c", str(out)]) == 0
    data = read_library(str(library))
    header = (out / "small_gaits.h").read_text()
    assert ("small_gaits_event_law" in header) == law == (data["law"] is not None)
    args = ", ".join(f"p[{j}]" for j in range(len(data["keys"])))
    (out / "main.c").write_text(CHECK_C.replace("PARAMS", args))
    exe = out / "check"
    subprocess.run(["cc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2", "-o", str(exe),
                    str(out / "main.c"), str(out / "small_gaits.c")], check=True)
    stdin = "\n".join(" ".join(repr(float(v)) for v in (*np.atleast_1d(p), *q, *dq, tau)) for p, q, dq, tau in cases)
    proc = subprocess.run([str(exe)], input=stdin, capture_output=True, text=True, check=True)
    for (p, q, dq, tau), row in zip(cases, proc.stdout.splitlines(), strict=True):
        got = np.array(row.split(), dtype=float)
        try:
            ref = evaluate(data, 0, p, q, tau)
        except ValueError as exc:
            assert got.tolist() == [-1 if "outside" in str(exc) else -3], (p, str(exc), row)
            continue
        expected = [0, ref["theta"], ref["tau"]] + [v for k in range(4) for v in
                                                    (ref["y"][k], ref["dy"][k], ref["ddy"][k], ref["ya"][k])]
        if law:
            dalpha = event_law(data, p, q, dq)
            with_law = evaluate(data, 0, p, q, tau, dalpha=dalpha)
            expected += list(dalpha) + [v for k in range(4) for v in
                                        (with_law["y"][k], with_law["dy"][k], with_law["ddy"][k])]
        assert np.allclose(got, expected, rtol=1e-12, atol=1e-12), (p, tau, got - expected)
    return data


def _own_outputs(library, index: str, tau: float) -> list:
    """A library point's desired outputs at τ from its own gait.yaml (Bézier polynomials of degree 5)."""
    gait = yaml.safe_load((library / "points" / index / "gait.yaml").read_text())
    return [sum(o["alpha"][j] * math.comb(5, j) * tau ** j * (1 - tau) ** (5 - j) for j in range(6))
            for o in gait["domains"]["right_stance"]["outputs"]["position"]]


def _random_cases(rng, ranges, count=40) -> list:
    return [(np.array([rng.uniform(lo, hi) for lo, hi in ranges]), rng.uniform(-1, 1, 7), rng.uniform(-3, 3, 7),
             rng.uniform(0, 1)) for _ in range(count)]


def test_the_c_export_matches_python(work, line, tmp_path):
    """The export of the line, compiled with -Wall -Wextra -Werror, against the Python evaluation at random
    parameters, joint positions and phases."""
    from hybridc.sweep.export import evaluate

    out, _ = line
    rng = np.random.default_rng(3)
    cases = _random_cases(rng, [(0.7, 0.8)]) + [(0.7, np.zeros(7), np.zeros(7), 0.0),
                                                (0.8, np.ones(7), np.ones(7), 1.0), (0.9, np.ones(7), np.ones(7), 0.5)]
    data = _check_export(out, tmp_path, cases, law=False)
    # at a library point the desired outputs are that gait's own Bézier polynomials
    assert np.allclose(evaluate(data, 0, 0.8, np.zeros(7), 0.3)["y"], _own_outputs(out, "002", 0.3), rtol=0,
                       atol=1e-14)
    with pytest.raises(ValueError, match="outside the library"):
        evaluate(data, 0, 0.9, np.zeros(7))


def _with_law(src, dst, rng):
    """A copy of the library `src` whose gaits carry an event-based law as the closed-loop analysis writes it into
    gait.yaml (update_gait_law), its gain and fixed point drawn at random per point: the export's interpolation
    and C are what is checked here; the law's design is tested in test_event_law.py."""
    from hybridc.gait.directory import update_gait_law
    shutil.copytree(src, dst)
    coordinates = ["q[BaseRotY]", "q[left_hip]", "q[right_knee]", "dq[BasePosX]", "dq[left_knee]", "dq[right_hip]"]
    parameters = ["alpha[swing_hip][2]", "alpha[swing_hip][5]", "alpha[swing_knee][3]"]
    for entry in yaml.safe_load((dst / "library.yaml").read_text())["points"]:
        if entry["status"] == "solved":
            update_gait_law(str(dst / entry["directory"]), {
                "law": "dalpha = -K (xi - xi*)", "outputs": ["swing_hip", "swing_knee"], "parameters": parameters,
                "coordinates": coordinates, "fixed_point": rng.uniform(-1, 1, 6).tolist(),
                "gain": rng.uniform(-2, 2, (3, 6)).tolist(), "max_eigenvalue": 0.5})
    return dst


def test_the_c_export_carries_the_event_based_law(work, line, tmp_path):
    """Gaits with an event-based law: K and ξ* interpolated as α is, δα in C against EventLaw.correction, and the
    desired outputs of α + δα."""
    from hybridc.errors import BuildError
    from hybridc.sweep.export import evaluate, event_law, read_library

    rng = np.random.default_rng(5)
    library = _with_law(line[0], tmp_path / "law", rng)
    cases = _random_cases(rng, [(0.7, 0.8)]) + [(0.75, np.zeros(7), np.zeros(7), 0.2)]
    data = _check_export(library, tmp_path, cases, law=True)
    # at a library point: that gait's own law, -K (ξ - ξ*), and its own outputs where ξ = ξ*
    law = yaml.safe_load((library / "points" / "001" / "gait.yaml").read_text())["event_law"]
    q, dq = rng.uniform(-1, 1, 7), rng.uniform(-1, 1, 7)
    x = dict(zip([f"q[{c}]" for c in data["coordinates"]] + [f"dq[{c}]" for c in data["coordinates"]], [*q, *dq]))
    xi = np.array([x[c] for c in law["coordinates"]])
    own = -np.array(law["gain"]) @ (xi - law["fixed_point"])
    assert np.allclose(event_law(data, 0.75, q, dq), own, rtol=1e-13, atol=1e-13)
    at_orbit = dict(zip(law["coordinates"], law["fixed_point"]))
    q0 = np.array([at_orbit.get(f"q[{c}]", 0.0) for c in data["coordinates"]])
    dq0 = np.array([at_orbit.get(f"dq[{c}]", 0.0) for c in data["coordinates"]])
    assert np.abs(event_law(data, 0.75, q0, dq0)).max() < 1e-14
    # δα changes only the law's coefficients: α_2 of swing_hip moves y by δα C(5,2) τ² (1-τ)³
    d = np.array([1e-3, 0.0, 0.0])
    moved = evaluate(data, 0, 0.77, q, 0.4, dalpha=d)["y"] - evaluate(data, 0, 0.77, q, 0.4)["y"]
    assert np.allclose(moved, [0, 0, 1e-3 * 10 * 0.4 ** 2 * 0.6 ** 3, 0], rtol=0, atol=1e-15)
    # a point without the law while the others have one is refused, naming it
    from hybridc.gait.directory import update_gait_law
    update_gait_law(str(library / "points" / "002"), None)
    with pytest.raises(BuildError, match=r"point\(s\) 002 carry no event-based law"):
        read_library(str(library))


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


def test_sigterm_stops_a_sweep_in_this_process_and_the_rerun_continues(work, capsys):
    """`timeout` or a batch scheduler sends SIGTERM: the sweep without workers stops as after Ctrl-C (it used to
    record the point being solved as failed, retry it and go on)."""
    out = work.root / "terminated"
    count = 16
    args = [work.spec, "--vary", f"constraints[0].value=0.7:0.85:{count}", "--out", str(out), "--build-dir",
            work.build, "--no-stability", "--workers", "0"]
    proc = subprocess.Popen([sys.executable, "-m", "hybridc.cli", "sweep", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        first = [proc.stdout.readline(), proc.stdout.readline()]
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert all("solved" in ln for ln in first), first
    assert proc.returncode == 143 and err.strip().startswith("hybridc: terminated (SIGTERM); every finished"), err
    assert "Traceback" not in err and "retrying" not in err, err
    finished = sorted(n for n in os.listdir(out / "points") if not n.startswith(".") and n[:3].isdigit()
                      and not n.endswith(".failed"))
    assert 2 <= len(finished) < count and not (out / "library.yaml").exists()

    code, lines, err = _sweep(capsys, *args)
    assert code == 0, err
    entries = yaml.safe_load((out / "library.yaml").read_text())["points"]
    assert sum(e["start"] == "kept from an earlier run" for e in entries) == len(finished)
    assert all(e["status"] == "solved" for e in entries)


@pytest.fixture(scope="module")
def grid(work):
    """RABBIT at 0.7 and 0.8 m/s with the swing foot at least 0, 0.01 and 0.02 m above the ground, in this
    process: the Library."""
    from hybridc.sweep.run import sweep
    return sweep(work.spec, ["constraints[0].value=0.7:0.8:2", "domains.right_stance.unilateral[0].min=0:0.02:3"],
                 out=str(work.root / "grid"), build_dir=work.build, workers=0, stability=False)


def test_a_grid_fills_from_solved_neighbours(grid):
    library = grid
    assert library.grid.seed == (0, 0) and library.where == "in this process"
    starts = {p: r["start"] for p, r in library.rows.items()}
    assert starts[(0, 0)] == "the spec's initial guess"
    assert starts[(0, 1)] == starts[(1, 0)] == "point 000"
    assert starts[(0, 2)] in ("point 001", "point 005")
    assert starts[(1, 1)] in ("point 001", "point 003") and starts[(1, 2)] in ("point 002", "point 004")
    arrays = np.load(os.path.join(library.out, "library.npz"))
    assert arrays["grid_index"].tolist() == [[0, 0], [0, 1], [0, 2], [1, 0], [1, 1], [1, 2]]
    assert np.allclose(arrays["speed_mps"], [0.7] * 3 + [0.8] * 3)


def test_the_c_export_of_a_grid_is_bilinear(work, grid, tmp_path):
    """A grid of two keys: bilinear on each cell in C as in Python; a cell with a failed corner refused (-3 in C,
    an error naming the point in Python), the others still evaluated; with the event-based law too."""
    from hybridc.sweep.export import evaluate

    out = pathlib.Path(grid.out)
    rng = np.random.default_rng(7)
    ranges = [(0.7, 0.8), (0.0, 0.02)]
    cases = _random_cases(rng, ranges, 30) + [((0.7, 0.0), np.zeros(7), np.zeros(7), 0.0),
                                               ((0.8, 0.02), np.ones(7), np.ones(7), 1.0),
                                               ((0.75, 0.03), np.ones(7), np.ones(7), 0.5)]
    data = _check_export(out, tmp_path / "grid", cases, law=False)
    assert data["keys"] == ["constraints[0].value", "domains.right_stance.unilateral[0].min"]
    # at a grid point its own gait; at the middle of a cell the mean of its four corners (B is linear in α)
    assert np.allclose(evaluate(data, 0, (0.8, 0.01), np.zeros(7), 0.3)["y"], _own_outputs(out, "004", 0.3),
                       rtol=0, atol=1e-14)
    corners = np.mean([_own_outputs(out, i, 0.6) for i in ("001", "002", "004", "005")], axis=0)
    assert np.allclose(evaluate(data, 0, (0.75, 0.015), np.zeros(7), 0.6)["y"], corners, rtol=0, atol=1e-14)

    # point 005 (0.8 m/s, 0.02 m) failed: its cell is refused, the other cell is not
    library = _with_law(out, tmp_path / "failed", rng)
    doc = yaml.safe_load((library / "library.yaml").read_text())
    doc["points"][5]["status"] = "failed"
    (library / "library.yaml").write_text(yaml.safe_dump(doc))
    cases = _random_cases(rng, ranges, 30)
    data = _check_export(library, tmp_path / "law", cases, law=True)
    assert any(p[1] > 0.01 for p, *_ in cases) and any(p[1] < 0.01 for p, *_ in cases)
    with pytest.raises(ValueError, match=r"failed point 005 \(constraints\[0\].value=0.8, domains.right_stance."
                                         r"unilateral\[0\].min=0.02\) at a corner"):
        evaluate(data, 0, (0.71, 0.019), np.zeros(7))
    assert "point 005 (constraints[0].value=0.8, domains.right_stance.unilateral[0].min=0.02)" in \
        (tmp_path / "law" / "c" / "small_gaits.h").read_text()


def test_the_duals_of_a_neighbour_save_iterations(work):
    compiled = work.compiled
    first = compiled.solve({"constraints[0].value": 0.75})
    primal = compiled.solve({"constraints[0].value": 0.8}, guess=first)
    both = compiled.solve({"constraints[0].value": 0.8}, guess=first, duals=True)
    assert primal.success and both.success
    assert both.solution.iterations < primal.solution.iterations
    assert abs(both.solution.objective - primal.solution.objective) < 1e-6 * abs(primal.solution.objective)
    assert first.solution.lam_x is not None and np.abs(first.solution.lam_x).max() > 0


def test_a_neighbour_at_another_speed_starts_from_its_gait_time_scaled(work):
    """A neighbour that walks faster starts from the solved gait walked faster along the same path (T / s, q̇ s,
    q̈ s², v_d and impulses s): the defects, guards and impacts still hold and the average velocity is the new
    one, only the dynamics' inertial part is off. On the small RABBIT, 0.75 -> 0.95 m/s took 33 iterations from
    the gait as it is and 11 from the time-scaled one (measured); the grid applies it to speed keys only."""
    from hybridc.gait.verify import verify
    from hybridc.nlp.initial_guess import time_scaled
    from hybridc.spec.loader import load_spec
    from hybridc.sweep.grid import Grid, parse_vary, with_spec_values

    compiled = work.compiled
    first = compiled.solve({"constraints[0].value": 0.75})
    x = time_scaled(compiled.problem, first.solution.x, 0.95 / 0.75)
    system, problem = compiled.variant({"constraints[0].value": 0.95})
    families = verify(system, problem, x).families
    for family in ("collocation", "average_velocity", "position_guard", "reset_plastic_impact.impact",
                   "initial_conditions", "variable_bounds"):
        assert families[family] < 1e-10, (family, families[family])
    assert families["dynamics.inverse_dynamics"] > 1.0  # the torques are the slower gait's
    assert verify(system, problem, first.solution.x).families["average_velocity"] > 0.05  # 0.2 m/s slower
    plain = compiled.solve({"constraints[0].value": 0.95}, guess=first)
    scaled = compiled.solve({"constraints[0].value": 0.95}, guess=x)
    assert plain.success and scaled.success
    assert scaled.solution.iterations < plain.solution.iterations
    assert abs(scaled.solution.objective - plain.solution.objective) < 1e-6 * abs(plain.solution.objective)
    spec = load_spec(work.spec)
    speed = with_spec_values(parse_vary("constraints[0].value=0.75:0.95:2"), spec)
    assert speed.speed and Grid([speed]).time_scale((1,), (0,)) == pytest.approx(0.95 / 0.75)
    other = with_spec_values(parse_vary("bounds.duration.all=1.0:2.0:3"), spec)
    assert not other.speed and Grid([other]).time_scale((2,), (1,)) == 1.0
    durus = load_spec(os.path.join(ROOT, "specs", "durus_flat.yaml"))
    assert with_spec_values(parse_vary("bounds.desired_velocity=0.1:0.4:7"), durus).speed
