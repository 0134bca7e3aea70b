"""jaxsusp uses jax, jaxlib and equinox through their public APIs only (issue 24).

Every module of the package is parsed (not imported) and searched for imports of
``jax._src``, ``jax.experimental`` or any jaxlib submodule, and for reads of the
private fields of equinox enumerations (``._value``, ``._enumeration``,
``._name_to_item``, ``._index_to_message``). The import-time warning names only the
jaxlib releases that can deadlock.
"""

from __future__ import annotations

import ast
import warnings
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "jaxsusp"

_PRIVATE_MODULES = ("jax._src.", "jax.experimental.", "jaxlib.")
_PRIVATE_ATTRIBUTES = {"_value", "_enumeration", "_name_to_item", "_index_to_message"}


def _private_module(name: str) -> bool:
    """``jax._src``, ``jax.experimental`` and their submodules, and jaxlib's submodules."""
    return (name + ".").startswith(_PRIVATE_MODULES) and name != "jaxlib"


def _private_uses(tree: ast.AST) -> list[tuple[int, str]]:
    """(line, what) of every private import or attribute read in a parsed module."""
    found = []
    for node in ast.walk(tree):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        bad = [n for n in names if _private_module(n)]
        if bad:
            found.append((node.lineno, f"import {bad[0]}"))
        if isinstance(node, ast.Attribute) and node.attr in _PRIVATE_ATTRIBUTES:
            found.append((node.lineno, f".{node.attr}"))
    return sorted(found)


def _modules():
    return sorted(PACKAGE.rglob("*.py"))


def test_the_scan_finds_each_kind_of_private_use():
    src = (
        "from jax._src import core\n"
        "import jax.experimental.serialize_executable\n"
        "from jax.experimental import serialize_executable\n"
        "from jaxlib import lapack\n"
        "import jaxlib.lapack\n"
        "x = result._value\n"
        "from jax import _src\n"
        "import jax, jaxlib, equinox\n"  # public: none of these counts
        "from jax import numpy, tree_util\n"
        "y = jax.numpy.zeros(3).value\n"
    )
    found = _private_uses(ast.parse(src))
    assert [line for line, _ in found] == [1, 2, 3, 4, 5, 6, 7], found


@pytest.mark.parametrize("path", _modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_module_uses_private_jax_jaxlib_or_equinox(path):
    found = _private_uses(ast.parse(path.read_text(), filename=str(path)))
    assert not found, f"{path.relative_to(PACKAGE.parent)}: {found}"


def test_xla_options_are_set_in_one_module_and_no_flag_anywhere():
    for path in _modules():
        text = path.read_text()
        assert "XLA_FLAGS" not in text, path
        if path.name != "_jit.py":
            assert "compiler_options" not in text and "xla_" not in text, path


@pytest.mark.parametrize(
    "version, warns",
    [("0.9.2", False), ("0.10.0", True), ("0.10.2", True), ("0.11.0", True),
     ("0.11.1", True), ("0.11.2", False), ("0.12.1", False), ("1.0.0", False)],
)  # fmt: skip
def test_the_import_warning_is_only_for_a_jaxlib_that_can_deadlock(monkeypatch, version, warns):
    import importlib.metadata

    import jaxsusp

    real = importlib.metadata.version
    monkeypatch.setattr(
        importlib.metadata, "version", lambda name: version if name == "jaxlib" else real(name)
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        jaxsusp._warn_if_deadlocking_jaxlib()
    said = [str(w.message) for w in caught if issubclass(w.category, RuntimeWarning)]
    assert bool(said) == warns, said
    assert all(version in s and "deadlock" in s for s in said)
