"""simulate at its step cap: the failure is flagged in the result, never raised.

Documented (`jaxsusp.nonlinear.simulate`): the solver runs with ``throw=False``, and "a
failed case is flagged"; ``max_steps`` is the "solver step cap". A 1 s step response
needs far more than 8 adaptive Dopri8 steps at rtol = atol = 1e-10, so with
``max_steps=8`` the call must return, with ``result`` max_steps_reached and ``ok``
False, not raise. The same call with the default cap is ok (the module's doctest). About
7 s with an empty compilation cache (max_steps sizes the solver's buffers: its own program).
"""

import diffrax
import numpy as np

import jaxsusp
from jaxsusp.nonlinear import Orifice, simulate, step


def test_the_step_cap_is_reported_not_raised():
    sim = simulate(jaxsusp.QuarterCar(), Orifice(5e-9), step(0.01), 1.0, n_save=41, max_steps=8)
    assert not bool(sim.ok)
    assert bool(sim.result == diffrax.RESULTS.max_steps_reached)
    assert np.asarray(sim.ts).shape == (41,)
