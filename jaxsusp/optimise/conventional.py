"""The best damping ratio of the spring-and-damper baseline (docs/model.md §8)."""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp

from .. import _xarray
from .._cache import first_call_notice
from .._status import nan_where_failed
from .._validate import check_range
from ..criteria.integrals import RMS
from ..model.design import ConventionalDesign
from ._common import (
    _LINE_GRID,
    _check_bounds,
    _check_criterion,
    _check_n,
    _check_refine,
    _check_scalar,
    _crit_and_rms,
    _kernel,
    _rms_one,
    _split_criterion,
)
from ._optax import _minimise_1d
from ._secant import _secant_1d


class ConventionalOptimum(NamedTuple):
    """Best damping ratio of the spring-and-damper baseline (docs/model.md §8).

    Scalar fields, all dimensionless.
    """

    xi: jax.Array
    """Damping ratio c / (2 sqrt(k m_s)) of the optimum."""
    U: jax.Array
    """Ride criterion at the optimum."""
    Phi: jax.Array
    """Wheel-travel criterion at the optimum."""
    gamma: jax.Array
    """Handling criterion at the optimum."""
    value: jax.Array
    """The criterion minimised."""
    grad: jax.Array
    """d criterion / d log xi at xi (relative to value below 1e-8 when converged)."""
    on_bound: jax.Array
    """True where the least value in xi_bounds lies on a bound."""
    converged: jax.Array
    """The first-order test holds at xi: an interior minimum with |grad| <= 1e-8 |value|
    and curvature > 0, or a KKT point on a bound (``on_bound``)."""
    status: jax.Array = 0
    """`jaxsusp.Status` code: OK where converged, MAX_ITERATIONS where the secant steps
    ran out first, FAILED (NaN values) where the criterion is not finite."""

    to_xarray = _xarray.to_xarray


@_kernel(static_argnames=("fn", "n_grid", "refine"))
def _conventional_kernel(e1, e3, idx, lo, hi, r1, r2, fn, n_grid, refine):
    design = lambda t: ConventionalDesign(e1, e3, jnp.exp(t))  # noqa: E731
    if refine == "optax":
        fun = lambda t: _crit_and_rms(design(t), fn, idx, r1, r2)[0]  # noqa: E731
        t, f, g, _, status, on_bound, ok = _minimise_1d(fun, lo, hi, n_grid)
        c = _rms_one(design(t), r1, r2)
        return _failed_nan(ConventionalOptimum(jnp.exp(t), *c, f, g, on_bound, ok, status))
    # Jazar's optimum over [0, inf), xi = sqrt(eps1 eps3) / 2, is the start.
    t0 = jnp.log(0.5 * jnp.sqrt(e1 * e3))[None]
    z = jnp.zeros(1)
    fun = lambda t, i: _crit_and_rms(design(t), fn, idx, r1, r2)  # noqa: E731
    out = _secant_1d(fun, lo, hi, n_grid, t0, RMS(z, z, z))
    t, f, g, _, c, status, on_bound, ok = jax.tree_util.tree_map(lambda x: x[0], out)
    return _failed_nan(ConventionalOptimum(jnp.exp(t), *c, f, g, on_bound, ok, status))


def _failed_nan(opt):
    """NaN in the values (xi to grad) where the status is FAILED."""
    return opt._replace(**dict(zip(opt._fields[:6], nan_where_failed(opt.status, opt[:6]))))


@first_call_notice("conventional_optimum")
def conventional_optimum(
    eps1,
    eps3,
    criterion="ride",
    r_range=(0.0, 20.0),
    xi_bounds=(1e-3, 10.0),
    n_grid: int = _LINE_GRID,
    refine: str = "newton",
) -> ConventionalOptimum:
    """Best damping ratio xi of the spring-and-damper baseline (docs/model.md §8).

    Minimises U ("ride"), gamma ("handling"), Phi ("travel") or
    ``criterion(ConventionalDesign)`` over xi in ``xi_bounds`` with the same eps1,
    eps3 (k in place of k_s, so the same omega_s) and frequency range, so that it
    compares with the air suspension's optima on equal terms. Grid and secant in
    log xi as in `minima_line`, started also from Jazar's optimum over [0, inf),
    xi = sqrt(eps1 eps3) / 2. Convergence test, at the xi returned: |grad| <= 1e-8
    |value| with positive curvature inside the bounds, or grad pointing out of the
    box on a bound (``on_bound``, a KKT point).

    Parameters
    ----------
    eps1
        Mass ratio m_u / m_s (dimensionless), scalar > 0.
    eps3
        Stiffness ratio k / k_t (dimensionless), scalar > 0.
    criterion
        ``"ride"``, ``"handling"``, ``"travel"`` or a callable on one scalar
        `ConventionalDesign`.
    r_range
        Frequency range ``(r1, r2)`` of the RMS criteria, in units of omega_s.
    xi_bounds
        ``(lo, hi)`` of the damping ratio (dimensionless), ``0 < lo < hi < inf``.
    n_grid
        Size of the coarse xi grid (static), >= 3.
    refine
        ``"newton"`` (default) or ``"optax"``, as in `minima_line`.

    Returns
    -------
    ConventionalOptimum
        ``xi, U, Phi, gamma, value, grad, on_bound, converged, status`` (scalars).

    Raises
    ------
    ValueError
        For eps1, eps3 not scalar > 0, or bad bounds, range or criterion.

    Examples
    --------
    >>> import jaxsusp.optimise as opt
    >>> c = opt.conventional_optimum(0.15, 0.2)
    >>> bool(c.converged), round(float(c.xi), 4), round(float(c.U), 4)
    (True, 0.0904, 2.1068)
    """
    e1 = _check_scalar("eps1", eps1)
    e3 = _check_scalar("eps3", eps3)
    _check_criterion(criterion)
    r1, r2 = check_range("r_range", r_range)
    lo, hi = _check_bounds("xi_bounds", xi_bounds, 0.0)
    n_grid = _check_n("n_grid", n_grid, 3)
    _check_refine(refine)
    fn, idx = _split_criterion(criterion)
    blo, bhi = math.log(lo), math.log(hi)
    return _conventional_kernel(e1, e3, idx, blo, bhi, r1, r2, fn, n_grid, refine)
