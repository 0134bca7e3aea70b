"""Global test configuration: float64 and the compilation cache, once per process, and how
pytest-xdist shares the suite between its workers.

The default run is parallel (``-n auto --dist loadgroup`` in pyproject's addopts). Every
worker points at the same on-disk compilation cache (`jaxsusp.enable_compilation_cache`:
``$JAXSUSP_CACHE_DIR`` or ``~/.cache/jaxsusp/xla``), so a program one worker compiles the
other loads. Concurrent use is safe: JAX writes each entry once under a key of its own,
and an entry read while another process writes it fails to load, with a warning, and is
compiled again; it is never run half-read.

Work units are derived from the layout, never from a list of file names (`_unit`):

- the test files of a concept whose tests call one another's compiled programs in
  process (``_SHARED``: model, criteria, nonlinear, optimise; ``tests/test_<concept>_*.py``)
  are one unit, with the doctests of ``jaxsusp/<concept>/``: a program is traced once per
  process even when the on-disk cache holds its compiled form (tracing, lowering and
  loading are about 40 % of a cold compile here), so each of them is traced once in the
  suite instead of once on each worker. These units come early in collection order, so
  the workers even out behind them;
- any other test file is one unit, so its module fixtures and the programs its tests trace
  stay in one process; a file whose name extends another's (``test_views_figures_output.py``
  extends ``test_views_figures.py``) joins that file's unit, as it calls the same programs;
- the doctests of any other ``jaxsusp/<sub>/<mod>.py`` join ``tests/test_<sub>_<mod>.py``
  where it exists (the same programs; those holding host callbacks cannot be shared on disk);
- a test marked ``alone`` (its work runs in subprocesses or notebook kernels of its own)
  is a unit of its own, and an explicit ``xdist_group`` mark names its unit.

The units that took longest in the last run (kept in pytest's cache) start first, so that
no worker is left with a long one at the end; without a cache, collection order.
``python -m pytest -n 0`` runs the suite serially in collection order.
"""

import pathlib

import jax
import pytest

jax.config.update("jax_enable_x64", True)

import jaxsusp  # noqa: E402  (after the float64 switch)

# Compiled programs are shared across test files, xdist workers, subprocesses and notebook kernels.
jaxsusp.enable_compilation_cache()

_TESTS = pathlib.Path(__file__).resolve().parent
_STEMS = sorted((p.stem for p in _TESTS.glob("test_*.py")), key=len)
# Concepts (tests/test_<concept>_*.py, jaxsusp/<concept>/) that are one work unit each. The
# package, sweeps and views files (subprocesses, servers, browsers, stores) are not: they
# share few programs, and units of their own keep the end of the run even.
_SHARED = ("model", "criteria", "nonlinear", "optimise")
_DURATIONS = "jaxsusp/test_seconds"  # pytest cache key: seconds per test in the last run


def _file_unit(path: str) -> str:
    """The unit of a test file or doctest module, from its path (see the module doc)."""
    p = pathlib.PurePosixPath(path)
    concept = p.parts[1] if p.parts[:1] == ("jaxsusp",) and len(p.parts) >= 3 else None
    if p.parts[:1] == ("tests",) and p.stem.startswith("test_"):
        concept = p.stem.split("_")[1]
    if concept in _SHARED:
        return f"tests/test_{concept}_*.py"
    if p.parts[:1] == ("jaxsusp",) and len(p.parts) == 3:  # jaxsusp/<sub>/<mod>.py
        stem = f"test_{p.parts[1]}_{p.stem}"
        if stem not in _STEMS:
            return path
    elif p.parts[:1] == ("tests",):
        stem = p.stem
    else:
        return path
    base = next((s for s in _STEMS if stem == s or stem.startswith(s + "_")), stem)
    return f"tests/{base}.py"


def _unit(item) -> str:
    """The xdist work unit of a collected test."""
    group = item.get_closest_marker("xdist_group")
    if group is not None:
        return group.args[0] if group.args else group.kwargs["name"]
    if item.get_closest_marker("alone") is not None:
        return item.nodeid
    return _file_unit(item.nodeid.split("::")[0])


_SECONDS: dict[str, float] = {}  # this run: seconds per test (setup, call and teardown)


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "alone: a work unit of its own (its work runs in its own subprocesses)"
    )


def pytest_collection_modifyitems(config, items):
    units = {item.nodeid: _unit(item) for item in items}
    for item in items:
        if item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(units[item.nodeid]))
    cache = getattr(config, "cache", None)
    if hasattr(config, "workerinput") and cache is not None:  # an xdist worker
        last = cache.get(_DURATIONS, {})
        total: dict[str, float] = {}
        for nodeid, unit in units.items():
            total[unit] = total.get(unit, 0.0) + last.get(nodeid, 0.0)
        items.sort(key=lambda item: -total[units[item.nodeid]])  # stable: ties keep order


def pytest_runtest_logreport(report):
    # In the controller (xdist forwards every worker's reports) or in a serial run.
    _SECONDS[report.nodeid] = _SECONDS.get(report.nodeid, 0.0) + report.duration


def pytest_sessionfinish(session, exitstatus):
    config = session.config
    cache = getattr(config, "cache", None)
    if hasattr(config, "workerinput") or cache is None or not _SECONDS:
        return
    known = cache.get(_DURATIONS, {})
    known.update(_SECONDS)  # a partial run keeps the other tests' last durations
    cache.set(_DURATIONS, known)
