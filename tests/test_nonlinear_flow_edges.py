"""ISO 6358 flow at the edges of its ranges: a rest pressure or temperature of exactly 0
is outside (0, inf), so it raises eagerly and is NaN under jit (the formula itself gives a
plausible 0.0 kg/s there, which must not leak out)."""

import jax
import numpy as np
import pytest

import jaxsusp.nonlinear as nl

ORIFICE = nl.Orifice(5e-9)


@pytest.mark.parametrize("name", ["P_0", "T_0"])
def test_zero_rest_state_is_refused_eagerly_and_nan_under_jit(name):
    with pytest.raises(ValueError, match=name):
        nl.iso6358_flow(3e5, 1e5, ORIFICE, **{name: 0.0})
    flow = jax.jit(lambda x: nl.iso6358_flow(3e5, 1e5, ORIFICE, **{name: x}))
    assert np.isfinite(flow(1e5 if name == "P_0" else 293.15))
    assert np.isnan(flow(0.0)), f"{name} = 0 under jit"
