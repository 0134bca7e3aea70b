"""The design problem of `design_hardware` and its solve (private): the epigraph problem on
the model's responses, the grid, and the Newton-KKT refinement with restarts and least
violation.

A problem holds functions f = M r + b of the raw responses r and unit
coordinates u: the first ``n_pieces`` rows are pieces of a max (the epigraph
objective t >= f_i), the others constraints f_i <= 0. ``ev(u, hess)`` returns
the values, gradients and Hessians of every row at u.
"""

from __future__ import annotations

import itertools
from typing import NamedTuple

import numpy as np

from ..criteria.road import RoadResponse
from . import newton_kkt
from ._hardware_model import _body_frequency_of, _grid_points, _Model
from ._hardware_setup import _FIELDS, _LIMITS, _index_labels, _nonlinear


class _Problem(NamedTuple):
    """Functions f = M r + b of the raw responses r (n_f P) and u (2): pieces, then constraints."""

    M: np.ndarray
    b: np.ndarray
    n_pieces: int
    labels: tuple


def _problem(P, weights, scale, travel, tyre, freq, index, objective, pieces_from=None):
    """The epigraph problem over P = K N (load, case) pairs, on raw values r (6P) and u (2).

    ``objective``: index of the objective field in `RoadResponse`; ``travel``, ``tyre``:
    per-pair limits (P,) or None; ``freq``: (f_lo, f_hi) Hz or None; ``index``: the
    label suffix of each pair (``"[k]"`` or ``"[k, j]"``); ``pieces_from``: the offset
    of the pieces in r (default the objective's).
    """
    n_r, rows = 6 * P + 2, []  # rows: (coefficients over r and u, offset, label)
    e = np.eye(n_r)
    off = objective * P if pieces_from is None else pieces_from
    if weights is None:
        rows += [(e[off + p] / scale, 0.0, f"objective{index[p]}") for p in range(P)]
    else:
        w = np.zeros(n_r)
        w[off : off + P] = weights / (np.sum(weights) * scale)
        rows.append((w, 0.0, "objective"))
    for name, limit in ((_LIMITS[0], travel), (_LIMITS[1], tyre)):
        if limit is not None:
            o = _FIELDS.index(name) * P
            rows += [(e[o + p] / limit[p], -1.0, f"{name}{index[p]}") for p in range(P)]
    if freq is not None:
        rows += [(-e[5 * P + p] / freq[0], 1.0, f"body_frequency_min{index[p]}") for p in range(P)]
        rows += [(e[5 * P + p] / freq[1], -1.0, f"body_frequency_max{index[p]}") for p in range(P)]
    for j, name in enumerate(("V_20", "C")):
        rows += [(-e[n_r - 2 + j], 0.0, f"{name} lower"), (e[n_r - 2 + j], -1.0, f"{name} upper")]
    M, b, labels = zip(*rows)
    return _Problem(np.array(M), np.array(b), P if weights is None else 1, labels)


def _evaluate(prob, model, u, hess=True, step=1e-5):
    """Values (n_f,), gradients (n_f, 2) and forward-difference Hessians (n_f, 2, 2) at u.

    The gradients are exact (forward mode); the Hessians are differences of the
    gradients at u + step e_i (`_STENCIL` points in one call of the model program), which
    only steer Newton's steps: the certificate is the KKT residual on the exact values
    and gradients.
    """
    pts = np.array([u, u + [step, 0], u + [0, step]]) if hess else np.array([u])
    J, r, _ = model(pts)
    full_r = np.concatenate([r[0], u])
    full_J = np.concatenate([J, np.broadcast_to(np.eye(2), (len(pts), 2, 2))], axis=1)
    f = prob.M @ full_r + prob.b
    g = np.einsum("fr,prj->pfj", prob.M, full_J)
    H = None
    if hess:
        H = np.stack([(g[1] - g[0]) / step, (g[2] - g[0]) / step], axis=-1)
        H = 0.5 * (H + np.swapaxes(H, 1, 2))
    return f, g[0], H


# ---------------------------------------------------------------- the refinement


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


def _least_travel(model, U, R, P, travel_limit, index):
    """Least worst-case travel RMS over the bounds, m, and its unit coordinates."""
    o = _FIELDS.index("travel_rms") * P
    scale = travel_limit or float(np.median(R[:, o : o + P]))
    prob = _problem(P, None, scale, None, None, None, index, 0, pieces_from=o)
    F = (prob.M @ np.concatenate([R, U], axis=1).T).T + prob.b
    i = int(np.argmin(np.max(F[:, :P], axis=1)))
    ev = lambda u, hess=True: _evaluate(prob, model, u, hess)  # noqa: E731
    best = refine(prob, ev, U[i])
    if best is None or best[1] > np.max(F[i, :P]):
        return float(np.max(F[i, :P]) * scale), U[i]
    return best[1] * scale, best[0]


