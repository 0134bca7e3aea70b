"""The Newton-KKT core of `jaxsusp.optimise`: small problems in the epigraph form.

`design_hardware` refines its hardware with it, and `pareto_front` and `alternatives`
solve their 2-D problems with it; `solve` is public so that the core can be
checked on its own (against SciPy SLSQP in ``tests/test_optimise_newton_kkt.py``) and its
certificate, `kkt_residual`, recomputed at any returned point. Every quantity is in the
caller's units: the rows are expected scaled to order one (dimensionless), so that ``tol``
is an absolute tolerance on them.

A problem has d variables x (d = 2 here: log-coordinates of two design parameters) and m
rows f_r(x), each a *piece* or a *constraint*:

    min t   s.t.   f_p(x) <= t  (pieces),   f_c(x) <= 0  (constraints),

so t = max over the pieces (one piece: an ordinary objective; several: a worst case). An
equality is two constraint rows, a bound a linear row. Every lane of a batch (leading
axis n) is its own problem with the same row layout; rows may be unused per lane.

**The KKT conditions** at x with multipliers lam_r >= 0 (t = max_p f_p):

    sum_r lam_r grad f_r = 0,   sum_p lam_p = 1,   lam_p (t - f_p) = 0,
    f_c <= 0,   lam_c f_c = 0.

**Convergence test** (`kkt_residual`, evaluated at the point returned, never after a
step): the largest of |sum_r lam_r grad f_r|, |1 - sum_p lam_p|, lam_p (t - f_p),
max(f_c, 0), |lam_c f_c| and max(-lam_r, 0) is below ``tol``, the rows scaled to order
one by the caller. The multipliers are those of the local model (`qp_step`) at that
point; when its step there is zero they are the problem's own. With ``curvature``, the
Lagrangian's least curvature along the directions the active rows leave free must also
exceed ``curvature`` times its scale (a second-order test, for Hessians known only to
some relative error).

**Where a constraint qualification fails** the KKT conditions have no solution with
finite multipliers, however near the point is to the optimum: a constraint whose
gradient vanishes where it holds with equality, or whose gradient opposes an active
bound's (the feasible set pinches to a point). Such a point is a *Fritz-John point*:
the gradients of the constraints within 100 ``tol`` of holding with equality are
positively dependent, some sum_c mu_c grad f_c with mu_c >= 0, sum mu_c = 1, of max norm
<= sqrt(tol) (an equality, two rows that are exact negatives, counts once, with a
multiplier of either sign). A Fritz-John point is never certified (a residual below
``tol`` there only reflects a multiplier that grows without bound), and a lane whose
step is rejected at one stops there: STALLED, the point returned. A lane whose
linearised constraints cannot be met is given the step of least linearised violation;
where that step, inside the trust radius, reduces the violation by nothing, the lane
stops at its least-violation point: INFEASIBLE.

**The iteration** (`solve`): sequential quadratic programming, which near a solution is
Newton's method on the KKT conditions of the active set the model picks. At x the
local model is the quadratic program

    min dt + dx' B dx / 2   s.t.   f_p + g_p dx <= t + dt,   f_c + g_c dx <= 0,   |dx|_inf <= radius,

B = sum_r lam_r H_r the Hessian of the Lagrangian (the multipliers of the previous
model), solved exactly by enumerating its active sets (at most d + 1 rows; a few
thousand tiny linear systems, NumPy). A step is taken when the exact penalty
max_p f_p + rho max(f_c, 0) falls by at least a tenth of the model's prediction;
otherwise the radius is halved. One evaluation (values, gradients and Hessians of every
row, all live lanes at once) per iteration.
"""

from __future__ import annotations

import functools
import itertools
from typing import NamedTuple

import jax
import numpy as np

from .._status import Status

__all__ = ["KKTSolution", "kkt_residual", "qp_step", "solve"]

_ACCEPT = 0.1
_MIN_RADIUS = 1e-13


class KKTSolution(NamedTuple):
    """The result of `solve` for each lane (leading axis n); units those of the rows.

    Fields are NumPy arrays with the leading axis n (one per problem); ``converged`` is
    ``status == Status.OK``: the convergence test held at ``x`` itself.

    Examples
    --------
    >>> sol = solve(_example, [[0.0]], piece=[True, False])
    >>> sol.x.round(6).tolist(), bool(sol.converged[0])
    ([[0.5]], True)
    """

    x: np.ndarray
    """The point returned, (n, d): the certified one, or the best iterate (least penalty)."""
    t: np.ndarray
    """max over the pieces at x, (n,)."""
    lam: np.ndarray
    """Multipliers of the rows at x, (n, m)."""
    residual: np.ndarray
    """`kkt_residual` at x, (n,)."""
    status: np.ndarray
    """`jaxsusp.Status` per lane: OK (the test held at x), MAX_ITERATIONS, STALLED (the
    trust radius collapsed, or a step was rejected at a Fritz-John point, where no KKT
    multipliers exist), INFEASIBLE (a least-violation point: the linearised constraints
    cannot be met and no step reduces their violation) or FAILED (no finite evaluation
    at the start)."""
    iterations: np.ndarray
    """Evaluations spent per lane, (n,)."""
    aux: object = None
    """The evaluation's aux at x (arrays with the leading axis n), or None."""

    @property
    def converged(self):
        return self.status == int(Status.OK)


