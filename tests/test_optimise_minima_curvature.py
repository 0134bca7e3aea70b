"""The curvature a line of minima reports, against quad.

``MinimaLine.curvature`` is d²U/d(log eps4)² at the minimiser (a central difference of
the exact gradient inside the solver). The reference shares no code with it: U(t) =
sqrt(∫ |u|² dr / (r2 - r1)) by SciPy quad (split at the resonances, epsrel 1e-12), and a
Richardson-extrapolated second difference in t = log eps4 (steps 1e-2 and 2e-2:
truncation ~1e-8, rounding ~1e-8 relative).
"""

import math

import numpy as np
import pytest
from test_optimise_pareto_alternatives import squared_integral
from tolerance import assert_close

from jaxsusp.optimise import minima_line

EPS2 = [1.05, 2.0, 5.0, 20.0]  # the shape of tests/test_optimise_minima_line.py: one program


def _ride(e1, e2, e3, t):
    return math.sqrt(squared_integral(e1, e2, e3, math.exp(t), "u") / 20.0)


def _second_difference(f, t, h):
    return (f(t + h) - 2.0 * f(t) + f(t - h)) / h**2


@pytest.mark.parametrize("eps1, eps3", [(0.15, 0.2), (0.3, 0.05)])
def test_curvature_of_the_ride_line_matches_quad(eps1, eps3):
    line = minima_line(eps1, eps3, EPS2, "ride")
    assert bool(line.converged.all()) and not bool(line.on_bound.any())
    for k, e2 in enumerate(EPS2):
        t = math.log(float(line.eps4[k]))
        f = lambda s, e2=e2: _ride(eps1, e2, eps3, s)  # noqa: E731
        assert_close(line.value[k], f(t), rtol=1e-9, what=f"U at eps2 = {e2}")
        d1, d2 = _second_difference(f, t, 1e-2), _second_difference(f, t, 2e-2)
        ref = (4.0 * d1 - d2) / 3.0
        assert ref > 0
        assert_close(line.curvature[k], ref, rtol=1e-5, what=f"curvature at eps2 = {e2}")
        assert np.isfinite(float(line.grad[k]))
