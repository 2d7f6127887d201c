"""The corpus of malformed specs (tests/bad_specs/): every file, run through the command line, gives exit code 2,
exactly one line on stderr equal to `hybridc: error: <the message in its header>`, no traceback, and writes
nothing. A sample also goes through `build`. And the `include` key on specs that are right."""
from __future__ import annotations

import glob
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest

from hybridc.nlp.problem import max_variables

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CORPUS = os.path.realpath(os.path.join(ROOT, "tests", "bad_specs"))
CASES = sorted(os.path.basename(p) for p in glob.glob(os.path.join(CORPUS, "*.yaml")))
# one case of each kind of check, for `build`: YAML, schema, URDF, names, cycle, eq. (16), rank, phase
# variable, bounds, include, IPOPT options
BUILD_SAMPLE = ["yaml_tab_indentation.yaml", "unknown_domain_key.yaml", "urdf_missing_link.yaml",
                "unknown_joint.yaml", "edge_cycle_disjoint.yaml", "too_few_outputs.yaml", "dependent_outputs.yaml",
                "phase_variable_held.yaml", "torque_lower_above_upper.yaml", "include_self.yaml",
                "bad_ipopt_option_value.yaml", "angle_in_degrees.yaml"]


def expected(case: str) -> str:
    with open(os.path.join(CORPUS, case), "rb") as fh:
        first = fh.readline().decode("utf-8").rstrip("\n")
    assert first.startswith("# expect: "), f"{case}: the first line must be '# expect: <message>'"
    return first[len("# expect: "):].replace("{dir}", CORPUS).replace("{max_variables}", f"{max_variables():,}")


def _run(args, cwd):
    return subprocess.run([sys.executable, "-m", "hybridc.cli", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=120)


def _tree(directory: str) -> dict:
    """Every file and directory under `directory`, with its size and modification time."""
    out = {}
    for base, dirs, names in os.walk(directory):
        dirs[:] = [d for d in dirs if d != "__pycache__"]
        for name in dirs + names:
            path = os.path.join(base, name)
            st = os.stat(path)
            out[os.path.relpath(path, directory)] = (st.st_size, st.st_mtime_ns)
    return out


@pytest.fixture(scope="module")
def checked():
    """{case: CompletedProcess of `hybridc check case`}, run in parallel from the corpus directory, and the
    corpus directory's content before and after."""
    before = _tree(CORPUS)
    with ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2)) as pool:
        results = dict(zip(CASES, pool.map(lambda case: _run(["check", case], CORPUS), CASES)))
    return results, before, _tree(CORPUS)


def _assert_one_line(proc, case):
    assert "Traceback" not in proc.stderr + proc.stdout, proc.stderr
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert proc.stderr.splitlines() == [f"hybridc: error: {expected(case)}"]


def test_the_corpus_is_large_enough():
    assert len(CASES) >= 50, CASES


@pytest.mark.parametrize("case", CASES)
def test_check_reports_the_expected_line(checked, case):
    _assert_one_line(checked[0][case], case)


def test_check_writes_nothing(checked):
    _, before, after = checked
    assert after == before
    assert not os.path.exists(os.path.join(CORPUS, "results"))
    assert not os.path.exists(os.path.join(CORPUS, ".hybridc-build"))


def test_build_reports_the_same_line_and_writes_nothing(tmp_path):
    def build(case):
        out, build_dir = tmp_path / case / "res", tmp_path / case / "build"
        return _run(["build", case, "--out", str(out), "--build-dir", str(build_dir)], CORPUS)

    with ThreadPoolExecutor(max_workers=max(2, os.cpu_count() or 2)) as pool:
        results = dict(zip(BUILD_SAMPLE, pool.map(build, BUILD_SAMPLE)))
    for case, proc in results.items():
        _assert_one_line(proc, case)
        assert not (tmp_path / case).exists(), f"{case}: build wrote {sorted(os.listdir(tmp_path / case))}"
    assert not os.path.exists(os.path.join(CORPUS, "results"))


