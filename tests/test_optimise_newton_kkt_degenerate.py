"""The Newton-KKT core (`jaxsusp.optimise.newton_kkt`) where a constraint qualification
fails, where no point is feasible, and with a box per lane: closed forms.

A point whose only KKT "multiplier" is infinite (a constraint's gradient vanishes, or
is parallel to an active bound's: a Fritz-John point) is never certified, and the lane
stops there at once instead of spending its evaluations; a regular point close by is
still certified with its finite multiplier. Problems are written in NumPy.
"""

import math

import numpy as np
import pytest
from tolerance import assert_close

from jaxsusp import Status
from jaxsusp.optimise.newton_kkt import kkt_residual, solve


def rows(pieces, constraints):
    """evaluate(x, lanes) from lists of (f, g, H) callables of one point (d = 2)."""

    def evaluate(X, lanes=None):
        F, G, H = [], [], []
        for x in X:
            F.append([p[0](x) for p in pieces + constraints])
            G.append([p[1](x) for p in pieces + constraints])
            H.append([p[2](x) for p in pieces + constraints])
        return np.array(F), np.array(G), np.array(H, dtype=float)

    piece = np.array([True] * len(pieces) + [False] * len(constraints))
    return evaluate, piece


def linear(a, b=0.0):
    """a . x + b as (f, g, H)."""
    a = np.asarray(a, float)
    return (lambda x: a @ x + b, lambda x: a, lambda x: np.zeros((2, 2)))


def box(lo, hi):
    """The four rows lo - x <= 0, x - hi <= 0."""
    e = np.eye(2)
    return [linear(-e[j], lo[j]) for j in range(2)] + [linear(e[j], -hi[j]) for j in range(2)]


def test_a_vanishing_gradient_at_the_only_feasible_point_is_not_certified():
    # min x1 s.t. |x|^2 <= 0: x* = 0, where grad |x|^2 = 0; no multiplier exists.
    disc = (lambda x: x @ x, lambda x: 2.0 * x, lambda x: 2.0 * np.eye(2))
    ev, piece = rows([linear([0.0, 1.0])], [disc] + box([-1, -1], [1, 1]))
    s = solve(ev, [[0.0, 0.0]], piece)
    assert not bool(s.converged[0]) and int(s.status[0]) == Status.STALLED
    assert_close(s.x[0], [0.0, 0.0], rtol=0.0, atol=0.0, what="the only feasible point")
    assert int(s.iterations[0]) <= 3, s.iterations  # stopped at once, not after 40
    # From an infeasible start it approaches x* with a growing multiplier: never OK.
    s = solve(ev, [[0.3, -0.4]], piece)
    assert not bool(s.converged[0]) and int(s.status[0]) != Status.OK


def test_a_constraint_parallel_to_an_active_bound_as_at_the_end_of_a_front():
    # min x1 s.t. x1^2 - x0 <= eps, x0 <= 0 (the box): for eps = 0 the feasible set is
    # the origin, where grad c = (-1, 0) opposes the bound's (1, 0); for eps > 0 the
    # optimum x = (0, -sqrt eps) is regular, with lam_c = 1 / (2 sqrt eps).
    def case(eps):
        c = (lambda x: x[1] ** 2 - x[0] - eps, lambda x: np.array([-1.0, 2 * x[1]]),
             lambda x: np.diag([0.0, 2.0]))  # fmt: skip
        return rows([linear([0.0, 1.0])], [c] + box([-1, -1], [0, 1]))

    ev, piece = case(0.0)
    s = solve(ev, [[0.0, 0.0]], piece, lo=[-1, -1], hi=[0, 1])
    assert not bool(s.converged[0]) and int(s.status[0]) == Status.STALLED
    assert int(s.iterations[0]) <= 3
    for eps in (1e-4, 1e-2):
        ev, piece = case(eps)
        s = solve(ev, [[0.0, 0.0]], piece, lo=[-1, -1], hi=[0, 1])
        assert bool(s.converged[0]) and int(s.status[0]) == Status.OK
        assert_close(s.x[0], [0.0, -math.sqrt(eps)], rtol=0.0, atol=1e-10, what="x*")
        assert_close(s.lam[0, 1], 0.5 / math.sqrt(eps), rtol=1e-8, what="lam_c")


