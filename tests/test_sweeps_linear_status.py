"""The linear sweeps' `status` (issue 27, "Failure is NaN everywhere"): a view of the values,
OK where U, Phi and gamma are finite and FAILED where a case is NaN."""

import dataclasses

import numpy as np

from jaxsusp import Status
from jaxsusp.sweeps import load_sweep, sweep


def test_status_is_ok_for_valid_designs_and_failed_where_a_case_is_nan(tmp_path):
    r = sweep({"eps4": [0.5, 1.0, 2.0]}, {"eps1": 0.15, "eps2": 3.0, "eps3": 0.2}, progress=False)
    assert r.status.shape == r.shape
    assert np.all(np.isfinite(r.U)) and np.all(r.status == Status.OK)
    nan_U = np.array(r.U, dtype=float)
    nan_U[1] = np.nan
    failed = dataclasses.replace(r, U=nan_U)
    np.testing.assert_array_equal(failed.status, [Status.OK, Status.FAILED, Status.OK])
    # the file keeps the values, and the status read back is the same view
    back = load_sweep(failed.save(tmp_path / "r.npz"))
    np.testing.assert_array_equal(back.status, failed.status)


def test_physical_sweep_status_follows_its_values():
    r = sweep({"V_20": [0.006, 0.012]}, {"R_F": 8e6}, progress=False)
    assert np.all(r.status == Status.OK)
    gamma = np.array(r.gamma, dtype=float)
    gamma[0] = np.nan
    np.testing.assert_array_equal(
        dataclasses.replace(r, gamma=gamma).status, [Status.FAILED, Status.OK]
    )
