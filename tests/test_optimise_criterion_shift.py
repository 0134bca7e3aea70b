"""A criterion shifted by a constant has the same minimiser and the same certificate.

The optimisers accept any callable criterion (``f(design) -> scalar``), so a criterion
may be negative. Adding a constant K changes neither the argmin nor the gradient, and
the convergence test is relative to ``|value|`` (docs: ``|grad| <= 1e-8 |value|``): with
K = 2 f(optimum) the shifted value -f(optimum) has the same magnitude, so the shifted
problem must be certified at the same point. The invariance is the reference; it shares
no code with the solvers. The optax paths compile a heavier program (slow).
"""

import numpy as np
import pytest
from tolerance import assert_close

from jaxsusp.criteria import traced_squared_integrals
from jaxsusp.optimise import conventional_optimum, minima_line

EPS2 = [1.5, 3.0, 8.0]


def _u2(design):  # ∫ u² over r in [0, 20]: the ride criterion squared, positive
    return traced_squared_integrals(design, 0.0, 20.0).u2


REFINE = ["newton", pytest.param("optax", marks=pytest.mark.slow)]


@pytest.mark.parametrize("refine", REFINE)
def test_minima_line_of_a_negative_criterion(refine):
    ref = minima_line(0.15, 0.2, EPS2, _u2, refine=refine)
    assert bool(ref.converged.all()) and not bool(ref.on_bound.any())
    shift = 2.0 * float(np.max(ref.value))
    line = minima_line(0.15, 0.2, EPS2, lambda d: _u2(d) - shift, refine=refine)
    assert bool((line.value < 0).all())
    assert bool(line.converged.all()), "a negative criterion is certified like any other"
    assert not bool(line.on_bound.any())
    assert_close(line.eps4, ref.eps4, rtol=1e-6, what="same minimiser")
    assert_close(line.value, ref.value - shift, rtol=1e-10, what="value is the callable")


@pytest.mark.parametrize("refine", REFINE)
def test_conventional_optimum_of_a_negative_criterion(refine):
    ref = conventional_optimum(0.15, 0.2, _u2, refine=refine)
    assert bool(ref.converged) and not bool(ref.on_bound)
    shift = 2.0 * float(ref.value)
    opt = conventional_optimum(0.15, 0.2, lambda d: _u2(d) - shift, refine=refine)
    assert float(opt.value) < 0
    assert bool(opt.converged), "a negative criterion is certified like any other"
    assert_close(opt.xi, ref.xi, rtol=1e-6, what="same minimiser")
    assert_close(opt.value, ref.value - shift, rtol=1e-10, what="value is the callable")
