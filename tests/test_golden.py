"""Golden files: the generated C of every shipped spec, and of the test walkers tests/specs/springfoot.yaml (every
constraint family of flat-footed walking) and tests/specs/heeltoe.yaml (the four-domain heel-toe cycle: line
contacts, an edge guard, two impacts), is regenerated and compared byte for byte with generated/<name>/.
After an intended change, rewrite them with `pytest tests/test_golden.py --update-golden`
(or `hybridc generate specs/<name>.yaml`) and review the diff."""
from __future__ import annotations

import os

import pytest

from hybridc.fileio import write_tree
from hybridc.pipeline import Pipeline

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# name -> spec: the shipped RABBIT and the test walkers of flat-footed and of heel-toe walking
SHIPPED = {"rabbit": "specs/rabbit.yaml", "springfoot": "tests/specs/springfoot.yaml",
           "heeltoe": "tests/specs/heeltoe.yaml"}
# specs whose generated code is too large to keep (DURUS: ~10 MB of C, PACER 2.4 MB): a SHA-256 per file is kept
# instead
HASHED = ["durus_flat", "durus_heeltoe", "pacer"]


def _read_tree(path: str) -> dict:
    out = {}
    for base, _, names in os.walk(path):
        for name in names:
            full = os.path.join(base, name)
            with open(full) as fh:
                out[os.path.relpath(full, path)] = fh.read()
    return out


@pytest.mark.parametrize("name", sorted(SHIPPED))
def test_generated_code_matches_golden(name, request):
    p = Pipeline(os.path.join(ROOT, SHIPPED[name]), quiet=True)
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


def _sha256(text: str) -> str:
    import hashlib
    return hashlib.sha256(text.encode()).hexdigest()


@pytest.mark.parametrize("name", HASHED)
def test_generated_code_matches_recorded_hashes(name, request):
    p = Pipeline(os.path.join(ROOT, "specs", f"{name}.yaml"), quiet=True)
    system, derived, model, problem = p.problem()
    files = p.generate(system, derived, model, problem)
    sums = {rel: _sha256(text) for rel, text in files.items()}
    path = os.path.join(ROOT, "generated", name, "SHA256SUMS")
    if request.config.getoption("--update-golden"):
        write_tree(os.path.dirname(path), {"SHA256SUMS": "".join(f"{h}  {rel}\n" for rel, h in sorted(sums.items()))})
        pytest.skip(f"rewrote {path}")
    recorded = {}
    for line in open(path):
        h, rel = line.rstrip("\n").split("  ", 1)
        recorded[rel] = h
    assert sorted(sums) == sorted(recorded), "generated file set differs from the recorded one"
    changed = [rel for rel in sorted(sums) if sums[rel] != recorded[rel]]
    assert not changed, f"generated code of {name} differs from generated/{name}/SHA256SUMS in {changed[:5]}; " \
                        "run pytest --update-golden after an intended change"


def test_generation_is_deterministic():
    """Two generations in one process give identical text (no hash-order or counter leaks)."""
    def once():
        p = Pipeline(os.path.join(ROOT, "specs", "rabbit.yaml"), quiet=True)
        system, derived, model, problem = p.problem()
        return p.generate(system, derived, model, problem)
    assert once() == once()
