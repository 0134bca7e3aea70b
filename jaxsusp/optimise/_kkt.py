"""The small 2-D problems of the Pareto front and the alternatives, on the Newton-KKT core.

Each problem is ``min obj(x)`` subject to ``con(x) = level`` (`Mode.EQ`), ``<= level``
(`Mode.LE`) or nothing (`Mode.FREE`), in a box of x = (log(eps2 - 1), log eps4) (docs/model.md §6),
where (obj, con) is (criterion, Phi), or (Phi, criterion) for ``swap``. From the best
point of a coarse grid, the Newton-KKT core of design_hardware too (`_newton_kkt.solve`:
trust-region SQP, Newton's method on the KKT conditions of the active set its local
model picks) solves every problem of a batch at once. Its convergence test holds at the
point returned: the KKT residual below GRAD_TOL (objective over its size at the start,
so relative), the constraint within CON_TOL relative, multipliers of the right sign;
``converged`` also needs the second-order test of `_status` there. A problem stops
once its test holds, so the iterations left evaluate fewer points.

The gradients are exact (forward mode), and so are the KKT test and the point it
accepts; the Hessian is the central difference of the exact gradients at x +- delta
e_k (the step of the line solver, `_secant`), about 1e-8 relative, and the
second-order tests ask for curvature above 100 times that error. Newton on a Hessian
1e-8 off still converges to the KKT point of the exact gradient (the same points as
exact Hessians, to ~1e-14).

One compiled program holds the criterion: `_jac_kernel`, the criterion, Phi and
their first derivatives at a fixed-size batch of points. The grid and the five
stencil points of every problem in every iteration go through it; the iterations
themselves (small linear algebra) run in NumPy and compile nothing. Forward over forward mode
inside a loop, the first version, took about three times as long to trace and
compile, which was most of a first call (benchmarks/first_call.py).
"""

from __future__ import annotations

import enum

import jax
import jax.numpy as jnp
import numpy as np

from ._common import _SOLVE_CHUNK, CON_TOL, GRAD_TOL, _crit_and_rms, _kernel, _padded, _to_design
from ._newton_kkt import solve
from ._secant import _DELTA

_N_KKT = 10
_N_KKT_EQ = 20
_POINTS = 5 * _SOLVE_CHUNK
"""Points per call of `_jac_kernel`: the stencils of one chunk of problems."""
_RADIUS = 0.5


class Mode(enum.IntEnum):
    """The constraint of a 2-D problem (stored as integers in the batch arrays)."""

    EQ = 0
    """con(x) = level."""
    LE = 1
    """con(x) <= level."""
    FREE = 2
    """No constraint."""


_FD_CURVATURE = 1e-6
"""Least curvature accepted by a second-order test, relative to the Hessian's largest
entry: 100 times the error of its central difference (`_derivs`) over the whole box."""


def _value_and_jac(fun, x):
    """Value (m,), Jacobian (m, 2) and aux of fun(x) = (value, aux), in forward mode."""

    def with_value(y):
        v, aux = fun(y)
        return v, (v, aux)

    j, (v, aux) = jax.jacfwd(with_value, has_aux=True)(x)
    return v, j, aux


_SHIFTS = np.array([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])


def _stencil(x):
    """x (n, 2) and x +- delta_k e_k: points (n, 5, 2) and the steps 2 delta_k (n, 2); NumPy.

    delta_k = _DELTA max(1, |x_k|), the step of the line solver (`_secant`).
    """
    delta = _DELTA * np.maximum(1.0, np.abs(x))
    pts = x[:, None, :] + _SHIFTS[None] * delta[:, None, :]
    steps = np.stack([pts[:, 1, 0] - pts[:, 2, 0], pts[:, 3, 1] - pts[:, 4, 1]], axis=-1)
    return pts, steps


def _derivs(x, pinned, *rest):
    """Value (n, m), exact Jacobian (n, m, 2), Hessian (n, m, 2, 2) and aux at x (n, 2).

    One call of the first-derivative program (`_evaluate`) on the 5-point stencil of
    every lane; the Hessian is the central difference of the exact Jacobian,
    symmetrised (truncation error ~delta^2 f'''/6, about 1e-8 relative; rounding about
    1e-12). A coordinate ``pinned`` (n, 2) by its bounds is not stepped: its cross
    terms come from the other coordinate's steps, and its own second derivative, which
    no step or test uses, is 0. ``rest`` = (e1, e3, idx, r1, r2, fn). NumPy.
    """
    n = x.shape[0]
    pts, steps = _stencil(x)
    use = np.concatenate([np.ones((n, 1), bool), np.repeat(~pinned, 2, axis=1)], axis=1)
    out = _evaluate(pts[use], *rest)

    def full(t):
        f = np.zeros((n, 5) + t.shape[1:], t.dtype)
        f[use] = t
        return f

    v, j, aux = jax.tree_util.tree_map(full, out)
    h = np.stack([j[:, 1] - j[:, 2], j[:, 3] - j[:, 4]], axis=-1) / steps[:, None, None, :]
    h = np.where(pinned[:, None, None, :], np.swapaxes(h, -1, -2), h)
    h = 0.5 * (h + np.swapaxes(h, -1, -2))
    return v[:, 0], j[:, 0], h, jax.tree_util.tree_map(lambda t: t[:, 0], aux)


