"""`newton_kkt.qp_step` (the local model) against SciPy: SLSQP on the same quadratic
program, and HiGHS (`linprog`) for whether its linearised constraints can be met.

The models mix what the per-lane candidate pruning leaves out: rows unused in a lane,
box rows far out of the trust region's reach and near it, per-coordinate step bounds.
"""

import numpy as np
import pytest
from scipy.optimize import linprog, minimize

from jaxsusp.optimise.newton_kkt import qp_step


def _model(seed, n=10, m=7, d=2):
    rng = np.random.default_rng(seed)
    piece = np.zeros(m, bool)
    piece[: 1 + seed % 2] = True  # one piece, or a max of two
    f = rng.normal(size=(n, m))
    g = rng.normal(size=(n, m, d))
    # the last 2d rows a box lo - x <= 0, x - hi <= 0: some lanes near it, most far
    for k in range(d):
        g[:, m - 2 * d + 2 * k] = -np.eye(d)[k]
        g[:, m - 2 * d + 2 * k + 1] = np.eye(d)[k]
    radius = rng.uniform(0.05, 0.5, (n, 2 * d)) if seed % 3 == 0 else rng.uniform(0.05, 0.5, n)
    reach = np.broadcast_to(radius.max(-1)[:, None] if radius.ndim == 2 else radius[:, None],
                            (n, 2 * d))  # fmt: skip
    near = rng.random((n, 2 * d)) < 0.4  # at 0 to 1.2 of the step's reach: some bind
    gap = np.where(near, rng.uniform(0.0, 1.2, (n, 2 * d)) * reach, rng.uniform(2, 9, (n, 2 * d)))
    f[:, m - 2 * d :] = -gap
    M = rng.normal(size=(n, d, d))
    B = M @ np.swapaxes(M, -1, -2) + 0.1 * np.eye(d)  # positive definite: dx is unique
    use = rng.random((n, m)) < 0.8
    use[:, piece] = True
    return f, g, B, piece, use, radius


def _rows(f, g, piece, use, i):
    """The lane i's rows A (dx, dt) <= b."""
    r = np.flatnonzero(use[i])
    t = np.max(f[i, piece & use[i]])
    A = np.concatenate([g[i, r], -piece[r, None].astype(float)], axis=1)
    return A, np.where(piece[r], t - f[i, r], -f[i, r])


@pytest.mark.parametrize("seed", range(6))
def test_the_step_is_the_slsqp_solution_of_the_model(seed):
    f, g, B, piece, use, radius = _model(seed)
    n, m, d = g.shape
    dx, lam, ok = qp_step(f, g, B, piece, use, radius)
    step = np.repeat(radius[:, None], 2 * d, 1) if radius.ndim == 1 else radius
    for i in range(n):
        A, b = _rows(f, g, piece, use, i)
        bounds = [(-step[i, d + k], step[i, k]) for k in range(d)] + [(None, None)]
        # HiGHS: can the linearised constraints be met in the trust region?
        lp = linprog(np.r_[np.zeros(d), 1.0], A_ub=A, b_ub=b, bounds=bounds, method="highs")
        if lp.status == 2:
            assert not ok[i]
            continue
        assert ok[i]
        ref = minimize(
            lambda z, H=B[i]: z[d] + 0.5 * z[:d] @ H @ z[:d], lp.x, method="SLSQP",
            bounds=bounds, options={"ftol": 1e-14, "maxiter": 500},
            constraints=[{"type": "ineq", "fun": lambda z, A=A, b=b: b - A @ z,
                          "jac": lambda z, A=A: -A}],
        )  # fmt: skip
        assert ref.success, ref.message
        t = np.max(f[i, piece & use[i]] + g[i, piece & use[i]] @ dx[i]) - np.max(
            f[i, piece & use[i]]
        )
        ours = t + 0.5 * dx[i] @ B[i] @ dx[i]
        assert ours == pytest.approx(ref.fun, abs=1e-9)
        np.testing.assert_allclose(dx[i], ref.x[:d], atol=1e-6)
        # the model's multipliers: >= 0, none on an unused row, the pieces' sum 1
        assert np.all(lam[i] >= -1e-12) and np.all(lam[i, ~use[i]] == 0)
        assert lam[i, piece].sum() == pytest.approx(1.0, abs=1e-9)
