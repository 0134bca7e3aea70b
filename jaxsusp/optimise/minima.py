"""Lines of minima (the paper's eq. 38, docs/model.md §6): the best eps4 for each eps2."""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import _xarray
from .._cache import first_call_notice
from .._jit import chunked
from .._status import nan_where_failed
from .._validate import check_greater, check_range
from ..criteria.integrals import RMS
from ..model.design import Design
from ._common import (
    _LINE_CHUNK,
    _LINE_GRID,
    _check_bounds,
    _check_criterion,
    _check_n,
    _check_refine,
    _check_scalar,
    _crit_and_phi,
    _crit_and_rms,
    _kernel,
    _rms_one,
    _split_criterion,
    _to_jax,
)
from ._optax import _minimise_1d
from ._secant import _secant_1d


class MinimaLine(NamedTuple):
    """A line of minima: for each eps2, the eps4 minimising the criterion.

    Every field has the shape of the ``eps2`` given; all are dimensionless.
    """

    eps2: jax.Array
    """Stiffness ratio k_s / k_sv, as given."""
    eps4: jax.Array
    """Refined minimiser (dissipation factor)."""
    U: jax.Array
    """Ride criterion at the minimiser."""
    Phi: jax.Array
    """Wheel-travel criterion at the minimiser."""
    gamma: jax.Array
    """Handling criterion at the minimiser."""
    value: jax.Array
    """The criterion minimised (equal to U or gamma for "ride" or "handling")."""
    grad: jax.Array
    """d criterion / d log eps4 at the refined point."""
    curvature: jax.Array
    """d² criterion / d (log eps4)² at the refined point (> 0 at a minimum)."""
    on_bound: jax.Array
    """True where the least value in eps4_bounds lies on a bound, grad pointing out of
    the box (a KKT point, not an interior minimum)."""
    converged: jax.Array
    """The first-order test holds at eps4: an interior minimum with
    |grad| <= 1e-8 |value| and curvature > 0, or a KKT point on a bound (``on_bound``)."""
    status: jax.Array = 0
    """`jaxsusp.Status` codes: OK where converged, MAX_ITERATIONS where the secant steps
    ran out first, FAILED (NaN values) where the criterion is not finite."""

    to_xarray = _xarray.to_xarray


def ride_eps4_limit(eps1, eps3):
    """The ride line of minima as r2 -> inf: eps4 = sqrt(eps1 eps3), for every eps2.

    Over r in [0, inf) the ride integral has the closed form (docs/model.md §10)

        ∫ u² dr = pi (eps1 eps3 + eps4²) / (2 eps1 eps3² eps4 (eps2 - 1)),

    the conventional suspension's with 2 xi = eps4, divided by eps2 - 1; it is least at
    ``eps4* = sqrt(eps1 eps3)`` whatever eps2. Then the time constant of the spring's
    zero, T eps2 = eps4 / omega_s (s), equals ``sqrt(m_u / k_t)``, one over the
    wheel-hop frequency. Over the default range [0, 20] the ride line lies within
    0.3 % of it; `minima_line` starts its search there.

    Parameters
    ----------
    eps1
        Mass ratio m_u / m_s (dimensionless), > 0.
    eps3
        Stiffness ratio k_s / k_t (dimensionless), > 0.

    Returns
    -------
    jax.Array
        sqrt(eps1 eps3) (dimensionless), broadcast over the inputs.

    Examples
    --------
    >>> import jaxsusp.optimise as opt
    >>> round(float(opt.ride_eps4_limit(0.15, 0.2)), 6)
    0.173205
    """
    return jnp.sqrt(jnp.asarray(eps1, dtype=float) * jnp.asarray(eps3, dtype=float))


def _line_one(e1, e2, e3, idx, r1, r2, blo, bhi, fn, n_grid):
    fun = lambda b: _crit_and_phi(Design(e1, e2, e3, jnp.exp(b)), fn, idx, r1, r2)[0]  # noqa: E731
    b, f, g, h, status, on_bound, ok = _minimise_1d(fun, blo, bhi, n_grid)
    c = _rms_one(Design(e1, e2, e3, jnp.exp(b)), r1, r2)
    return _failed_nan(
        MinimaLine(e2, jnp.exp(b), c.U, c.Phi, c.gamma, f, g, h, on_bound, ok, status)
    )


@_kernel(static_argnames=("fn", "n_grid", "refine"))
def _line_kernel(e1, e2, e3, idx, r1, r2, blo, bhi, fn, n_grid, refine):
    if refine == "optax":
        one = lambda a, b, c, i: _line_one(a, b, c, i, r1, r2, blo, bhi, fn, n_grid)  # noqa: E731
        return jax.vmap(one)(e1, e2, e3, idx)

    def fun(b, i):
        return _crit_and_rms(Design(e1[i], e2[i], e3[i], jnp.exp(b)), fn, idx[i], r1, r2)

    t0 = jnp.log(ride_eps4_limit(e1, e3))
    z = jnp.zeros_like(t0)
    b, f, g, h, c, status, on_bound, ok = _secant_1d(fun, blo, bhi, n_grid, t0, RMS(z, z, z))
    return _failed_nan(
        MinimaLine(e2, jnp.exp(b), c.U, c.Phi, c.gamma, f, g, h, on_bound, ok, status)
    )


