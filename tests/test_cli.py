"""End to end through the command line: RABBIT builds to a verified gait; user mistakes exit 2 with one line
and write nothing."""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys

import pytest

from hybridc.cli import main

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RABBIT = os.path.join(ROOT, "specs", "rabbit.yaml")


def _spec_copy(tmp_path, edit=None, name="spec.yaml"):
    text = open(RABBIT).read()
    if edit:
        old, new = edit
        assert old in text, old
        text = text.replace(old, new)
    os.makedirs(tmp_path / "robots", exist_ok=True)
    shutil.copy(os.path.join(ROOT, "specs", "robots", "rabbit.urdf"), tmp_path / "robots" / "rabbit.urdf")
    path = tmp_path / name
    path.write_text(text)
    return str(path)


def test_rabbit_builds_to_a_verified_gait(tmp_path, capsys, monkeypatch):
    out, build = tmp_path / "res", tmp_path / "build"
    rc = main(["build", RABBIT, "--out", str(out), "--build-dir", str(build)])
    text = capsys.readouterr().out
    assert rc == 0, text
    assert not re.search(r"iteration \d+, objective", text)  # a short solve: no progress lines
    for stage in ("parse", "model", "symbolic", "generate", "compile", "solve", "verify"):
        assert re.search(rf"\[ *{stage}\] +[0-9.]+ s", text), stage
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "Solve_Succeeded"
    assert summary["verification"]["max_constraint_violation"] <= 1e-6
    assert summary["nlp"]["variables"] == 705 and summary["nlp"]["constraints"] == 818
    assert set(summary["stage_times_s"]) >= {"parse", "model", "symbolic", "generate", "compile", "solve", "verify"}
    assert abs(summary["gait"]["speed_mps"] - 0.75) < 1e-6
    for name in ("gait.yaml", "trajectories.npz", "solution.npz"):
        assert (out / name).exists()

    # unchanged spec: symbolic, generate and compile come from the cache; progress lines at every iteration
    monkeypatch.setattr("hybridc.solve.ipopt.PROGRESS_INTERVAL_S", 0.0)
    rc = main(["build", RABBIT, "--out", str(out), "--build-dir", str(build)])
    text = capsys.readouterr().out
    assert rc == 0
    assert re.search(r"\[ *compile\] +[0-9.]+ s  unchanged, cached", text)
    progress = re.findall(r"(?m)^\[ *solve\] +\d+ s  iteration (\d+), objective \S+, largest constraint "
                          r"violation (\S+)$", text)
    assert [int(k) for k, _ in progress] == list(range(summary["iterations"] + 1)), text
    assert float(progress[-1][1]) <= 1e-8
    # the same gait: the closed-loop analysis and report are kept, unless other code made them
    assert re.search(r"\[ *simulate\] +[0-9.]+ s  unchanged gait, kept", text), text
    summary = json.loads((out / "summary.json").read_text())
    summary["simulation"]["hybridc_code"] = "another version"
    (out / "summary.json").write_text(json.dumps(summary))
    assert main(["build", RABBIT, "--out", str(out), "--build-dir", str(build)]) == 0
    text = capsys.readouterr().out
    assert re.search(r"\[ *simulate\] +[0-9.]+ s  first step", text), text


def test_previous_solution_as_initial_guess(tmp_path, capsys):
    out, build = tmp_path / "res", tmp_path / "build"
    assert main(["build", RABBIT, "--out", str(out), "--build-dir", str(build), "--quiet"]) == 0
    spec = _spec_copy(tmp_path, ("initial_guess: {type: nominal, seed: 0}",
                                 f"initial_guess: {{type: file, path: {out}}}"))
    assert main(["build", spec, "--out", str(tmp_path / "res2"), "--build-dir", str(build), "--quiet"]) == 0
    first = json.loads((out / "summary.json").read_text())
    summary = json.loads((tmp_path / "res2" / "summary.json").read_text())
    # from the optimum IPOPT only re-centres (its barrier starts at mu = 0.1): fewer iterations, same gait
    assert summary["iterations"] < first["iterations"]
    assert abs(summary["objective"] - first["objective"]) < 1e-6 * first["objective"]