def _example(x, lanes):
    """min (x - 1)^2 s.t. x - 0.5 <= 0, one variable: (f, g, H) for the doctests."""
    f = np.stack([(x[:, 0] - 1.0) ** 2, x[:, 0] - 0.5], axis=-1)
    g = np.stack([2.0 * (x[:, 0] - 1.0), np.ones(len(x))], axis=-1)[..., None]
    H = np.zeros((len(x), 2, 1, 1))
    H[:, 0] = 2.0
    return f, g, H


def kkt_residual(f, g, lam, piece, use):
    """The KKT residual (max norm) of each lane at its evaluated point: the certificate.

    The largest of the violations listed in the module doc (stationarity, the pieces'
    multipliers summing to one, complementarity, feasibility, signs), in the units of the
    rows (dimensionless when they are scaled to order one).

    Parameters
    ----------
    f : array (n, m)
        Values of the rows at each lane's point.
    g : array (n, m, d)
        Their gradients.
    lam : array (n, m)
        Multipliers of the rows.
    piece : bool array (m,)
        True for the pieces of the maximum, False for the constraints ``f_c <= 0``.
    use : bool array (n, m)
        The rows each lane uses (unused rows count with lam = 0).

    Returns
    -------
    array (n,)
        The residual; inf where a used value or gradient is not finite.

    Examples
    --------
    >>> f, g, _ = _example(np.array([[0.5]]), None)  # min (x-1)^2 s.t. x <= 0.5
    >>> use = np.ones((1, 2), bool)
    >>> kkt_residual(f, g, np.array([[1.0, 1.0]]), np.array([True, False]), use).tolist()
    [0.0]
    """
    lam = np.where(use, lam, 0.0)
    t = np.max(np.where(use & piece, f, -np.inf), axis=-1)
    stat = np.max(np.abs(np.einsum("nm,nmd->nd", lam, np.where(use[..., None], g, 0.0))), -1)
    total = np.abs(1.0 - np.sum(np.where(piece, lam, 0.0), axis=-1))
    comp_p = np.max(np.where(use & piece, lam * (t[:, None] - f), 0.0), axis=-1)
    con = use & ~piece
    feas = np.max(np.where(con, np.maximum(f, 0.0), 0.0), axis=-1)
    comp_c = np.max(np.where(con, np.abs(lam * f), 0.0), axis=-1)
    sign = np.max(np.maximum(-lam, 0.0), axis=-1)
    r = np.max(np.stack([stat, total, comp_p, feas, comp_c, sign]), axis=0)
    finite = np.all(np.isfinite(np.where(use, f, 0.0)), -1) & np.all(
        np.isfinite(np.where(use[..., None], g, 0.0)), (-1, -2)
    )
    return np.where(finite & np.isfinite(r), r, np.inf)


def _second_order(f, g, H, lam, piece, use, tol, curvature):
    """True where the Lagrangian's curvature along the directions the active rows leave
    free exceeds ``curvature`` times its scale (the second-order test of `solve`).

    Active rows: those with lam > 0 and those within tol of holding with equality
    (t - f_p for a piece, -f_c for a constraint). The free directions are the null space
    in x of the active constraints' gradients and of the differences of the active
    pieces' gradients (along them t moves with every active piece); the test is the
    least eigenvalue of sum_r lam_r H_r on that space, against ``curvature`` times
    sum_r |lam_r| max |H_r| (a relative margin: the error of a difference Hessian, say).
    A lane with no free direction passes.

    A *weakly* active row (lam <= tol) bounds the free directions on one side only, so
    that null space alone is not enough: the curvature must also exceed the margin on the
    critical cone, the directions d that keep every strongly active row (lam > tol) at
    equality and every weakly active one at <= 0 (`_cone_ok`). Without that a saddle held
    by a weakly active piece would pass.
    """
    n, m, d = g.shape
    lam = np.where(use, lam, 0.0)
    t = np.max(np.where(use & piece, f, -np.inf), axis=-1)
    slack = np.where(piece, t[:, None] - f, -f)
    active = use & ((lam > 0) | (slack <= tol))
    first = np.argmax(active & piece, axis=-1)
    ref = np.where(piece[:, None], g[np.arange(n), first][:, None, :], 0.0)
    rows = np.where(active[..., None], g - ref, 0.0)
    _, sv, vh = np.linalg.svd(rows, full_matrices=True)
    rank = np.sum(sv > 1e-9 * np.maximum(1.0, sv[:, :1]), axis=-1)
    free = np.arange(d)[None, :] >= rank[:, None]  # rows of vh spanning the null space
    basis = np.where(free[..., None], vh, 0.0)
    proj = np.einsum("nki,nkj->nij", basis, basis)
    Hl = np.where(use[..., None, None], H, 0.0)
    B = np.einsum("nm,nmij->nij", lam, Hl)
    B = 0.5 * (B + np.swapaxes(B, -1, -2))
    scale = np.einsum("nm,nm->n", np.abs(lam), np.max(np.abs(Hl), axis=(-1, -2)))
    big = 1e6 * (1.0 + np.max(np.abs(B), axis=(-1, -2)))
    low = np.linalg.eigvalsh(proj @ B @ proj + big[:, None, None] * (np.eye(d) - proj))[:, 0]
    ok = np.where(rank >= d, True, low > curvature * scale)
    ok &= np.all(np.isfinite(B), axis=(-1, -2))
    weak = active & (lam <= tol)
    for k in np.flatnonzero(ok & np.any(weak, axis=-1)):
        ok[k] = _cone_ok(g[k], B[k], lam[k], piece, active[k], weak[k], curvature * scale[k])
    return ok


