"""The package's own import graph, read from its source (no import is executed).

`code_files("demtriax.report.page")` is every file of the package that a module uses, itself
and whatever it imports from the package, at any depth and from any line (imports inside
functions too): a rule keyed on them reruns when any of that code changes
(workflow/rules/report.smk).  `graph()` is the whole package's module -> modules it imports.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

PACKAGE = "demtriax"
# the package's floors, bottom first: a module imports from its own folder and the floors
# below it only.  Folders on one floor (run and report) do not import each other.  Above
# them all stand the package's face (demtriax/__init__.py, which loads only the version
# when loaded, and which nothing of the package imports) and its command line (demtriax.cli).
LAYERS = (("core",), ("styles",), ("physics",), ("plan",), ("data",), ("run", "report"),
          ("bench",))
TOP = (PACKAGE, f"{PACKAGE}.cli")
ROOT = Path(__file__).resolve().parents[1]   # the package: workflow/demtriax


def module_file(name: str) -> Path | None:
    """The source file of a module of the package (a.b -> a/b.py or a/b/__init__.py)."""
    parts = name.split(".")
    if parts[0] != PACKAGE:
        return None
    base = ROOT.joinpath(*parts[1:])
    for path in (base.with_suffix(".py"), base / "__init__.py"):
        if path.is_file():
            return path
    return None


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT).with_suffix("")
    parts = [p for p in rel.parts if p != "__init__"]
    return ".".join([PACKAGE, *parts])


def _imports_of(path: Path) -> set[str]:
    """The package's modules that the file at `path` imports (from any line)."""
    name = _module_name(path)
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found |= {a.name for a in node.names if a.name.split(".")[0] == PACKAGE}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.split(".")[0] != PACKAGE:
                continue
            found.add(mod)
            # `from . import x` names modules as well as attributes
            found |= {f"{mod}.{a.name}" for a in node.names if module_file(f"{mod}.{a.name}")}
    return {m for m in found if module_file(m) and m != name}


@functools.lru_cache(maxsize=1)
def graph() -> dict[str, frozenset[str]]:
    """Every module of the package -> the package's modules it imports."""
    return {_module_name(p): frozenset(_imports_of(p)) for p in sorted(ROOT.rglob("*.py"))}


def layer_of(name: str) -> str | None:
    """The layer folder of a module (demtriax.plan.cost and demtriax.plan -> plan), None for
    the top (TOP)."""
    parts = name.split(".")
    return None if name in TOP or len(parts) < 2 else parts[1]


def floor_of(name: str) -> int:
    """The floor of a module's layer (0 for core), len(LAYERS) for the top."""
    layer = layer_of(name)
    for i, names in enumerate(LAYERS):
        if layer in names:
            return i
    return len(LAYERS)


def upward_imports() -> list[tuple[str, str]]:
    """Every import that breaks the floors: (module, what it imports)."""
    bad = []
    for mod, deps in graph().items():
        for dep in deps:
            if layer_of(dep) is not None and layer_of(dep) == layer_of(mod):
                continue
            if floor_of(dep) >= floor_of(mod) and mod not in TOP:
                bad.append((mod, dep))
    return sorted(bad)


def closure(name: str) -> set[str]:
    """A module and every module of the package it imports, at any depth."""
    g = graph()
    if name not in g:
        raise KeyError(f"{name} is not a module of the {PACKAGE} package")
    seen, todo = set(), [name]
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        todo.extend(g.get(m, ()))
        # importing a.b runs a/__init__.py first
        parent = m.rsplit(".", 1)[0]
        if parent != m and parent in g:
            todo.append(parent)
    return seen


def code_files(name: str) -> list[str]:
    """The source files of `closure(name)`, sorted."""
    return sorted(str(module_file(m)) for m in closure(name))
