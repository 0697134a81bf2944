"""The house has no import cycle: every ``import`` of a gridisc module by another, at the top
level or inside a function (a lazy import is still a dependency), forms a directed graph,
and that graph must be acyclic.

An edge is an explicit import: ``import gridisc.a.b`` and ``from gridisc.a import b`` (b a
module) point at ``gridisc.a.b``; ``from gridisc.a.b import name`` points at ``gridisc.a.b``.
The parent packages Python runs first are not edges: a package ``__init__`` only re-exports
its own submodules. Imports under ``if TYPE_CHECKING:`` are not dependencies at run time.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

import gridisc

ROOT = Path(gridisc.__file__).resolve().parent


def module_names() -> dict[str, Path]:
    out = {}
    for p in ROOT.rglob("*.py"):
        rel = p.relative_to(ROOT.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _type_checking(node) -> bool:
    t = node.test
    return (isinstance(t, ast.Name) and t.id == "TYPE_CHECKING") or \
        (isinstance(t, ast.Attribute) and t.attr == "TYPE_CHECKING")


def imports_of(path: Path, name: str, modules: dict[str, Path]) -> set[str]:
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and _type_checking(node):
            skip.update(id(n) for n in ast.walk(node))
    out = set()
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "gridisc":
                    out.add(a.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.split(".")[0] != "gridisc":
                continue
            for a in node.names:
                sub = f"{mod}.{a.name}"
                out.add(sub if sub in modules else mod)
    out.discard(name)
    return {m for m in out if m in modules}


def graph() -> dict[str, set[str]]:
    modules = module_names()
    return {n: imports_of(p, n, modules) for n, p in modules.items()}


def cycles(g: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(g[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))
    for v in sorted(g):
        if v not in index:
            visit(v)
    return out


def test_the_scanner_sees_a_cycle():
    # the detector itself can fail: a two-module circle and a three-module one are found,
    # a chain is not
    assert cycles({"a": {"b"}, "b": {"a"}, "c": set()}) == [["a", "b"]]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": set()}) == []


def test_the_scanner_reads_lazy_imports(tmp_path):
    src = ("import os\nfrom gridisc.mesh import grid\n\ndef f():\n    from gridisc.io.files "
           "import atomic_write_text\n\nif TYPE_CHECKING:\n    import gridisc.engine.zeus\n")
    p = tmp_path / "m.py"
    p.write_text(src)
    mods = module_names()
    assert imports_of(p, "gridisc.x.m", mods) == {"gridisc.mesh.grid", "gridisc.io.files"}


def test_no_import_cycle():
    found = cycles(graph())
    assert not found, "import cycles: " + "; ".join(" <-> ".join(c) for c in found)


@pytest.mark.parametrize("package", ["analysis", "campaign", "cli", "config", "engine",
                                     "gravity", "io", "kernels", "mesh", "physics",
                                     "reference", "scene"])
def test_every_module_sits_in_a_package_of_its_concern(package):
    assert (ROOT / package / "__init__.py").exists()


def test_top_level_holds_only_the_front_door():
    top = sorted(p.name for p in ROOT.glob("*.py"))
    # the front door, __main__, the version and the errors; simulation.py and params.py are
    # the one-release re-export shims of the old public paths
    assert top == ["__init__.py", "__main__.py", "errors.py", "params.py", "simulation.py",
                   "version.py"]


def test_the_public_paths_still_work():
    """The front doors docs and users call keep working after the move (the shims of
    gridisc.simulation and gridisc.params are for one release)."""
    import importlib
    for m in module_names():                 # every submodule imported: none shadows a name
        if not m.startswith("gridisc.scenes") and m != "gridisc.__main__":
            importlib.import_module(m)
    import gridisc.config
    import gridisc.simulation
    from gridisc.engine.simulation import Simulation
    assert gridisc.config.resolve.__module__ == "gridisc.config.layers"
    assert callable(gridisc.config.parse_argv)
    assert gridisc.simulation.Simulation is Simulation
    assert callable(gridisc.run) and callable(gridisc.load) and callable(gridisc.load_history)
    assert gridisc.io.load is gridisc.load


def test_a_source_tree_runs_its_own_scenes():
    """Run from a source tree (as in CI and this checkout), the shipped scenes are this
    tree's problems/ folder, not those of whichever tree an editable install points at."""
    from gridisc.scene.loader import builtin_dir
    tree = ROOT.parent
    if (tree / "pyproject.toml").exists():
        assert builtin_dir() == tree / "problems"
