"""The step's bias of simulate_road, computed exactly for the linear car.

ShARK on a linear SDE is a linear recurrence, so the stationary covariance of the
discrete scheme (with the Wk filter's step on the sampled acceleration) solves a Stein
equation: `road_step_bias` gives the step's bias of every RMS value exactly. References:
one ShARK step of `diffrax.ShARK` on the linear car against the recurrence's ``M x +
va W + vb H``, and SciPy's `solve_discrete_lyapunov` / `solve_continuous_lyapunov` with
the recurrence written again here.
"""

import diffrax
import jax.numpy as jnp
import numpy as np
import pytest
from brownian_reference import TabulatedBrownian
from road_step_reference import foh_quadrature, shark_recurrence, step_bias

import jaxsusp
from jaxsusp.criteria import road_state_space
from jaxsusp.nonlinear import road_step_bias

CAR = jaxsusp.QuarterCar.paper_table1()


def test_one_shark_step_is_the_recurrence():
    a, b, _ = (np.asarray(x) for x in road_state_space(CAR.design(2e6), CAR))
    A, g = a[:5, :5], 0.01 * b[:5]
    h, W, H = 2e-3, 0.03, -0.011
    x0 = np.array([0.01, -0.003, 0.002, 0.1, -0.4])
    grid = jnp.array([0.0, h])
    bm = TabulatedBrownian(grid, jnp.array([W]), jnp.array([H]))
    terms = diffrax.MultiTerm(
        diffrax.ODETerm(lambda t, y, _: jnp.asarray(A) @ y),
        diffrax.ControlTerm(lambda t, y, _: jnp.asarray(g), bm),
    )
    sol = diffrax.diffeqsolve(
        terms, diffrax.ShARK(), 0.0, h, h, jnp.asarray(x0), saveat=diffrax.SaveAt(t1=True)
    )
    M, va, vb = shark_recurrence(A, g, h)
    np.testing.assert_allclose(np.asarray(sol.ys[-1]), M @ x0 + va * W + vb * H, rtol=1e-12)


@pytest.mark.parametrize("R", [5.3e5, 4e6, 1.6e7])
def test_step_bias_against_scipy(R):
    h = 2e-3
    got = np.asarray(road_step_bias(CAR, R, h))
    np.testing.assert_allclose(got, step_bias(CAR, R, h, foh=foh_quadrature), rtol=1e-4, atol=1e-7)


def test_default_step_is_fine_for_ordinary_orifices():
    # 2 ms: below 0.15 % on every RMS value up to R = 4e6 Pa/(kg/s); a stiff (nearly closed)
    # orifice needs shorter steps, as the result's step_bias says.
    for R, bound in ((5.3e5, 1.5e-3), (4e6, 1.5e-3), (1.6e7, 1e-2)):
        b = np.asarray(road_step_bias(CAR, R, 2e-3))
        assert b.shape == (4,) and np.max(np.abs(b)) < bound, (R, b)
    b1 = road_step_bias(CAR, 1.6e7, 1e-3)
    assert float(jnp.max(jnp.abs(b1))) < 1.5e-3


@pytest.mark.parametrize(
    "R, h, match", [(-1.0, 2e-3, "resistance"), (4e6, 0.0, "dt"), (4e6, np.nan, "dt")]
)
def test_bad_step_bias_input_raises(R, h, match):
    with pytest.raises(ValueError, match=match):
        road_step_bias(CAR, R, h)
