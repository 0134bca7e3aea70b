"""The Newton-KKT core (`jaxsusp.optimise.newton_kkt`): small epigraph problems against
SciPy's SLSQP and closed forms; its ``converged`` is the KKT test at the point returned.

The problems are written here in NumPy (values, gradients, Hessians): worst cases of
convex and non-convex quadratics under a disc and a box, as design_hardware poses them.
"""

import numpy as np
import pytest
from scipy.optimize import minimize
from tolerance import assert_close

from jaxsusp import Status
from jaxsusp.optimise.newton_kkt import kkt_residual, solve


def quadratics(rng, k):
    """k random quadratics q_i(x) = (x - c_i)' A_i (x - c_i) + e_i (A_i symmetric, some indefinite)."""
    c = rng.uniform(0.0, 1.0, (k, 2))
    a = rng.normal(size=(k, 2, 2))
    A = (
        np.einsum("kij,klj->kil", a, a)
        + 0.2 * np.eye(2)
        - rng.uniform(0, 0.4, (k, 1, 1)) * np.eye(2)
    )
    return c, A, rng.uniform(-0.2, 0.2, k)


def problem(c, A, e, radius):
    """Pieces q_i, then the constraint |x - (0.5, 0.5)|² <= radius² and the box rows."""

    def ev(X, lanes=None):
        F, G, H = [], [], []
        for x in X:
            d = x - c
            f = list(np.einsum("ki,kij,kj->k", d, A, d) + e)
            g = list(2 * np.einsum("kij,kj->ki", A, d))
            h = list(2 * A)
            r = x - 0.5
            f.append(r @ r - radius**2)
            g.append(2 * r)
            h.append(2 * np.eye(2))
            for j in range(2):
                f += [-x[j], x[j] - 1.0]
                g += [-np.eye(2)[j], np.eye(2)[j]]
                h += [np.zeros((2, 2))] * 2
            F.append(f), G.append(g), H.append(h)
        return np.array(F), np.array(G), np.array(H)

    piece = np.array([True] * len(c) + [False] * 5)
    return ev, piece


def slsqp(ev, piece, x0):
    """min t s.t. f_p <= t, f_c <= 0 by SciPy SLSQP from x0 (tight tolerance)."""

    def cons(z):
        f = ev(z[None, :2])[0][0]
        return np.where(piece, z[2] - f, -f)

    t0 = np.max(ev(np.asarray(x0)[None])[0][0][piece])
    out = minimize(lambda z: z[2], np.r_[x0, t0], method="SLSQP",
                   constraints=[dict(type="ineq", fun=cons)], options=dict(ftol=1e-14, maxiter=500))  # fmt: skip
    return out


@pytest.mark.parametrize("seed", range(6))
def test_a_converged_answer_is_the_slsqp_optimum_and_passes_its_test(seed):
    rng = np.random.default_rng(seed)
    c, A, e = quadratics(rng, 3)
    ev, piece = problem(c, A, e, radius=0.35)
    x0 = np.array([0.5, 0.5]) + rng.uniform(-0.2, 0.2, 2)
    s = solve(ev, x0[None], piece, lo=0.0, hi=1.0)
    ref = slsqp(ev, piece, x0)
    if not bool(s.converged[0]):  # never certified without the test holding
        assert s.residual[0] > 1e-10 and s.status[0] != Status.OK
        return
    f, g, _ = ev(s.x)
    assert kkt_residual(f, g, s.lam, piece, np.ones_like(f, bool))[0] <= 1e-10
    assert np.all(s.lam[0] >= -1e-10) and np.all(f[0][~piece] <= 1e-10)
    assert_close(s.t[0], np.max(f[0][piece]), rtol=1e-12, what="t = max of the pieces")
    # a KKT point is at least a local optimum: SLSQP from the same start lands no lower
    # unless it found another basin; from the core's point it stays there.
    polish = slsqp(ev, piece, s.x[0])
    assert polish.success
    assert_close(s.t[0], polish.x[2], rtol=0.0, atol=1e-8, what="SLSQP from the core's point")
    assert_close(s.x[0], polish.x[:2], rtol=0.0, atol=1e-5, what="its point")
    if ref.success and np.allclose(ref.x[:2], s.x[0], atol=1e-3):
        assert_close(s.t[0], ref.x[2], rtol=0.0, atol=1e-8, what="SLSQP from x0")


def test_a_disc_constraint_meets_its_closed_form():
    # min |x - (2, 0.3)|² s.t. |x|² <= 1: x* = (2, 0.3) / |(2, 0.3)|, lam = |(2,0.3)| - 1
    def ev(X, lanes=None):
        F = [[(x[0] - 2) ** 2 + (x[1] - 0.3) ** 2, x @ x - 1.0] for x in X]
        G = [[2 * (x - [2, 0.3]), 2 * x] for x in X]
        H = [[2 * np.eye(2), 2 * np.eye(2)] for _ in X]
        return np.array(F), np.array(G), np.array(H)

    s = solve(ev, [[0.0, 0.0], [-0.5, 0.8]], np.array([True, False]))
    p = np.array([2.0, 0.3])
    assert np.all(s.converged)
    assert_close(s.x, np.tile(p / np.hypot(*p), (2, 1)), rtol=0.0, atol=1e-10, what="x*")
    assert_close(s.lam[:, 1], np.full(2, np.hypot(*p) - 1), rtol=1e-8, what="multiplier")


def test_starved_and_failed_lanes_are_not_certified():
    rng = np.random.default_rng(1)
    ev, piece = problem(*quadratics(rng, 2), radius=0.35)
    s = solve(ev, [[0.3, 0.6]], piece, iters=0)
    assert not s.converged[0] and s.status[0] == Status.MAX_ITERATIONS
    assert_close(s.x[0], [0.3, 0.6], rtol=0.0, atol=0.0, what="the start is returned")

    def nan(X, lanes=None):
        f, g, h = ev(X)
        return np.full_like(f, np.nan), g, h

    s = solve(nan, [[0.3, 0.6]], piece)
    assert s.status[0] == Status.FAILED and not s.converged[0]