def test_check_of_a_good_spec_writes_nothing(tmp_path):
    spec = tmp_path / "walk.yaml"
    text = open(os.path.join(CORPUS, "unknown_joint.yaml")).read().replace("right_kne,", "right_knee,")
    spec.write_text(text.replace("../../specs/robots/rabbit.urdf", os.path.join(ROOT, "specs", "robots",
                                                                                "rabbit.urdf")))
    before = _tree(str(tmp_path))
    proc = _run(["check", "walk.yaml"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "bad_rabbit: spec OK; NLP" in proc.stdout and proc.stderr == ""
    assert _tree(str(tmp_path)) == before


# ----------------------------------------------------------------------------------------------------------------
# include, on specs without mistakes


def _load(path):
    from hybridc.spec.loader import load_spec
    return load_spec(str(path))


@pytest.fixture
def parts(tmp_path):
    """A spec split in three: common/robot.yaml (with the URDF relative to it), common/gait.yaml, walk.yaml."""
    whole = open(os.path.join(CORPUS, "unknown_joint.yaml")).read().replace("right_kne,", "right_knee,")
    robot = whole[whole.index("robot:"):whole.index("domains:")]
    gait = whole[whole.index("domains:"):whole.index("solver:")]
    (tmp_path / "common" / "robots").mkdir(parents=True)
    (tmp_path / "common" / "robots" / "rabbit.urdf").write_text(
        open(os.path.join(ROOT, "specs", "robots", "rabbit.urdf")).read())
    (tmp_path / "common" / "robot.yaml").write_text(robot.replace("../../specs/robots/rabbit.urdf", "robots/rabbit.urdf"))
    (tmp_path / "common" / "gait.yaml").write_text("include: [robot.yaml]\nsolver: {max_iter: 7}\n" + gait)
    return tmp_path


def test_include_merges_top_level_keys(parts):
    (parts / "walk.yaml").write_text("hybridc: 1\nname: walk\ninclude: [common/gait.yaml]\nsolver: {max_iter: 3}\n")
    spec = _load(parts / "walk.yaml")
    assert spec.name == "walk" and list(spec.domains) == ["right_stance"] and len(spec.edges) == 1
    assert spec.robot.urdf == str(parts / "common" / "robots" / "rabbit.urdf")  # relative to robot.yaml
    assert spec.solver.max_iter == 3  # the including file wins
    assert spec.robot.points["hip"].loc.file == os.path.join(str(parts), "common", "robot.yaml")


def test_earlier_include_wins(parts):
    (parts / "fast.yaml").write_text("solver: {max_iter: 5}\n")
    (parts / "walk.yaml").write_text("hybridc: 1\nname: walk\ninclude: [fast.yaml, common/gait.yaml]\n")
    assert _load(parts / "walk.yaml").solver.max_iter == 5


def test_one_file_included_twice_is_not_a_cycle(parts):
    (parts / "walk.yaml").write_text("hybridc: 1\nname: walk\ninclude: [common/gait.yaml, common/robot.yaml]\n")
    assert _load(parts / "walk.yaml").robot.base == "planar"


def test_error_in_an_included_file_names_it(parts, monkeypatch):
    monkeypatch.chdir(parts)
    text = (parts / "common" / "robot.yaml").read_text().replace("base: planar", "base: planer")
    (parts / "common" / "robot.yaml").write_text(text)
    (parts / "walk.yaml").write_text("hybridc: 1\nname: walk\ninclude: [common/gait.yaml]\n")
    from hybridc.errors import SpecError
    with pytest.raises(SpecError) as exc:
        _load("walk.yaml")
    assert str(exc.value) == ("common/robot.yaml:3: robot.base: expected 'fixed', 'planar' or 'floating', got "
                              "'planer'; did you mean 'planar'?")
