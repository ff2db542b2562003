"""Package import direction (DESIGN.md "Packages"): imports point down, nothing imports cli,
and matplotlib stays in plot/ (and the CLI).

Scripts that generate a package's data files (``*/data/*.py``) sit beside their data and may
use the simulator; library modules may not.
"""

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
}


def _imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            yield node.module, node.lineno
        elif isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno


def test_imports_point_down_and_matplotlib_stays_in_plot():
    wrong = []
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT)
        if len(rel.parts) < 2 or rel.parts[0] not in ALLOWED or "data" in rel.parts[1:-1]:
            continue
        pkg = rel.parts[0]
        for module, line in _imports(path):
            target = module.split(".")[1] if module.startswith("mtvsim.") else None
            if target == "cli" or (target and target != pkg and target not in ALLOWED[pkg]):
                wrong.append(f"{rel}:{line} imports {module}")
            if module.split(".")[0] == "matplotlib" and pkg != "plot":
                wrong.append(f"{rel}:{line} imports {module}")
    assert not wrong, "\n".join(wrong)


def test_every_package_is_covered():
    packages = {p.name for p in ROOT.iterdir() if (p / "__init__.py").is_file()}
    assert packages - {"cli", "missions"} <= set(ALLOWED), packages - set(ALLOWED)
