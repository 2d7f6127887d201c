"""The package layering: every import of a hybridc module, at the top of a file or inside a function, read with
`ast`. No two packages import each other, directly or around a loop; no package imports one on a floor above
its own ("lower floors never import upper ones, not even inside a function"); and hybridc.spec, the ground
floor, rests on nothing but hybridc.errors and hybridc.fileio.

A package is a directory under hybridc/ (spec, model, hybrid, symbolic, nlp, codegen, compile, solve, gait,
simulate, report, sweep) or a top-level module (errors, fileio, pipeline, cli, new ...); `hybridc` is the package's
own __init__.
"""
from __future__ import annotations

import ast
import textwrap
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# Imports of an upper floor in files being rewritten elsewhere, (importing file, imported module), left out of
# the graph; the set goes once those files no longer have them.
PENDING = set()

# The floors, lowest first: the stages of the pipeline in their order, then what drives them; `hybridc` itself
# (its __init__) is the face of the API on top.
FLOORS = [{"errors", "fileio", "templates", "version"}, {"spec"}, {"model"}, {"hybrid"}, {"symbolic"}, {"nlp"},
          {"codegen"}, {"provenance"}, {"compiler"}, {"solve"}, {"gait"}, {"simulate"}, {"report"},
          {"pipeline", "new"}, {"api"}, {"sweep"}, {"cli", "hybridc"}]
GROUND = {"spec", "errors", "fileio"}


def imports(root: Path) -> list:
    """[(file, line, importing package, imported module, imported package)] of every import of a module of the
    package at `root` (its directory, e.g. ROOT / 'hybridc'), relative ones resolved."""
    name = root.name
    out = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root.parent)
        here = rel.with_suffix("").parts[:-1]  # the package a relative import starts from
        source = _floor(root, rel.with_suffix("").parts)
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"), str(rel))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    base = ".".join(here[:len(here) - node.level + 1] + ((base,) if base else ()))
                # `from pkg import sub` imports the module pkg.sub when there is one
                targets = [f"{base}.{a.name}" if _is_module(root, f"{base}.{a.name}") else base for a in node.names]
            else:
                continue
            for target in dict.fromkeys(targets):
                parts = tuple(target.split("."))
                if parts[0] == name:
                    out.append((str(rel), node.lineno, source, target, _floor(root, parts)))
    return out


def _is_module(root: Path, dotted: str) -> bool:
    path = root.parent.joinpath(*dotted.split("."))
    return path.with_suffix(".py").is_file() or path.is_dir()


def _floor(root: Path, parts: tuple) -> str:
    """The package of module `parts` ('hybridc', 'spec', 'loader') -> 'spec'; ('hybridc', 'cli') -> 'cli'."""
    return parts[1] if len(parts) > 1 and parts[1] != "__init__" else root.name


def package_graph(found: list, pending=frozenset()) -> dict:
    """{package: {imported package: [(file, line, module)]}}, without imports inside a package and `pending`."""
    graph = {}
    for file, line, source, target, floor in found:
        if source != floor and (file, target) not in pending:
            graph.setdefault(source, {}).setdefault(floor, []).append((file, line, target))
    return graph


def cycles(graph: dict) -> list:
    """One shortest loop [a, b, ..., a] through each group of packages that reach one another."""
    reach = {p: _reachable(graph, p) for p in graph}
    loops, seen = [], set()
    for start in sorted(graph):
        if start in seen or start not in reach[start]:
            continue
        group = {p for p in reach[start] if start in reach.get(p, ())}
        seen |= group
        loops.append(_shortest_loop(graph, start, group))
    return loops


def _reachable(graph: dict, start: str) -> set:
    """The packages that `start` imports, directly or through others (itself only around a loop)."""
    seen, todo = set(), [start]
    while todo:
        for nxt in graph.get(todo.pop(), {}):
            if nxt not in seen:
                seen.add(nxt)
                todo.append(nxt)
    return seen


def _shortest_loop(graph: dict, start: str, group: set) -> list:
    paths, frontier = {start: [start]}, [start]
    while True:  # breadth first: `start` is in a loop, so this ends
        following = []
        for p in frontier:
            for q in sorted(graph.get(p, {})):
                if q == start:
                    return paths[p] + [start]
                if q in group and q not in paths:
                    paths[q] = paths[p] + [q]
                    following.append(q)
        frontier = following


