"""The one status convention of every jaxsusp result.

Every result type carries ``status``: an integer array of `Status` codes, one per case
(shape of the batch; a scalar for a single case). Three outcomes are told apart:

- **ok** (`Status.OK`): the value passed its own test. For an optimiser or a fixed
  point that test is a first-order (stationarity or KKT) test evaluated at the returned
  point, never only "the last step was small". An optimum on a bound is a KKT point, so it
  is ok; the result names the active bound in its message or its own fields.
- **not certified** (`Status.MAX_ITERATIONS`, `Status.STALLED`, `Status.INFEASIBLE`): an
  optimiser or fixed point stopped before its test held. Its last iterate is returned
  (for an infeasible design, the least-violation point), and the code says why.
- **failed** (`Status.FAILED`): no meaningful value (solver error, unphysical state,
  non-finite). Every value field of that case is NaN.

The boolean fields that results expose (``converged``, ``feasible``, ``verified``,
``ok``) are read-only views of ``status`` (`is_ok`), with the same meaning everywhere.

Examples
--------
>>> import numpy as np
>>> from jaxsusp import Status
>>> s = np.array([Status.OK, Status.MAX_ITERATIONS, Status.FAILED])
>>> Status.is_ok(s).tolist(), Status.is_failed(s).tolist()
([True, False, False], [False, False, True])
>>> Status.describe(Status.STALLED)
'not certified: the iteration stalled before its convergence test held'
"""

from __future__ import annotations

import enum

import jax.numpy as jnp
import numpy as np


class Status(enum.IntEnum):
    """Outcome codes of a case (see the module docstring); stored as integers in results."""

    OK = 0
    MAX_ITERATIONS = 1
    STALLED = 2
    INFEASIBLE = 3
    FAILED = 4

    @classmethod
    def describe(cls, code) -> str:
        """The sentence a message gives for ``code``."""
        return _MESSAGES[cls(int(code))]

    @staticmethod
    def is_ok(status):
        """True where the case is ok (NumPy or JAX array in, same kind out)."""
        xp = jnp if _is_jax(status) else np
        return xp.asarray(status) == Status.OK

    @staticmethod
    def is_certified(status):
        """Alias of `is_ok` for optimisers: the returned point passed its convergence test."""
        return Status.is_ok(status)

    @staticmethod
    def is_failed(status):
        """True where the case failed (its values are NaN)."""
        xp = jnp if _is_jax(status) else np
        return xp.asarray(status) == Status.FAILED


_MESSAGES = {
    Status.OK: "ok",
    Status.MAX_ITERATIONS: (
        "not certified: the iteration cap was reached before its convergence test held"
    ),
    Status.STALLED: "not certified: the iteration stalled before its convergence test held",
    Status.INFEASIBLE: (
        "not certified: no point in the bounds meets every limit; the least-violation "
        "point is returned"
    ),
    Status.FAILED: "failed: no meaningful value (solver error, unphysical state or non-finite)",
}


def _is_jax(x) -> bool:
    import jax

    return isinstance(x, jax.Array) and not isinstance(x, np.ndarray)


def status_code(ok, *, failed=None, max_iterations=None, stalled=None, infeasible=None):
    """Combine boolean masks into `Status` codes (jittable; NumPy where no mask is a JAX array).

    ``failed`` wins over every other mask, then ``infeasible``, ``stalled`` and
    ``max_iterations``; where ``ok`` is False and no mask is set the case is
    ``MAX_ITERATIONS`` (stopped before its test held).

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> from jaxsusp._status import status_code
    >>> status_code(jnp.array([True, False, False]), failed=jnp.array([False, False, True])).tolist()
    [0, 1, 4]
    """
    masks = (ok, failed, max_iterations, stalled, infeasible)
    xp = jnp if any(_is_jax(m) for m in masks) else np
    ok = xp.asarray(ok, bool)
    code = xp.where(ok, int(Status.OK), int(Status.MAX_ITERATIONS))
    for mask, value in (
        (max_iterations, Status.MAX_ITERATIONS),
        (stalled, Status.STALLED),
        (infeasible, Status.INFEASIBLE),
        (failed, Status.FAILED),
    ):
        if mask is not None:
            code = xp.where(xp.asarray(mask, bool), int(value), code)
    return code.astype(xp.int32)


def nan_where_failed(status, tree):
    """NaN in every floating leaf of ``tree`` where ``status`` is FAILED (broadcast from the
    leading axes); other leaves unchanged. Jittable. Where neither ``status`` nor a leaf
    is a JAX array, that leaf is computed and returned in NumPy (no small eager programs
    to compile for a result already on the host)."""
    import jax

    def f(x):
        xp = jnp if (_is_jax(x) or _is_jax(status)) else np
        x = xp.asarray(x)
        if not xp.issubdtype(x.dtype, xp.floating):
            return x
        failed = xp.asarray(status) == Status.FAILED
        m = (
            failed.reshape(failed.shape + (1,) * (x.ndim - failed.ndim))
            if x.ndim >= failed.ndim
            else failed
        )
        return xp.where(m, xp.nan, x)

    return jax.tree_util.tree_map(f, tree)