def test_an_equality_as_two_rows_is_no_fritz_john_point():
    # min x0 + x1 s.t. |x|^2 = 1 (rows c <= 0 and -c <= 0, exact negatives).
    c = (lambda x: x @ x - 1.0, lambda x: 2.0 * x, lambda x: 2.0 * np.eye(2))
    neg = (lambda x: 1.0 - x @ x, lambda x: -2.0 * x, lambda x: -2.0 * np.eye(2))
    ev, piece = rows([linear([1.0, 1.0])], [c, neg])
    s = solve(ev, [[-0.5, -0.9], [0.2, -1.1]], piece)
    assert np.all(s.converged)
    assert_close(s.x, np.full((2, 2), -1 / math.sqrt(2)), rtol=0.0, atol=1e-10, what="x*")
    assert_close(s.lam[:, 1] - s.lam[:, 2], np.full(2, 1 / math.sqrt(2)), rtol=1e-9, what="lam")


def test_an_infeasible_problem_stops_at_its_least_violation_point():
    # min |x|^2 s.t. 1 - x0 <= 0 in the box x0 <= 0.5: infeasible; least violation at
    # x0 = 0.5 (any x1; the restoring step keeps x1).
    bowl = (lambda x: x @ x, lambda x: 2.0 * x, lambda x: 2.0 * np.eye(2))
    ev, piece = rows([bowl], [linear([-1.0, 0.0], 1.0)] + box([-1, -1], [0.5, 1]))
    s = solve(ev, [[0.0, 0.3]], piece, lo=[-1, -1], hi=[0.5, 1])
    assert int(s.status[0]) == Status.INFEASIBLE and not bool(s.converged[0])
    assert_close(s.x[0, 0], 0.5, rtol=0.0, atol=1e-12, what="x0 on its bound")
    assert int(s.iterations[0]) < 10


@pytest.mark.parametrize("pinned", [False, True])
def test_each_lane_its_own_box(pinned):
    # min |x - (2, -0.3)|^2 in the lane's box: x* = the target clipped to the box, a KKT
    # point of the box rows; a lane with lo0 = hi0 holds x0 (its two rows, an equality).
    target = np.array([2.0, -0.3])
    bowl = (lambda x: (x - target) @ (x - target), lambda x: 2 * (x - target),
            lambda x: 2.0 * np.eye(2))  # fmt: skip
    lo = np.array([[-1.0, -1.0], [0.5 if pinned else 0.0, 0.0], [-3.0, -0.2]])
    hi = np.array([[1.0, 1.0], [0.5, 2.0], [3.0, 0.4]])

    def evaluate(X, lanes):
        F, G, H = [], [], []
        for x, k in zip(X, lanes):
            r = [bowl] + box(lo[k], hi[k])
            F.append([p[0](x) for p in r]), G.append([p[1](x) for p in r])
            H.append([p[2](x) for p in r])
        return np.array(F), np.array(G), np.array(H, dtype=float)

    piece = np.arange(5) == 0
    s = solve(evaluate, [[0.0, 0.0], [0.5, 1.0], [0.0, 0.0]], piece, lo=lo, hi=hi)
    assert np.all(s.converged)
    assert_close(s.x, np.clip(target, lo, hi), rtol=0.0, atol=1e-12, what="x* per lane")
    f, g, _ = evaluate(s.x, np.arange(3))
    assert np.all(kkt_residual(f, g, s.lam, piece, np.ones_like(f, bool)) <= 1e-10)
    # Started at their solutions, every lane is certified at once, each by its own rows
    # (a pinned lane's two bound rows are an equality there, whatever the other lanes).
    s = solve(evaluate, np.clip(target, lo, hi), piece, lo=lo, hi=hi, iters=0)
    assert np.all(s.converged), s.status
