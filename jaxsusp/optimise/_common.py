"""Shared pieces of the optimisers: criteria, coordinates, input checks, the kernels' jit.

Named criteria are passed to the kernels as a dynamic index into (U, Phi, gamma), so
that "ride", "travel" and "handling" share one compilation; a callable is static.
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from .._jit import CHUNK, lazy_jit
from .._validate import check_greater, check_positive
from ..criteria.integrals import RMS
from ..criteria.integrals import traced_squared_integrals as _integrals_one
from ..model.design import Design

CRITERIA = {"ride": "U", "handling": "gamma", "travel": "Phi"}
"""Criterion names and the `RMS` field each one minimises."""

GRAD_TOL = 1e-8
"""Optimality condition: |d f / d log eps| <= GRAD_TOL * |f| at a refined point."""

CON_TOL = 1e-10
"""Relative violation of an equality (or active) constraint accepted at a refined point."""

_FIELDS = ("U", "Phi", "gamma")

_LINE_CHUNK = CHUNK
"""Points of a line of minima per call of the line kernel (`jaxsusp._jit.chunked`)."""
_LINE_GRID = 8
_REFINE = ("newton", "optax")
_SOLVE_CHUNK = 16
"""2-D problems per call of the optax start kernel, a width of `jaxsusp._jit.BATCH_WIDTHS`."""

# --------------------------------------------------------------------------- criteria


def _rms_one(design, r1, r2) -> RMS:
    i = _integrals_one(design, r1, r2)
    w = r2 - r1
    return RMS(U=jnp.sqrt(i.u2 / w), Phi=jnp.sqrt(i.eta2 / w), gamma=jnp.sqrt(i.tau2 / w))


def _crit_and_phi(design, fn, idx, r1, r2):
    """(criterion, Phi) of one scalar design, from one evaluation of the poles."""
    c = _rms_one(design, r1, r2)
    if fn is not None:
        return jnp.asarray(fn(design), dtype=float), c.Phi
    return jnp.stack([c.U, c.Phi, c.gamma])[idx], c.Phi


def _crit_and_rms(design, fn, idx, r1, r2):
    """(criterion, RMS) of one scalar design, from one evaluation of the poles."""
    c = _rms_one(design, r1, r2)
    if fn is not None:
        return jnp.asarray(fn(design), dtype=float), c
    return jnp.stack([c.U, c.Phi, c.gamma])[idx], c


def _split_criterion(criterion):
    """(static callable or None, dynamic index) for a criterion name or callable."""
    if callable(criterion):
        return criterion, 0
    return None, _FIELDS.index(CRITERIA[criterion])


def _to_design(e1, e3, x):
    """The design at x = (log(eps2 - 1), log eps4)."""
    return Design(e1, 1.0 + jnp.exp(x[0]), e3, jnp.exp(x[1]))


def _finite(v):
    return jnp.where(jnp.isfinite(v), v, jnp.inf)


def _clip(x, lo, hi):
    # Unlike jnp.clip, the derivative at a bound is the one-sided one from inside (not 1/2).
    return jnp.where(x < lo, lo, jnp.where(x > hi, hi, x))


# --------------------------------------------------------------------------- input checks


def _check_criterion(criterion):
    if callable(criterion) or criterion in CRITERIA:
        return
    raise ValueError(
        f"criterion must be one of {sorted(CRITERIA)} or a callable f(design) -> scalar; "
        f"got {criterion!r}"
    )


def _check_refine(refine):
    if refine not in _REFINE:
        raise ValueError(f"refine must be one of {list(_REFINE)}; got {refine!r}")


def _check_scalar(name, x, lower=0.0):
    if np.ndim(x) != 0:
        raise ValueError(f"{name} must be a scalar (one design family); got shape {np.shape(x)}")
    if lower == 0.0:
        check_positive(name, x)
    else:
        check_greater(name, x, lower)
    return float(x)


def _check_bounds(name, bounds, lower):
    try:
        lo, hi = (float(v) for v in bounds)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name} must be a pair (lo, hi) of numbers; got {bounds!r}") from err
    if not (math.isfinite(lo) and math.isfinite(hi) and lower < lo < hi):
        raise ValueError(
            f"{name} must satisfy {lower:g} < lo < hi < inf (allowed range ({lower:g}, inf)); "
            f"got ({lo}, {hi})"
        )
    return lo, hi


def _check_n(name, n, least=2):
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < least:
        raise ValueError(f"{name} must be an integer >= {least}; got {n!r}")
    return int(n)


def _box(eps2_bounds, eps4_bounds):
    """Bounds of (log(eps2 - 1), log eps4)."""
    lo = np.array([math.log(eps2_bounds[0] - 1.0), math.log(eps4_bounds[0])])
    hi = np.array([math.log(eps2_bounds[1] - 1.0), math.log(eps4_bounds[1])])
    return lo, hi


# --------------------------------------------------------------------------- batching


def _kernel(*, static_argnames=()):
    """Decorator: `jax.jit` built at the first call, compiled with `jaxsusp._jit.QUICK_COMPILE`
    (the kernels take and return NumPy, so they are never traced)."""
    return lazy_jit(static_argnames=static_argnames, quick=True)


def _to_jax(tree):
    """The NumPy leaves of a result as JAX arrays (a transfer; nothing is compiled)."""
    return jax.tree_util.tree_map(jnp.asarray, tree)
