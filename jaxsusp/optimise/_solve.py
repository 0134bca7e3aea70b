"""The 2-D problems of the Pareto front and the alternatives, in fixed-size batches."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._jit import chunked
from .._status import status_code
from ..criteria.rms import RMS
from ._common import _SOLVE_CHUNK
from ._kkt import _N_KKT, _kkt_solve
from ._optax import _al_kernel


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
    """`jaxsusp.Status` codes: OK where converged, MAX_ITERATIONS where the Newton steps
    ran out first, FAILED where the point or its values are not finite."""


def _solve(
    level, x0, mode, swap, lo, hi, *, e1, e3, idx, r1, r2, fn, refine="newton", n_steps=_N_KKT
):
    """Newton-KKT on a batch of problems (optax L-BFGS first for ``refine="optax"``).

    The per-problem arrays come first: level (n,), starts x0 (n, 2), `Mode` (n,), swap
    (n,), and the box lo, hi of each problem, shape (n, 2) or (2,); the design family
    (e1, e3), criterion (idx, fn) and range (r1, r2) are keywords. At most n_steps
    Newton steps; ``converged`` is the KKT test of `_kkt._status` at the point returned.
    """
    n = np.shape(level)[0]
    lo, hi = np.broadcast_to(lo, (n, 2)), np.broadcast_to(hi, (n, 2))
    rest = (e1, e3, idx, r1, r2)
    if refine == "optax":
        batched = (level, x0, mode, swap, lo, hi)
        x0 = chunked(_al_kernel, _SOLVE_CHUNK, batched, *rest, fn=fn)
    out = _kkt_solve(
        level, x0, mode, swap, lo, hi, e1=e1, e3=e3, idx=idx, r1=r1, r2=r2, fn=fn,
        n_steps=int(n_steps),
    )  # fmt: skip
    x, ok, value = out[0], out[3], out[4]
    finite = np.all(np.isfinite(x), axis=-1) & np.all(np.isfinite(value), axis=-1)
    status = np.asarray(status_code(ok, failed=~finite))
    return _Solved(*out, status)