_MAX_WEAK = 8


def _cone_ok(g, B, lam, piece, active, weak, margin):
    """True where d' B d > margin |d|^2 for every d != 0 of the critical cone of one lane.

    The cone: the strongly active rows at equality (constraint gradients, and differences
    of the active pieces' gradients from the piece of largest multiplier, along which t
    moves), the weakly active ones at <= 0. Its least value over the unit sphere lies in
    the relative interior of one face (a subset S of the weak rows at equality), where it
    is a stationary value of d' B d on the null space of the strong rows and S, an
    eigenvalue there with an eigenvector that keeps the other weak rows < 0. So every face
    is searched for an eigenvalue <= margin with such an eigenvector (either sign). A
    repeated eigenvalue <= margin, whose eigenspace the eigenvectors do not cover, and more
    than `_MAX_WEAK` weak rows are refused (not certified).
    """
    d = g.shape[-1]
    ref = int(np.argmax(np.where(active & piece, lam, -np.inf)))
    row = np.where(piece[:, None], g - g[ref], g)
    strong = active & ~weak
    strong[ref] = False  # the reference piece's own difference is zero
    weak = weak.copy()
    weak[ref] = False
    w = np.flatnonzero(weak)
    if len(w) > _MAX_WEAK:
        return False
    A = row[strong]
    norm = max(1.0, float(np.max(np.abs(row[active]), initial=0.0)))
    for size in range(len(w) + 1):
        for S in itertools.combinations(w, size):
            eq = np.concatenate([A, row[list(S)]]) if S else A
            if len(eq):
                _, sv, vh = np.linalg.svd(eq, full_matrices=True)
                rank = int(np.sum(sv > 1e-9 * max(1.0, sv[0])))
                Z = vh[rank:].T
            else:
                Z = np.eye(d)
            if Z.shape[1] == 0:
                continue
            values, vectors = np.linalg.eigh(Z.T @ B @ Z)
            low = values <= margin
            if not np.any(low):
                continue
            if np.sum(low) > 1 and np.min(np.diff(values[: np.sum(low) + 1])) <= 1e-9 * (
                1.0 + np.max(np.abs(values))
            ):
                return False
            rest = row[[r for r in w if r not in S]]
            for v in (Z @ vectors[:, low]).T:
                along = rest @ v
                if np.all(along <= 1e-12 * norm) or np.all(-along <= 1e-12 * norm):
                    return False
    return True


@functools.cache
def _sets(m_rows, d):
    """Every set of 1 to d + 1 rows of m_rows, by size, then in lexicographic order: an
    array (s, d + 1) of row indices, -1 after the rows of a smaller set (read-only)."""
    sets = [c + (-1,) * (d + 1 - k) for k in range(1, d + 2)
            for c in itertools.combinations(range(m_rows), k)]  # fmt: skip
    out = np.array(sets, dtype=int).reshape(-1, d + 1)
    out.flags.writeable = False
    return out


def _linear_solve(K, rhs, dim=None, q=None):
    """K \\ rhs for a stack of small square systems (c, w, w): LU where K is well
    conditioned (|det K| above 1e-10 of Hadamard's bound), the pseudo-inverse's
    least-squares solution where it is singular or nearly so (an unused or repeated row).

    ``dim`` (c,): a system padded to size w (identity rows and columns after its first
    ``dim``, which leave the determinant and the bound as they are) has its
    pseudo-inverse taken of its first ``dim`` rows and columns. ``q``: the systems with
    dim = w = 2q are KKT systems [[H, A'], [A, 0]] with A square (q, q), solved through
    A: det K = (-1)^q det(A)^2, x = A \\ rhs_2, y = A' \\ (rhs_1 - H x).
    """
    dim = np.full(len(K), K.shape[-1]) if dim is None else np.asarray(dim)
    bound = np.prod(np.sqrt(np.einsum("cij,cij->ci", K, K)), axis=-1)
    square = np.zeros(len(K), bool) if q is None or 2 * q != K.shape[-1] else dim == 2 * q
    det = np.empty(len(K))
    if square.any():
        det[square] = (-1.0) ** q * np.linalg.det(K[square, q:, :q]) ** 2
    if not square.all():
        det[~square] = np.linalg.det(K[~square])
    good = np.isfinite(det) & (np.abs(det) > 1e-10 * bound)
    sol = np.full(rhs.shape, np.nan)
    i = np.flatnonzero(good & square)
    if i.size:
        Ks, top, bottom = K[i], rhs[i, :q], rhs[i, q:]
        x = np.linalg.solve(Ks[:, q:, :q], bottom[..., None])
        y = np.linalg.solve(np.swapaxes(Ks[:, q:, :q], -1, -2), top[..., None] - Ks[:, :q, :q] @ x)
        sol[i] = np.concatenate([x, y], axis=1)[..., 0]
    i = np.flatnonzero(good & ~square)
    if i.size:
        sol[i] = np.linalg.solve(K[i], rhs[i][..., None])[..., 0]
    bad = ~good & np.all(np.isfinite(K), axis=(-1, -2))
    for r in np.unique(dim[bad]):
        i = np.flatnonzero(bad & (dim == r))
        sol[i] = 0.0
        Ki = K[i, :r, :r]
        sym = np.all(Ki == np.swapaxes(Ki, -1, -2), axis=(-1, -2))  # a KKT matrix: eigh
        for h in (True, False):
            j = np.flatnonzero(sym == h)
            if j.size:
                P = np.linalg.pinv(Ki[j], hermitian=h)
                sol[i[j], :r] = np.einsum("kij,kj->ki", P, rhs[i[j], :r])
    return sol


