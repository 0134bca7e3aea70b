"""Tests and benchmarks use jaxsusp's public API: no private name or module of a subpackage.

Read from the source (an AST walk, nothing imported). A *private use* is a dotted path of
jaxsusp below the top level with a part that starts with an underscore, reached by

- an import (``from jaxsusp.nonlinear._sde import x``, ``from jaxsusp.sweeps import _io``,
  ``import jaxsusp.a._b``), also inside a string of code run in a subprocess;
- an attribute of a name that a jaxsusp import bound (``runner._helper``);
- a string naming it (``monkeypatch.setattr("jaxsusp.sweeps._io.x", ...)``).

``jaxsusp._*`` itself, the top-level private helpers and modules (`jaxsusp._jit`,
`jaxsusp._units`, ...), are the package's shared infrastructure and usable anywhere, as in
`tests/test_package_layout.py`. The namedtuple methods (``_replace``, ``_asdict``, ...)
are public API despite their underscore.

Every other private use must be in `ALLOWED` (kept for a stated reason) or in `PENDING`
(to be made public or tested through the public API, in a module another piece of work
owns for now). Both lists only shrink: an entry that no longer matches a use fails too.
This file and `tests/test_package_layout.py` are not scanned: their toy packages name
private modules on purpose.
"""

from __future__ import annotations

import ast
import pathlib
import textwrap

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
SCANNED = ("tests", "benchmarks")
_TOYS = {pathlib.Path(__file__).name, "test_package_layout.py"}  # their toy packages
_NAMEDTUPLE = {"_replace", "_asdict", "_fields", "_make", "_field_defaults"}

# (file, private path) -> why the test keeps it.
ALLOWED = {
    (
        "tests/test_sweeps_no_overwrite.py",
        "jaxsusp.sweeps._distributed",
    ): "fault injection: an interrupt after the second Zarr block, mid-write; no public seam",
    (
        "tests/test_views_explorer_session.py",
        "jaxsusp.views.explorer._model",
    ): "fault injection (a FloatingPointError in the page's callback) and the explorer's "
    "on-disk cache of reference curves, which no public entry exposes",
    (
        "tests/test_views_explorer_session.py",
        "jaxsusp.views.explorer._program",
    ): "the explorer's program cache key follows the package source (its digest, uncached)",
    (
        "tests/test_nonlinear_reuse.py",
        "jaxsusp.nonlinear.band._sensitivity",
    ): "the lowered text of band_criterion's sensitivity program, read for host callbacks "
    "(jax < 0.11 keeps none in its persistent cache); band_criterion is a host loop, so no "
    "public function lowers that program",
}

# file -> private paths it still uses, each a kernel tested one by one against a reference,
# in a module that another piece of work owns this round (model/_roots.py, nonlinear/*,
# optimise/_common, _solve, minima, criteria/integrals.py). Make the name public there, or test it through the
# public entry point, then drop it here.
PENDING = {
    "tests/test_model_polynomials.py": ("jaxsusp.model._roots",),
    "tests/test_nonlinear_random_road.py": ("jaxsusp.nonlinear._sde",),
    "tests/test_nonlinear_road_contacts.py": (
        "jaxsusp.nonlinear._sde",
        "jaxsusp.nonlinear.random_road._road_system",
    ),
    "benchmarks/optimise.py": (
        "jaxsusp.optimise._common",
        "jaxsusp.optimise._solve",
    ),
}
_PENDING = {(f, u) for f, uses in PENDING.items() for u in uses}


def _private(path: str) -> str | None:
    """The dotted prefix of ``path`` up to its first private part below the top level, or None."""
    parts = path.split(".")
    if parts[0] != "jaxsusp":
        return None
    for i, part in enumerate(parts[2:], start=2):
        if part.startswith("_") and not part.startswith("__") and part not in _NAMEDTUPLE:
            return ".".join(parts[: i + 1])
    return None


