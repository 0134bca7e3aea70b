"""Global test configuration: float64 and the compilation cache, once per process, and how
pytest-xdist shares the suite between its workers.

The default run is parallel (``-n auto --dist loadgroup`` in pyproject's addopts). Every
worker points at the same on-disk compilation cache (`jaxsusp.enable_compilation_cache`:
``$JAXSUSP_CACHE_DIR`` or ``~/.cache/jaxsusp/xla``), so a program one worker compiles the
other loads. Concurrent use is safe: JAX writes each entry once under a key of its own,
and an entry read while another process writes it fails to load, with a warning, and is
compiled again; it is never run half-read.

Each test file is one xdist work unit, so its module fixtures and the programs its tests
trace stay in one process. Files that call the same jitted programs with the same static
arguments and shapes form one unit (`_FAMILIES`), and tests whose work happens in their own
subprocesses or notebook kernels are units of their own (`_ALONE`). The units known to take
longest start first (`_LONGEST_FIRST`), so that no worker is left with a long one at the
end. ``python -m pytest -n 0`` runs the suite serially in collection order.
"""

import jax
import pytest

jax.config.update("jax_enable_x64", True)

import jaxsusp  # noqa: E402  (after the float64 switch)

# Compiled programs are shared across test files, xdist workers, subprocesses and notebook kernels.
jaxsusp.enable_compilation_cache()

# Files that compile the same programs: design_hardware with the same static setting
# (road class, objective, levelled) and the same batch shapes in all three; simulate and
# random_road below.
_FAMILIES = {
    "tests/test_optimise_hardware_design.py": "design_hardware",
    "tests/test_optimise_hardware_design_restarts.py": "design_hardware",
    "tests/test_optimise_hardware_design_unlevelled.py": "design_hardware",
    # the doctests run the tests' simulation and random-road programs (these hold host
    # callbacks, so the on-disk cache cannot share them between workers)
    "tests/test_nonlinear_simulate.py": "simulate",
    "tests/test_nonlinear_flow_and_inputs.py": "simulate",
    "jaxsusp/nonlinear/simulate.py": "simulate",
    "tests/test_nonlinear_random_road.py": "random_road",
    "jaxsusp/nonlinear/random_road.py": "random_road",
}

# Node-id prefixes of tests that are one work unit each (their work is in subprocesses
# or kernels of their own, and they share nothing in-process with their neighbours).
_ALONE = (
    "tests/test_package_notebooks.py::test_notebook_runs_and_shows_its_plots",
    "tests/test_package_no_deadlock.py::test_",
)

# Work units by decreasing duration (an empty-cache run with `--durations=0 --junitxml`, summed
# per unit); the rest follow in collection order.
_LONGEST_FIRST = (
    "tests/test_views_figures.py",
    "tests/test_criteria_rms.py",
    "simulate",
    "design_hardware",
    "tests/test_package_no_deadlock.py::test_new_users_study_loop_finishes",
    "tests/test_sweeps_distributed.py",
    "tests/test_nonlinear_cacheable.py",
    "tests/test_package_input_errors.py",
    "tests/test_package_first_call_notice.py",
    "tests/test_nonlinear_optimum.py",
    "tests/test_package_properties.py",
    "random_road",
    "tests/test_optimise_studies.py",
    "tests/test_views_explorer_session.py",
    "tests/test_model_roots.py",
    "tests/test_nonlinear_contacts.py",
    "tests/test_nonlinear_tabulated_spring.py",
    "tests/test_criteria_road.py",
    "tests/test_model_polynomials.py",
    "tests/test_package_notebooks.py::test_notebook_runs_and_shows_its_plots[05_nonlinear_vs_linear]",
    "tests/test_package_notebooks.py::test_notebook_runs_and_shows_its_plots[07_datasheet_to_hardware]",
    "tests/test_views_explorer_browser.py",
    "tests/test_sweeps_run.py",
    "tests/test_package_no_deadlock.py::test_two_batched_solves_do_not_deadlock",
    "tests/test_package_notebooks.py::test_notebook_runs_and_shows_its_plots[04_ride_and_handling]",
    "tests/test_nonlinear_flow_and_inputs.py",
    "tests/test_optimise_minima_line.py",
    "tests/test_sweeps_si.py",
    "tests/test_package_notebooks.py::test_notebook_runs_and_shows_its_plots[01_linear_model]",
    "tests/test_package_notebooks.py::test_notebook_runs_and_shows_its_plots[02_ride_optimisation]",
)


def _unit(item) -> str:
    """The xdist work unit of a collected test: its family, itself, or its file."""
    path = item.nodeid.split("::")[0]
    if path in _FAMILIES:
        return _FAMILIES[path]
    if item.nodeid.startswith(_ALONE):
        return item.nodeid
    return path


def pytest_collection_modifyitems(config, items):
    rank = {name: k for k, name in enumerate(_LONGEST_FIRST)}
    for item in items:
        if not any(item.iter_markers("xdist_group")):  # an explicit group wins
            item.add_marker(pytest.mark.xdist_group(_unit(item)))
    if hasattr(config, "workerinput"):  # an xdist worker: the longest units first
        items.sort(key=lambda item: rank.get(_unit(item), len(rank)))