def qp_step(f, g, B, piece, use, radius):
    """The exact solution of the local model (module doc) of every lane.

    The model's rows are the problem's m rows, then the 2d trust-region rows
    +-dx_k <= radius. Every active set of 1 to d + 1 rows with at least one piece is solved
    as a linear KKT system (by the pseudo-inverse); a candidate counts when it solves its
    system, is feasible for every row, and its multipliers are >= 0; the least model
    value wins.

    Parameters
    ----------
    f, g : arrays (n, m), (n, m, d)
        Values and gradients of the rows at each lane's point (the rows' units).
    B : array (n, d, d)
        The model's Hessian (of the Lagrangian).
    piece, use : bool arrays (m,), (n, m)
        As in `kkt_residual`.
    radius : array (n,) or (n, 2d)
        Trust radius, in the units of x (max norm); or the bounds of each step's
        coordinates, (dx_k <= radius[:, k], -dx_k <= radius[:, d + k]).

    Returns
    -------
    dx : array (n, d)
        The step.
    lam : array (n, m)
        The model's multipliers of the problem's rows.
    ok : bool array (n,)
        False where no candidate counts (the linearised constraints cannot be met in the
        trust region); dx is then 0.

    Examples
    --------
    >>> f, g, _ = _example(np.array([[0.5]]), None)
    >>> use = np.ones((1, 2), bool)
    >>> dx, lam, ok = qp_step(f, g, np.full((1, 1, 1), 2.0), np.array([True, False]), use,
    ...                       np.array([0.2]))
    >>> bool(np.abs(dx).max() < 1e-12), lam.round(9).tolist(), ok.tolist()
    (True, [[1.0, 1.0]], [True])
    """
    n, m, d = g.shape
    t = np.max(np.where(use & piece, f, -np.inf), axis=-1)
    # rows a . (dx, dt) <= b
    a = np.concatenate([g, np.where(piece[:, None], -1.0, 0.0)[None].repeat(n, 0)], axis=-1)
    b = np.where(piece, t[:, None] - f, -f)
    b = np.where(use, b, 1.0)
    a = np.where(use[..., None], a, 0.0)
    eye = np.eye(d)
    tr = np.concatenate([np.concatenate([eye, -eye]), np.zeros((2 * d, 1))], axis=1)
    a = np.concatenate([a, np.broadcast_to(tr, (n, 2 * d, d + 1))], axis=1)
    radius = np.asarray(radius, float)
    step = np.repeat(radius[:, None], 2 * d, axis=1) if radius.ndim == 1 else radius
    b = np.concatenate([b, step], axis=1)
    is_piece = np.concatenate([piece, np.zeros(2 * d, bool)])
    used = np.concatenate([np.any(use, axis=0), np.ones(2 * d, bool)])
    # Rows whose gradients (in x and t) are parallel in every lane: an active set with
    # two of them has a singular system, and its solution, where there is one, is
    # that of a set with one of them (the multipliers of a cone need no dependent rows).
    ga = a / np.maximum(np.linalg.norm(a, axis=-1, keepdims=True), 1e-300)
    cos = np.einsum("nri,nsi->nrs", ga, ga)
    norm = np.linalg.norm(a, axis=-1)
    parallel = np.all((np.abs(np.abs(cos) - 1.0) <= 1e-14) & (norm[:, :, None] > 0)
                      & (norm[:, None, :] > 0), axis=0)  # fmt: skip
    np.fill_diagonal(parallel, False)
    # Every candidate set, all sizes in one stack: slot i of a set smaller than d + 1
    # is padding, an identity row and column of K (multiplier 0), so that K stays
    # block diagonal with the same determinant and row norms (`_linear_solve`'s test).
    sets = _sets(m + 2 * d, d)
    slot = sets >= 0
    at = np.where(slot, sets, 0)
    keep = np.any(is_piece[at] & slot, axis=1) & np.all(used[at] | ~slot, axis=1)
    # no two rows parallel in every lane: K would be singular
    both = slot[:, :, None] & slot[:, None, :]
    keep &= ~np.any(parallel[at[:, :, None], at[:, None, :]] & both, axis=(1, 2))
    sets = sets[keep]
    q = d + 1
    scale = 1.0 + np.max(np.abs(b[:, :m]), axis=-1)
    slot = sets >= 0
    at = np.where(slot, sets, 0)
    # Candidates that cannot count, left out per lane: a set with a row unused in its
    # lane (a = 0, b = 1: a zero row of K, inconsistent by 1 > 1e-9 (1 + max |rhs|)),
    # and a set with a constraint row out of reach of the trust region (b_r, with a
    # margin, above sum_k |a_rk| max|dx_k|: any solution with that row active lies
    # outside the trust rows' feasibility tolerance, or fails the consistency test).
    reach = np.einsum("nrk,nk->nr", np.abs(a[:, :, :d]),
                      np.maximum(step[:, :d], step[:, d:]) + 1e-12 * scale[:, None])  # fmt: skip
    big = 1.0 + np.max(np.where(np.isfinite(b), np.abs(b), 0.0), axis=-1)
    far = ~is_piece & (b > 1.001 * reach + 1e-6 * big[:, None])
    rhs_max = np.maximum(1.0, np.max(np.where(slot[None], np.abs(b[:, at]), 0.0), axis=-1))
    unused = np.concatenate([~use, np.zeros((n, 2 * d), bool)], axis=1)
    skip = np.any(unused[:, at] & slot[None], axis=-1) & (1.0 > 1e-9 * (1.0 + rhs_max))
    skip |= np.any(far[:, at] & slot[None], axis=-1)
    ln, sn = np.nonzero(~skip)  # the candidates solved, flat
    lanes = np.arange(n)
    if ln.size == 0:
        return np.zeros((n, d)), np.zeros((n, m)), np.zeros(n, bool)
    slots = slot[sn]
    aS = np.where(slots[..., None], a[ln[:, None], at[sn]], 0.0)  # (c, d+1, d+1)
    bS = np.where(slots, b[ln[:, None], at[sn]], 0.0)
    K = np.zeros((ln.size, 2 * q, 2 * q))
    K[:, :d, :d] = B[ln]
    K[:, :q, q:] = np.swapaxes(aS, -1, -2)
    K[:, q:, :q] = aS
    ci, ii = np.nonzero(~slots)
    K[ci, q + ii, q + ii] = 1.0
    rhs = np.concatenate([np.zeros((ln.size, d)), np.full((ln.size, 1), -1.0), bS], -1)
    with np.errstate(all="ignore"):
        sol = _linear_solve(K, rhs, np.sum(slots, axis=-1) + q, q)
        consistent = np.max(np.abs(np.einsum("cij,cj->ci", K, sol) - rhs), -1) <= 1e-9 * (
            1.0 + np.max(np.abs(rhs), axis=-1)
        )
        z, mu = sol[:, :q], sol[:, q:]
        feasible = np.all(np.einsum("crj,cj->cr", a[ln], z) <= b[ln] + 1e-12 * scale[ln, None], -1)
        signs = np.all(mu >= -1e-12, axis=-1)
        val = z[:, d] + 0.5 * np.einsum("ci,cij,cj->c", z[:, :d], B[ln], z[:, :d])
        val = np.where(consistent & feasible & signs & np.isfinite(val), val, np.inf)
    # The first least value over the sets in order of size (ties: the smaller set).
    table = np.full((n, len(sets)), np.inf)
    table[ln, sn] = val
    where = np.zeros((n, len(sets)), int)
    where[ln, sn] = np.arange(ln.size)
    j = np.argmin(table, axis=1)
    ok = np.isfinite(table[lanes, j])
    c = where[lanes, j]
    best_z = np.where(ok[:, None], z[c], 0.0)
    best_lam = np.zeros((n, m + 2 * d))
    for i in range(q):
        best_lam[lanes, at[j, i]] += np.where(ok & slot[j, i], mu[c, i], 0.0)
    return best_z[:, :d], best_lam[:, :m], ok


