"""The small 2-D problems of the Pareto front and the alternatives: what they evaluate.

Each problem is ``min obj(x)`` subject to ``con(x) = level`` (`Mode.EQ`), ``<= level``
(`Mode.LE`) or nothing (`Mode.FREE`), in a box of x = (log(eps2 - 1), log eps4)
(docs/model.md §6), where (obj, con) is (criterion, Phi), or (Phi, criterion) for
``swap``. The Newton-KKT core (`newton_kkt`, through `_solve`) solves them from the best
point of a coarse grid (`_grid`, `_best`, `_near_level`); this module holds what it
evaluates.

The gradients are exact (forward mode), and so are the KKT test and the point it
accepts; the Hessian is the central difference of the exact gradients at x +- delta
e_k (the step of the line solver, `_secant`), about 1e-8 relative, and the
second-order test asks for curvature above 100 times that error (`_FD_CURVATURE`).
Newton on a Hessian 1e-8 off still converges to the KKT point of the exact gradient
(the same points as exact Hessians, to ~1e-14).

One compiled program holds the criterion: `_jac_kernel`, the criterion, Phi and
their first derivatives at a fixed-size batch of points. The grid and the five
stencil points of every problem at every iteration go through it; the iterations
themselves (the core's small quadratic programs) run in NumPy and compile nothing.
Forward over forward mode inside a loop, the first version, took about three times
as long to trace and compile, which was most of a first call (benchmarks/first_call.py).
"""

from __future__ import annotations

import enum

import jax
import jax.numpy as jnp
import numpy as np

from .._jit import CHUNK, chunked
from ._common import _crit_and_rms, _kernel, _to_design
from ._secant import _DELTA

_N_KKT = 10
"""Newton steps of an inequality or free problem (`_solve`'s ``n_steps``)."""
_N_KKT_EQ = 20
"""Newton steps of an equality problem."""
_RADIUS = 0.5
"""The core's first trust radius, in the log coordinates."""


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


def _grid(e1, e3, idx, r1, r2, lo, hi, x1, fn, n_grid):
    """(criterion, Phi) on an n_grid x n_grid grid of the box (points (n_grid², 2)), and
    (criterion, RMS) at x1 (None, None without x1: an n_grid² that is a multiple of the
    chunk then takes no padded chunk); NumPy, by `_evaluate` (non-finite values as inf)."""
    a = np.linspace(lo[0], hi[0], n_grid)
    b = np.linspace(lo[1], hi[1], n_grid)
    aa, bb = np.meshgrid(a, b, indexing="ij")
    xs = np.stack([aa.ravel(), bb.ravel()], axis=-1)
    m = len(xs)
    pts = xs if x1 is None else np.concatenate([xs, np.asarray(x1)[None, :]])
    v, _, c = _evaluate(pts, e1, e3, idx, r1, r2, fn)
    one = None if x1 is None else jax.tree_util.tree_map(lambda t: t[m], c)
    fin = np.where(np.isfinite(v[:m]), v[:m], np.inf)
    return xs, fin[:, 0], fin[:, 1], None if x1 is None else v[m, 0], one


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
