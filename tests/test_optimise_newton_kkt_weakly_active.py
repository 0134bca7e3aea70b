"""The second-order test of the Newton-KKT core (`jaxsusp.optimise.newton_kkt.solve`
with ``curvature``) where pieces are weakly active: at the maximum, with multiplier 0.

The module doc defines the level t = max over the (used) pieces, and the test's active
rows as those with lam > 0 or within ``tol`` of holding with equality (t - f_p for a
piece, -f_c for a constraint). So a piece at the maximum is active whatever its
multiplier, and whatever the values of the constraints and of the unused rows: a
feasible, inactive constraint whose value lies above t (t < f_c < 0), or an unused piece
with a finite value above t, must not move the level. The problem below is a strict
local minimum held up by two weakly active pieces: along the free direction they leave
the Lagrangian curves upwards, while without them (all of R^3) it curves downwards.
The expected certificate is computed here from the definition (SciPy null space,
NumPy eigenvalues), and the minimum is checked directly by sampling. NumPy only (no JAX,
no compile).
"""

import numpy as np
import pytest
import scipy.linalg

from jaxsusp import Status
from jaxsusp.optimise.newton_kkt import solve

# Pieces f1 = -1 + x' H1 x / 2, f2 = -1 + a2 x, f3 = -1 + a3 x; a fourth row
# -0.5 + x3 (a constraint x3 <= 0.5, or a piece that the lane does not use).
H1 = np.array([[1.0, 0.0, 0.3], [0.0, -0.5, 0.0], [0.3, 0.0, 2.0]])
A2 = np.array([-1.0, 1.0, 0.0])
A3 = np.array([-1.0, -1.0, 0.0])
E3 = np.array([0.0, 0.0, 1.0])
LEVEL, FOURTH = -1.0, -0.5
TOL, CURVATURE = 1e-8, 1e-4

CASES = {
    # name: (piece, use) of the four rows
    "inactive_constraint": ([True, True, True, False], [True, True, True, True]),
    "unused_piece": ([True, True, True, True], [True, True, True, False]),
}


def evaluate(x, lanes):
    n = len(x)
    f1 = LEVEL + 0.5 * np.einsum("ni,ij,nj->n", x, H1, x)
    f = np.stack([f1, LEVEL + x @ A2, LEVEL + x @ A3, FOURTH + x @ E3], axis=-1)
    g = np.stack([x @ H1] + [np.broadcast_to(a, (n, 3)) for a in (A2, A3, E3)], axis=1)
    H = np.zeros((n, 4, 3, 3))
    H[:, 0] = H1
    return f, g, H


def _reference(f, g, H, lam, piece, use):
    """The documented second-order test of one lane, from its definition."""
    t = max(f[r] for r in range(len(f)) if use[r] and piece[r])
    active = [
        r
        for r in range(len(f))
        if use[r] and (lam[r] > 0 or (t - f[r] if piece[r] else -f[r]) <= TOL)
    ]
    pieces = [r for r in active if piece[r]]
    rows = [g[r] for r in active if not piece[r]] + [g[r] - g[pieces[0]] for r in pieces[1:]]
    Z = scipy.linalg.null_space(np.array(rows)) if rows else np.eye(g.shape[1])
    B = sum(lam[r] * H[r] for r in range(len(f)) if use[r])
    scale = sum(abs(lam[r]) * np.max(np.abs(H[r])) for r in range(len(f)) if use[r])
    if Z.shape[1] == 0:
        return active, Z, None, True
    least = np.linalg.eigvalsh(Z.T @ B @ Z)[0]
    return active, Z, least, bool(least > CURVATURE * scale)


@pytest.mark.parametrize("case", sorted(CASES))
def test_weakly_active_pieces_keep_the_free_space_of_a_strict_minimum(case):
    """At x0 = 0 the three pieces are at the maximum t = -1, the first with multiplier 1,
    the other two with 0; the fourth row (-0.5, above t) is a feasible inactive
    constraint or an unused piece. The documented active set is the three pieces; their
    gradient differences a2, a3 leave the line x1 = x2 = 0 free, where the Lagrangian
    H1 curves upwards (2): certified at x0, with no step. x0 is indeed a strict local
    minimum (sampled below), although H1 has a negative eigenvalue (-0.5, along x2): a
    test that dropped the two weakly active pieces would refuse it."""
    piece, use = (np.array(v, bool) for v in CASES[case])
    x0 = np.zeros((1, 3))
    f, g, H = (v[0] for v in evaluate(x0, np.arange(1)))
    assert np.all(f[:3] == LEVEL) and f[3] == FOURTH
    assert LEVEL + TOL < f[3] < -100 * TOL  # above t; as a constraint feasible, inactive

    # x0 is a strict local minimum of max_p f_p (the used pieces) on the feasible set:
    # every sampled point on spheres around it lies above the level.
    rng = np.random.default_rng(0)
    u = rng.standard_normal((4000, 3))
    u = np.concatenate([u, np.eye(3), -np.eye(3), [[1.0, 1.0, 0.0], [1.0, -1.0, 0.0]]])
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    for radius in (1e-3, 1e-2, 1e-1):
        fs = evaluate(radius * u, None)[0]
        feasible = np.all(np.where(use & ~piece, fs, -1.0) <= 0.0, axis=1)
        worst = np.max(np.where(use & piece, fs, -np.inf), axis=1)
        assert np.all(worst[feasible] > LEVEL) and feasible.all()
    assert np.linalg.eigvalsh(H1)[0] < -0.49  # f1 alone falls along x2

    # The expected certificate, from the definition, with the multipliers (1, 0, 0, 0).
    lam = np.array([1.0, 0.0, 0.0, 0.0])
    active, Z, least, certified = _reference(f, g, H, lam, piece, use)
    assert active == [0, 1, 2]
    assert Z.shape == (3, 1) and abs(abs(Z[:, 0] @ E3) - 1.0) < 1e-12
    assert abs(least - H1[2, 2]) < 1e-12 and certified
    # Without the weakly active pieces the free space would be R^3, the least curvature
    # -0.5: refused. So the answer hinges on them.
    assert np.linalg.eigvalsh(lam[0] * H1)[0] < -CURVATURE * np.max(np.abs(H1))

    sol = solve(evaluate, x0, piece=piece, use=use[None], tol=TOL, curvature=CURVATURE)
    assert int(sol.status[0]) == Status.OK
    assert int(sol.iterations[0]) == 1  # certified where it starts: no step taken
    np.testing.assert_array_equal(sol.x, x0)
    np.testing.assert_allclose(sol.lam[0], lam, atol=1e-12)
    assert float(sol.residual[0]) <= TOL
    assert float(sol.t[0]) == LEVEL
