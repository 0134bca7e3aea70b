"""equivalent_road_response's implicit-function rule: its two ways of taking F_p p'.

With at most `_FD_ELEMENTS` (8) parameter elements carrying a tangent the rule takes F_p
by central differences; with more, by forward mode. The two must give the same
derivatives: a Jacobian in nine car fields at once (forward mode) against the same
columns taken one field at a time (differences), and both against central differences
of the function itself.
"""

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from tolerance import assert_close

import jaxsusp
from jaxsusp.nonlinear import Orifice, equivalent_road_response

CAR = jaxsusp.QuarterCar.paper_table1()
NAMES = ("V_20", "m_s", "m_u", "k_t", "P_A", "T_0", "n", "g", "h_0")
THETA = np.array([float(getattr(CAR, k)) for k in NAMES])


def _fields(theta):
    """(a_w, travel, log R_eq, mean travel) with the car's fields NAMES set to theta (a
    sequence: a field given as a number carries no tangent)."""
    car = eqx.tree_at(lambda c: [getattr(c, k) for k in NAMES], CAR, list(theta))
    r = equivalent_road_response(car, Orifice(2e-8), "B", 18.0)
    return jnp.stack([r.acc_wk_rms, r.travel_rms, jnp.log(r.R_eq), r.mean_travel])


@pytest.mark.slow
def test_forward_mode_and_differenced_F_p_agree():
    full = np.asarray(jax.jacfwd(_fields)(THETA))  # nine tangent elements: forward mode
    assert np.all(np.isfinite(full))
    for j in (0, 8):  # one element each: F_p by differences

        def only(t, j=j):  # field j traced, the others plain numbers
            return _fields([t if i == j else float(v) for i, v in enumerate(THETA)])

        one = jax.jacfwd(only)(float(THETA[j]))
        # Elasticities d f / d log theta_j: a difference step of 1e-5 relative leaves a
        # round-off of about 1e-10 in them, whatever the size of the derivative.
        el, el_full = np.asarray(one) * THETA[j], full[:, j] * THETA[j]
        assert_close(el, el_full, rtol=1e-7, atol=1e-9, what=f"d/dlog {NAMES[j]}")
        h = 1e-4 * abs(THETA[j])
        fd = (np.asarray(_fields(THETA + h * np.eye(9)[j]))
              - np.asarray(_fields(THETA - h * np.eye(9)[j]))) / (2 * h)  # fmt: skip
        assert_close(
            el_full, fd * THETA[j], rtol=1e-5, atol=1e-8, what=f"central d/dlog {NAMES[j]}"
        )
