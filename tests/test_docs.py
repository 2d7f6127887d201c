"""docs/spec.md against the code: every key and enumeration value the loader accepts is documented, the YAML
excerpts quoted from the shipped specs are verbatim, and the document's internal links resolve."""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
LOADER = ROOT / "hybridc" / "spec" / "loader.py"
DOC = ROOT / "docs" / "spec.md"


def _doc() -> str:
    return DOC.read_text(encoding="utf-8")


def _string_parts(node) -> list:
    """The literal text of a string argument: a plain string, or the constant parts of an f-string."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return [node.value]
    if isinstance(node, ast.JoinedStr):
        return [v.value for v in node.values if isinstance(v, ast.Constant) and isinstance(v.value, str)]
    return []


def loader_keys() -> set:
    """Every key named in the `required`/`optional` arguments of a `_Fields(node, required, optional)` call."""
    tree = ast.parse(LOADER.read_text(encoding="utf-8"))
    keys, calls = set(), 0
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "_Fields":
            calls += 1
            args = list(node.args[1:3]) + [k.value for k in node.keywords if k.arg in ("required", "optional")]
            for arg in args:
                for text in _string_parts(arg):
                    keys.update(text.split())
    assert calls >= 20, f"found only {calls} _Fields calls in {LOADER}"
    return keys


def loader_enumerations() -> dict:
    """The module-level tuples of accepted values (BASES, CONTACT_TYPES, ...)."""
    tree = ast.parse(LOADER.read_text(encoding="utf-8"))
    out = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            name = node.targets[0].id
            if name.isupper() and isinstance(node.value, ast.Tuple):
                values = [e.value for e in node.value.elts if isinstance(e, ast.Constant) and isinstance(e.value, str)]
                if values:
                    out[name] = values
    return out


def test_key_extraction_finds_the_language():
    keys = loader_keys()
    for key in ("hybridc", "phase_variables", "cardinal_nodes", "torsional_friction", "zmp", "velocity",
                "contact", "min_speed", "smoothing", "nodes", "alpha", "desired_velocity", "posture", "hessian"):
        assert key in keys
    assert len(keys) >= 70


@pytest.mark.parametrize("key", sorted(loader_keys()))
def test_every_loader_key_is_documented(key):
    assert f"`{key}`" in _doc(), f"key '{key}' accepted by hybridc/spec/loader.py is not documented in docs/spec.md"


def test_every_enumeration_value_is_documented():
    enums = loader_enumerations()
    for name in ("BASES", "CONTACT_TYPES", "FRICTION_MODELS", "COST_TYPES", "CONSTRAINT_TYPES", "NODE_SELECTIONS",
                 "INITIAL_GUESS_TYPES", "HESSIANS", "LINEAR_SOLVERS", "IMPACTS", "GUARD_DIRECTIONS",
                 "PHASE_DIRECTIONS", "AXES"):
        assert name in enums, name
    doc = _doc()
    missing = [f"{name}: {v}" for name, values in enums.items() for v in values if f"`{v}`" not in doc]
    assert not missing, f"values accepted by the loader but not documented: {missing}"


def test_solver_keys_of_options_are_documented():
    from hybridc.spec.loader import _SOLVER_KEY_OF_OPTION

    doc = _doc()
    for option in _SOLVER_KEY_OF_OPTION:
        assert f"`{option}`" in doc, option


def test_x_keys_are_documented():
    assert "`x-`" in _doc()


def _excerpts():
    """(spec file, [lines]) of every ```yaml block that starts with a `# specs/<file>.yaml` line."""
    out = []
    for block in re.findall(r"```yaml\n(.*?)```", _doc(), flags=re.S):
        lines = block.rstrip("\n").split("\n")
        m = re.fullmatch(r"# (specs/[\w./-]+\.yaml)", lines[0].strip())
        if m:
            out.append((m.group(1), lines[1:]))
    return out


def test_excerpts_are_found():
    files = {f for f, _ in _excerpts()}
    assert {"specs/rabbit.yaml", "specs/durus_flat.yaml"} <= files


@pytest.mark.parametrize("source,lines", _excerpts(), ids=lambda v: v if isinstance(v, str) else "")
def test_excerpts_are_verbatim(source, lines):
    spec_lines = {line.rstrip() for line in (ROOT / source).read_text(encoding="utf-8").split("\n")}
    for line in lines:
        if line.strip() in ("", "..."):
            continue
        assert line.rstrip() in spec_lines, f"excerpt line not in {source}: {line!r}"


def _anchor(heading: str) -> str:
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def test_internal_links_resolve():
    doc = _doc()
    anchors = {_anchor(h) for h in re.findall(r"^#+ (.+)$", doc, flags=re.M)}
    links = set(re.findall(r"\]\(#([^)]+)\)", doc))
    assert links, "no internal links found"
    assert not links - anchors, f"links without a heading: {sorted(links - anchors)}"
