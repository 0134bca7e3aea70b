"""The one first-order test of every 1-D optimiser, and its safeguarded Newton step.

Shared infrastructure of the 1-D minimisers (lines of minima and the conventional
optimum in `jaxsusp.optimise`, the comfort optimum, the orifice optimum of
`jaxsusp.nonlinear`): each minimises f(t) over t in [lo, hi] in a log coordinate t and
calls `certify_1d` at the point it returns, with f' and f'' evaluated there.

The test (``converged``) holds at t when

- t is interior, f'' > ``curvature`` and |f'| <= ``gtol`` and, where ``xtol`` is
  given, the estimated distance to the minimiser |f'| / f'' <= ``xtol`` (in t's own
  units: a relative error in eps4, xi or C); or
- t is on a bound and f' points out of the box (f' >= 0 at lo, f' <= 0 at hi): a KKT
  point, whose multiplier is |f'|; ``on_bound`` says so and the distance is 0.

The last step being small is never part of it. Where the test fails the point is
still returned, with `jaxsusp.Status.MAX_ITERATIONS` (or ``STALLED`` where the caller
says the iteration stalled); a non-finite f or f' is ``FAILED``.

Every function takes NumPy or JAX arrays alike (jittable). `certify_1d` computes in
NumPy where none of its arguments is a JAX array (a certificate of a result already
in NumPy, as in `jaxsusp.optimise.pareto_front`): eager `jax.numpy` there would
compile a small program for each of its dozen operations on the first call.

Examples
--------
>>> import numpy as np
>>> from jaxsusp._optimality import certify_1d
>>> c = certify_1d(0.3, 1.0, 2e-9, 4.0, 0.0, 1.0, gtol=1e-8, xtol=1e-6)
>>> bool(c.converged), float(c.error), int(c.status)
(True, 5e-10, 0)
>>> bool(certify_1d(0.0, 1.0, 0.5, 4.0, 0.0, 1.0, gtol=1e-8).on_bound)
True
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ._status import Status


class Certificate(NamedTuple):
    """The first-order test at one point (arrays of the batch shape)."""

    converged: object
    """The test holds at the point (interior stationary point or KKT point on a bound)."""
    on_bound: object
    """The point is on a bound with f' pointing out of the box (a KKT point)."""
    error: object
    """Estimated distance to the minimiser, |f'| / f'' (0 on a bound; inf without
    positive curvature), in the units of t."""
    status: object
    """`jaxsusp.Status` codes (int32)."""


def certify_1d(t, f, g, h, lo, hi, *, gtol, xtol=None, curvature=0.0, stalled=None):
    """The first-order test of a 1-D minimiser at t (see the module docstring).

    Parameters
    ----------
    t, f, g, h
        The point, f, f' and f'' there (any shape; NumPy or JAX).
    lo, hi
        The bounds of t.
    gtol
        Largest |f'| accepted at an interior point (absolute: scale it by |f| for a
        relative test).
    xtol
        Largest estimated distance |f'| / f'' accepted at an interior point, in the
        units of t, or None for no such test.
    curvature
        Least f'' accepted at an interior point (an upper bound on the error of f'').
    stalled
        Mask of cases whose iteration stalled (their status is STALLED, not
        MAX_ITERATIONS, where the test fails).

    Returns
    -------
    Certificate
        converged, on_bound, error and status.
    """
    args = (t, f, g, h, lo, hi, gtol, xtol, curvature, stalled)
    xp = jnp if any(isinstance(a, jax.Array) for a in args) else np
    t, f, g, h = (xp.asarray(x) for x in (t, f, g, h))
    at_lo, at_hi = t <= lo, t >= hi
    on_bound = (at_lo & (g >= 0)) | (at_hi & (g <= 0))
    finite = xp.isfinite(f) & xp.isfinite(g)
    curved = h > curvature
    with np.errstate(invalid="ignore", divide="ignore"):
        error = xp.where(
            on_bound, 0.0, xp.where(curved, xp.abs(g) / xp.where(curved, h, 1.0), xp.inf)
        )
        interior = ~at_lo & ~at_hi & curved & (xp.abs(g) <= gtol)
        if xtol is not None:
            interior = interior & (error <= xtol)
    ok = finite & (on_bound | interior)
    code = xp.where(ok, int(Status.OK), int(Status.MAX_ITERATIONS))
    if stalled is not None:
        code = xp.where(~ok & xp.asarray(stalled, bool), int(Status.STALLED), code)
    code = xp.where(finite, code, int(Status.FAILED)).astype(xp.int32)
    return Certificate(ok, on_bound & finite, xp.where(finite, error, xp.nan), code)


def newton_step_1d(t, g, h, lo, hi, *, max_step, a=None, b=None):
    """The safeguarded Newton step from t on f' (g) and f'' (h): the new point.

    ``t - g / h`` where h > 0, limited to ``max_step`` and kept in [lo, hi]; a step of
    ``max_step`` downhill where h <= 0. With a bracket [a, b] of the minimiser (f' < 0
    at a, > 0 at b; an end may be a bound), a point outside it is replaced by the
    bracket's midpoint.
    """
    t, g, h = (jnp.asarray(x) for x in (t, g, h))
    newton = -g / jnp.where(h > 0, h, 1.0)
    step = jnp.where(h > 0, jnp.clip(newton, -max_step, max_step), -jnp.sign(g) * max_step)
    new = jnp.clip(t + step, lo, hi)
    if a is not None:
        inside = (new >= jnp.minimum(a, b)) & (new <= jnp.maximum(a, b))
        new = jnp.where(inside, new, 0.5 * (a + b))
    return jnp.where(jnp.isfinite(new), new, t)


def shrink_bracket(a, b, t, g):
    """The bracket [a, b] (f' < 0 at a, > 0 at b) with t (f'(t) = g) replacing the end on
    its side; unchanged where g is not finite."""
    a, b, t, g = (jnp.asarray(x) for x in (a, b, t, g))
    ok = jnp.isfinite(g)
    return jnp.where(ok & (g < 0), t, a), jnp.where(ok & (g > 0), t, b)
