"""A nonlinear sweep stores each case's `jaxsusp.Status`, in memory, ``.npz`` and Zarr.

10 cm at 8 Hz collapses the Table 1 car's spring (no periodic state: FAILED, NaN in
every value) while 2 mm beside it is periodic (OK); a tolerance no shooting can meet
within two iterations leaves a finite last iterate that is not certified
(MAX_ITERATIONS). ``converged`` is the view ``status == OK`` of every store, and the
status is the direct `frequency_response` call's.
"""

import json

import numpy as np
import pytest

from jaxsusp import QuarterCar, Status
from jaxsusp.nonlinear import Orifice, frequency_response
from jaxsusp.sweeps import load_sweep, run_spec, sweep

AMPLITUDES = [2e-3, 0.1]
FIXED = {"C": 20e-9, "frequency": 8.0}
SPEC = {"axes": {"amplitude": AMPLITUDES}, "fixed": FIXED, "options": {"model": "nonlinear"}}
VALUES = ("z_s", "z_u", "travel", "tyre_force")
WANT = [Status.OK, Status.FAILED]


def _check(r, want=WANT):
    status = np.asarray(r.status)
    assert np.issubdtype(status.dtype, np.integer), status.dtype
    np.testing.assert_array_equal(status, want)
    np.testing.assert_array_equal(np.asarray(r.converged, bool), Status.is_ok(status))
    failed = Status.is_failed(status)
    for name in VALUES:
        v = np.asarray(getattr(r, name))
        assert np.all(np.isnan(v[failed])) and np.all(np.isfinite(v[~failed])), (name, v)


def test_failed_and_ok_cases_in_memory_npz_and_zarr(tmp_path):
    xr = pytest.importorskip("xarray")
    r = sweep({"amplitude": AMPLITUDES}, FIXED, model="nonlinear", progress=False)
    _check(r)
    # the status of the direct call on the same cases (its default tol is the sweep's 1e-4)
    fr = frequency_response(
        QuarterCar(), Orifice(20e-9), np.array(AMPLITUDES), 8.0, tol=1e-4, max_periods=200
    )
    np.testing.assert_array_equal(np.asarray(fr.status), WANT)

    npz = run_spec(SPEC, tmp_path / "s.npz", progress=False)
    _check(npz.result)
    _check(load_sweep(tmp_path / "s.npz"))
    zarr = run_spec(SPEC, tmp_path / "s.zarr", progress=False)
    _check(zarr.result)
    _check(load_sweep(tmp_path / "s.zarr"))
    for ds in (load_sweep(tmp_path / "s.npz").to_xarray(), xr.open_zarr(tmp_path / "s.zarr")):
        assert ds.status.dims == ("amplitude",)
        np.testing.assert_array_equal(ds.status.values, WANT)
        assert ds.status.attrs["units"] == "1"
        assert list(ds.status.attrs["flag_values"]) == [int(s) for s in Status]
        assert ds.status.attrs["flag_meanings"].split() == [s.name for s in Status]


def test_not_certified_is_told_from_failed():
    """Two Newton iterations cannot meet tol = 1e-12: the 2 mm case keeps finite values
    with MAX_ITERATIONS, the 10 cm case is still FAILED."""
    r = sweep(
        {"amplitude": AMPLITUDES},
        FIXED,
        model="nonlinear",
        options={"tol": 1e-12, "max_periods": 2},
        progress=False,
    )
    _check(r, [Status.MAX_ITERATIONS, Status.FAILED])


def test_a_file_written_before_status_reads_with_status_derived(tmp_path):
    """An ``.npz`` without the status array (written by 0.2 and earlier) still loads:
    FAILED where the values are NaN, OK where converged, else MAX_ITERATIONS."""
    r = sweep({"amplitude": AMPLITUDES}, FIXED, model="nonlinear", progress=False)
    p = r.save(tmp_path / "new.npz")
    with np.load(p) as data:
        arrays = {k: data[k] for k in data.files if k != "status"}
    np.savez(tmp_path / "old.npz", **arrays)
    old = load_sweep(tmp_path / "old.npz")
    _check(old)
    assert json.loads(str(arrays["metadata"]))["spec_digest"] == old.metadata["spec_digest"]
