"""Every public definition in design/, optimize/ and studies/ has a docstring.

Read with ``ast`` only (no module is imported), so the check is fast and does not depend on
CasADi. Counted as public: each module itself; module-level functions and classes (dataclasses
included) whose names do not start with ``_``; and the methods of those classes whose names do
not start with ``_`` (so ``__init__`` and the other dunders are left out). Left out as well:
functions nested in functions, ``@<name>.setter`` / ``.deleter`` methods (the property's getter
carries the docstring), ``@overload`` stubs, and a contract system's implementations of the
methods ``design.contract.system.System`` documents (the contract says what each one returns).
"""
import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("design", "optimize", "studies")


def _decorator_names(node):
    """The dotted names of ``node``'s decorators, call arguments dropped: ``x.setter``, ``overload``."""
    names = []
    for decorator in node.decorator_list:
        if isinstance(decorator, ast.Call):
            decorator = decorator.func
        parts = []
        while isinstance(decorator, ast.Attribute):
            parts.append(decorator.attr)
            decorator = decorator.value
        if isinstance(decorator, ast.Name):
            parts.append(decorator.id)
        names.append(".".join(reversed(parts)))
    return names


def _exempt(node):
    """True for an ``@overload`` stub or a property's setter/deleter."""
    for name in _decorator_names(node):
        if name in ("overload", "typing.overload") or name.endswith((".setter", ".deleter")):
            return True
    return False


def _contract_methods(root=ROOT):
    """Names of the documented methods of the contract's base class, design.contract.system.System."""
    tree = ast.parse((root / "design" / "contract" / "system.py").read_text(encoding="utf-8"))
    base = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "System")
    return {m.name for m in base.body if isinstance(m, ast.FunctionDef) and ast.get_docstring(m)}


def missing_docstrings(root=ROOT, packages=PACKAGES):
    """``path:line name`` of each public definition without a docstring, path relative to ``root``."""
    missing = []
    for package in packages:
        for path in sorted((root / package).rglob("*.py")):
            relative = path.relative_to(root).as_posix()
            tree = ast.parse(path.read_text(encoding="utf-8"), filename=relative)
            if ast.get_docstring(tree) is None:
                missing.append(f"{relative}:1 (module)")
            for node in tree.body:
                if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                    continue
                if node.name.startswith("_") or _exempt(node):
                    continue
                if ast.get_docstring(node) is None:
                    missing.append(f"{relative}:{node.lineno} {node.name}")
                if not isinstance(node, ast.ClassDef):
                    continue
                contract = any(getattr(b, "id", None) == "System" for b in node.bases)
                for item in node.body:
                    if not isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef)):
                        continue
                    if item.name.startswith("_") or _exempt(item):
                        continue
                    if contract and item.name in _contract_methods(root):
                        continue
                    if ast.get_docstring(item) is None:
                        missing.append(f"{relative}:{item.lineno} {node.name}.{item.name}")
    return missing


def test_public_definitions_have_docstrings():
    missing = missing_docstrings()
    assert not missing, (
        f"{len(missing)} public definition(s) in {', '.join(PACKAGES)} have no docstring "
        "(one line saying what it is or returns, SI units where relevant):\n  "
        + "\n  ".join(missing)
    )


def test_the_check_finds_what_it_should(tmp_path):
    """The walker flags an undocumented module, function, class and method, and nothing exempt."""
    package = tmp_path / "pkg"
    package.mkdir()
    (package / "mod.py").write_text(
        "import typing\n"
        "def f():\n"
        "    def nested():\n"
        "        pass\n"
        "def _private():\n"
        "    pass\n"
        "class C:\n"
        "    def __init__(self):\n"
        "        pass\n"
        "    def m(self):\n"
        "        pass\n"
        "    def _h(self):\n"
        "        pass\n"
        "    @property\n"
        "    def p(self):\n"
        "        '''Documented.'''\n"
        "    @p.setter\n"
        "    def p(self, value):\n"
        "        pass\n"
        "    @typing.overload\n"
        "    def o(self, x: int): ...\n"
        "    def o(self, x):\n"
        "        '''Documented.'''\n"
        "class _Hidden:\n"
        "    def m(self):\n"
        "        pass\n"
    )
    assert missing_docstrings(tmp_path, ("pkg",)) == [
        "pkg/mod.py:1 (module)",
        "pkg/mod.py:2 f",
        "pkg/mod.py:7 C",
        "pkg/mod.py:10 C.m",
    ]