def _pair(e1, e3, idx, r1, r2, fn):
    """x -> ([criterion, Phi], RMS) at the design x = (log(eps2 - 1), log eps4)."""

    def pair(x):
        f, c = _crit_and_rms(_to_design(e1, e3, x), fn, idx, r1, r2)
        return jnp.stack([f, c.Phi]), c

    return pair


# --------------------------------------------------------------------------- Newton passes
# NumPy over the batch (leading axis n): these few small steps compile nothing.


def _scaled(v, j, h, swap, level, mode, fs):
    """Objective and constraint (value, gradient, Hessian), scaled to order one."""
    s1, s2, s3 = swap, swap[:, None], swap[:, None, None]
    o, c = np.where(s1, v[:, 1], v[:, 0]), np.where(s1, v[:, 0], v[:, 1])
    go, gc = np.where(s2, j[:, 1], j[:, 0]), np.where(s2, j[:, 0], j[:, 1])
    ho, hc = np.where(s3, h[:, 1], h[:, 0]), np.where(s3, h[:, 0], h[:, 1])
    use = mode != Mode.FREE
    cs = np.where(use & (level != 0), np.abs(level), 1.0)
    sc = np.where(use, (c - level) / cs, -1.0)
    gc = np.where(use[:, None], gc / cs[:, None], 0.0)
    hc = np.where(use[:, None, None], hc / cs[:, None, None], 0.0)
    return (o / fs, go / fs[:, None], ho / fs[:, None, None]), (sc, gc, hc), cs


def _quad(t, a):
    """t_n . a_n . t_n for t (n, 2), a (n, 2, 2)."""
    return np.einsum("ni,nij,nj->n", t, a, t)


def _lowest(a):
    """The lower eigenvalue of each symmetric a (n, 2, 2), its trace and determinant."""
    tr = a[:, 0, 0] + a[:, 1, 1]
    det = a[:, 0, 0] * a[:, 1, 1] - a[:, 0, 1] * a[:, 1, 0]
    return 0.5 * tr - np.sqrt(np.maximum(0.25 * tr**2 - det, 0.0)), tr, det


def _free_axis(fixed):
    """The unit vector of the coordinate left free where the other one is held."""
    return np.where(fixed[:, :1], np.array([0.0, 1.0]), np.array([1.0, 0.0]))


def _tangent(gc):
    """The unit tangent of the constraint's level set."""
    t = np.stack([-gc[:, 1], gc[:, 0]], axis=-1)
    return t / np.maximum(np.linalg.norm(gc, axis=-1), 1e-300)[:, None]


def _active_set(x, lam, gl, sc, lo, hi, mode):
    """Bounds held (fixed, fix_lo, pinned) and whether the constraint is active."""
    pinned = lo >= hi
    fix_lo = pinned | ((x <= lo) & (gl > 0))
    fixed = fix_lo | ((x >= hi) & (gl < 0))
    active = (mode == Mode.EQ) | ((mode == Mode.LE) & ((lam > 0) | (sc > -CON_TOL)))
    return fixed, fix_lo, pinned, active


def _clip_np(x, lo, hi):
    # As _common._clip, in NumPy.
    return np.where(x < lo, lo, np.where(x > hi, hi, x))


