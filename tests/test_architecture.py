"""The house rules of the package layout, read from the sources (nothing is imported).

* ``design/`` is physics, profiles, controllers and the system contract: it never imports
  ``optimize/`` or ``studies/`` (a system module must not climb to the solver to be written);
* ``optimize/`` (the one path, the solvers, certification, baselines) never imports ``studies/``
  (the command line and the study scripts sit on top of it);
* no two modules of hyde import each other, directly or through others (an import circle makes
  the order of imports decide what works).
"""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("design", "optimize", "studies")


def _modules() -> dict[str, Path]:
    out = {}
    for package in PACKAGES:
        for path in (ROOT / package).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            out[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return out


def _imports(path: Path) -> set[str]:
    """Every module a file imports, at its top or inside a function (``from a.b import c`` names
    a.b and a.b.c: c may be a module)."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
            names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def import_graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: {m for m in _imports(path) if m in modules and m != name} for name, path in modules.items()}


def import_circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan, iterative)."""
    index, low, on_stack, stack, circles, counter = {}, {}, set(), [], [], [0]

    def visit(root):
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    if len(component) > 1:
                        circles.append(sorted(component))
            elif child not in index:
                index[child] = low[child] = counter[0]
                counter[0] += 1
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(sorted(graph[child]))))
            elif child in on_stack:
                low[node] = min(low[node], index[child])

    for name in sorted(graph):
        if name not in index:
            visit(name)
    return circles


def test_design_imports_neither_optimize_nor_studies():
    offending = sorted(f"{name} imports {dep}" for name, deps in import_graph().items() if name.startswith("design")
                       for dep in deps if dep.split(".")[0] in ("optimize", "studies"))
    assert offending == []


def test_optimize_imports_nothing_from_studies():
    offending = sorted(f"{name} imports {dep}" for name, deps in import_graph().items() if name.startswith("optimize")
                       for dep in deps if dep.split(".")[0] == "studies")
    assert offending == []


def test_no_import_circle():
    assert import_circles(import_graph()) == []


def test_the_circle_finder_finds_a_circle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert import_circles(graph) == [["a", "b", "c"]]
