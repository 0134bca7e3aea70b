"""The second-order test of the Newton-KKT core on the critical cone: a weakly active
piece (at the maximum, multiplier 0) bounds the free directions on one side only, so a
saddle it holds up must not be certified (`converged`/OK must never hold at a point that
is not a minimum). Checked against the definition: the point is shown not to be a local
minimum by a direction along which max_p f_p falls below its level. NumPy only."""

import numpy as np
import pytest

from jaxsusp import Status
from jaxsusp.optimise.newton_kkt import solve

LEVEL, TOL, CURVATURE = -1.0, 1e-8, 1e-4


def _saddle(phi):
    """Pieces f1 = -1 + (y1^2 - y2^2)/2, f2 = -1 + y2, in coordinates y = Q' x."""
    c, s = np.cos(phi), np.sin(phi)
    Q = np.array([[c, -s], [s, c]])
    H1 = Q @ np.diag([1.0, -1.0]) @ Q.T

    def evaluate(x, lanes):
        y = x @ Q
        f = np.stack([LEVEL + 0.5 * (y[:, 0] ** 2 - y[:, 1] ** 2), LEVEL + y[:, 1]], -1)
        g = np.stack([x @ H1, np.broadcast_to(Q[:, 1], x.shape)], axis=1)
        H = np.zeros((len(x), 2, 2, 2))
        H[:, 0] = H1
        return f, g, H

    return evaluate, Q


@pytest.mark.parametrize("phi", [0.0, 0.4])
def test_a_saddle_held_by_a_weakly_active_piece_is_not_certified(phi):
    evaluate, Q = _saddle(phi)
    x0 = np.zeros((1, 2))
    # Not a local minimum: along -y2 the worst piece falls below the level.
    for r in (1e-3, 1e-2, 1e-1):
        f = evaluate(-r * Q[:, 1][None], None)[0][0]
        assert f.max() < LEVEL - 0.4 * r**2
    sol = solve(evaluate, x0, piece=np.array([True, True]), iters=1, tol=TOL, curvature=CURVATURE)
    assert int(sol.status[0]) != Status.OK
    assert not bool(sol.converged[0])


def test_the_same_pieces_with_an_upward_second_piece_are_certified():
    """The mirror case: with f2 = -1 - y2 the weak piece blocks the falling direction, so
    x0 is a strict minimum (sampled) and is certified where it starts."""
    H1 = np.diag([1.0, -1.0])

    def evaluate(x, lanes):
        f = np.stack([LEVEL + 0.5 * (x[:, 0] ** 2 - x[:, 1] ** 2), LEVEL + x[:, 1]], -1)
        f = np.stack([f[:, 0], LEVEL + x[:, 1], LEVEL - x[:, 1]], -1)
        g = np.stack(
            [x @ H1, np.broadcast_to([0.0, 1.0], x.shape), np.broadcast_to([0.0, -1.0], x.shape)],
            axis=1,
        )
        H = np.zeros((len(x), 3, 2, 2))
        H[:, 0] = H1
        return f, g, H

    rng = np.random.default_rng(1)
    u = rng.standard_normal((2000, 2))
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    for r in (1e-3, 1e-2, 1e-1):
        assert np.all(evaluate(r * u, None)[0].max(axis=1) > LEVEL)
    sol = solve(
        evaluate, np.zeros((1, 2)), piece=np.array([True, True, True]), tol=TOL, curvature=CURVATURE
    )
    assert int(sol.status[0]) == Status.OK
    np.testing.assert_array_equal(sol.x, np.zeros((1, 2)))
