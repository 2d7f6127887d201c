"""The Python API (docs/api.md): its example runs as written; overrides, on the command line and in `solve`."""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RABBIT = os.path.join(ROOT, "specs", "rabbit.yaml")


def _hybridc(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "hybridc.cli", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=600)


def test_the_documented_example_runs(tmp_path, monkeypatch):
    text = open(os.path.join(ROOT, "docs", "api.md")).read()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 1
    os.symlink(os.path.join(ROOT, "specs"), tmp_path / "specs")
    monkeypatch.chdir(tmp_path)
    exec(compile(blocks[0], "docs/api.md", "exec"), {})  # noqa: S102 - the project's own documentation
    summary = json.loads((tmp_path / "results" / "rabbit-0.8" / "summary.json").read_text())
    assert summary["success"] and summary["overrides"] == ["constraints[0].value=0.8"]
    assert abs(summary["gait"]["speed_mps"] - 0.8) < 1e-6
    assert "stability" in summary


def test_set_is_checked_like_the_spec(tmp_path):
    proc = _hybridc("check", RABBIT, "--set", "bounds.duration.all=abc")
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip() == (f"hybridc: error: {RABBIT}:69: bounds.duration.all: expected [lower, upper], "
                                   "got 'abc'; set by --set bounds.duration.all=abc")
    proc = _hybridc("check", RABBIT, "--set", "bounds.desired_velocty=[0.3,0.3]")
    assert proc.returncode == 2
    assert proc.stderr.strip().endswith("unknown key 'desired_velocty' in bounds; set by --set "
                                        "bounds.desired_velocty=[0.3,0.3]; did you mean 'desired_velocity'?")
    proc = _hybridc("check", RABBIT, "--set", "domains.right_stnce.cardinal_nodes=5")
    assert proc.returncode == 2
    assert proc.stderr.strip() == ("hybridc: error: --set domains.right_stnce.cardinal_nodes: domains has no "
                                   "'right_stnce'; did you mean 'right_stance'?")
    proc = _hybridc("check", RABBIT, "--set", "constraints[1].value=0.8")
    assert proc.returncode == 2 and "constraints has 1 entry, there is no [1]" in proc.stderr
    proc = _hybridc("check", RABBIT, "--set", "cardinal_nodes")
    assert proc.returncode == 2 and "expected KEY=VALUE" in proc.stderr


def test_set_changes_the_checked_spec(tmp_path):
    proc = _hybridc("check", RABBIT, "--set", "domains.right_stance.cardinal_nodes=7")
    assert proc.returncode == 0, proc.stderr
    assert "NLP 381 variables" in proc.stdout, proc.stdout  # 705 with its 13 nodes


def test_overrides_apply_through_anchors_and_includes(tmp_path):
    """An override of a merged (`<<: *anchor`) entry changes that domain only; keys of included files keep
    their siblings."""
    from hybridc.spec.loader import load_spec
    import shutil
    shutil.copytree(os.path.join(ROOT, "specs", "robots"), tmp_path / "robots")
    shutil.copy(os.path.join(ROOT, "tests", "specs", "anchors.yaml"), tmp_path / "anchors.yaml")
    spec = load_spec(tmp_path / "anchors.yaml", {"domains.right_stance.outputs.epsilon": 3,
                                                 "domains.left_stance.cardinal_nodes": 9})
    assert spec.domains["right_stance"].outputs.epsilon == 3.0
    assert spec.domains["left_stance"].outputs.epsilon == 10.0
    assert spec.domains["left_stance"].cardinal_nodes == 9
    (tmp_path / "base.yaml").write_text(open(RABBIT).read().replace("robots/", str(tmp_path / "robots") + "/"))
    (tmp_path / "child.yaml").write_text("include: [base.yaml]\nname: child\n")
    spec = load_spec(tmp_path / "child.yaml", ["bounds.duration.all=[0.3, 0.9]"])
    assert (spec.bounds.duration["all"].lower, spec.bounds.duration["all"].upper) == (0.3, 0.9)
    assert spec.bounds.torque["all"].upper == 100 and spec.name == "child"


def test_runtime_overrides_derive_generate_and_compile_nothing(tmp_path, monkeypatch):
    """A solve with other runtime values reuses the compiled library: the symbolic, generate and compile stages
    are not entered (they would raise here), and the gait follows the new values. A structural override is
    refused with the way to do it."""
    import hybridc
    import hybridc.pipeline as pipeline
    from hybridc.errors import SpecError

    problem = hybridc.compile(RABBIT, {"domains.right_stance.cardinal_nodes": 7}, build_dir=str(tmp_path))
    first = problem.solve()

    def forbidden(*args, **kwargs):
        raise AssertionError("a runtime override ran a code-generating stage")

    for name in ("derive_kernels", "build_kernels", "generate", "build_library"):
        monkeypatch.setattr(pipeline, name, forbidden)
    result = problem.solve({"constraints[0].value": 0.6, "cost[0].weight": 2.0,
                            "bounds.duration.all": [0.3, 0.9],
                            "domains.right_stance.unilateral[0].min": 0.001,
                            "edges[0].guard.min_speed": 0.2}, guess=first)
    assert result.success, result.failure()
    assert abs(result.gait["speed_mps"] - 0.6) < 1e-6
    assert 0.3 - 1e-9 <= result.gait["period_s"] <= 0.9 + 1e-9
    assert result.problem.g_lb[result.problem.g_names.index("terminal_right_stance:right_stance[12]:guard_rate")] == 0.2
    again = hybridc.compile(RABBIT, {"domains.right_stance.cardinal_nodes": 7, "constraints[0].value": 0.6},
                            build_dir=str(tmp_path))
    assert again.library == problem.library  # the same code: the cache answers the compile too
    with pytest.raises(SpecError, match="changes the generated code"):
        problem.solve({"domains.right_stance.outputs.epsilon": 5})
    with pytest.raises(SpecError, match="did you mean 'right_knee'"):  # checked against the model as in a build
        problem.solve({"bounds.coordinates.right_kne": [0.0, 1.0]})


def test_a_damaged_cache_entry_is_rebuilt(tmp_path, capsys):
    import glob

    import hybridc

    overrides = {"domains.right_stance.cardinal_nodes": 5}
    first = hybridc.compile(RABBIT, overrides, build_dir=str(tmp_path))
    (entry,) = glob.glob(str(tmp_path / "nlp-*.json"))
    text = open(entry).read()
    open(entry, "w").write(text[: len(text) // 2])  # cut short, as a full disk or a killed copy would leave it
    again = hybridc.compile(RABBIT, overrides, build_dir=str(tmp_path))
    err = capsys.readouterr().err
    assert f"hybridc: cache entry {entry} is damaged" in err and "rebuilding it" in err
    assert again.library == first.library and again.solve().success


def test_a_damaged_library_is_linked_again(tmp_path, capsys):
    import hybridc

    overrides = {"domains.right_stance.cardinal_nodes": 5}
    first = hybridc.compile(RABBIT, overrides, build_dir=str(tmp_path))
    open(first.library, "wb").close()  # emptied, as a full disk would leave it
    again = hybridc.compile(RABBIT, overrides, build_dir=str(tmp_path))
    err = capsys.readouterr().err
    assert "is damaged" in err and "changed since it was built" in err and "rebuilding it" in err
    assert again.library == first.library and os.path.getsize(again.library) > 0
    assert again.solve().success
