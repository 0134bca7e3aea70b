"""The orifice that minimises a road criterion on a car: the comfort optimum (docs/model.md §9-§10)."""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import _xarray
from .._cache import first_call_notice
from .._jit import lazy_jit, pad_batch
from .._optimality import certify_1d, newton_step_1d, shrink_bracket
from .._status import nan_where_failed
from .._validate import is_traced
from ..criteria.road import RoadResponse, road_velocity_psd
from ..criteria.road import criterion_field as _check_criterion
from ..criteria.road import traced_road_field as _field_one
from ..model.car import QuarterCar
from ..model.design import Design


class ComfortOptimum(NamedTuple):
    """The eps4 (and orifice resistance) that minimises a road criterion, per speed."""

    eps4: jax.Array
    """Optimal dissipation factor, shaped like the speeds."""
    R_F: jax.Array
    """The orifice resistance that gives this eps4 on the car, Pa/(kg/s)."""
    value: jax.Array
    """The criterion at the optimum (SI units of its `RoadResponse` field)."""
    interior: jax.Array
    """False where the grid minimum lay on the edge of eps4_range (the optimum may lie outside)."""
    converged: jax.Array = True
    """The first-order test holds at eps4 (see `comfort_optimum`): an interior minimum
    with ``log_eps4_error <= xtol``, or a KKT point on an end of eps4_range (``on_bound``)."""
    on_bound: jax.Array = False
    """eps4 is an end of eps4_range with the criterion's slope pointing out of it."""
    log_eps4_error: jax.Array = 0.0
    """Estimated distance to the minimiser in log eps4, |g| / h of g, h the first and
    second derivatives of log(criterion) in log eps4 at eps4 (0 on a bound)."""
    status: jax.Array = 0
    """`jaxsusp.Status` codes: OK where converged, MAX_ITERATIONS where the Newton steps
    ran out first, FAILED (NaN) for an invalid speed."""
    to_xarray = _xarray.to_xarray


@lazy_jit(static_argnames="n_newton")
def _optimum(car, g_v, grid, field_index, n_newton, xtol):
    # field_index is an input of the program: every criterion runs one compiled program
    e1, e2, e3 = car.eps1, car.eps2, car.eps3

    def log_f(x, gv):
        return jnp.log(_field_one(Design(e1, e2, e3, jnp.exp(x)), car, gv, field_index))

    def one(gv):
        x_grid = jnp.log(grid)
        lo, hi, n = x_grid[0], x_grid[-1], grid.shape[0]
        vals = jax.vmap(log_f, in_axes=(0, None))(x_grid, gv)
        i = jnp.nanargmin(vals)
        interior = (i > 0) & (i < n - 1)
        g = jax.grad(log_f)
        h = jax.grad(g)
        step_max = x_grid[1] - x_grid[0]
        # The grid neighbours bracket the least grid value; Newton stays inside.
        a0, b0 = x_grid[jnp.maximum(i - 1, 0)], x_grid[jnp.minimum(i + 1, n - 1)]

        def newton(_, s):
            x, a, b = s
            gx, hx = g(x, gv), h(x, gv)
            a, b = shrink_bracket(a, b, x, gx)
            return newton_step_1d(x, gx, hx, lo, hi, max_step=step_max, a=a, b=b), a, b

        x = jax.lax.fori_loop(0, n_newton, newton, (x_grid[i], a0, b0))[0]
        lf, gx, hx = log_f(x, gv), g(x, gv), h(x, gv)
        cert = certify_1d(x, lf, gx, hx, lo, hi, gtol=jnp.inf, xtol=xtol)
        value = jnp.exp(lf)
        # An invalid speed (possible only under jit) gives NaN, never a grid-edge eps4.
        ok = jnp.isfinite(value)
        out = (jnp.exp(x), value, interior & ok, cert.converged, cert.on_bound, cert.error)
        return nan_where_failed(cert.status, out) + (cert.status,)

    eps4, value, interior, conv, on_bound, err, status = jax.vmap(one)(g_v.reshape(-1))
    R_F = eps4 / car.eps4(1.0)
    out = (eps4, R_F, value, interior, conv, on_bound, err, status)
    return ComfortOptimum(*(x.reshape(g_v.shape) for x in out))