def _restore(f, g, H, piece, use, radius, bad, dx, lq, lam, room):
    """For the lanes ``bad``: the step of least linearised violation of the constraints in
    the radius and the box (the model with the constraints as its pieces; curvature of
    the most violated one), keeping their multipliers. ``room`` (n, 2d): the steps
    hi - x and x - lo to the box. Returns (dx, lq)."""
    k = np.flatnonzero(bad)
    con = use[k] & ~piece
    worst = np.argmax(np.where(con, f[k], -np.inf), axis=-1)
    B = H[k, worst]
    B = np.where(np.isfinite(B), 0.5 * (B + np.swapaxes(B, -1, -2)), 0.0)
    pieces = np.broadcast_to(~piece, con.shape)
    limit = np.minimum(radius[k, None], room[k])
    d, _, ok = qp_step(f[k], g[k], B, ~piece, con & pieces, limit)
    dx, lq = dx.copy(), lq.copy()
    dx[k] = np.where(ok[:, None], d, 0.0)
    lq[k] = lam[k]
    return dx, lq


def _pairs(f, g, H, con):
    """Equalities, (n, m, m): rows a, b of a lane, both its constraints, that are exact
    negatives of each other there (value, gradient and Hessian), as an equality is posed
    (or a coordinate pinned by its two bounds)."""
    neg = (f[:, :, None] == -f[:, None, :]) & (con[:, :, None] & con[:, None, :])
    neg &= np.all(g[:, :, None] == -g[:, None, :], axis=-1)
    neg &= np.all(H[:, :, None] == -H[:, None, :], axis=(-1, -2))
    neg[:, np.arange(f.shape[1]), np.arange(f.shape[1])] = False
    return neg


