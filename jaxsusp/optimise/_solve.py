"""The 2-D problems of the Pareto front and the alternatives, on the Newton-KKT core.

Each problem is ``min obj(x)`` subject to ``con(x) = level`` (`Mode.EQ`), ``<= level``
(`Mode.LE`) or nothing (`Mode.FREE`), in a box of x = (log(eps2 - 1), log eps4)
(docs/model.md §6), where (obj, con) is (criterion, Phi), or (Phi, criterion) for
``swap``. `newton_kkt.solve` solves a batch of them as epigraph problems of seven rows
(`_ROWS`): the objective, scaled by its value at the start; the constraint as two rows,
``<= level`` and ``>= level``, scaled by the level and by GRAD_TOL / CON_TOL, so that the
core's one tolerance (GRAD_TOL) asks for stationarity within GRAD_TOL and the constraint
within CON_TOL (relative); and the four rows of the box. A coordinate pinned by its
bounds (lo = hi: the eps2-held problems of a line of minima) is held by its two rows.

The gradients are exact (forward mode, `_problems._jac_kernel`); the Hessians are
central differences of them (`_problems._derivs`, about 1e-8 relative), so the core's
second-order test asks for curvature along the free directions above `_FD_CURVATURE`
of the Hessians' scale, 100 times that error.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._jit import chunked
from .._status import Status
from ..criteria.integrals import RMS
from . import newton_kkt
from ._common import _SOLVE_CHUNK, CON_TOL, GRAD_TOL
from ._optax import _al_kernel
from ._problems import _FD_CURVATURE, _N_KKT, _RADIUS, Mode, _derivs

_ROWS = 7
"""Objective; constraint <= level, >= level; lo0 - x0, x0 - hi0, lo1 - x1, x1 - hi1."""
_PIECE = np.arange(_ROWS) == 0
_CON_SCALE = GRAD_TOL / CON_TOL
_ITERATIONS = 3
"""Iterations of the core per Newton step of ``n_steps`` (a step, its second-order
correction, and slack for a rejected trial)."""


class _Solved(NamedTuple):
    """Solutions of a batch of problems (NumPy arrays with a leading axis n)."""

    x: np.ndarray
    multiplier: np.ndarray
    on_bound: np.ndarray
    converged: np.ndarray
    value: np.ndarray
    """(n, 2): criterion and Phi."""
    jac: np.ndarray
    """(n, 2, 2): their gradients in x."""
    hess: np.ndarray
    """(n, 2, 2, 2): their Hessians in x (central differences of the exact gradients;
    0 for the second derivative in a coordinate pinned by its bounds)."""
    rms: RMS
    status: np.ndarray
    """`jaxsusp.Status` codes of the core (`newton_kkt.KKTSolution.status`): OK where
    converged, MAX_ITERATIONS, STALLED or INFEASIBLE where not; FAILED where the point or
    its values are not finite."""


def _rows(v, j, h, x, lanes, level, mode, swap, lo, hi, fs, cs):
    """The core's rows (values (k, 7), gradients (k, 7, 2), Hessians (k, 7, 2, 2)) from
    (criterion, Phi) and their derivatives at x (k, 2) of the problems ``lanes``."""
    sw = swap[lanes]
    o = np.where(sw, v[:, 1], v[:, 0]), np.where(sw[:, None], j[:, 1], j[:, 0])
    o = o + (np.where(sw[:, None, None], h[:, 1], h[:, 0]),)
    c = np.where(sw, v[:, 0], v[:, 1]), np.where(sw[:, None], j[:, 0], j[:, 1])
    c = c + (np.where(sw[:, None, None], h[:, 0], h[:, 1]),)
    s_o, s_c = fs[lanes], _CON_SCALE / cs[lanes]
    k = len(lanes)
    f, g, hh = np.zeros((k, _ROWS)), np.zeros((k, _ROWS, 2)), np.zeros((k, _ROWS, 2, 2))
    f[:, 0], g[:, 0], hh[:, 0] = o[0] / s_o, o[1] / s_o[:, None], o[2] / s_o[:, None, None]
    up = (c[0] - level[lanes]) * s_c
    f[:, 1], g[:, 1], hh[:, 1] = up, c[1] * s_c[:, None], c[2] * s_c[:, None, None]
    f[:, 2], g[:, 2], hh[:, 2] = -f[:, 1], -g[:, 1], -hh[:, 1]
    eye = np.eye(2)
    for i in range(2):
        f[:, 3 + 2 * i], g[:, 3 + 2 * i] = lo[lanes, i] - x[:, i], -eye[i]
        f[:, 4 + 2 * i], g[:, 4 + 2 * i] = x[:, i] - hi[lanes, i], eye[i]
    return f, g, hh


def _solve(
    level, x0, mode, swap, lo, hi, *, e1, e3, idx, r1, r2, fn, refine="newton", n_steps=_N_KKT
):
    """Newton-KKT (`newton_kkt.solve`) on a batch of problems (optax L-BFGS first for
    ``refine="optax"``).

    The per-problem arrays come first: level (n,), starts x0 (n, 2), `Mode` (n,), swap
    (n,), and the box lo, hi of each problem, shape (n, 2) or (2,); the design family
    (e1, e3), criterion (idx, fn) and range (r1, r2) are keywords. At most
    `_ITERATIONS` * n_steps iterations of the core; ``converged`` is the core's
    test (KKT residual <= GRAD_TOL, second order) at the point returned.
    """
    level, mode, swap = (np.asarray(a) for a in (level, mode, swap))
    n = np.shape(level)[0]
    lo, hi = np.broadcast_to(lo, (n, 2)), np.broadcast_to(hi, (n, 2))
    rest = (e1, e3, idx, r1, r2)
    if refine == "optax":
        batched = (level, x0, mode, swap, lo, hi)
        x0 = chunked(_al_kernel, _SOLVE_CHUNK, batched, *rest, fn=fn)
    x0 = np.clip(np.asarray(x0, dtype=float), lo, hi)
    pinned = lo >= hi
    use = np.ones((n, _ROWS), bool)
    use[:, 1] = mode != Mode.FREE
    use[:, 2] = mode == Mode.EQ
    cs = np.where(use[:, 1] & (level != 0), np.abs(level), 1.0)
    with np.errstate(all="ignore"):
        first = _derivs(x0, pinned, *rest, fn)
    o = np.where(swap, first[0][:, 1], first[0][:, 0])
    fs = np.where(np.isfinite(o) & (o != 0), np.abs(o), 1.0)
    box = (level, mode, swap, lo, hi, fs, cs)
    start = [first]

    def evaluate(x, lanes):
        if start:  # the core's first call: every lane at x0, already evaluated
            out = start.pop()
        else:
            with np.errstate(all="ignore"):
                out = _derivs(x, pinned[lanes], *rest, fn)
        v, j, h, aux = out
        return (*_rows(v, j, h, x, lanes, *box), (v, j, h, aux))

    sol = newton_kkt.solve(
        evaluate, x0, _PIECE, use, lo=lo, hi=hi, iters=_ITERATIONS * int(n_steps),
        tol=GRAD_TOL, radius=_RADIUS, curvature=_FD_CURVATURE,
    )  # fmt: skip
    x, lam = sol.x, sol.lam
    v, j, h, aux = sol.aux
    multiplier = (lam[:, 1] - lam[:, 2]) * _CON_SCALE * fs / cs
    tiny = 1e-12 * np.maximum(1.0, np.abs(x))
    on_bound = (x - lo <= tiny) | (hi - x <= tiny)
    finite = np.all(np.isfinite(x), axis=-1) & np.all(np.isfinite(v), axis=-1)
    status = np.where(finite, sol.status, int(Status.FAILED)).astype(np.int32)
    return _Solved(x, multiplier, on_bound, sol.converged & finite, v, j, h, aux, status)
