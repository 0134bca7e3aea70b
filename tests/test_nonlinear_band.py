"""jaxsusp.nonlinear.band_criterion, the criterion `jaxsusp.optimise.optimum_orifice`
minimises: J against J written out here from converged public periodic solves
(`frequency_response`), and its implicit-function gradient against their central
differences."""

import jax.numpy as jnp
import numpy as np
import pytest
from tolerance import assert_close

import jaxsusp
from jaxsusp import Status
from jaxsusp import nonlinear as nl

CAR = jaxsusp.QuarterCar()
F = jnp.array([1.0, 2.0, 3.5, 6.0])


def J_public(C, Z, name, f=F):
    """The criterion written out here from converged public solves."""
    fr = nl.frequency_response(
        CAR, nl.Orifice(C), Z, f, tol=1e-8, rtol=1e-10, atol=1e-10, max_periods=40
    )
    assert bool(np.all(fr.converged))
    r = 2 * np.pi * np.asarray(f) / float(CAR.omega_s)
    q = {"ride": r**2 * fr.z_s, "travel": fr.travel, "handling": fr.tyre_force}[name]
    return float(np.sqrt(np.mean(np.asarray(q) ** 2)))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ride", "handling"])
def test_gradient_matches_central_differences(name):
    theta, h, Z = np.log(15e-9), 3e-3, 2e-3
    J, g, status = nl.band_criterion(CAR, nl.Orifice(np.exp(theta)), Z, F, name)
    assert status == Status.OK
    assert_close(J, J_public(15e-9, Z, name), rtol=1e-6, what="J")
    fd = (J_public(np.exp(theta + h), Z, name) - J_public(np.exp(theta - h), Z, name)) / (2 * h)
    assert abs(fd) > 1e-3  # not at a stationary point
    assert_close(g, fd, rtol=1e-4, what=f"dJ/dlog C, {name}")


def test_invalid_inputs():
    for kw, match in [
        (dict(criterion="comfort"), "criterion"),
        (dict(amplitude=-1e-3), "amplitude"),
        (dict(frequencies=[1.0, 0.0]), "frequencies"),
        (dict(orifice=nl.Orifice(np.array([1e-8, 2e-8]))), "one orifice"),
    ]:
        args = dict(car=CAR, orifice=nl.Orifice(1e-8), amplitude=1e-3, frequencies=F) | kw
        with pytest.raises(ValueError, match=match):
            nl.band_criterion(**args)
