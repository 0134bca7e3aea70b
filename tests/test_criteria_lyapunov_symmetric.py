"""`jaxsusp.criteria.lyapunov.lyapunov` (the symmetric solve) against SciPy."""

import numpy as np
import pytest
import scipy.linalg
from tolerance import assert_close

from jaxsusp.criteria.lyapunov import lyapunov


@pytest.mark.parametrize("n", [1, 5, 8])
def test_matches_scipy_on_random_hurwitz_matrices(n):
    rng = np.random.default_rng(n)
    a = rng.normal(size=(n, n))
    a -= (np.max(np.linalg.eigvals(a).real) + 0.5) * np.eye(n)  # Hurwitz
    b = rng.normal(size=(n, 2))
    q = b @ b.T
    ref = scipy.linalg.solve_continuous_lyapunov(a, -q)
    p = np.asarray(lyapunov(a, q))
    assert_close(p, ref, rtol=1e-10, atol=1e-12 * np.abs(ref).max(), what="P")
    assert np.array_equal(p, p.T)
