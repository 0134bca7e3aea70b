"""KKT refinement of `design_hardware` (private): the Newton-KKT core, restarts, least violation.

A problem holds functions f = M r + b of the raw responses r and unit
coordinates u: the first ``n_pieces`` rows are pieces of a max (the epigraph
objective t >= f_i), the others constraints f_i <= 0. ``ev(u, hess)`` returns
the values, gradients and Hessians of every row at u.
"""

from __future__ import annotations

import itertools

import numpy as np

from . import newton_kkt


def refine(prob, ev, u0, iters=40, tol=1e-11):
    """The KKT point that the Newton-KKT core (`newton_kkt.solve`) reaches from u0:
    (u, t, active), or None where its convergence test fails (the iteration cap, a
    stall, or a failed evaluation).

    The test is the core's, at the point returned: the KKT residual of the whole problem
    (every piece and constraint, the bounds among them) with the model's multipliers,
    below ``tol`` in the max norm; the rows are scaled to order one (pieces by the
    objective's median, constraints by their limits, u in [0, 1]). ``active``: the
    constraints within 1e-8 of 0 with a multiplier > 0 or on a bound.
    """
    n_p = prob.n_pieces
    piece = np.arange(len(prob.labels)) < n_p

    def evaluate(x, lanes):
        out = [ev(u) for u in x]
        return tuple(np.stack(v) for v in zip(*out))

    s = newton_kkt.solve(
        evaluate, np.asarray(u0, float)[None], piece, lo=0.0, hi=1.0, iters=iters, tol=tol
    )
    if not bool(s.converged[0]):
        return None
    u, t, lam = s.x[0], float(s.t[0]), s.lam[0]
    f = ev(u, hess=False)[0]
    active = tuple(int(i) for i in range(n_p, f.size)
                   if abs(f[i]) < 1e-8 and (lam[i] > 0 or prob.labels[i].endswith(("lower", "upper"))))  # fmt: skip
    return u, t, active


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
        out = refine(prob, ev, u0, **kw)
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

    best = refine_restarts(vp, vev, seeds, float(worst[i]))
    if best is None:
        return float(worst[i]), U[i]
    return best[1], best[0]