def test_solution_on_a_coarser_mesh_starts_a_finer_one(tmp_path):
    """A file guess with other node counts is resampled in normalised time (mesh refinement)."""
    import numpy as np
    coarse, build = tmp_path / "coarse", tmp_path / "build"
    spec = _spec_copy(tmp_path, ("cardinal_nodes: 13", "cardinal_nodes: 7"), name="coarse.yaml")
    assert main(["build", spec, "--out", str(coarse), "--build-dir", str(build), "--quiet", "--no-report"]) == 0
    text = open(RABBIT).read().replace("cardinal_nodes: 13", "cardinal_nodes: 19").replace(
        "initial_guess: {type: nominal, seed: 0}", f"initial_guess: {{type: file, path: {coarse}}}")
    fine_spec = tmp_path / "fine.yaml"
    fine_spec.write_text(text)
    fine = tmp_path / "fine"
    assert main(["build", str(fine_spec), "--out", str(fine), "--build-dir", str(build), "--quiet",
                 "--no-report"]) == 0
    a = json.loads((coarse / "summary.json").read_text())
    b = json.loads((fine / "summary.json").read_text())
    assert b["status"] == "Solve_Succeeded" and b["iterations"] < a["iterations"]
    assert abs(b["objective"] - a["objective"]) < 0.05 * a["objective"]  # the same gait, finer discretisation

    from hybridc.nlp.initial_guess import _resample
    from hybridc.pipeline import Pipeline
    pl = Pipeline(str(fine_spec), quiet=True)
    system = pl.system(*pl.front())
    old = np.load(coarse / "solution.npz")
    table = dict(zip([str(n) for n in old["x_names"]], old["x"]))
    new = _resample(table, system)
    dom = system.domains[0]
    assert dom.nodes == 37
    for name, v in table.items():
        if name.startswith(f"{dom.name}[0].") or ".eta_bar[" in name:
            assert new[name] == v  # the first node and the per-domain variables are kept
    last_old, last_new = f"{dom.name}[12].", f"{dom.name}[36]."
    assert all(new[last_new + k[len(last_old):]] == v for k, v in table.items() if k.startswith(last_old))
    mid = [k for k in table if k.startswith(f"{dom.name}[3].q[")][0]  # coarse node 3 of 13 = fine node 9 of 37
    assert abs(new[mid.replace("[3].", "[9].", 1)] - table[mid]) < 1e-12


def test_spec_error_exits_2_with_one_line_and_writes_nothing(tmp_path):
    spec = _spec_copy(tmp_path, ("actuated: [right_hip, right_knee, left_hip, left_knee]",
                                 "actuated: [right_hip, right_kne, left_hip, left_knee]"))
    out, build = tmp_path / "res", tmp_path / "build"
    proc = subprocess.run([sys.executable, "-m", "hybridc.cli", "build", spec, "--out", str(out),
                           "--build-dir", str(build)], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2
    err = proc.stderr.strip().splitlines()
    assert len(err) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    assert re.match(rf"hybridc: error: {re.escape(spec)}:\d+: domains\.right_stance\.actuated\[1\]: "
                    r"unknown joint 'right_kne'; did you mean 'right_knee'\?", err[0]), err[0]
    assert not out.exists() and not build.exists()


def test_check_prints_the_nlp_size(capsys):
    assert main(["check", RABBIT]) == 0
    text = capsys.readouterr().out
    assert "NLP 705 variables, 818 constraints" in text
    assert "; about 1 MB to lay out, 4 MB to build" in text


def test_max_memory_refuses_a_larger_nlp_in_one_line(capsys):
    """`--max-memory` replaces the default budget (half the machine's memory) of the size guard."""
    with pytest.raises(SystemExit) as exc:  # a size that is not one is argparse's usage error
        main(["check", RABBIT, "--max-memory", "8X"])
    assert exc.value.code == 2
    assert "'8X' is not a memory size" in capsys.readouterr().err
    assert main(["check", RABBIT, "--max-memory", "100k"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].endswith(
        "domains.right_stance: the NLP would have at least 625 variables ('right_stance': 25 nodes of 25 "
        "variables), more than the 16 that fit in --max-memory 100 kB; use fewer cardinal_nodes, or a larger "
        "--max-memory"), err
    assert main(["check", RABBIT, "--max-memory", "8G"]) == 0


@pytest.mark.parametrize("edit, message", [
    ("        - {name: swing_knee, linear: {left_knee: 1.0}}\n", "domain 'right_stance' has 3 position outputs but "
     "eq. (16) requires 4 (m = 4 actuators <= n - n_v = 7 - 2, 0 velocity outputs)"),
    ("- {name: swing_knee, linear: {left_knee: 1.0}}", "- {name: swing_knee, linear: {left_knee: 2.0, left_hip: 0}}"),
])
def test_output_checks(tmp_path, capsys, edit, message):
    if edit.startswith("- {name: swing_knee"):  # a dependent output: swing_knee = 2 * ... of stance_hip
        edit = ("- {name: swing_knee, linear: {left_knee: 1.0}}", "- {name: swing_knee, linear: {right_hip: 2.0}}")
        message = ("outputs 'stance_hip' and 'swing_knee' are dependent: the output Jacobian of domain "
                   "'right_stance' has rank 3 < 4 (Def. 3), and no smaller set of its outputs is; drop one of them "
                   "or choose independent outputs")
    else:
        edit = (edit, "")
    spec = _spec_copy(tmp_path, edit)
    assert main(["check", spec]) == 2
    err = capsys.readouterr().err.strip()
    assert err.endswith(message), err
    assert re.match(rf"hybridc: error: {re.escape(spec)}:\d+: domains\.right_stance\.outputs", err), err