def _status(x, lam, gl, hl, sc, gc, fixed, fix_lo, pinned, active, mode, margin):
    """True where the first- and second-order KKT conditions hold to tolerance.

    The curvature of the Lagrangian along the free directions must exceed ``margin``
    (an upper bound on the error of the difference Hessian), not merely zero.
    """
    fix_hi = fixed & ~fix_lo
    n_act = np.sum(fixed, axis=-1) + active
    t = np.where(active[:, None], _tangent(gc), _free_axis(fixed))
    low, tr, det = _lowest(hl)
    pos_def = (det > 0) & (tr > 0) & (low > margin)
    second = np.where(n_act >= 2, True, np.where(n_act == 1, _quad(t, hl) > margin, pos_def))
    stationary = np.all(fixed | (np.abs(gl) <= GRAD_TOL), axis=-1)
    lo_ok = ~fix_lo | pinned | (gl >= -GRAD_TOL)
    signs = np.all(lo_ok & (~fix_hi | (gl <= GRAD_TOL)), axis=-1)
    feasible = np.where(active, np.abs(sc) <= CON_TOL, sc <= CON_TOL)
    multiplier_ok = (mode != Mode.LE) | (lam >= -GRAD_TOL)
    finite = np.all(np.isfinite(x), axis=-1) & np.isfinite(lam)
    return finite & stationary & signs & feasible & multiplier_ok & second


def _pass(first, last, x, lam, fs, derivs, level, lo, hi, mode, swap):
    """The scaled KKT quantities and the status at x (``first``: the objective's scale fs
    and the multiplier estimated here). Returns (x, lam, fs, converged, multiplier).

    Only the test: the steps are the Newton-KKT core's (`_newton_kkt.solve`), so ``last``
    must be True (the argument stays for the callers of the first version)."""
    if not last:
        raise ValueError("_pass only evaluates the KKT test; the steps are _newton_kkt.solve's")
    v, j, h = derivs
    o = np.where(swap, v[:, 1], v[:, 0])
    if first:
        fs = np.where(np.isfinite(o) & (o != 0), np.abs(o), 1.0)
    (so, go, ho), (sc, gc, hc), cs = _scaled(v, j, h, swap, level, mode, fs)
    if first:
        estimate = -np.sum(go * gc, axis=-1) / np.maximum(np.sum(gc * gc, axis=-1), 1e-300)
        estimate = np.where(mode == Mode.LE, np.maximum(estimate, 0.0), estimate)
        lam = np.where(mode == Mode.FREE, 0.0, estimate)
    gl, hl = go + lam[:, None] * gc, ho + lam[:, None, None] * hc
    fixed, fix_lo, pinned, active = _active_set(x, lam, gl, sc, lo, hi, mode)
    scale = np.max(np.abs(ho), axis=(1, 2)) + np.abs(lam) * np.max(np.abs(hc), axis=(1, 2))
    ok = _status(x, lam, gl, hl, sc, gc, fixed, fix_lo, pinned, active, mode, _FD_CURVATURE * scale)
    return x, lam, fs, ok, lam * fs / cs


# --------------------------------------------------------------------------- the program


@_kernel(static_argnames=("fn",))
def _jac_kernel(x, e1, e3, idx, r1, r2, fn):
    """(criterion, Phi) (m, 2), their exact Jacobian (m, 2, 2) and RMS at points x (m, 2).

    The one compiled program of the 2-D problems (forward mode, two directions): the
    grid and every Newton pass go through it (`_evaluate`).
    """
    pair = _pair(e1, e3, idx, r1, r2, fn)
    return jax.vmap(lambda y: _value_and_jac(pair, y))(x)


def _evaluate(x, e1, e3, idx, r1, r2, fn):
    """`_jac_kernel` at any number of points x (m, 2), in chunks of one size; NumPy."""
    return _padded(_jac_kernel, _POINTS, (x,), e1, e3, idx, r1, r2, fn=fn)


