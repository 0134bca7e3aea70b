"""The criteria that other subpackages trace into their own programs (sweeps, optimisers):
`traced_rms` and `traced_squared_integrals` give what `rms` and `squared_integrals` give,
under jit and vmap, and NaN for an invalid design."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from reference import rms_ref, transfer_polys
from tolerance import assert_close

import jaxsusp
from jaxsusp.criteria import traced_rms, traced_squared_integrals

DESIGNS = np.array([[0.15, 5.18, 0.2, 1.8], [0.1, 1.5, 0.4, 0.2], [0.3, 10.0, 0.1, 8.0]])


def test_traced_rms_of_a_batch_is_rms_and_quad():
    d = jaxsusp.Design(*DESIGNS.T)
    got = jax.jit(lambda d: traced_rms(d, 0.0, 20.0))(d)
    want = jaxsusp.rms(d, (0.0, 20.0))
    for a, b in zip(got, want):
        assert_close(a, b, rtol=1e-12)
    ref = np.array([rms_ref(transfer_polys(*row)) for row in DESIGNS])
    assert_close(np.stack(got, axis=-1), ref, rtol=1e-8, what="quad")


def test_traced_squared_integrals_vmapped_is_squared_integrals():
    d = jaxsusp.Design(*(jnp.asarray(c) for c in DESIGNS.T))
    got = jax.vmap(lambda d: traced_squared_integrals(d, 0.3, 7.5))(d)
    want = jaxsusp.squared_integrals(jaxsusp.Design(*DESIGNS.T), (0.3, 7.5))
    for a, b in zip(got, want):
        assert_close(a, b, rtol=1e-12)


@pytest.mark.parametrize("fn", [traced_rms, traced_squared_integrals])
def test_an_invalid_design_or_range_is_nan(fn):
    bad = jax.jit(lambda e2, r2: fn(jaxsusp.Design(0.15, e2, 0.2, 1.0), 0.0, r2))
    for e2, r2 in ((0.5, 20.0), (3.0, -1.0)):
        assert all(np.isnan(float(x)) for x in bad(e2, r2))
    assert all(np.isfinite(float(x)) for x in bad(3.0, 20.0))
