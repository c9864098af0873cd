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


#: Each package of hybrid and the packages of hybrid it may import, bottom to top: core at the bottom, the CLI on top.
ALLOWED = {
    "core": set(),
    "scene": {"core"},
    "raster": {"core", "scene"},
    "techniques": {"core", "scene", "raster"},
    "truth": {"core"},
    "compare": {"core", "scene", "truth"},
    "report": {"core", "scene", "compare"},
    "external": {"core", "scene", "raster", "report"},
    "pipeline": {"core", "scene", "raster", "techniques", "truth", "compare", "report", "external"},
    "api": {"core", "scene", "raster", "techniques", "truth", "compare", "report", "external", "pipeline"},
    "testing": {"core", "api"},
    "cli": {"core", "scene", "raster", "techniques", "truth", "compare", "report", "external", "pipeline", "api"},
}


def _package_imports():
    """{package: {(imported package, file)}} over hybrid's packages (a top-level module such as testing.py counts as one)."""
    found = {}
    for path, module in _imports("hybrid"):
        parts = path.relative_to(ROOT / "hybrid").with_suffix("").parts
        if parts == ("__init__",) or parts == ("__main__",):
            continue
        source, target = parts[0], module.split(".")
        if target[0] == "hybrid" and len(target) > 1 and target[1] in ALLOWED and target[1] != source:
            found.setdefault(source, set()).add((target[1], str(path.relative_to(ROOT))))
    return found


def test_every_package_of_hybrid_has_a_rule():
    packages = {p.stem for p in (ROOT / "hybrid").iterdir() if (p.is_dir() and (p / "__init__.py").exists()) or (p.suffix == ".py" and p.stem not in ("__init__", "__main__"))}
    assert packages == set(ALLOWED)


@pytest.mark.parametrize("package", sorted(ALLOWED))
def test_a_package_imports_only_the_packages_below_it(package):
    bad = sorted((target, path) for target, path in _package_imports().get(package, ()) if target not in ALLOWED[package])
    assert not bad, f"hybrid.{package} imports {bad}"


def _first_cycle(graph):
    """An import path that comes back to a package on it (depth-first from every package), or None."""

    def cycle_from(node, path):
        for nxt in sorted(graph.get(node, ())):
            if nxt in path:
                return path[path.index(nxt):] + [nxt]
            found = cycle_from(nxt, path + [nxt])
            if found:
                return found
        return None

    return next((c for c in (cycle_from(p, [p]) for p in sorted(graph)) if c), None)


def test_the_package_graph_of_hybrid_has_no_cycle():
    cycle = _first_cycle({source: {target for target, _ in edges} for source, edges in _package_imports().items()})
    assert cycle is None, " -> ".join(cycle)


def test_the_cycle_check_finds_a_cycle_through_several_packages():
    """Guard on the checker: the cycle the old tree had (external -> report -> techniques -> pipeline -> external)."""
    graph = {"external": {"report"}, "report": {"techniques", "core"}, "techniques": {"pipeline"}, "pipeline": {"external"}}
    assert _first_cycle(graph) == ["external", "report", "techniques", "pipeline", "external"]
    assert _first_cycle({**graph, "pipeline": {"core"}}) is None


@pytest.mark.parametrize(
    "folder, forbidden",
    [
        ("reference", ("hybrid", "moderngl")),
        ("hybrid/core", ("moderngl", "reference")),
        ("hybrid/compare", ("moderngl",)),
        ("hybrid/truth", ("moderngl",)),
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
    assert "hybrid.scene.preflight" in {module for _, module in _imports("hybrid/raster")}  # gl.py: a late import inside check_gl_limits
