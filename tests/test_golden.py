"""Golden files: the generated C of every shipped spec is regenerated and compared byte for byte with
generated/<name>/. After an intended change, rewrite them with `pytest tests/test_golden.py --update-golden`
(or `hybridc generate specs/<name>.yaml`) and review the diff."""
from __future__ import annotations

import os

import pytest

from hybridc.fileio import write_tree
from hybridc.pipeline import Pipeline

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SHIPPED = ["rabbit"]


def _read_tree(path: str) -> dict:
    out = {}
    for base, _, names in os.walk(path):
        for name in names:
            full = os.path.join(base, name)
            with open(full) as fh:
                out[os.path.relpath(full, path)] = fh.read()
    return out


@pytest.mark.parametrize("name", SHIPPED)
def test_generated_code_matches_golden(name, request):
    p = Pipeline(os.path.join(ROOT, "specs", f"{name}.yaml"), quiet=True)
    system, derived, model, problem = p.problem()
    files = p.generate(system, derived, model, problem)
    golden_dir = os.path.join(ROOT, "generated", name)
    if request.config.getoption("--update-golden"):
        write_tree(golden_dir, files)
        pytest.skip(f"rewrote {golden_dir}")
    golden = _read_tree(golden_dir)
    assert sorted(files) == sorted(golden), "generated file set differs from the golden copy"
    changed = [rel for rel in sorted(files) if files[rel] != golden[rel]]
    assert not changed, f"generated code differs from generated/{name}/ in {changed[:5]}; " \
                        "run pytest --update-golden after an intended change"


def test_generation_is_deterministic():
    """Two generations in one process give identical text (no hash-order or counter leaks)."""
    def once():
        p = Pipeline(os.path.join(ROOT, "specs", "rabbit.yaml"), quiet=True)
        system, derived, model, problem = p.problem()
        return p.generate(system, derived, model, problem)
    assert once() == once()
