"""SciPy reference of the linear car's step bias (`jaxsusp.nonlinear.road_step_bias`).

The ShARK recurrence of the car's states on a step h, the Wk filter by first-order hold,
and the discrete Lyapunov equation of the pair, all written again here with NumPy and
SciPy (no jaxsusp numerics: only the state-space matrices come from the package).
"""

import numpy as np
import scipy.linalg as sl

from jaxsusp.criteria import road_state_space, wk_state_space


def shark_recurrence(A, g, h):
    """x(t + h) = M x + va W + vb H of one ShARK step of x' = A x + g w (W, H: the step's
    Brownian increment and space-time Levy area)."""
    M = np.eye(A.shape[0]) + h * A + 0.5 * h * h * A @ A
    va = g + 0.5 * h * A @ g
    vb = h * A @ g + 0.5 * h * h * A @ A @ g
    return M, va, vb


def foh_expm(a, b, h):
    """Phi, G0, G1 of x(t + h) = Phi x + G0 u(t) + G1 u(t + h), u linear over the step,
    from the block exponential (Van Loan)."""
    n = a.shape[0]
    m = np.zeros((n + 2, n + 2))
    m[:n, :n], m[:n, n], m[n, n + 1] = a * h, b * h, 1.0
    e = sl.expm(m)
    return e[:n, :n], e[:n, n] - e[:n, n + 1], e[:n, n + 1]


def foh_quadrature(a, b, h, nodes=2001):
    """The same Phi, G0, G1 by trapezoidal quadrature of e^{a (h - s)} b u(s)."""
    s = np.linspace(0.0, h, nodes)
    kern = np.stack([sl.expm(a * (h - si)) @ b for si in s])
    G0 = np.trapezoid(kern * (1 - s / h)[:, None], s, axis=0)
    G1 = np.trapezoid(kern * (s / h)[:, None], s, axis=0)
    return sl.expm(a * h), G0, G1


def step_bias(car, R, h, foh=foh_expm):
    """RMS of (acc, Wk acc, travel, tyre force) on the step grid over the exact RMS, - 1."""
    a, b, c = (np.asarray(x) for x in road_state_space(car.design(R), car))
    aw, bw, cw, dw = (np.asarray(x) for x in wk_state_space())
    n = aw.shape[0]
    Phi, G0, G1 = foh(aw, bw, h)
    M, va, vb = shark_recurrence(a[:5, :5], b[:5], h)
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
