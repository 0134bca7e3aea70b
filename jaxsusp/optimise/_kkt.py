"""Newton on the KKT conditions of the small 2-D problems (Pareto front, alternatives).

Each problem is ``min obj(x)`` subject to ``con(x) = level`` (`Mode.EQ`), ``<= level``
(`Mode.LE`) or nothing (`Mode.FREE`), in a box of x = (log(eps2 - 1), log eps4) (docs/model.md §6),
where (obj, con) is (criterion, Phi), or (Phi, criterion) for ``swap``. A few Newton
steps on the KKT system from the best point of a coarse grid: the active set (bounds,
constraint) is read off each iterate, the Lagrangian's curvature along the free
directions is kept positive for the step (never for the test), and steps are limited
to a trust radius. The last pass only evaluates: the status belongs to the point
returned. A problem whose KKT conditions hold and whose step is below _STILL stops
there (its point and status are returned), so the passes left evaluate fewer points.

The gradients are exact (forward mode), and so are the KKT test and the point it
accepts; the Hessian is the central difference of the exact gradients at x +- delta
e_k (the step of the line solver, `_secant`), about 1e-8 relative, and the
second-order tests ask for curvature above 100 times that error. Newton on a Hessian
1e-8 off still converges to the KKT point of the exact gradient (the same points as
exact Hessians, to ~1e-14).

One compiled program holds the criterion: `_jac_kernel`, the criterion, Phi and
their first derivatives at a fixed-size batch of points. The grid and the five
stencil points of every problem in every pass go through it; the passes themselves
(2 x 2 and 3 x 3 algebra) run in NumPy and compile nothing. Forward over forward mode
inside a loop, the first version, took about three times as long to trace and
compile, which was most of a first call (benchmarks/first_call.py).
"""

from __future__ import annotations

import enum

import jax
import jax.numpy as jnp
import numpy as np

from .._jit import CHUNK, chunked
from ._common import CON_TOL, GRAD_TOL, _crit_and_rms, _kernel, _to_design
from ._secant import _DELTA

_N_KKT = 10
_N_KKT_EQ = 20
_RADIUS = 0.5
_CURVATURE = 1e-2


class Mode(enum.IntEnum):
    """The constraint of a 2-D problem (stored as integers in the batch arrays)."""

    EQ = 0
    """con(x) = level."""
    LE = 1
    """con(x) <= level."""
    FREE = 2
    """No constraint."""


_STILL = 1e-10
"""A problem whose KKT conditions hold is finished once a step moves x (log
coordinates) and the multiplier (relative) by less than this."""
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


def _positive(hl, t, active, fixed):
    """hl with its curvature along the free direction(s) raised to at least _CURVATURE."""
    low = _lowest(hl)[0]
    along = np.where(active[:, None], t, _free_axis(fixed))
    held = active | np.any(fixed, axis=-1)
    lift = np.maximum(_CURVATURE - np.where(held, _quad(along, hl), low), 0.0)
    shape = np.where(held[:, None, None], along[:, :, None] * along[:, None, :], np.eye(2))
    return hl + lift[:, None, None] * shape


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