def below_ground(graph: dict) -> list:
    """The imports by which hybridc.spec, or what it imports, rests on a package outside GROUND."""
    reached, todo, bad = {"spec"}, ["spec"], []
    while todo:
        for floor, sites in sorted(graph.get(todo.pop(), {}).items()):
            if floor not in GROUND:
                bad += [f"{file}:{line}: imports {module}" for file, line, module in sites]
            elif floor not in reached:
                reached.add(floor)
                todo.append(floor)
    return bad


def describe(graph: dict, loop: list) -> str:
    lines = [" -> ".join(loop)]
    for a, b in zip(loop, loop[1:]):
        lines.append(f"  {a} -> {b}:")
        lines += [f"    {file}:{line}: imports {module}" for file, line, module in graph[a][b]]
    return "\n".join(lines)


def test_no_loop_between_packages():
    graph = package_graph(imports(ROOT / "hybridc"), PENDING)
    loops = cycles(graph)
    assert not loops, "packages that import each other:\n" + "\n".join(describe(graph, c) for c in loops)


def test_no_package_imports_an_upper_floor():
    floor = {package: k for k, packages in enumerate(FLOORS) for package in packages}
    graph = package_graph(imports(ROOT / "hybridc"), PENDING)
    unknown = sorted(({p for p in graph} | {q for p in graph for q in graph[p]}) - set(floor))
    assert not unknown, f"packages without a floor in FLOORS: {unknown}"
    upward = [f"{file}:{line}: {a} imports {module}" for a in sorted(graph) for b, sites in sorted(graph[a].items())
              if floor[b] > floor[a] for file, line, module in sites]
    assert not upward, "imports of an upper floor:\n" + "\n".join(upward)


def test_the_spec_package_is_the_ground_floor():
    bad = below_ground(package_graph(imports(ROOT / "hybridc")))
    assert not bad, "hybridc.spec may rest only on hybridc.errors and hybridc.fileio:\n" + "\n".join(bad)


TREE = {  # a package with imports in every form, and a loop between hybrid and model
    "pkg/__init__.py": "__version__ = '1'\n",
    "pkg/errors.py": "",
    "pkg/spec/__init__.py": "",
    "pkg/spec/loader.py": "import pkg.errors\n",
    "pkg/model/__init__.py": "",
    "pkg/model/tree.py": "from ..hybrid import system\nfrom .. import __version__\n",
    "pkg/hybrid/__init__.py": "",
    "pkg/hybrid/system.py": """\
        from pkg.spec.loader import load


        def build():
            from ..model.tree import Tree
            return Tree()
        """,
}


def _tree(tmp_path: Path) -> Path:
    for rel, text in TREE.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(textwrap.dedent(text))
    return tmp_path / "pkg"


def test_imports_are_read_in_every_form(tmp_path):
    """Absolute and relative, at the top and inside a function, `from package import module` as the module,
    `from package import name` as the package."""
    assert imports(_tree(tmp_path)) == [
        ("pkg/hybrid/system.py", 1, "hybrid", "pkg.spec.loader", "spec"),
        ("pkg/hybrid/system.py", 5, "hybrid", "pkg.model.tree", "model"),
        ("pkg/model/tree.py", 1, "model", "pkg.hybrid.system", "hybrid"),
        ("pkg/model/tree.py", 2, "model", "pkg", "pkg"),
        ("pkg/spec/loader.py", 1, "spec", "pkg.errors", "errors")]


def test_a_loop_is_reported_with_its_imports(tmp_path):
    graph = package_graph(imports(_tree(tmp_path)))
    loops = cycles(graph)
    assert loops == [["hybrid", "model", "hybrid"]]
    assert describe(graph, loops[0]) == "\n".join([
        "hybrid -> model -> hybrid",
        "  hybrid -> model:",
        "    pkg/hybrid/system.py:5: imports pkg.model.tree",
        "  model -> hybrid:",
        "    pkg/model/tree.py:1: imports pkg.hybrid.system"])
    pending = {("pkg/model/tree.py", "pkg.hybrid.system")}
    assert cycles(package_graph(imports(tmp_path / "pkg"), pending)) == []


def test_a_ground_floor_resting_on_an_upper_one_is_reported(tmp_path):
    root = _tree(tmp_path)
    assert below_ground(package_graph(imports(root))) == []
    (root / "errors.py").write_text("def hint():\n    from pkg.model.tree import Tree\n")
    assert below_ground(package_graph(imports(root))) == ["pkg/errors.py:2: imports pkg.model.tree"]
