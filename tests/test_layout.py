"""The layout promises of docs/architecture.md: imports run one way, no cycles, modules of a size
a person reads, imports at the top, the core never prints."""

from __future__ import annotations

import ast
import functools
from pathlib import Path

import pytest

import orthoglide_cam

PACKAGE = Path(orthoglide_cam.__file__).parent
#: The parts in the order of the data: each may import only from itself and the parts before it.
LAYERS = ("_numba", "errors", "kinematics", "machine", "limits", "table", "gcode", "cl", "path", "planning", "run", "io", "plots",
          "pose", "api", "batch", "cli")
#: At most this many lines in a module (the compiled kernels excepted: numba wants them in one).
MAX_LINES = 500
KERNELS = {"planning/_kernel.py"}
#: The imports that stay inside functions, each for a reason: optional dependencies (numba, Dask), and
#: the heavy ones only drawing and mat files need (matplotlib, scipy.io: over a second of every command).
LOCAL_IMPORTS_ALLOWED = {"numba", "distributed", "asyncio", "matplotlib", "mpl_toolkits", "scipy"}  # (asyncio: Dask's)


def _modules():
    return sorted(p for p in PACKAGE.rglob("*.py") if "__pycache__" not in p.parts)


@functools.cache
def _tree(path: Path) -> ast.Module:
    """A module's syntax tree, parsed once for the tests of this file (which only read it)."""
    return ast.parse(path.read_text(encoding="utf-8"))


def _name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _imports(path: Path, *, top_level: bool):
    """The package's modules a file imports (resolved), at its top level or inside functions."""
    tree = _tree(path)
    me = _name(path)
    pkg = me if path.name == "__init__.py" else me.rpartition(".")[0]
    nodes = tree.body if top_level else [n for f in ast.walk(tree) if isinstance(f, (ast.FunctionDef, ast.AsyncFunctionDef))
                                          for n in ast.walk(f)]
    for node in nodes:
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if node.module is None:  # from . import x: a submodule, if it is one
                for alias in node.names:
                    sub = f"{target}.{alias.name}"
                    yield (sub if _exists(sub) else target), node.lineno
            else:
                yield target, node.lineno
        elif isinstance(node, ast.Import):
            for alias in node.names:
                yield alias.name, node.lineno


def _exists(module: str) -> bool:
    rel = Path(*module.split(".")[1:])
    return (PACKAGE / rel).with_suffix(".py").exists() or (PACKAGE / rel / "__init__.py").exists()


def _graph():
    return {_name(p): {t for t, _ in _imports(p, top_level=True) if t.startswith("orthoglide_cam") and t != _name(p)}
            for p in _modules()}


def test_every_part_is_in_the_layers():
    parts = {_layer(_name(p)) for p in _modules()} - {"__init__", "__main__"}
    assert parts <= set(LAYERS), parts - set(LAYERS)


def test_imports_run_one_way():
    bad = []
    for module, targets in _graph().items():
        here = _layer(module)
        if here in ("__init__", "__main__"):
            continue
        for t in targets:
            there = _layer(t)
            if there == "__init__" and t == "orthoglide_cam":  # the version number
                continue
            if LAYERS.index(there) > LAYERS.index(here):
                bad.append(f"{module} imports {t}")
    assert not bad, bad


def test_no_import_cycles():
    graph = _graph()
    state: dict[str, int] = {}
    cycles = []

    def visit(node, stack):
        state[node] = 1
        for t in graph.get(node, ()):
            if state.get(t) == 1:
                cycles.append(stack[stack.index(t):] + [t])
            elif t in graph and not state.get(t):
                visit(t, stack + [t])
        state[node] = 2

    for node in graph:
        if not state.get(node):
            visit(node, [node])
    assert not cycles, cycles


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_modules_are_of_a_readable_size(path):
    rel = path.relative_to(PACKAGE).as_posix()
    if rel in KERNELS:
        return
    assert len(path.read_text(encoding="utf-8").splitlines()) <= MAX_LINES


def test_imports_stay_at_the_top():
    local = [f"{p.relative_to(PACKAGE)}:{line}: {t}" for p in _modules() for t, line in _imports(p, top_level=False)
             if t.split(".")[0] not in LOCAL_IMPORTS_ALLOWED]
    assert not local, local


def test_only_the_command_line_prints():
    offenders = []
    for p in _modules():
        if _layer(_name(p)) == "cli":
            continue
        for node in ast.walk(_tree(p)):
            if isinstance(node, ast.Call):
                f = node.func
                name = f.id if isinstance(f, ast.Name) else f.attr if isinstance(f, ast.Attribute) else ""
                if name in ("print", "echo", "secho"):
                    offenders.append(f"{p.relative_to(PACKAGE)}:{node.lineno}")
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                mods = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
                if any(m.split(".")[0] == "click" for m in mods):
                    offenders.append(f"{p.relative_to(PACKAGE)}:{node.lineno}: imports click")
    assert not offenders, offenders
