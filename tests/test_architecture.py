"""Package import direction (DESIGN.md "Packages"): imports point down, nothing imports cli,
matplotlib stays in plot/ (and the CLI), and no module imports itself round a cycle.

Every import counts, at module level or inside a function, in every module of the package:
there are no exemptions (the scripts that generate data files live in ``tools/``, outside
the package).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "mtvsim"

ALLOWED = {
    "core": set(),
    "io": {"core"},
    "plot": {"io", "core"},
    "world": {"core"},
    "vehicle": {"io", "core"},  # io: the one file-validation idiom (io/validation.py)
    "sensing": {"world", "core"},
    "planning": {"world", "core"},
    "guidance": {"core"},
    "control": {"vehicle", "world", "core"},
    "sim": {"planning", "guidance", "control", "sensing", "vehicle", "world", "io", "core"},
    "missions": set(),
}
"""Which packages each package may import (besides itself); ``cli`` may import all of them."""


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


MODULES = {_module_name(p): p for p in sorted(ROOT.rglob("*.py"))}
"""Every module of the package by dotted name (packages by their own name)."""


def _imports(name: str):
    """``(imported module, line)`` for every import in module ``name``, relative ones
    resolved; ``from pkg import sub`` names the submodule when there is one."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                base = ".".join([*up, *([base] if base else [])])
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                yield (sub if sub in MODULES else base), node.lineno


def _graph() -> dict[str, set[str]]:
    return {m: {t for t, _ in _imports(m) if t in MODULES and t != m} for m in MODULES}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = 0
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph[child]))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    top = stack.pop()
                    on_stack.discard(top)
                    component.append(top)
                    if top == node:
                        break
                if len(component) > 1:
                    out.append(sorted(component))
    return out


def _package(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "mtvsim" else None


def test_imports_point_down_and_matplotlib_stays_in_plot():
    wrong = []
    for name, path in MODULES.items():
        pkg = _package(name)
        if pkg is None or pkg == "cli":
            continue
        assert pkg in ALLOWED, f"{pkg} has no row in ALLOWED"
        for module, line in _imports(name):
            target = _package(module)
            if target == "cli" or (target and target != pkg and target not in ALLOWED[pkg]):
                wrong.append(f"{path.relative_to(ROOT)}:{line} imports {module}")
            if module.split(".")[0] == "matplotlib" and pkg != "plot":
                wrong.append(f"{path.relative_to(ROOT)}:{line} imports {module}")
    assert not wrong, "\n".join(wrong)


def test_no_import_cycles():
    cycles = _cycles(_graph())
    assert not cycles, "import cycles:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def test_the_checks_see_what_they_look_for():
    """The cycle finder and the resolver on hand-made cases (so a silent pass means no cycle)."""
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []
    imported = {m for m, _ in _imports("mtvsim.world.bathymetry")}
    assert {"mtvsim.world.importers", "mtvsim.world.grid"} <= imported
    # A function-level import counts like a module-level one.
    assert "mtvsim.world.georef" in {m for m, _ in _imports("mtvsim.world.grid")}


def test_every_package_is_covered():
    packages = {p.name for p in ROOT.iterdir() if (p / "__init__.py").is_file()}
    assert packages - {"cli"} <= set(ALLOWED), packages - set(ALLOWED)
