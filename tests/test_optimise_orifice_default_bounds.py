"""`optimum_orifice`'s default ``C_bounds`` is the documented (1e-9, 300e-9) m³/(s Pa).

A band whose linear optimum is a wide-open orifice (ride over 1.5-4 Hz: the linear
model's J falls all the way to the smallest resistance it tries) puts the start above
the upper bound, so the answer of the default call is the documented upper bound itself.
"""

import numpy as np
import pytest

import jaxsusp
from jaxsusp.optimise import optimum_orifice

CAR = jaxsusp.QuarterCar.paper_table1()
Z = 3e-3
BAND = np.linspace(1.5, 4.0, 6)
DOCUMENTED = (1e-9, 300e-9)


@pytest.mark.slow  # one band of periodic solves with gradients: 15-40 s here
def test_default_bounds_are_the_documented_ones():
    # the start only (no optax or Newton step): one band evaluation, at the start clipped
    # into the default bounds
    default = optimum_orifice(CAR, Z, BAND, "ride", max_iterations=0, max_newton=0)
    # the premise: the linear start lies above the documented upper bound
    assert min(default.C_secant, default.C_tangent) > 2 * DOCUMENTED[1]
    # exactly the documented bound (the optimiser returns the bound given, not exp(log))
    assert default.C == DOCUMENTED[1] and default.on_bound
    # J still falls towards a wider orifice there: a KKT point on the upper bound
    assert default.gradient < 0 and default.converged