@first_call_notice("comfort_optimum")
def comfort_optimum(
    car: QuarterCar,
    road_class: str,
    speeds,
    *,
    criterion: str = "comfort_iso2631",
    eps4_range=(1e-2, 1e2),
    n_grid: int = 161,
    n_newton: int = 4,
    xtol: float = 1e-8,
) -> ComfortOptimum:
    """The eps4 (and R_F) of the car that minimises a road criterion, at each speed.

    eps1, eps2, eps3 are the car's own; eps4 is searched on a log grid of
    n_grid points over eps4_range, then refined by n_newton safeguarded Newton steps
    (`jaxsusp._optimality.newton_step_1d`, kept between the grid neighbours of the
    least grid value) on log(criterion) in log(eps4) (exact derivatives by
    `jax.grad`). Convergence test, at the eps4 returned, with g and h the first and
    second derivatives of log(criterion) in log eps4 there: h > 0 and the estimated
    distance to the minimiser ``log_eps4_error = |g| / h <= xtol`` inside the range,
    or g pointing out of the range at an end of it (a KKT point, ``on_bound``);
    otherwise ``converged`` is False and ``status`` MAX_ITERATIONS. R_F follows
    from eps4 = R_F x car.eps4(1). With w = 2 every variance is proportional to
    V Gd(n0), so the optimum is the same for every class and speed; only
    `value` (the RMS) scales, as sqrt(V Gd(n0)).

    Parameters
    ----------
    car
        the `QuarterCar`.
    road_class
        ``"A"`` to ``"H"``.
    speeds
        V in m/s, > 0, any shape S.
    criterion
        a `road_criterion` name, default ``"comfort_iso2631"``.
    eps4_range
        (lo, hi), 0 < lo < hi, the search range of eps4.
    n_grid, n_newton
        grid size (>= 3) and number of Newton steps (>= 0).
    xtol
        largest estimated distance to the minimiser in log eps4 accepted, > 0.

    Returns
    -------
    ComfortOptimum
        `ComfortOptimum` with fields of shape S.

    Raises
    ------
    ValueError
        for an unknown criterion or class, a non-positive speed, a bad range
        or grid size. Under jit an invalid speed gives NaN in eps4, R_F and
        value, and interior False.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp import optimise
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> o = optimise.comfort_optimum(car, "C", [10.0, 30.0])
    >>> bool(abs(o.eps4[0] - o.eps4[1]) < 1e-6 * o.eps4[0])
    True
    """
    field = _check_criterion(criterion)
    g_v = road_velocity_psd(road_class, speeds)
    lo, hi = (float(v) for v in eps4_range)
    if not (0.0 < lo < hi < math.inf):
        raise ValueError(f"eps4_range must satisfy 0 < lo < hi < inf; got {eps4_range!r}")
    if int(n_grid) < 3 or int(n_newton) < 0:
        raise ValueError(f"n_grid must be >= 3 and n_newton >= 0; got {n_grid}, {n_newton}")
    if not (float(xtol) > 0 and math.isfinite(float(xtol))):
        raise ValueError(f"xtol must be finite and > 0; got {xtol!r}")
    grid = np.geomspace(lo, hi, int(n_grid))
    idx = np.int32(RoadResponse._fields.index(field))
    xtol = np.float64(xtol)
    if is_traced(car, g_v):
        return _optimum(car, g_v, grid, idx, n_newton=int(n_newton), xtol=xtol)
    (flat,), restore = pad_batch([g_v])  # other numbers of speeds reuse the program
    return restore(_optimum(car, flat, grid, idx, n_newton=int(n_newton), xtol=xtol))
