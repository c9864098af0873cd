"""The folders keep their layering: imports flow scene -> raster -> techniques, truth -> compare, never back.

Checked statically, from every module's import statements (``ast``), so a
late import inside a function counts too.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _imports(folder):
    """(module file, imported module) for every import in ``folder``, relative imports resolved."""
    found = []
    for path in (ROOT / folder).rglob("*.py"):
        package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found += [(path, alias.name) for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = package.rsplit(".", node.level - 1)[0] if node.level else ""
                module = ".".join(part for part in (base, node.module) if part)
                found += [(path, module)] + [(path, f"{module}.{alias.name}") for alias in node.names]
    return found


@pytest.mark.parametrize(
    "folder, forbidden",
    [
        ("reference", ("hybrid", "moderngl")),
        ("hybrid/compare", ("hybrid.techniques", "hybrid.raster", "moderngl")),
        ("hybrid/truth", ("hybrid.techniques", "hybrid.raster", "hybrid.compare", "moderngl")),
        ("hybrid/techniques", ("hybrid.compare", "hybrid.truth")),
    ],
)
def test_a_folder_imports_nothing_from_the_layers_it_must_not_know(folder, forbidden):
    bad = [(path.relative_to(ROOT), module) for path, module in _imports(folder) if any(module == f or module.startswith(f + ".") for f in forbidden)]
    assert not bad, f"{folder} imports {bad}"


def test_only_ray_traced_techniques_trace_rays():
    """A raster technique never calls the truth's ray tracer; a hybrid technique of techniques/ray_traced/ does, by design."""
    tracing = {path.relative_to(ROOT).parts[2] for path, module in _imports("hybrid/techniques") if module.split(".")[0] == "reference"}
    assert tracing <= {"ray_traced"}, tracing


def test_the_import_walker_sees_relative_and_late_imports():
    """Guard on the checker itself: it must resolve ``from ..x import y`` and imports inside functions."""
    modules = {module for _, module in _imports("hybrid/pipeline")}
    assert "hybrid.compare" in modules  # analysis.py: from ..compare import comparison_for
    assert "hybrid.raster.gl" in modules  # frame.py: a late import inside Frame.gl
