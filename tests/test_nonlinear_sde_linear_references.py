"""The linear car's step-grid references at the edges: slow modes and long windows.

`road_step_bias` and `road_window_mean_square` solve their Stein and Lyapunov equations by
doubling (Smith's method, matrix products only). The sums must reach every mode however
slow: a nearly closed orifice (R = 1e9 Pa/(kg/s)) leaves an air mode that decays over
minutes, and a long window at a short step has 10^5 terms. References: SciPy's
`solve_discrete_lyapunov` / `solve_continuous_lyapunov` on the recurrence written again
here (first-order hold of the Wk filter from the block exponential, not by quadrature),
and the window's sum term by term.
"""

import math

import jax
import numpy as np
import pytest
import scipy.linalg as sl
from road_step_reference import step_bias

import jaxsusp
from jaxsusp.criteria import road_state_space
from jaxsusp.nonlinear import road_step_bias, road_window_mean_square

CAR = jaxsusp.QuarterCar.paper_table1()


@pytest.mark.parametrize("R, h", [(1e9, 1e-3), (1e8, 5e-4), (5.3e5, 4e-3)])
def test_step_bias_at_slow_modes_and_long_steps(R, h):
    a = np.asarray(road_state_space(CAR.design(R), CAR).a)
    if R >= 1e9:  # the case is the hard one: a mode that decays over minutes
        assert -np.max(np.linalg.eigvals(a).real) < 0.01
    got = np.asarray(road_step_bias(CAR, R, h))
    np.testing.assert_allclose(got, step_bias(CAR, R, h), rtol=1e-4, atol=1e-7)


def test_window_mean_over_a_long_window_of_a_slow_car():
    # 20 s after 5 s at 0.5 ms: 40,000 grid times, with a mode of time constant ~3 minutes.
    R, t_b, h, m = 1e9, 5.0, 5e-4, 40_000
    a, b, c = (np.asarray(x) for x in road_state_space(CAR.design(R), CAR))
    w = 0.5 * (2 * math.pi * 0.1) ** 2 * 256e-6 * 12.0  # class C at 12 m/s
    p_inf = sl.solve_continuous_lyapunov(a, -w * np.outer(b, b))
    phi, e = sl.expm(a * h), sl.expm(a * t_b)
    acc = np.zeros(4)
    for _ in range(m):  # E[y(t_k)^2] = c (P_inf - e^{A t_k} P_inf e^{A' t_k}) c'
        acc += np.einsum("ij,jk,ik->i", c, p_inf - e @ p_inf @ e.T, c)
        e = phi @ e
    got = road_window_mean_square(CAR, R, "C", 12.0, start=t_b, dt=h, n_times=m)
    np.testing.assert_allclose(np.asarray(got), acc / m, rtol=1e-7)


@pytest.mark.slow
def test_step_bias_is_reverse_differentiable():
    # The exponentials and Stein sums are loops of static length: jax.grad goes through.
    R, h = 4e6, 1e-3
    g = float(jax.grad(lambda r: road_step_bias(CAR, r, h)[1])(R))
    d = 1e-3 * R
    fd = (step_bias(CAR, R + d, h)[1] - step_bias(CAR, R - d, h)[1]) / (2 * d)
    assert g == pytest.approx(fd, rel=1e-3)