# ---------------------------------------------------------------- the solver


class _Solution(NamedTuple):
    """A solve's design u (unit coordinates), its active rows, whether it converged or no
    design meets the limits (then the least violation, the least worst-case travel and the
    binding row's label), its problem and the per-pair limits it was solved with."""

    u: np.ndarray
    active: tuple
    converged: bool
    infeasible: bool
    prob: _Problem
    limits: dict  # the per-pair limits it was solved with
    violation: float = float("nan")
    least_travel: float = float("nan")
    binding: str = ""


class _Solver:
    """One setting's kernels, grid values and problems: solve for given per-pair limits."""

    def __init__(self, setup):
        self.s = s = setup
        bounds = s.bounds
        self.lo = np.log([bounds["V_20_bounds"][0], bounds["C_bounds"][0]])
        self.width = np.log([bounds["V_20_bounds"][1], bounds["C_bounds"][1]]) - self.lo
        self.P = s.loads.size * len(s.cases)
        self.objective = _FIELDS.index(s.objective)
        self.index = _index_labels(s)
        contacts = _nonlinear().Contacts() if s.contacts is None else s.contacts
        self.model = _Model(s.car, s.loads, s.v_eff, self.lo, self.width, contacts,
                            levelled=s.levelled, model=s.model,
                            with_freq=s.freq is not None)  # fmt: skip
        self._responses = {}
        self.U = _grid_points(s.grid)
        self.R = self.model(self.U)[1]
        o = self.objective * self.P
        self.scale = float(np.nanmedian(np.abs(self.R[:, o : o + self.P]))) or 1.0

    def problem(self, lim):
        s = self.s
        return _problem(self.P, s.w, self.scale, lim["travel_limit"], lim["tyre_load_limit"],
                        s.freq, self.index, self.objective)  # fmt: skip

    def solve(self, lim):
        prob = self.problem(lim)
        U, R = self.U, self.R
        F = (prob.M @ np.concatenate([R, U], axis=1).T).T + prob.b
        ev = lambda u, hess=True: _evaluate(prob, self.model, u, hess)  # noqa: E731
        ok = np.all(F[:, prob.n_pieces :] <= 0, axis=1) & np.all(np.isfinite(F), axis=1)
        h = 1.0 / (self.s.grid - 1)
        if np.any(ok):
            i = int(np.argmin(np.where(ok, np.max(F[:, : prob.n_pieces], axis=1), np.inf)))
            u0 = U[i]
        else:  # no grid point is feasible: minimise the worst scaled violation of the limits
            violation, u0 = least_violation(prob, ev, F, U, h)
            if violation > 1e-9:
                travel = self.s.limits["travel_limit"]
                least = _least_travel(self.model, U, R, self.P, travel, self.index)[0]
                f = ev(u0, hess=False)[0]
                rows = [i for i, n in enumerate(prob.labels)
                        if i >= prob.n_pieces and not n.endswith(("lower", "upper"))]  # fmt: skip
                worst = rows[int(np.argmax(f[rows]))]
                return _Solution(u0, (), False, True, prob, lim, float(violation), float(least),
                                 prob.labels[worst])  # fmt: skip
        t0 = float(np.max(ev(u0, hess=False)[0][: prob.n_pieces]))
        # Newton from the start; if it finds no KKT point at least as good, restart nearby.
        best = refine_restarts(prob, ev, around(u0, h), t0)
        converged = best is not None
        u, active = (best[0], best[2]) if converged else (u0, ())
        return _Solution(u, active, converged, False, prob, lim)

    def responses(self, V, C):
        """Model responses (RoadResponse of (K, N) arrays), R, f_body, status, stops (K, N);
        one model call per design (the verification, the tightening and the result ask
        for the same one)."""
        key = (float(V), float(C))
        if key not in self._responses:
            u = (np.log([V, C]) - self.lo) / self.width
            _, raw, (R, status, stops, poles) = self.model(u[None])
            K, N = self.s.loads.size, len(self.s.cases)
            parts = raw[0].reshape(6, K, N)
            # Without frequency bounds the program leaves the body frequency out.
            f = parts[5] if self.model.with_freq else _body_frequency_of(poles[0])
            self._responses[key] = (RoadResponse(*parts[:5]), R[0], f, status[0], stops[0])
        return self._responses[key]

    @property
    def calls(self):
        """Calls of the model program so far."""
        return self.model.calls
