"""pareto_front: its line of minima is certified the same for a scaled criterion, and
its default eps4 box starts at the documented 0.01.

References: invariance (a criterion times a constant c > 0 has the same minimisers; the
convergence test is relative to the criterion, docs: ``|grad| <= 1e-8 |value|`` and
curvature above the difference Hessian's error, both scale with c), and the signature's
default ``eps4_bounds=(0.01, 50.0)``: a criterion increasing in eps4 at every eps2 has
its line of minima on that lower bound.
"""

import jax.numpy as jnp
import numpy as np
import pytest
from tolerance import assert_close

from jaxsusp.criteria import traced_squared_integrals
from jaxsusp.optimise import pareto_front

SMALL = dict(n=3, n_grid=8)


def _u2(design):  # ∫ u² over r in [0, 20]: the ride criterion squared
    return traced_squared_integrals(design, 0.0, 20.0).u2


@pytest.mark.slow
def test_a_scaled_criterion_has_the_same_certified_line_of_minima():
    ref = pareto_front(0.15, 0.2, _u2, **SMALL).line
    assert bool(np.all(ref.converged)) and not bool(np.any(ref.on_bound))
    scaled = pareto_front(0.15, 0.2, lambda d: 1e-10 * _u2(d), **SMALL).line
    assert bool(np.all(scaled.converged)), "the certificate is relative to the criterion"
    assert_close(scaled.eps4, ref.eps4, rtol=1e-6, what="same minimisers")
    assert_close(scaled.value, 1e-10 * ref.value, rtol=1e-10, what="value is the callable")


def _rising_in_eps4(d):
    return d.eps4 * (1.0 + jnp.log(d.eps2 - 1.0) ** 2)


@pytest.mark.slow
def test_the_default_eps4_box_starts_at_one_hundredth():
    line = pareto_front(0.15, 0.2, _rising_in_eps4, **SMALL).line
    assert_close(line.eps4, 0.01, rtol=1e-12, what="eps4 on the default lower bound")
    assert bool(np.all(line.on_bound)) and bool(np.all(line.converged))
