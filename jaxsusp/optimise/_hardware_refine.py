"""KKT refinement of `design_hardware` (private): Newton on active sets, restarts, least violation.

A problem holds functions f = M r + b of the raw responses r and unit
coordinates u: the first ``n_pieces`` rows are pieces of a max (the epigraph
objective t >= f_i), the others constraints f_i <= 0. ``ev(u, hess)`` returns
the values, gradients and Hessians of every row at u.
"""

from __future__ import annotations

import itertools

import numpy as np


def newton_kkt(prob, ev, A, u0, iters=40, tol=1e-11):
    """Newton on the KKT system of the epigraph problem with active set A; (u, t, lam) or None.

    Convergence test, evaluated at the point returned (never after a step): the KKT
    residual of the active set, sum_A lam_i grad f_i = 0, sum of the pieces'
    multipliers = 1 and f_i = t (pieces) or 0 (constraints) on A, below ``tol`` in
    the max norm (the rows are scaled to order one: pieces by the objective's median,
    constraints by their limits, u in [0, 1]). None after ``iters`` steps without it.
    """
    A = np.asarray(A)
    is_piece = (A < prob.n_pieces).astype(float)
    f, g, _ = ev(u0, hess=False)
    u, t = np.array(u0, dtype=float), float(np.max(f[: prob.n_pieces]))
    lam = np.where(is_piece, 1.0 / max(1, int(is_piece.sum())), 0.0)
    for _ in range(iters):
        f, g, H = ev(u)
        res = np.concatenate([g[A].T @ lam, [1.0 - (lam * is_piece).sum()], f[A] - t * is_piece])
        if np.max(np.abs(res)) < tol:
            return u, t, lam
        n = len(A)
        Jm = np.zeros((3 + n, 3 + n))
        Jm[:2, :2] = np.einsum("a,aij->ij", lam, H[A])
        Jm[:2, 3:] = g[A].T
        Jm[2, 3:] = -is_piece
        Jm[3:, :2] = g[A]
        Jm[3:, 2] = -is_piece
        if not (np.all(np.isfinite(Jm)) and np.all(np.isfinite(res))):
            return None  # a failed evaluation (NaN) is no KKT point of this active set
        try:
            dz = -np.linalg.lstsq(Jm, res, rcond=None)[0]
        except np.linalg.LinAlgError:
            return None
        du = dz[:2]
        shrink = min(1.0, 0.2 / max(np.max(np.abs(du)), 1e-300))
        u, t, lam = u + shrink * du, t + shrink * dz[2], lam + shrink * dz[3:]
        if not np.all(np.isfinite(u)) or np.any(np.abs(u - 0.5) > 1.0):
            return None
    return None


def refine(prob, ev, u0, f0, spread=0.15, floor=0.0):
    """Best KKT point over the small active sets near u0; (u, t, active) or None.

    Pieces within ``max(spread |top|, floor)`` of the largest and constraints
    above ``-spread`` at u0 are candidates; a KKT point of an active set counts only
    when it is a KKT point of the whole problem: feasible (every constraint <= 1e-9),
    multipliers >= 0, and no piece outside the set above the epigraph value t (else t
    is not the objective there and the stationarity holds for the wrong pieces).
    """
    n_p = prob.n_pieces
    top = float(np.max(f0[:n_p]))
    pieces = [i for i in range(n_p) if f0[i] >= top - max(spread * abs(top), floor)]
    cons = [i for i in range(n_p, f0.size) if f0[i] > -spread]
    best = None
    for size in (1, 2, 3):
        for A in itertools.combinations(pieces + cons, size):
            if not any(i < n_p for i in A):
                continue
            out = newton_kkt(prob, ev, A, u0)
            if out is None:
                continue
            u, t, lam = out
            f, _, _ = ev(u, hess=False)
            if np.max(f[n_p:], initial=-np.inf) > 1e-9 or np.any(lam < -1e-9):
                continue
            if np.max(f[:n_p]) > t + 1e-9 * max(1.0, abs(t)):
                continue
            t = float(np.max(f[:n_p]))
            if best is None or t < best[1] - 1e-14 * abs(t):
                active = tuple(int(i) for i, li in zip(A, lam) if i >= n_p and abs(f[i]) < 1e-8)
                best = (u, t, active)
    return best


def around(u0, h):
    """u0 and its 8 neighbours h away (unit coordinates, clipped to the bounds), u0 first."""
    pts = [np.clip(np.asarray(u0, dtype=float) + h * np.array(d), 0.0, 1.0)
           for d in itertools.product((0, 1, -1), repeat=2)]  # fmt: skip
    out = []
    for p in pts:
        if not any(np.array_equal(p, q) for q in out):
            out.append(p)
    return out


def refine_restarts(prob, ev, seeds, t_ref, **kw):
    """The first seed's KKT point if it converges, else the best over all seeds; or None.

    A point converges when `refine` finds a KKT point with an epigraph value
    t <= t_ref (the best feasible value known, e.g. the grid's), so a restart
    never returns anything worse than the start.
    """
    best = None
    for k, u0 in enumerate(seeds):
        out = refine(prob, ev, u0, ev(u0, hess=False)[0], **kw)
        if out is not None and out[1] <= t_ref + 1e-12 * max(1.0, abs(t_ref)):
            if best is None or out[1] < best[1]:
                best = out
        if k == 0 and best is not None:
            return best
    return best


def violation_problem(prob):
    """The problem min over u of the worst constraint row of prob that is not a bound.

    Its pieces are prob's travel and tyre-load rows (r / limit - 1), its
    constraints the bound rows: the minimum is <= 0 exactly when prob is feasible.
    """
    n_p = prob.n_pieces
    rows = np.arange(n_p, len(prob.labels))
    is_bound = np.array([prob.labels[i].endswith(("lower", "upper")) for i in rows], dtype=bool)
    order = np.concatenate([rows[~is_bound], rows[is_bound]])
    labels = tuple(prob.labels[i] for i in order)
    return prob._replace(M=prob.M[order], b=prob.b[order], n_pieces=int((~is_bound).sum()),
                         labels=labels)  # fmt: skip


def least_violation(prob, ev, F, U, h):
    """(least worst scaled violation, its unit coordinates) of prob's limits over the bounds.

    F: prob's rows at the grid points U. Starts from the grid point of least
    violation, then its grid neighbours (restarts) if Newton fails there.
    """
    vp = violation_problem(prob)
    n_c = vp.n_pieces
    G = np.where(np.isfinite(F), F, np.inf)[:, prob.n_pieces :][:, :n_c]
    worst = np.max(G, axis=1)
    i = int(np.argmin(worst))
    seeds = around(U[i], h)

    def vev(u, hess=True):
        f, g, H = ev(u, hess)
        order = [prob.labels.index(name) for name in vp.labels]
        return f[order], g[order], None if H is None else H[order]

    best = refine_restarts(vp, vev, seeds, float(worst[i]), floor=0.15)
    if best is None:
        return float(worst[i]), U[i]
    return best[1], best[0]