def _fritz_john(f, g, H, piece, use, tol):
    """True where x is a Fritz-John point with no KKT multipliers of bounded size: x meets
    every constraint to ``tol``, and the gradients of the constraints within ``100 tol``
    of holding with equality are positively dependent to sqrt(tol): some sum_c mu_c grad
    f_c, mu_c >= 0, sum_c mu_c = 1, has max norm <= sqrt(tol) (an equality, two rows that
    are exact negatives in value, gradient and Hessian, enters once with a multiplier of
    either sign).

    There a constraint qualification fails (a constraint's gradient vanishes, or it is
    parallel to an active bound's with the opposite sign) and the linear model of the
    constraints misleads every step, so the iteration stops there, not certified.
    """
    n, m, d = g.shape
    con = use & ~piece
    feasible = np.all(np.where(con, f <= tol, True), axis=-1)
    near = con & (f >= -100.0 * tol)
    pairs = _pairs(f, g, H, con)
    best = np.full(n, np.inf)
    with np.errstate(all="ignore"):
        rows = np.flatnonzero(np.any(near, axis=0))
        for k in range(1, min(d + 1, rows.size) + 1):
            for S in itertools.combinations(rows.tolist(), k):
                S = list(S)
                ok = np.all(near[:, S], axis=-1) & ~np.any(pairs[:, S][:, :, S], axis=(1, 2))
                if not ok.any():
                    continue
                G = g[:, S]  # (n, k, d)
                K = np.zeros((n, k + 1, k + 1))
                K[:, :k, :k] = np.einsum("nid,njd->nij", G, G)
                K[:, :k, k] = K[:, k, :k] = 1.0
                rhs = np.zeros((n, k + 1))
                rhs[:, k] = 1.0
                sym = bool(np.all(K == np.swapaxes(K, -1, -2)))  # Gram: symmetric, eigh
                mu = np.einsum("nij,nj->ni", np.linalg.pinv(K, hermitian=sym), rhs)[:, :k]
                point = np.einsum("ni,nid->nd", mu, G)
                dist = np.max(np.abs(point), axis=-1)
                fits = ok & np.all(mu >= -1e-12, axis=-1) & (np.abs(mu.sum(-1) - 1) < 1e-9)
                best = np.where(fits & (dist < best), dist, best)
    return feasible & (best <= np.sqrt(tol))


def _violation(f, piece, use):
    """The worst constraint violation max(f_c, 0) of each lane."""
    return np.max(np.where(use & ~piece, np.maximum(f, 0.0), 0.0), axis=-1, initial=0.0)


def _certified(f, g, H, lam, piece, use, tol, curvature, first_order):
    """The rest of the convergence test where the first-order test holds: no Fritz-John
    point (`_fritz_john`: its KKT residual can be small only through a multiplier that
    grows without bound) and, with ``curvature``, the second-order test."""
    out = np.zeros(first_order.shape, bool)
    k = np.flatnonzero(first_order)
    if k.size:
        ok = ~_fritz_john(f[k], g[k], H[k], piece, use[k], tol)
        if curvature is not None:
            ok &= _second_order(f[k], g[k], H[k], lam[k], piece, use[k], tol, curvature)
        out[k] = ok
    return out


def _penalty(f, piece, use, rho):
    t = np.max(np.where(use & piece, f, -np.inf), axis=-1)
    v = np.max(np.where(use & ~piece, f, 0.0), axis=-1, initial=0.0)
    out = t + rho * np.maximum(v, 0.0)
    finite = np.all(np.isfinite(np.where(use, f, 0.0)), axis=-1)
    return np.where(finite, out, np.inf)


def _accept(before, ft, gt, pred, piece, use, rho):
    """Whether the exact penalty at the trial point fell by a tenth of the prediction."""
    after = _penalty(ft, piece, use, rho)
    slack = 1e-13 * (1.0 + np.abs(before))  # rounding, where the model predicts ~0
    take = np.isfinite(after) & (before - after >= _ACCEPT * pred - slack)
    return take & np.all(np.isfinite(gt.reshape(len(before), -1)), axis=-1)


def _call(evaluate, x, lanes):
    """(f, g, H, aux) of ``evaluate`` at x for these lanes, as float arrays (aux may be None)."""
    out = evaluate(x, lanes)
    f, g, H = (np.asarray(v, dtype=float) for v in out[:3])
    return f, g, H, (out[3] if len(out) > 3 else None)


def _put(store, rows, aux, take=None):
    """aux (leading axis len(rows), or its rows ``take``) written into store at rows."""
    if aux is None:
        return store
    if take is not None:
        aux = jax.tree_util.tree_map(lambda a: np.asarray(a)[take], aux)

    def put(o, a):
        o[rows] = a
        return o

    return jax.tree_util.tree_map(put, store, aux)


