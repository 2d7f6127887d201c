"""The compile stage: generated C is warning-free at -Wall -Wextra, objects are cached by content, and a
missing or failing compiler is reported in one clear line."""
from __future__ import annotations

import os
import subprocess

import pytest

from hybridc.compiler.build import build_library
from hybridc.errors import BuildError

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
GOLDEN = os.path.join(ROOT, "generated", "rabbit")


def _golden_files() -> dict:
    out = {}
    for base, _, names in os.walk(GOLDEN):
        for name in names:
            path = os.path.join(base, name)
            out[os.path.relpath(path, GOLDEN)] = open(path).read()
    return out


def test_generated_c_compiles_without_warnings(tmp_path):
    sources = sorted(p for p in _golden_files() if p.endswith(".c"))
    cmd = ["gcc", "-std=c99", "-O0", "-Wall", "-Wextra", "-Werror", "-fsyntax-only", "-I", GOLDEN]
    proc = subprocess.run(cmd + [os.path.join(GOLDEN, s) for s in sources], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[:2000]


def test_objects_are_cached_by_content(tmp_path):
    files = {"hybridc.h": "typedef long long hc_int;\n",
             "a.c": '#include "hybridc.h"\nhc_int hc_work_size(void) { return 1; }\n'}
    lib1, compiled1, units = build_library(files, str(tmp_path))
    lib2, compiled2, _ = build_library(files, str(tmp_path))
    assert lib1 == lib2 and compiled1 == units and compiled2 == 0
    files["a.c"] = files["a.c"].replace("return 1", "return 2")
    lib3, compiled3, _ = build_library(files, str(tmp_path))
    assert lib3 != lib1 and compiled3 == 1


def test_missing_compiler_is_named(tmp_path, monkeypatch):
    monkeypatch.setenv("CC", "no-such-cc")
    with pytest.raises(BuildError, match=r"C compiler 'no-such-cc' not found on PATH"):
        build_library({"a.c": "int x;\n"}, str(tmp_path))


def test_compiler_error_is_reported_with_the_first_error(tmp_path):
    with pytest.raises(BuildError, match=r"gcc failed on bundle00.c: .*error"):
        build_library({"hybridc.h": "", "a.c": "int f(void) { return undefined_symbol; }\n"}, str(tmp_path))


def test_a_renamed_spec_compiles_nothing(tmp_path):
    """The spec's name is a label: renaming it finds the cached build, and with that entry gone, the same objects
    (0 of N translation units compiled)."""
    import glob
    import io
    import re

    from hybridc.pipeline import Pipeline

    text = open(os.path.join(ROOT, "specs", "rabbit.yaml")).read().replace(
        "urdf: robots/rabbit.urdf", f"urdf: {os.path.join(ROOT, 'specs', 'robots', 'rabbit.urdf')}")
    text = text.replace("hessian: exact", "hessian: limited-memory")  # no Hessians: a quicker compile
    text = re.sub(r"cardinal_nodes: \d+", "cardinal_nodes: 3", text)

    def build(name: str) -> str:
        spec = tmp_path / f"{name}.yaml"
        spec.write_text(re.sub(r"^name: \w+$", f"name: {name}", text, flags=re.M))
        out = io.StringIO()
        p = Pipeline(str(spec), build_root=str(tmp_path / "build"))
        p.out = out
        p.build()
        return next(line for line in out.getvalue().splitlines() if line.startswith("[  compile]"))

    first = build("walk")
    compiled, units = map(int, re.search(r"\((\d+) of (\d+) translation units compiled", first).groups())
    assert compiled == units > 0
    assert "unchanged, cached" in build("walk_renamed")
    for entry in glob.glob(str(tmp_path / "build" / "nlp-*.json")):
        os.remove(entry)
    assert re.search(rf"\(0 of {units} translation units compiled", build("walk_renamed_again"))
