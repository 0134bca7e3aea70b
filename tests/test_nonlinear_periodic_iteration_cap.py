"""frequency_response's shooting counts Newton iterations and stops at ``max_periods``.

Documented: ``periods`` "counts Newton iterations (each integrates one period with its
tangents)" and ``max_periods`` is the "cap on the periods integrated"; a case that does
not converge within it is MAX_ITERATIONS with its last iterate. So a case that converges
in p iterations under the default cap of 12 reports periods = p; capped at m < p it stops
after exactly m iterations (periods = m, not converged, finite values); capped at p it is
the same solve, bit for bit. The case is the one of
`test_nonlinear_periodic.py::test_not_converged_is_reported` (the same compiled programs:
the cap is an input of them, not a constant); slow, as its compile takes over a minute on
an empty cache here.
"""

import numpy as np
import pytest

import jaxsusp
from jaxsusp import nonlinear as nl

CAR = jaxsusp.QuarterCar()
ARGS = (CAR, nl.Orifice(30e-9), 4e-3, 5.5)


@pytest.mark.slow  # the shooting programs: about 70 s with an empty cache here
def test_max_periods_caps_the_newton_iterations_counted_in_periods():
    free = nl.frequency_response(*ARGS, start="rest")
    p = int(free.periods)
    assert bool(free.converged) and int(free.status) == jaxsusp.Status.OK
    assert 3 <= p <= 12, p  # from rest it takes several iterations, within the default cap
    for m in (3, p - 1):  # (a cap of 2: test_not_converged_is_reported)
        capped = nl.frequency_response(*ARGS, start="rest", max_periods=m)
        assert int(capped.periods) == m, (m, int(capped.periods))
        assert not bool(capped.converged) and int(capped.status) == jaxsusp.Status.MAX_ITERATIONS
        assert np.isfinite(float(capped.z_s)) and np.isfinite(float(capped.travel))
    exact = nl.frequency_response(*ARGS, start="rest", max_periods=p)
    assert int(exact.periods) == p and bool(exact.converged)
    for name in ("z_s", "z_u", "travel", "tyre_force", "phase_z_s"):
        assert float(getattr(exact, name)) == float(getattr(free, name)), name