def _solve3(a, b):
    """a (n, 3, 3) \\ b (n, 3); NaN for a singular system."""
    try:
        return np.linalg.solve(a, b[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.full_like(b, np.nan)
        for i in range(b.shape[0]):
            try:
                out[i] = np.linalg.solve(a[i], b[i])
            except np.linalg.LinAlgError:
                pass
        return out


def _newton_step(x, lam, gl, hl, sc, gc, lo, hi, fixed, fix_lo, active):
    """The damped Newton step on the KKT system of the active set: (x, lam)."""
    hs = _positive(hl, _tangent(gc), active, fixed)
    rows = np.where(fixed, x - np.where(fix_lo, lo, hi), gl)
    j_rows = np.where(fixed[:, :, None], np.eye(2), hs)
    j_rows = np.concatenate([j_rows, np.where(fixed, 0.0, gc)[:, :, None]], axis=2)
    j_con = np.concatenate([gc, np.zeros_like(gc[:, :1])], axis=1)
    j_last = np.where(active[:, None], j_con, np.array([0.0, 0.0, 1.0]))
    jac = np.concatenate([j_rows, j_last[:, None, :]], axis=1)
    dz = _solve3(jac, np.concatenate([rows, np.where(active, sc, lam)[:, None]], axis=1))
    dz = np.where(np.all(np.isfinite(dz), axis=-1, keepdims=True), dz, 0.0)
    big = np.maximum(np.max(np.abs(dz[:, :2]), axis=-1), 1e-300)
    dz = dz * np.minimum(1.0, _RADIUS / big)[:, None]
    return _clip_np(x - dz[:, :2], lo, hi), lam - dz[:, 2]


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
    """One pass over the batch: the scaled KKT quantities, the status at x and, unless
    ``last``, the Newton step. Returns (x, lam, fs, converged, multiplier)."""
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
    mult = lam * fs / cs
    if not last:
        x, lam = _newton_step(x, lam, gl, hl, sc, gc, lo, hi, fixed, fix_lo, active)
    return x, lam, fs, ok, mult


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
    """`_jac_kernel` at any number of points x (m, 2), in chunks of `CHUNK`; NumPy."""
    return chunked(_jac_kernel, CHUNK, (x,), e1, e3, idx, r1, r2, fn=fn)


def _kkt_solve(level, x0, mode, swap, lo, hi, *, e1, e3, idx, r1, r2, fn, n_steps):
    """Solve a batch of problems (leading axis n, each lane its own box lo, hi): (x,
    multiplier, on_bound, converged, value (n, 2) of (criterion, Phi), Jacobian
    (n, 2, 2), Hessian (n, 2, 2, 2), RMS), NumPy. Up to n_steps Newton steps.

    The passes run here, in NumPy, so the one compiled program (`_jac_kernel`) is
    traced once whatever n and n_steps; the last pass only evaluates. A problem is
    finished early at a pass whose point satisfies its KKT conditions and whose step
    moves x and the multiplier by less than _STILL (the steps left would move them
    less still): that point and its status are returned, as the last pass would.
    """
    level, mode, swap = (np.asarray(a) for a in (level, mode, swap))
    n = len(level)
    x, lam, fs = np.asarray(x0, dtype=float).copy(), np.zeros(n), np.ones(n)
    lo, hi = np.broadcast_to(lo, (n, 2)), np.broadcast_to(hi, (n, 2))
    pinned, live, out = lo >= hi, np.arange(n), None
    with np.errstate(all="ignore"):
        for k in range(n_steps + 1):
            x_k = _clip_np(x[live], lo[live], hi[live])
            v, j, h, aux = _derivs(x_k, pinned[live], e1, e3, idx, r1, r2, fn)
            batch = (level, lo, hi, mode, swap)
            state = (x_k, lam[live], fs[live], (v, j, h)) + tuple(a[live] for a in batch)
            x_new, lam_new, fs[live], ok, mult = _pass(k == 0, k == n_steps, *state)
            still = (np.max(np.abs(x_new - x_k), axis=-1) <= _STILL) & (
                np.abs(lam_new - lam[live]) <= _STILL * np.maximum(1.0, np.abs(lam[live]))
            )
            out = _store(out, n, live, (x_k, mult, ok, v, j, h, aux))
            x[live], lam[live] = x_new, lam_new
            live = live[~(ok & still)]
            if live.size == 0:
                break
    x, mult, ok, v, j, h, aux = out
    return x, mult, (x <= lo) | (x >= hi), ok, v, j, h, aux


def _store(out, n, live, values):
    """``values`` (leading axis len(live)) written into the rows ``live`` of ``out``
    (arrays with the leading axis n, made on the first call)."""
    if out is None:
        out = jax.tree_util.tree_map(lambda t: np.zeros((n,) + t.shape[1:], t.dtype), values)

    def put(o, t):
        o[live] = t
        return o

    return jax.tree_util.tree_map(put, out, values)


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
