"""jaxsusp.sweeps is layered: each module imports only the layers below it (issue 25).

Function-local imports count: a cycle dodged by importing inside a function fails too.
"""

import ast
from pathlib import Path

import jaxsusp.sweeps

LAYERS = [
    {"_kinds", "_io"},
    {"spec"},
    {"store"},
    {"_checkpoint"},
    {"_zarr"},
    {"_files"},
    {"_evaluate"},
    {"_distributed"},
    {"runner"},
    {"__init__"},
]
"""The modules of jaxsusp/sweeps, bottom first (the order of the package docstring)."""


def _imports(path: Path) -> set[str]:
    """The jaxsusp.sweeps modules that ``path`` imports, anywhere in it."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level == 1:
                found |= {node.module} if node.module else {a.name for a in node.names}
            elif (node.module or "").startswith("jaxsusp.sweeps."):
                found.add(node.module.split(".")[2])
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("jaxsusp.sweeps."):
                    found.add(a.name.split(".")[2])
    return {m.split(".")[0] for m in found}


def test_every_module_imports_only_the_layers_below():
    root = Path(jaxsusp.sweeps.__file__).parent
    level = {m: i for i, layer in enumerate(LAYERS) for m in layer}
    modules = {p.stem for p in root.glob("*.py")}
    assert modules == set(level), "a module of jaxsusp/sweeps is missing from LAYERS"
    for name in modules:
        for target in _imports(root / f"{name}.py"):
            assert level[target] < level[name], f"{name} imports {target}, at or above its layer"


def test_the_check_sees_a_function_local_import(tmp_path):
    (tmp_path / "m.py").write_text("def f():\n    from .runner import sweep\n")
    assert _imports(tmp_path / "m.py") == {"runner"}
