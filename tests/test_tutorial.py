"""docs/adding-a-robot.md cannot rot: its ```shell blocks run in order, in a copy of docs/tutorial/, and each
```text block that follows one must appear in what the commands printed. The YAML and XML excerpts are checked
against the files they quote, and the last build must leave a verified gait."""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DOC = os.path.join(ROOT, "docs", "adding-a-robot.md")
TUTORIAL = os.path.join(ROOT, "docs", "tutorial")
_DECIMAL = re.compile(r"-?(?:[0-9]+\.[0-9]+(?:e[+-]?[0-9]+)?|[0-9]+e[+-]?[0-9]+)")


def blocks() -> list:
    """[(language, text, text of the ```text block right after it or None)] of the document's fenced blocks."""
    doc = open(DOC, encoding="utf-8").read()
    found = [(m.group(1), m.group(2), m.start(), m.end())
             for m in re.finditer(r"^```(\w*)\n(.*?)^```[ \t]*$", doc, flags=re.M | re.S)]
    out = []
    for k, (lang, text, _, end) in enumerate(found):
        shown = None
        if lang == "shell" and k + 1 < len(found) and found[k + 1][0] == "text" and \
                not doc[end:found[k + 1][2]].strip():
            shown = found[k + 1][1]
        if lang != "text":
            out.append((lang, text, shown))
    return out


def line_pattern(shown: str) -> re.Pattern:
    """A shown output line as a pattern: decimals (timings, violations) match any number, runs of spaces any
    run of spaces, and a line that ends in '...' is a prefix."""
    prefix = shown.endswith("...")
    if prefix:
        shown = shown[:-3]
    parts, pos = [], 0
    for m in _DECIMAL.finditer(shown):
        parts.append(re.escape(shown[pos:m.start()]))
        parts.append(r"-?[0-9.]+(?:e[+-]?[0-9]+)?")
        pos = m.end()
    parts.append(re.escape(shown[pos:]))
    pattern = re.sub(r"(\\ )+", " +", "".join(parts))
    return re.compile(pattern + ("" if prefix else r"\Z"))


def assert_shown(shown: str, printed: str) -> None:
    """Every shown line matches a printed line, in order."""
    lines = printed.splitlines()
    at = 0
    for want in shown.splitlines():
        if not want.strip() or want.strip() == "...":
            continue
        pattern = line_pattern(want)
        while at < len(lines) and not pattern.match(lines[at]):
            at += 1
        assert at < len(lines), f"not printed (in this order):\n{want}\n--- printed:\n{printed}"
        at += 1


def test_the_document_has_commands_and_outputs():
    shells = [b for b in blocks() if b[0] == "shell"]
    assert len(shells) >= 10
    assert sum(1 for b in shells if b[2] and "hybridc: error:" in b[2]) >= 6  # the errors a newcomer meets
    assert "hybridc build" in shells[-1][1]


def test_line_patterns():
    assert line_pattern("[  compile]   3.430 s  libhybridc-...").match("[  compile]  13.5 s  libhybridc-ab12.so (1)")
    assert line_pattern("gait: period 0.335 s, cost 2.034").match("gait: period 0.1 s, cost 12.5")
    assert not line_pattern("requires 4 (m = 4 actuators)").match("requires 5 (m = 4 actuators)")
    assert not line_pattern("spec OK").match("spec OK; more")


@pytest.fixture(scope="module")
def tutorial(tmp_path_factory):
    """Run every shell block in order; [(block, CompletedProcess, shown output)] and the spec after each."""
    work = tmp_path_factory.mktemp("tutorial") / "strider"
    shutil.copytree(TUTORIAL, work)
    env = dict(os.environ, PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""))
    env.pop("CC", None)
    runs, specs = [], []
    for lang, text, shown in blocks():
        if lang != "shell":
            continue
        proc = subprocess.run(["bash", "-e", "-c", text], cwd=work, env=env, capture_output=True, text=True,
                              timeout=300)
        runs.append((text, proc, shown))
        if (work / "strider.yaml").exists():
            specs.append((work / "strider.yaml").read_text())
    return work, runs, specs


def test_every_command_prints_what_the_document_shows(tutorial):
    _, runs, _ = tutorial
    for text, proc, shown in runs:
        printed = proc.stdout + proc.stderr
        assert "Traceback" not in printed, f"{text}\n{printed}"
        expect_error = shown is not None and "hybridc: error:" in shown
        if expect_error:
            assert proc.returncode in (1, 2), f"{text}\nexited {proc.returncode}:\n{printed}"
        else:
            assert proc.returncode == 0, f"{text}\nexited {proc.returncode}:\n{printed}"
        if shown is not None:
            assert_shown(shown, printed)


def test_the_last_build_leaves_a_verified_gait(tutorial):
    work, _, _ = tutorial
    summary = json.loads((work / "results" / "strider" / "summary.json").read_text())
    assert summary["success"] is True and summary["status"] == "Solve_Succeeded"
    assert summary["verification"]["max_constraint_violation"] <= 1e-6
    assert abs(summary["gait"]["speed_mps"] - 0.7) < 1e-6
    assert "converged: false" in (work / "results" / "strider.failed" / "gait.yaml").read_text()


def test_excerpts_are_verbatim(tutorial):
    _, _, specs = tutorial
    spec_lines = {line.rstrip() for text in specs for line in text.splitlines()}
    urdf_lines = {line.rstrip() for line in open(os.path.join(TUTORIAL, "strider.urdf")).read().splitlines()}
    checked = 0
    for lang, text, _ in blocks():
        lines = urdf_lines if lang == "xml" else spec_lines if lang == "yaml" else None
        if lines is None:
            continue
        for line in text.splitlines():
            if line.strip() and line.strip() != "...":
                assert line.rstrip() in lines, f"{lang} excerpt line not in the file it quotes: {line!r}"
                checked += 1
    assert checked >= 10
