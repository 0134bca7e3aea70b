"""jaxsusp.optimise.optimum_orifice: its start maps the linear optimum, its descent
lowers J written out from converged public periodic solves (`test_nonlinear_band.J_public`),
and the optimum beats its neighbours."""

import sys
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest
from tolerance import assert_close

sys.path.insert(0, str(Path(__file__).parent))
from test_nonlinear_band import CAR, F, J_public  # noqa: E402

from jaxsusp import nonlinear as nl  # noqa: E402
from jaxsusp.optimise import optimum_orifice  # noqa: E402


@pytest.mark.slow
def test_descent_lowers_the_criterion_and_maps_the_linear_optimum():
    band = jnp.linspace(0.5, 8.0, 16)
    o = optimum_orifice(CAR, 1e-3, band, "ride", max_iterations=3)
    assert o.iterations == 3 and not o.converged
    C0 = np.sqrt(o.C_secant * o.C_tangent)  # the documented start
    assert o.value < J_public(C0, 1e-3, "ride", band)
    R_sec = nl.secant_resistance(CAR, nl.Orifice(o.C_secant))
    R_tan = nl.tangent_resistance(CAR, nl.Orifice(o.C_tangent))
    assert_close(R_sec, o.R_F_linear, rtol=1e-12, what="secant map")
    assert_close(R_tan, o.R_F_linear, rtol=1e-12, what="tangent map")


@pytest.mark.slow
def test_optimum_is_a_minimum():
    """1 mm, 0.5-8 Hz: about 25 optax steps (C* = 109e-9 m³/(s Pa) in the benchmark)."""
    band = jnp.linspace(0.5, 8.0, 16)
    o = optimum_orifice(CAR, 1e-3, band, "ride")
    assert o.converged and not o.on_bound
    J0 = J_public(o.C, 1e-3, "ride", band)
    assert_close(o.value, J0, rtol=1e-6, what="J(C*)")
    for s in (0.97, 1.03):
        assert J_public(o.C * s, 1e-3, "ride", band) > J0


def test_invalid_inputs():
    for kw, match in [
        (dict(criterion="comfort"), "criterion"),
        (dict(C_bounds=(1e-8, 1e-9)), "C_bounds"),
        (dict(amplitude=0.0), "amplitude"),
    ]:
        args = dict(car=CAR, amplitude=1e-3, frequencies=F) | kw
        with pytest.raises(ValueError, match=match):
            optimum_orifice(**args)
