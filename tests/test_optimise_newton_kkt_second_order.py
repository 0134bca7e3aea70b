"""The second-order test of the Newton-KKT core (`jaxsusp.optimise.newton_kkt.solve`
with ``curvature``) against its definition, computed here with SciPy.

The module doc defines the test: the least eigenvalue of the Lagrangian's Hessian on the
null space of the active constraints' gradients (and of the differences of the active
pieces' gradients) must exceed ``curvature`` times sum_r |lam_r| max |H_r|. It is asked at
every point that passes the first-order test, i.e. wherever `kkt_residual` <= ``tol``,
not only at an exact KKT point; so with a loose ``tol`` a point with a stationarity
residual is tested too, on the tangent space of its active rows at that point. Problems
are written in NumPy (no JAX, no compile).
"""

import numpy as np
import pytest
import scipy.linalg

from jaxsusp import Status
from jaxsusp.optimise.newton_kkt import kkt_residual, solve

# min A y1 + p y1^2 / 2 + W y2^2 / 2  s.t.  y2 <= 0, in coordinates y = Q' x rotated by phi.
A, W = 0.05, 1.0e3
TOL, CURVATURE = 0.1, 1e-4


def _rotation(phi):
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


def _problem(p, phi):
    Q = _rotation(phi)
    H_f = Q @ np.diag([p, W]) @ Q.T

    def evaluate(x, lanes):
        y = x @ Q  # rows y = Q' x
        f = np.stack([A * y[:, 0] + 0.5 * p * y[:, 0] ** 2 + 0.5 * W * y[:, 1] ** 2, y[:, 1]], -1)
        g_f = np.stack([A + p * y[:, 0], W * y[:, 1]], -1) @ Q.T
        g_c = np.broadcast_to(Q[:, 1], (len(x), 2))
        H = np.zeros((len(x), 2, 2, 2))
        H[:, 0] = H_f
        return f, np.stack([g_f, g_c], axis=1), H

    return evaluate, H_f, Q[:, 1]


@pytest.mark.parametrize("phi", [0.0, 0.7])
@pytest.mark.parametrize("p", [1.0, -1.0])
def test_second_order_test_is_on_the_tangent_space_of_the_active_constraint(p, phi):
    """At x0 = 0 the constraint holds with equality (active), its multiplier is 0 and
    the stationarity residual is |A| = 0.05 (times the rotation's larger entry) <= tol: the first-order test holds there.
    The second-order test must then use the constraint's tangent line, along which the
    curvature is p: certified at x0 for p = 1, not for p = -1 (along the tangent line,
    inside the feasible set, f falls without bound: no point is a minimum), however
    steeply f curves across the constraint (W = 1000)."""
    evaluate, H_f, g_c = _problem(p, phi)
    x0 = np.zeros((1, 2))
    # The first-order test at x0, with the model's multipliers (1 on the piece, 0 on the
    # constraint): the residual is the max norm of grad f = A (cos phi, sin phi), below tol.
    f, g, _ = evaluate(x0, np.arange(1))
    res = kkt_residual(f, g, np.array([[1.0, 0.0]]), np.array([True, False]), np.ones((1, 2), bool))
    stationarity = A * max(abs(np.cos(phi)), abs(np.sin(phi)))
    assert abs(float(res[0]) - stationarity) < 1e-15 and stationarity <= TOL
    # The reference: the least eigenvalue of the Hessian on the null space of the active
    # constraint's gradient (SciPy), against curvature * max |H|.
    Z = scipy.linalg.null_space(g_c[None, :])
    least = np.linalg.eigvalsh(Z.T @ H_f @ Z)[0]
    assert abs(least - p) < 1e-12
    certified = least > CURVATURE * np.max(np.abs(H_f))
    sol = solve(evaluate, x0, piece=[True, False], tol=TOL, curvature=CURVATURE)
    if certified:
        assert int(sol.status[0]) == Status.OK
        assert int(sol.iterations[0]) == 1  # certified where it starts: no step taken
        np.testing.assert_array_equal(sol.x, x0)
        assert abs(float(sol.residual[0]) - stationarity) < 1e-15
    else:
        # Not at x0, and nowhere else either: f has no minimum on the feasible set.
        assert int(sol.status[0]) != Status.OK
        assert not np.allclose(sol.x, x0)
    # First order only (curvature None): x0 passes either way.
    first = solve(evaluate, x0, piece=[True, False], tol=TOL)
    assert int(first.status[0]) == Status.OK and int(first.iterations[0]) == 1
