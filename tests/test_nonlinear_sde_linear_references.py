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

import jaxsusp
from jaxsusp.criteria import road_state_space, wk_state_space
from jaxsusp.nonlinear import road_step_bias, road_window_mean_square

CAR = jaxsusp.QuarterCar.paper_table1()


def _foh(a, b, h):
    """x(t + h) = Phi x + G0 u(t) + G1 u(t + h) for u linear over the step (Van Loan)."""
    n = a.shape[0]
    m = np.zeros((n + 2, n + 2))
    m[:n, :n], m[:n, n], m[n, n + 1] = a * h, b * h, 1.0
    e = sl.expm(m)
    return e[:n, :n], e[:n, n] - e[:n, n + 1], e[:n, n + 1]


def _bias(R, h):
    a, b, c = (np.asarray(x) for x in road_state_space(CAR.design(R), CAR))
    aw, bw, cw, dw = (np.asarray(x) for x in wk_state_space())
    n = aw.shape[0]
    Phi, G0, G1 = _foh(aw, bw, h)
    A, g = a[:5, :5], b[:5]
    M = np.eye(5) + h * A + 0.5 * h * h * A @ A
    va, vb = g + 0.5 * h * A @ g, h * A @ g + 0.5 * h * h * A @ A @ g
    q = h * np.outer(va, va) + h / 12 * np.outer(vb, vb)
    ca = c[0, :5]
    F = np.block([[M, np.zeros((5, n))], [np.outer(G0, ca) + np.outer(G1, ca) @ M, Phi]])
    B = np.vstack([np.eye(5), np.outer(G1, ca)])
    P = sl.solve_discrete_lyapunov(F, B @ q @ B.T)
    z = np.zeros(n)
    rows = np.array([np.r_[ca, z], np.r_[dw * ca, cw], np.r_[c[2, :5], z], np.r_[c[3, :5], z]])
    pc = sl.solve_continuous_lyapunov(a, -np.outer(b, b))
    disc = np.einsum("ij,jk,ik->i", rows, P, rows)
    return np.sqrt(disc / np.einsum("ij,jk,ik->i", c, pc, c)) - 1


@pytest.mark.parametrize("R, h", [(1e9, 1e-3), (1e8, 5e-4), (5.3e5, 4e-3)])
def test_step_bias_at_slow_modes_and_long_steps(R, h):
    a = np.asarray(road_state_space(CAR.design(R), CAR).a)
    if R >= 1e9:  # the case is the hard one: a mode that decays over minutes
        assert -np.max(np.linalg.eigvals(a).real) < 0.01
    got = np.asarray(road_step_bias(CAR, R, h))
    np.testing.assert_allclose(got, _bias(R, h), rtol=1e-4, atol=1e-7)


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
    fd = (_bias(R + d, h)[1] - _bias(R - d, h)[1]) / (2 * d)
    assert g == pytest.approx(fd, rel=1e-3)
