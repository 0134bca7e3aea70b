"""Failure is NaN in the optimisers' results too (issue 27): a criterion that is NaN
everywhere gives status FAILED, and then every value field of that point is NaN, never
a plausible number (the front's U and Phi, or a "0 % improvement")."""

import jax.numpy as jnp
import numpy as np
import pytest

import jaxsusp
from jaxsusp import Status
from jaxsusp.optimise import alternatives, conventional_optimum, minima_line, pareto_front


def _nan_criterion(d):
    return jnp.nan * d.eps4


def _nan_everywhere(*arrays):
    for a in arrays:
        a = np.asarray(a, dtype=np.float64)
        assert np.all(np.isnan(a)), a


def test_a_failed_pareto_front_is_nan_in_every_value():
    front = pareto_front(0.15, 0.2, _nan_criterion, n=3, n_grid=5)
    assert np.all(np.asarray(front.status) == Status.FAILED)
    assert not np.any(np.asarray(front.converged))
    _nan_everywhere(front.eps2, front.eps4, front.U, front.Phi, front.gamma, front.value)
    _nan_everywhere(front.multiplier)
    assert np.all(np.isfinite(np.asarray(front.level)))  # the levels asked for, not values


def test_failed_alternatives_are_nan_and_claim_no_improvement():
    alt = alternatives(jaxsusp.Design(0.15, 5.18, 0.2, 1.8), _nan_criterion, n_grid=5)
    assert np.all(np.asarray(alt.status) == Status.FAILED)
    _nan_everywhere(alt.same_objective.eps2, alt.same_objective.eps4)
    _nan_everywhere(alt.same_Phi.eps2, alt.same_Phi.eps4)
    _nan_everywhere(*(np.asarray(x)[1:] for x in alt.rms), np.asarray(alt.value)[1:])
    _nan_everywhere(alt.Phi_improvement, alt.value_improvement)
    # Point 1 is the design given: its RMS values are the model's, whatever the criterion.
    assert all(np.isfinite(np.asarray(x)[0]) for x in alt.rms)


@pytest.mark.parametrize("which", ["minima_line", "conventional_optimum"])
def test_the_one_dimensional_optimisers_fail_to_nan(which):
    if which == "minima_line":
        r = minima_line(0.15, 0.2, np.array([3.0, 5.0]), _nan_criterion)
        fields = (r.eps4, r.U, r.Phi, r.gamma, r.value, r.grad, r.curvature)
    else:
        r = conventional_optimum(0.15, 0.2, lambda d: jnp.nan * d.xi)
        fields = (r.xi, r.U, r.Phi, r.gamma, r.value, r.grad)
    assert np.all(np.asarray(r.status) == Status.FAILED)
    assert not np.any(np.asarray(r.converged))
    _nan_everywhere(*fields)