def _failed_nan(line):
    """NaN in the computed values of the FAILED lanes (eps2, an input, is kept)."""
    values = nan_where_failed(line.status, line[1:8])
    return line._replace(**dict(zip(line._fields[1:8], values)))


def _line(e1, e2, e3, idx, r1, r2, blo, bhi, fn, n_grid, refine="newton"):
    """The line kernel on flat arrays e1, e2, e3, idx of one length, in fixed-size chunks."""
    batched = (e1, e2, e3, np.asarray(idx, dtype=np.int32))
    static = dict(fn=fn, n_grid=n_grid, refine=refine)
    return chunked(_line_kernel, _LINE_CHUNK, batched, r1, r2, blo, bhi, **static)


@first_call_notice("minima_line")
def minima_line(
    eps1,
    eps3,
    eps2,
    criterion="ride",
    r_range=(0.0, 20.0),
    eps4_bounds=(0.01, 50.0),
    n_grid: int = _LINE_GRID,
    refine: str = "newton",
) -> MinimaLine:
    """Line of minima (paper eq. 38): for each eps2, the eps4 that minimises the criterion.

    For fixed eps1, eps3 and each value of eps2, minimise f(eps4) = U ("ride"),
    gamma ("handling"), Phi ("travel") or ``criterion(Design)`` over
    ``eps4_bounds`` (docs/model.md §6), in t = log eps4: the least of ``n_grid``
    log-spaced values and of the closed-form ride optimum `ride_eps4_limit`, then
    12 safeguarded secant (Illinois) steps on the exact df/dt (forward mode) inside
    the bracket of the best point's neighbours where df/dt changes sign, and
    d²f/dt² by a central difference of the exact df/dt (step 1e-4); vmapped over
    eps2. Convergence test, at the eps4 returned: ``|df/dt| <= 1e-8 f`` and
    ``d²f/dt² > 0`` inside the bounds, or df/dt pointing out of the box on a bound
    (a KKT point: ``on_bound`` and ``converged``); else ``status`` says why.
    ``refine="optax"`` instead refines the best grid point by optax L-BFGS (zoom
    line search) and 4 Newton steps: the same answers, a heavier program to compile.

    Parameters
    ----------
    eps1
        Mass ratio m_u / m_s (dimensionless), scalar > 0.
    eps3
        Stiffness ratio k_s / k_t (dimensionless), scalar > 0.
    eps2
        Stiffness ratios k_s / k_sv (dimensionless), array of shape (n,) or scalar,
        each > 1.
    criterion
        ``"ride"``, ``"handling"``, ``"travel"``, or a callable ``f(design) -> scalar``
        on one scalar `Design` (JAX traceable and twice differentiable).
    r_range
        Frequency range ``(r1, r2)`` of the RMS criteria, in units of omega_s,
        ``0 <= r1 < r2 < inf``.
    eps4_bounds
        ``(lo, hi)`` of the dissipation factor eps4 (dimensionless), ``0 < lo < hi < inf``.
    n_grid
        Size of the coarse eps4 grid (static), >= 3.
    refine
        ``"newton"`` (default) or ``"optax"`` (static), as above.

    Returns
    -------
    MinimaLine
        Fields ``eps2, eps4, U, Phi, gamma, value, grad, curvature, on_bound,
        converged, status`` of the shape of ``eps2`` (dimensionless). ``converged``
        is True at an interior minimum meeting the optimality condition and at a KKT
        point on a bound (``on_bound=True``).

    Raises
    ------
    ValueError
        For eps1 or eps3 not scalar and > 0, eps2 <= 1, bad bounds, range,
        criterion, n_grid or refine (the message names the parameter and its range).

    Examples
    --------
    >>> import jaxsusp.optimise as opt
    >>> line = opt.minima_line(0.15, 0.2, [2.0, 5.0], "handling")
    >>> bool(line.converged.all()), [round(float(e), 4) for e in line.eps4]
    (True, [0.3346, 0.8675])
    """
    e1 = _check_scalar("eps1", eps1)
    e3 = _check_scalar("eps3", eps3)
    check_greater("eps2", eps2, 1.0)
    _check_criterion(criterion)
    r1, r2 = check_range("r_range", r_range)
    lo, hi = _check_bounds("eps4_bounds", eps4_bounds, 0.0)
    n_grid = _check_n("n_grid", n_grid, 3)
    _check_refine(refine)
    e2 = np.asarray(eps2, dtype=np.float64)
    flat = e2.reshape(-1)
    fn, idx = _split_criterion(criterion)
    ones = np.ones_like(flat)
    idx = np.full(flat.shape, idx, dtype=np.int32)
    blo, bhi = math.log(lo), math.log(hi)
    out = _line(e1 * ones, flat, e3 * ones, idx, r1, r2, blo, bhi, fn, n_grid, refine)
    return _to_jax(jax.tree_util.tree_map(lambda x: x.reshape(e2.shape), out))