def _uses(source: str) -> set[str]:
    """The private paths of jaxsusp that ``source`` reaches (see the module docstring)."""
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return set()
    found, bound = set(), {}
    for n in ast.walk(tree):
        if isinstance(n, ast.ImportFrom) and not n.level and (n.module or "").startswith("jaxsusp"):
            for a in n.names:
                full = f"{n.module}.{a.name}"
                bound[a.asname or a.name] = full
                found.add(_private(full))
        elif isinstance(n, ast.Import):
            for a in n.names:
                if a.name.split(".")[0] == "jaxsusp":
                    found.add(_private(a.name))
                    if a.asname:
                        bound[a.asname] = a.name
                    else:
                        bound["jaxsusp"] = "jaxsusp"
    for n in ast.walk(tree):
        if isinstance(n, ast.Attribute):
            chain, x = [n.attr], n.value
            while isinstance(x, ast.Attribute):
                chain.append(x.attr)
                x = x.value
            if isinstance(x, ast.Name) and x.id in bound:
                found.add(_private(".".join([bound[x.id], *reversed(chain)])))
        elif isinstance(n, ast.Constant) and isinstance(n.value, str):
            text = n.value.strip()
            if " " not in text and text.startswith("jaxsusp."):
                found.add(_private(text))
            elif "jaxsusp" in text and "import" in text:
                found |= _uses(textwrap.dedent(n.value))
    found.discard(None)
    return found


def _scan(root: pathlib.Path, dirs=SCANNED) -> set[tuple[str, str]]:
    return {
        (p.relative_to(root).as_posix(), use)
        for d in dirs
        for p in sorted((root / d).rglob("*.py"))
        if p.name not in _TOYS
        for use in _uses(p.read_text(encoding="utf-8"))
    }


FOUND = _scan(ROOT)


def test_no_private_jaxsusp_use_in_tests_beyond_the_lists():
    new = sorted(FOUND - set(ALLOWED) - _PENDING)
    assert not new, (
        "private jaxsusp names or modules used in tests/benchmarks (use the public API, make "
        "the thing public in its subpackage, or test it through its public entry point):\n"
        + "\n".join(f"{f}: {u}" for f, u in new)
    )


def test_the_lists_only_shrink():
    stale = sorted((set(ALLOWED) | _PENDING) - FOUND)
    assert not stale, "entries that no longer match a use; drop them:\n" + "\n".join(
        f"{f}: {u}" for f, u in stale
    )
    assert not set(ALLOWED) & _PENDING
    assert len(ALLOWED) <= 5, "the allow-list is for a few justified cases, not a backlog"


@pytest.mark.parametrize(
    ("source", "want"),
    [
        ("from jaxsusp.nonlinear._sde import foh", {"jaxsusp.nonlinear._sde"}),
        ("from jaxsusp.sweeps import _io, sweep", {"jaxsusp.sweeps._io"}),
        ("from jaxsusp.nonlinear.field import _cfg", {"jaxsusp.nonlinear.field._cfg"}),
        ("import jaxsusp.model._roots as r", {"jaxsusp.model._roots"}),
        ("from jaxsusp.sweeps import runner\nrunner._x()", {"jaxsusp.sweeps.runner._x"}),
        ("import jaxsusp\njaxsusp.optimise._kkt.f", {"jaxsusp.optimise._kkt"}),
        ("m.setattr('jaxsusp.sweeps._io.atomic_write', f)", {"jaxsusp.sweeps._io"}),
        (
            "code = '''\nfrom jaxsusp.views.explorer import _program\n'''",
            {"jaxsusp.views.explorer._program"},
        ),
        # the top level's private helpers are shared infrastructure; namedtuple methods public
        ("from jaxsusp._jit import lazy_jit\nfrom jaxsusp import _xarray", set()),
        ("import jaxsusp\njaxsusp._warn()\njaxsusp.Design(1, 2, 3, 4)._replace(eps1=2)", set()),
        ("from jaxsusp.model import DEFAULT\nDEFAULT._replace(eps1=2)", set()),
        ("from jaxsusp.sweeps import sweep, load_sweep", set()),
        ("import numpy as np\nnp._x", set()),
    ],
)
def test_the_scan_finds_each_kind_of_private_use(source, want):
    assert _uses(source) == want


def test_the_scan_reads_the_files(tmp_path):
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "test_a.py").write_text("from jaxsusp.sweeps import _io\n")
    (tmp_path / "tests" / "test_b.py").write_text("from jaxsusp import sweep\n")
    assert _scan(tmp_path, ("tests",)) == {("tests/test_a.py", "jaxsusp.sweeps._io")}