def _kkt_solve(level, x0, mode, swap, lo, hi, *, e1, e3, idx, r1, r2, fn, n_steps):
    """Solve a batch of problems (leading axis n, each lane its own box lo, hi): (x,
    multiplier, on_bound, converged, value (n, 2) of (criterion, Phi), Jacobian
    (n, 2, 2), Hessian (n, 2, 2, 2), RMS), NumPy. Up to n_steps steps of the Newton-KKT
    core (`_newton_kkt.solve`), each one call of the one compiled program (`_jac_kernel`).

    Each lane is the epigraph problem of the core with one piece, the objective over its
    magnitude at the start, and the constraint rows (c - level) / (0.01 |level|) <= 0
    (`Mode.LE`; `Mode.EQ` adds its negative; `Mode.FREE` neither) and the four bounds;
    the factor 0.01 = CON_TOL / GRAD_TOL makes the core's one tolerance (GRAD_TOL) hold
    the constraint to CON_TOL relative. ``converged`` is `_status` (first- and
    second-order KKT conditions) at the point returned, where the core's test held.
    """
    level, mode, swap = (np.asarray(a) for a in (level, mode, swap))
    n = len(level)
    lo = np.array(np.broadcast_to(lo, (n, 2)), dtype=float)
    hi = np.array(np.broadcast_to(hi, (n, 2)), dtype=float)
    pinned = lo >= hi
    x = _clip_np(np.asarray(x0, dtype=float), lo, hi)
    rest = (e1, e3, idx, r1, r2, fn)
    use_con = mode != Mode.FREE
    cs = np.where(use_con & (level != 0), np.abs(level), 1.0) * (CON_TOL / GRAD_TOL)
    scale = {}

    def evaluate(xq, lanes):
        v, j, h, aux = _derivs(xq, pinned[lanes], *rest)
        s1, s2, s3 = swap[lanes], swap[lanes, None], swap[lanes, None, None]
        o, c = np.where(s1, v[:, 1], v[:, 0]), np.where(s1, v[:, 0], v[:, 1])
        go, gc = np.where(s2, j[:, 1], j[:, 0]), np.where(s2, j[:, 0], j[:, 1])
        ho, hc = np.where(s3, h[:, 1], h[:, 0]), np.where(s3, h[:, 0], h[:, 1])
        if "fs" not in scale:  # the first call: every lane at its start
            scale["fs"] = np.where(np.isfinite(o) & (o != 0), np.abs(o), 1.0)
        fs, k = scale["fs"][lanes], cs[lanes]
        e = np.eye(2)
        sc = (c - level[lanes]) / k
        f = np.stack([o / fs, sc, -sc, lo[lanes, 0] - xq[:, 0], xq[:, 0] - hi[lanes, 0],
                      lo[lanes, 1] - xq[:, 1], xq[:, 1] - hi[lanes, 1]], axis=-1)  # fmt: skip
        gk = gc / k[:, None]
        g = np.stack([go / fs[:, None], gk, -gk] + [np.broadcast_to(r, go.shape) for r in
                     (-e[0], e[0], -e[1], e[1])], axis=1)  # fmt: skip
        hk = hc / k[:, None, None]
        zero = np.zeros_like(ho)
        H = np.stack([ho / fs[:, None, None], hk, -hk, zero, zero, zero, zero], axis=1)
        return f, g, H, (v, j, h, aux)

    piece = np.array([True] + [False] * 6)
    use = np.ones((n, 7), bool)
    use[:, 1], use[:, 2] = use_con, mode == Mode.EQ
    with np.errstate(all="ignore"):
        s = solve(evaluate, x, piece, use, iters=int(n_steps), tol=GRAD_TOL, radius=_RADIUS)
        v, j, h, aux = s.aux
        lam = (s.lam[:, 1] - s.lam[:, 2]) / (CON_TOL / GRAD_TOL)
        batch = (level, lo, hi, mode, swap)
        fs = scale["fs"]
        ok, mult = _pass(False, True, s.x, lam, fs, (v, j, h), *batch)[3:]
    ok = ok & s.converged
    return s.x, mult, (s.x <= lo) | (s.x >= hi), ok, v, j, h, aux


def _grid(e1, e3, idx, r1, r2, lo, hi, x1, fn, n_grid):
    """(criterion, Phi) on an n_grid x n_grid grid of the box (points (n_grid², 2)), and
    (criterion, RMS) at x1; NumPy, by `_evaluate` (non-finite values as inf)."""
    a = np.linspace(lo[0], hi[0], n_grid)
    b = np.linspace(lo[1], hi[1], n_grid)
    aa, bb = np.meshgrid(a, b, indexing="ij")
    xs = np.stack([aa.ravel(), bb.ravel()], axis=-1)
    v, _, c = _evaluate(np.concatenate([xs, np.asarray(x1)[None, :]]), e1, e3, idx, r1, r2, fn)
    one = jax.tree_util.tree_map(lambda t: t[-1], c)
    fin = np.where(np.isfinite(v[:-1]), v[:-1], np.inf)
    return xs, fin[:, 0], fin[:, 1], v[-1, 0], one


def _near_level(xs, value, con, level, fallback, band=0.02):
    """The grid point of least value within ``band`` (relative) of con = level; NumPy.

    The start of an equality problem; the grid point nearest the level set where the
    band holds none.
    """
    gap = np.abs(con / level - 1.0)
    if not np.any(gap <= band):
        return xs[np.argmin(gap)] if np.any(np.isfinite(gap)) else np.asarray(fallback)
    return _best(xs, value, gap <= band, fallback)


def _best(xs, value, feasible, fallback):
    """The grid point of least value among the feasible ones (fallback if none is); NumPy."""
    if not np.any(feasible):
        return np.asarray(fallback)
    return xs[np.argmin(np.where(feasible, value, np.inf))]
