"""equivalent_road_response differentiated in the car, the orifice and the speed at once.

Documented: "Gradients (`jax.grad`, `jax.jvp`) with respect to the car, the orifice and the
speed come from the implicit function theorem at the returned point". Here every leaf of
the car, of the orifice and the speed carries a tangent together (one `jax.jacfwd` over
all of them, so no parameter is a constant of the rule), and columns of that Jacobian are
checked against central differences of the function's values: the reference shares no
derivative code with the package (tests/test_nonlinear_equivalent_ift.py checks nine car
fields at once and one at a time).
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from tolerance import assert_close

import jaxsusp
from jaxsusp.nonlinear import Orifice, equivalent_road_response

CAR = jaxsusp.QuarterCar.paper_table1()
LEAVES, TREEDEF = jax.tree_util.tree_flatten((CAR, Orifice(2e-8), 18.0))
THETA = np.array([float(x) for x in LEAVES])


def _fields(theta):
    """(a_w, travel, log R_eq, mean travel) at the car, orifice and speed of `theta`."""
    car, orifice, speed = jax.tree_util.tree_unflatten(TREEDEF, list(theta))
    r = equivalent_road_response(car, orifice, "B", speed)
    return jnp.stack([r.acc_wk_rms, r.travel_rms, jnp.log(r.R_eq), r.mean_travel])


PICKS = ("[0].m_s", "[0].V_20", "[0].k_t", "[0].spring.alpha", "[1].C", "[1].b", "[2]")


def _names():
    paths = jax.tree_util.tree_flatten_with_path((CAR, Orifice(2e-8), 18.0))[0]
    return [jax.tree_util.keystr(p) for p, _ in paths]


@pytest.mark.slow
def test_the_jacobian_in_every_input_at_once_matches_central_differences():
    full = np.asarray(jax.jacfwd(_fields)(jnp.asarray(THETA)))  # (4, every leaf)
    assert full.shape == (4, THETA.size) and np.all(np.isfinite(full))
    names = _names()
    # the sprung mass, reservoir, tyre, the spring's area slope, the orifice's C and b,
    # and the speed
    picks = [names.index(n) for n in PICKS]
    for j in picks:
        h = 1e-4 * abs(THETA[j])
        e = np.eye(THETA.size)[j]
        fd = (np.asarray(_fields(THETA + h * e)) - np.asarray(_fields(THETA - h * e))) / (2 * h)
        # elasticities d f / d log theta_j (a step of 1e-4 relative: truncation ~1e-8)
        assert np.max(np.abs(fd * THETA[j])) > 1e-6, names[j]  # the input matters
        assert_close(
            full[:, j] * THETA[j], fd * THETA[j], rtol=1e-5, atol=1e-8, what=f"d/dlog {names[j]}"
        )
