"""Newton on the KKT conditions of the small 2-D problems (Pareto front, alternatives).

Each problem is ``min obj(x)`` subject to ``con(x) = level`` (mode _EQ), ``<= level``
(_LE) or nothing (_FREE), in a box of x = (log(eps2 - 1), log eps4) (docs/model.md §6),
where (obj, con) is (criterion, Phi), or (Phi, criterion) for ``swap``. A few Newton
steps on the KKT system from the best point of a coarse grid: the active set (bounds,
constraint) is read off each iterate, the Lagrangian's curvature along the free
directions is kept positive for the step (never for the test), and steps are limited
to a trust radius. All problem data are dynamic, so one compiled program serves every
problem; the loop runs over the batch with `jax.vmap` inside its body, so it is traced
once. The last pass only evaluates: the status belongs to the point returned.

The gradients are exact (forward mode), and so are the KKT test and the point it
accepts; the Hessian is the central difference of the exact gradients at x +- delta
e_k (the step of the line solver, `_secant`), about 1e-8 relative, and the
second-order tests ask for curvature above 100 times that error. The five gradient
points of every problem go through one vmapped call, so the program holds one copy
of the criterion and its first derivatives: forward over forward mode (exact
Hessians) took about three times as long to trace and compile, most of a first call
(benchmarks/first_call.py), for the same points to ~1e-14 (Newton on a Hessian 1e-8
off still converges to the KKT point of the exact gradient).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ...criteria.rms import RMS
from ._common import CON_TOL, GRAD_TOL, _clip, _crit_and_rms, _finite, _kernel, _to_design
from ._secant import _DELTA

_N_KKT = 10
_N_KKT_EQ = 20
_RADIUS = 0.5
_CURVATURE = 1e-2
_EQ, _LE, _FREE = 0, 1, 2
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


def _stencil(x):
    """x (n, 2) and x +- delta_k e_k: points (n, 5, 2) and the steps 2 delta_k (n, 2).

    delta_k = _DELTA max(1, |x_k|), the step of the line solver (`_secant`).
    """
    delta = _DELTA * jnp.maximum(1.0, jnp.abs(x))
    shifts = jnp.array([[0, 0], [1, 0], [-1, 0], [0, 1], [0, -1]], dtype=x.dtype)
    pts = x[:, None, :] + shifts[None] * delta[:, None, :]
    steps = jnp.stack([pts[:, 1, 0] - pts[:, 2, 0], pts[:, 3, 1] - pts[:, 4, 1]], axis=-1)
    return pts, steps


def _derivs(evaluate, x, lanes):
    """Value (n, m), exact Jacobian (n, m, 2), Hessian (n, m, 2, 2) and aux at x (n, 2).

    One vmapped call of the first-derivative program on the 5-point stencil of each
    lane; the Hessian is the central difference of the exact Jacobian, symmetrised
    (truncation error ~delta^2 f'''/6, about 1e-8 relative; rounding about 1e-12).
    """
    n = x.shape[0]
    pts, steps = _stencil(x)
    v, j, aux = evaluate(pts.reshape(5 * n, 2), jnp.repeat(lanes, 5))
    j = j.reshape((n, 5) + j.shape[1:])
    h = jnp.stack([j[:, 1] - j[:, 2], j[:, 3] - j[:, 4]], axis=-1) / steps[:, None, None, :]
    h = 0.5 * (h + jnp.swapaxes(h, -1, -2))
    centre = jax.tree_util.tree_map(lambda t: t.reshape((n, 5) + t.shape[1:])[:, 0], (v, aux))
    return centre[0], j[:, 0], h, centre[1]


def _pair(e1, e3, idx, r1, r2, fn):
    """x -> ([criterion, Phi], RMS) at the design x = (log(eps2 - 1), log eps4)."""

    def pair(x):
        f, c = _crit_and_rms(_to_design(e1, e3, x), fn, idx, r1, r2)
        return jnp.stack([f, c.Phi]), c

    return pair


def _scaled(v, j, h, swap, level, mode, fs):
    """Objective and constraint (value, gradient, Hessian), scaled to order one."""
    o, c = jnp.where(swap, v[1], v[0]), jnp.where(swap, v[0], v[1])
    go, gc = jnp.where(swap, j[1], j[0]), jnp.where(swap, j[0], j[1])
    ho, hc = jnp.where(swap, h[1], h[0]), jnp.where(swap, h[0], h[1])
    use = mode != _FREE
    cs = jnp.where(use & (level != 0), jnp.abs(level), 1.0)
    sc = jnp.where(use, (c - level) / cs, -1.0)
    gc, hc = jnp.where(use, gc / cs, 0.0), jnp.where(use, hc / cs, 0.0)
    return (o / fs, go / fs, ho / fs), (sc, gc, hc), cs


def _positive(hl, t, active, fixed):
    """hl with its curvature along the free direction(s) raised to at least _CURVATURE."""
    tr, det = jnp.trace(hl), jnp.linalg.det(hl)
    low = 0.5 * tr - jnp.sqrt(jnp.maximum(0.25 * tr**2 - det, 0.0))
    free = jnp.where(fixed[0], jnp.array([0.0, 1.0]), jnp.array([1.0, 0.0]))
    along = jnp.where(active, t, free)
    kappa = jnp.where(active | jnp.any(fixed), along @ hl @ along, low)
    lift = jnp.maximum(_CURVATURE - kappa, 0.0)
    whole = ~active & ~jnp.any(fixed)
    return hl + lift * jnp.where(whole, jnp.eye(2), jnp.outer(along, along))


def _active_set(x, lam, gl, sc, lo, hi, mode):
    """Bounds held (fixed, fix_lo, pinned) and whether the constraint is active."""
    pinned = lo >= hi
    fix_lo = pinned | ((x <= lo) & (gl > 0))
    fixed = fix_lo | ((x >= hi) & (gl < 0))
    active = (mode == _EQ) | ((mode == _LE) & ((lam > 0) | (sc > -CON_TOL)))
    return fixed, fix_lo, pinned, active


def _newton_step(x, lam, gl, hl, sc, gc, lo, hi, fixed, fix_lo, active):
    """The damped Newton step on the KKT system of the active set: (x, lam)."""
    t = jnp.stack([-gc[1], gc[0]]) / jnp.maximum(jnp.linalg.norm(gc), 1e-300)
    hs = _positive(hl, t, active, fixed)
    bound = jnp.where(fix_lo, lo, hi)
    rows = jnp.where(fixed, x - bound, gl)
    j_rows = jnp.where(fixed[:, None], jnp.eye(2), hs)
    j_rows = jnp.concatenate([j_rows, jnp.where(fixed, 0.0, gc)[:, None]], axis=1)
    j_last = jnp.where(active, jnp.append(gc, 0.0), jnp.array([0.0, 0.0, 1.0]))
    jac = jnp.concatenate([j_rows, j_last[None, :]], axis=0)
    dz = jnp.linalg.solve(jac, jnp.append(rows, jnp.where(active, sc, lam)))
    dz = jnp.where(jnp.all(jnp.isfinite(dz)), dz, 0.0)
    dz = dz * jnp.minimum(1.0, _RADIUS / jnp.maximum(jnp.max(jnp.abs(dz[:2])), 1e-300))
    return _clip(x - dz[:2], lo, hi), lam - dz[2]


def _status(x, lam, gl, hl, sc, gc, fixed, fix_lo, pinned, active, mode, margin):
    """True where the first- and second-order KKT conditions hold to tolerance.

    The curvature of the Lagrangian along the free directions must exceed ``margin``
    (an upper bound on the error of the difference Hessian), not merely zero.
    """
    fix_hi = fixed & ~fix_lo
    n_act = jnp.sum(fixed) + active
    t = jnp.where(
        active,
        jnp.stack([-gc[1], gc[0]]) / jnp.maximum(jnp.linalg.norm(gc), 1e-300),
        jnp.where(fixed[0], jnp.array([0.0, 1.0]), jnp.array([1.0, 0.0])),
    )
    tr, det = jnp.trace(hl), jnp.linalg.det(hl)
    low = 0.5 * tr - jnp.sqrt(jnp.maximum(0.25 * tr**2 - det, 0.0))
    pos_def = (det > 0) & (tr > 0) & (low > margin)
    second = jnp.where(n_act >= 2, True, jnp.where(n_act == 1, t @ hl @ t > margin, pos_def))
    stationary = jnp.all(fixed | (jnp.abs(gl) <= GRAD_TOL))
    lo_ok = ~fix_lo | pinned | (gl >= -GRAD_TOL)
    signs = jnp.all(lo_ok & (~fix_hi | (gl <= GRAD_TOL)))
    feasible = jnp.where(active, jnp.abs(sc) <= CON_TOL, sc <= CON_TOL)
    multiplier_ok = (mode != _LE) | (lam >= -GRAD_TOL)
    finite = jnp.all(jnp.isfinite(x)) & jnp.isfinite(lam)
    return finite & stationary & signs & feasible & multiplier_ok & second


def _lane(k, x, lam, fs, derivs, level, lo, hi, mode, swap, last):
    """One pass of one problem: the scaled KKT quantities, the step and the status."""
    v, j, h = derivs
    first = k == 0
    o = jnp.where(swap, v[1], v[0])
    fs = jnp.where(first, jnp.where(jnp.isfinite(o) & (o != 0), jnp.abs(o), 1.0), fs)
    (so, go, ho), (sc, gc, hc), cs = _scaled(v, j, h, swap, level, mode, fs)
    estimate = -(go @ gc) / jnp.maximum(gc @ gc, 1e-300)
    estimate = jnp.where(mode == _LE, jnp.maximum(estimate, 0.0), estimate)
    lam = jnp.where(first, jnp.where(mode == _FREE, 0.0, estimate), lam)
    gl, hl = go + lam * gc, ho + lam * hc
    fixed, fix_lo, pinned, active = _active_set(x, lam, gl, sc, lo, hi, mode)
    x_new, lam_new = _newton_step(x, lam, gl, hl, sc, gc, lo, hi, fixed, fix_lo, active)
    stop = k == last
    x_new, lam_new = jnp.where(stop, x, x_new), jnp.where(stop, lam, lam_new)
    margin = _FD_CURVATURE * (jnp.max(jnp.abs(ho)) + jnp.abs(lam) * jnp.max(jnp.abs(hc)))
    ok = _status(x, lam, gl, hl, sc, gc, fixed, fix_lo, pinned, active, mode, margin)
    return x_new, lam_new, fs, ok, lam * fs / cs


def _kkt_solve(pair, level, x0, lo, hi, mode, swap, aux0, n_steps):
    """Solve a batch of problems (leading axis n): (x, multiplier, on_bound, converged,
    value (n, 2) of (criterion, Phi), Jacobian (n, 2, 2), Hessian (n, 2, 2, 2), aux).

    ``pair(x, i)`` returns ``([criterion, Phi], aux)`` for lane i; aux0 gives aux's
    structure (with the leading axis n). n_steps (dynamic) Newton steps are taken.
    """
    n = level.shape[0]
    lanes = jnp.arange(n)
    evaluate = jax.vmap(lambda x, i: _value_and_jac(lambda y: pair(y, i), x))
    lane = jax.vmap(_lane, in_axes=(None, 0, 0, 0, 0, 0, 0, 0, 0, 0, None))

    def body(k, s):
        x, lam, fs = s[:3]
        x_c = _clip(x, lo, hi)
        v, j, h, aux = _derivs(evaluate, x_c, lanes)
        x_new, lam_new, fs, ok, mult = lane(
            k, x_c, lam, fs, (v, j, h), level, lo, hi, mode, swap, n_steps
        )
        return x_new, lam_new, fs, ok, mult, v, j, h, aux

    z = jnp.zeros(n)
    v0, j0, h0 = jnp.zeros((n, 2)), jnp.zeros((n, 2, 2)), jnp.zeros((n, 2, 2, 2))
    init = (x0, z, z + 1.0, z > 0, z, v0, j0, h0, aux0)
    x, _, _, ok, mult, v, j, h, aux = jax.lax.fori_loop(0, n_steps + 1, body, init)
    on_bound = (x <= lo) | (x >= hi)
    return x, mult, on_bound, ok, v, j, h, aux


@_kernel(static_argnames=("fn",))
def _kkt_kernel(level, x0, mode, swap, lo, hi, e1, e3, idx, r1, r2, n_steps, fn):
    """The batch of problems (level, x0, mode, swap, lo, hi), each lane its own box."""
    base = _pair(e1, e3, idx, r1, r2, fn)
    z = jnp.zeros(level.shape[0])
    aux0 = RMS(z, z, z)
    return _kkt_solve(lambda y, i: base(y), level, x0, lo, hi, mode, swap, aux0, n_steps)


@_kernel(static_argnames=("fn", "n_grid"))
def _grid_kernel(e1, e3, idx, r1, r2, lo, hi, x1, fn, n_grid):
    """(criterion, Phi) on an n_grid x n_grid grid of the box, and (criterion, RMS) at x1."""
    a = jnp.linspace(lo[0], hi[0], n_grid)
    b = jnp.linspace(lo[1], hi[1], n_grid)
    aa, bb = jnp.meshgrid(a, b, indexing="ij")
    xs = jnp.stack([aa.ravel(), bb.ravel()], axis=-1)
    xs1 = jnp.concatenate([xs, x1[None, :]])
    v, c = jax.vmap(_pair(e1, e3, idx, r1, r2, fn))(xs1)
    one = jax.tree_util.tree_map(lambda t: t[-1], c)
    return xs, _finite(v[:-1, 0]), _finite(v[:-1, 1]), v[-1, 0], one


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