def solve(
    evaluate, x0, piece, use=None, *, lo=None, hi=None, iters=40, tol=1e-10, radius=0.2,
    curvature=None,
):  # fmt: skip
    """Solve a batch of epigraph problems (module doc) from x0 (n, d).

    Parameters
    ----------
    evaluate : callable
        ``evaluate(x, lanes)`` for points x (k, d) of the lanes ``lanes`` (k,) returns
        values (k, m), gradients (k, m, d) and Hessians (k, m, d, d) of every row, and
        optionally an aux (arrays with the leading axis k, kept for the point returned).
        It is called once per iteration with every lane still running (twice after a
        second-order correction).
    x0 : array (n, d)
        Starting points, in the units of x (any; the trust radius is in the same units).
    piece : bool array (m,)
        True for the pieces of the maximum, False for the constraints ``f_c <= 0``.
    use : bool array (n, m), optional
        The rows of each lane (default all).
    lo, hi : arrays (d,) or (n, d), optional
        A box the iterates are clipped to, shared or one per lane (its rows must also be
        rows of the problem for the multipliers to account for it).
    iters : int
        Evaluations at most per lane.
    tol : float
        Of the convergence test, on `kkt_residual` (rows scaled to order one).
    radius : float
        The first trust radius (max norm, units of x).
    curvature : float, optional
        If given, the convergence test also asks for the Lagrangian's curvature along
        the free directions above ``curvature`` times sum_r |lam_r| max |H_r| (module
        doc); None (default) tests first order only.

    Returns
    -------
    KKTSolution
        Status OK only where `kkt_residual` <= tol at the returned x, which is no
        Fritz-John point (module doc), and, with ``curvature``, the second-order test
        holds; otherwise the best iterate and MAX_ITERATIONS, STALLED (the trust radius
        collapsed, or a Fritz-John point), INFEASIBLE (a least-violation point) or FAILED.

    Examples
    --------
    One lane, one variable: min (x - 1)^2 subject to x - 0.5 <= 0.

    >>> def evaluate(x, lanes):
    ...     f = np.stack([(x[:, 0] - 1.0) ** 2, x[:, 0] - 0.5], axis=-1)
    ...     g = np.stack([2.0 * (x[:, 0] - 1.0), np.ones(len(x))], axis=-1)[..., None]
    ...     H = np.zeros((len(x), 2, 1, 1))
    ...     H[:, 0] = 2.0
    ...     return f, g, H
    >>> sol = solve(evaluate, [[0.0]], piece=[True, False])
    >>> sol.x.round(6).tolist(), sol.lam.round(6).tolist(), sol.status.tolist()
    ([[0.5]], [[1.0, 1.0]], [0])
    """
    x = np.array(x0, dtype=float, ndmin=2)
    n = x.shape[0]
    piece = np.asarray(piece, bool)
    m = piece.size
    use = np.ones((n, m), bool) if use is None else np.asarray(use, bool)
    d = x.shape[1]
    lo = np.broadcast_to(-np.inf if lo is None else np.asarray(lo, float), (n, d))
    hi = np.broadcast_to(np.inf if hi is None else np.asarray(hi, float), (n, d))
    x = np.clip(x, lo, hi)
    f, g, H, aux0 = _call(evaluate, x, np.arange(n))
    f, g, H = f.copy(), g.copy(), H.copy()
    store = None if aux0 is None else jax.tree_util.tree_map(lambda a: np.array(a), aux0)
    top = np.argmax(np.where(use & piece, f, -np.inf), axis=-1)
    lam = np.zeros((n, m))
    lam[np.arange(n), top] = 1.0
    rho = np.full(n, 10.0)
    rad = np.full(n, float(radius))
    cap = max(0.5, float(radius))
    status = np.full(n, int(Status.MAX_ITERATIONS))
    status[~np.all(np.isfinite(np.where(use, f, 0.0)), axis=-1)] = int(Status.FAILED)
    res = np.full(n, np.inf)
    lam_out = np.zeros((n, m))
    spent = np.ones(n, int)
    live = status == int(Status.MAX_ITERATIONS)
    with np.errstate(all="ignore"):
        for _ in range(iters):
            idx = np.flatnonzero(live)
            if idx.size == 0:
                break
            B = np.einsum("nm,nmij->nij", lam[idx], np.where(use[idx, :, None, None], H[idx], 0.0))
            B = 0.5 * (B + np.swapaxes(B, -1, -2))
            B = np.where(np.isfinite(B), B, 0.0)
            dx, lq, ok = qp_step(f[idx], g[idx], B, piece, use[idx], rad[idx])
            r = kkt_residual(f[idx], g[idx], lq, piece, use[idx])
            lam_out[idx] = np.where(ok[:, None], lq, lam_out[idx])
            res[idx] = np.where(ok, r, res[idx])
            done = ok & (r <= tol)
            done &= _certified(f[idx], g[idx], H[idx], lq, piece, use[idx], tol, curvature, done)
            status[idx[done]] = int(Status.OK)
            live[idx[done]] = False
            if not np.all(ok):  # the linearised constraints cannot be met in the radius
                room = np.concatenate([hi[idx] - x[idx], x[idx] - lo[idx]], axis=-1)
                dx, lq = _restore(
                    f[idx], g[idx], H[idx], piece, use[idx], rad[idx], ~ok, dx, lq, lam[idx],
                    np.where(np.isfinite(room), room, np.inf),
                )  # fmt: skip
            go = ~done
            if not np.all(ok):
                # A least-violation point: the restoring step, inside the radius, reduces
                # the linearised violation by nothing (an infeasible problem, as far as
                # the model can see).
                xr = np.clip(x[idx] + dx, lo[idx], hi[idx])
                v0 = _violation(f[idx], piece, use[idx])
                v1 = _violation(f[idx] + np.einsum("nmd,nd->nm", g[idx], xr - x[idx]), piece,
                                use[idx])  # fmt: skip
                inside = np.all(np.abs(dx) < 0.99 * rad[idx, None], axis=-1)  # not radius-bound
                stuck = ~ok & ~done & (v0 > tol) & (v0 - v1 <= 1e-3 * tol) & inside
                status[idx[stuck]] = int(Status.INFEASIBLE)
                live[idx[stuck]] = False
                go &= ~stuck
            stalled = rad[idx] < _MIN_RADIUS
            status[idx[stalled & ~done]] = int(Status.STALLED)
            live[idx[stalled & ~done]] = False
            go &= ~stalled
            restoring = ~ok[go]
            idx, dx, lq = idx[go], dx[go], lq[go]
            if idx.size == 0:
                continue
            rho[idx] = np.maximum(rho[idx], 2.0 * np.sum(np.where(piece, 0.0, lq), -1) + 1.0)
            xt = np.clip(x[idx] + dx, lo[idx], hi[idx])
            ft, gt, Ht, at = _call(evaluate, xt, idx)
            spent[idx] += 1
            before = _penalty(f[idx], piece, use[idx], rho[idx])
            lin = f[idx] + np.einsum("nmd,nd->nm", g[idx], xt - x[idx])
            pred = np.maximum(before - _penalty(lin, piece, use[idx], rho[idx]), 0.0)
            take = _accept(before, ft, gt, pred, piece, use[idx], rho[idx])
            if np.any(restoring):
                # A restoring step is taken on its own merit: the violation falls by a
                # tenth of its linearised fall (the penalty may rise: the objective does).
                r = np.flatnonzero(restoring)
                vb = _violation(f[idx[r]], piece, use[idx[r]])
                fall = vb - _violation(lin[r], piece, use[idx[r]])
                va = _violation(ft[r], piece, use[idx[r]])
                good = np.all(np.isfinite(ft[r]), -1) & np.all(
                    np.isfinite(gt[r].reshape(len(r), -1)), -1
                )
                take[r] = good & (vb - va >= _ACCEPT * np.maximum(fall, 0.0) - 1e-13 * (1.0 + vb))
            # Second-order correction where the step failed on the curvature of the rows
            # (the Maratos effect near a curved active constraint): the model again with
            # the rows' values at the trial point, one more evaluation.
            soc = ~take & np.all(np.isfinite(ft), -1) & (spent[idx] < iters + 1)
            if np.any(soc):
                k = np.flatnonzero(soc)
                fc = ft[k] - np.einsum("nmd,nd->nm", g[idx[k]], xt[k] - x[idx[k]])
                d2, _, ok2 = qp_step(fc, g[idx[k]], B[go][k], piece, use[idx[k]], rad[idx[k]])
                x2 = np.clip(x[idx[k]] + d2, lo[idx[k]], hi[idx[k]])
                f2, g2, H2, a2 = _call(evaluate, x2, idx[k])
                spent[idx[k]] += 1
                t2 = ok2 & _accept(before[k], f2, g2, pred[k], piece, use[idx[k]], rho[idx[k]])
                kk = k[t2]
                xt[kk], ft[kk], gt[kk], Ht[kk], take[kk] = x2[t2], f2[t2], g2[t2], H2[t2], True
                store = _put(store, idx[kk], a2, t2)
            # A rejected step at a Fritz-John point (a constraint qualification fails):
            # the linear model misleads every step from here, so stop, not certified.
            if not np.all(take):
                k = np.flatnonzero(~take)
                fj = _fritz_john(f[idx[k]], g[idx[k]], H[idx[k]], piece, use[idx[k]], tol)
                status[idx[k[fj]]] = int(Status.STALLED)
                live[idx[k[fj]]] = False
            j = idx[take]
            x[j], f[j], g[j], H[j] = xt[take], ft[take], gt[take], Ht[take]
            if at is not None:  # the SOC lanes' aux is already stored
                plain = take & ~soc
                store = _put(store, idx[plain], at, plain)
            lam[j] = lq[take]
            step = np.max(np.abs(dx), axis=-1)
            rad[j] = np.where(step[take] >= 0.99 * rad[j], np.minimum(2.0 * rad[j], cap), rad[j])
            k = idx[~take]
            rad[k] = 0.5 * np.minimum(rad[k], np.maximum(step[~take], _MIN_RADIUS))
        # The test at the last iterate of the lanes still running.
        idx = np.flatnonzero(live)
        if idx.size:
            B = np.einsum("nm,nmij->nij", lam[idx], np.where(use[idx, :, None, None], H[idx], 0.0))
            B = np.where(np.isfinite(B), 0.5 * (B + np.swapaxes(B, -1, -2)), 0.0)
            _, lq, ok = qp_step(f[idx], g[idx], B, piece, use[idx], rad[idx])
            r = np.where(ok, kkt_residual(f[idx], g[idx], lq, piece, use[idx]), np.inf)
            lam_out[idx], res[idx] = lq, r
            done = r <= tol
            done &= _certified(f[idx], g[idx], H[idx], lq, piece, use[idx], tol, curvature, done)
            status[idx[done]] = int(Status.OK)
    t = np.max(np.where(use & piece, f, -np.inf), axis=-1)
    return KKTSolution(x, t, lam_out, res, status, spent, store)
