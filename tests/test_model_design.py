"""The design's helpers that other subpackages use: `broadcast_design`, and the roots
traced into a caller's program (`traced_poly_roots`), against NumPy."""

import jax
import numpy as np
import pytest
from tolerance import assert_close

import jaxsusp
from jaxsusp.model.design import broadcast_design, check_design
from jaxsusp.model.polynomials import WIDE_BATCH, polynomials, traced_poly_roots


def test_broadcast_design_flattens_the_broadcast_fields():
    d = jaxsusp.Design(0.15, np.array([[3.0], [4.0]]), 0.2, np.array([0.5, 1.0, 2.0]))
    flat, shape = broadcast_design(d)
    assert shape == (2, 3)
    for name in ("eps1", "eps2", "eps3", "eps4"):
        want = np.broadcast_to(np.asarray(getattr(d, name)), shape).reshape(-1)
        np.testing.assert_array_equal(getattr(flat, name), want)


@pytest.mark.parametrize("method", ["iterate", "eig", "auto"])
def test_traced_poly_roots_are_numpys_roots_under_jit_and_vmap(method):
    e4 = np.array([0.05, 1.0, 20.0])
    q = polynomials(check_design(jaxsusp.Design(0.15, 3.0, 0.2, e4)))[0].T  # (3, 6)
    got = jax.jit(jax.vmap(lambda c: traced_poly_roots(c, method)))(q)
    for row, z in zip(np.asarray(q), np.asarray(got)):
        want = np.roots(row[::-1])
        assert_close(np.sort_complex(z), np.sort_complex(want), rtol=1e-10, what=method)
    assert WIDE_BATCH > len(e4)  # "auto" took the eigenvalues here


def test_traced_poly_roots_names_its_methods():
    with pytest.raises(ValueError, match="method must be 'iterate', 'eig' or 'auto'"):
        traced_poly_roots(np.array([2.0, 3.0, 1.0]), "bairstow")
