"""The paper's alternatives (points 2 and 3) of an off-optimal design (docs/model.md §6)."""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import _xarray
from .._cache import first_call_notice
from .._status import nan_where_failed
from .._validate import check_range
from ..criteria.integrals import RMS
from ..model.design import Design
from ._common import (
    _box,
    _check_bounds,
    _check_criterion,
    _check_n,
    _check_refine,
    _check_scalar,
    _split_criterion,
    _to_jax,
)
from ._problems import _N_KKT_EQ, Mode, _grid, _near_level
from ._solve import _solve


class Alternatives(NamedTuple):
    """The paper's points 2 and 3 for an off-optimal point 1 (same eps1, eps3)."""

    design: Design
    """Point 1, as given."""
    same_objective: Design
    """Point 2: equal criterion and least Phi."""
    same_Phi: Design
    """Point 3: equal Phi and least criterion."""
    rms: RMS
    """U, Phi, gamma of points 1, 2, 3 (each field of shape (3,), dimensionless)."""
    value: jax.Array
    """Criterion of points 1, 2, 3, shape (3,)."""
    Phi_improvement: jax.Array
    """100 (Phi_1 - Phi_2) / Phi_1, in %."""
    value_improvement: jax.Array
    """100 (value_1 - value_3) / value_1, in %."""
    on_bound: jax.Array
    """(2, 2): eps2, eps4 of points 2 and 3 on their bounds."""
    converged: jax.Array
    """(2,): points 2 and 3 satisfy their KKT conditions to tolerance."""
    status: jax.Array = 0
    """(2,): `jaxsusp.Status` codes of points 2 and 3 (OK where converged; otherwise
    MAX_ITERATIONS, STALLED or INFEASIBLE, as in `pareto_front`; FAILED: no meaningful
    value, and that point's eps2, eps4, RMS, criterion and improvement are NaN)."""

    to_xarray = _xarray.to_xarray


def _check_design(design):
    if not isinstance(design, Design):
        raise ValueError(f"design must be a scalar jaxsusp.Design; got {type(design).__name__}")
    return (
        _check_scalar("eps1", design.eps1),
        _check_scalar("eps2", design.eps2, 1.0),
        _check_scalar("eps3", design.eps3),
        _check_scalar("eps4", design.eps4),
    )


@first_call_notice("alternatives")
def alternatives(
    design: Design,
    criterion="ride",
    eps2_bounds=(1.02, 20.0),
    eps4_bounds=(0.01, 50.0),
    r_range=(0.0, 20.0),
    n_grid: int = 48,
    refine: str = "newton",
) -> Alternatives:
    """The paper's alternatives (points 2 and 3) of an off-optimal design (point 1).

    With eps1 and eps3 of ``design`` fixed and eps2, eps4 free in the bounds
    (docs/model.md §6): point 2 (``same_objective``) minimises Phi subject to
    f = f(point 1), and point 3 (``same_Phi``) minimises f subject to
    Phi = Phi(point 1), where f is U ("ride"), gamma ("handling") or a callable.
    Each is refined as in `pareto_front` (an equality constraint, at most 60
    iterations), with the same convergence test at the point returned; ``status``
    says why a point is not converged (INFEASIBLE where no design in the bounds has
    the level: the least-violation point is returned). Improvements are in per cent.

    Parameters
    ----------
    design
        A scalar `Design` (point 1), dimensionless eps1 > 0, eps2 > 1, eps3 > 0, eps4 > 0.
    criterion
        As in `minima_line`.
    eps2_bounds
        ``(lo, hi)`` of eps2, ``1 < lo < hi < inf``.
    eps4_bounds
        ``(lo, hi)`` of eps4, ``0 < lo < hi < inf``.
    r_range
        Frequency range ``(r1, r2)`` of the RMS criteria, in units of omega_s.
    n_grid
        Coarse grid size per axis (static), >= 3.
    refine
        ``"newton"`` (default) or ``"optax"``, as in `pareto_front`.

    Returns
    -------
    Alternatives
        ``design, same_objective, same_Phi, rms, value, Phi_improvement (%),
        value_improvement (%), on_bound, converged``.

    Raises
    ------
    ValueError
        For an invalid design, bounds, criterion or refine.

    Examples
    --------
    >>> import jaxsusp, jaxsusp.optimise as opt
    >>> alt = opt.alternatives(jaxsusp.Design(0.15, 5.18, 0.2, 1.8))
    >>> round(float(alt.value_improvement), 1), round(float(alt.Phi_improvement), 1)
    (59.2, 2.5)
    """
    e1, e2, e3, e4 = _check_design(design)
    _check_criterion(criterion)
    _check_refine(refine)
    n_grid = _check_n("n_grid", n_grid, 3)
    lo, hi = _box(
        _check_bounds("eps2_bounds", eps2_bounds, 1.0),
        _check_bounds("eps4_bounds", eps4_bounds, 0.0),
    )
    r1, r2 = check_range("r_range", r_range)
    fn, idx = _split_criterion(criterion)
    x1 = np.array([math.log(e2 - 1.0), math.log(e4)])
    grid = _grid(e1, e3, idx, r1, r2, lo, hi, x1, fn, n_grid)
    xs, fg, pg, f1, c1 = jax.tree_util.tree_map(np.asarray, grid)
    # Point 2: least Phi with criterion = f1; point 3: least criterion with Phi = Phi1.
    x0 = np.stack([_near_level(xs, pg, fg, f1, x1), _near_level(xs, fg, pg, c1.Phi, x1)])
    levels, modes, swaps = np.stack([f1, c1.Phi]), np.full(2, Mode.EQ), np.array([True, False])
    rest = dict(e1=e1, e3=e3, idx=idx, r1=r1, r2=r2, fn=fn, refine=refine, n_steps=_N_KKT_EQ)
    out = _solve(levels, x0, modes, swaps, lo, hi, **rest)
    status = np.asarray(out.status)
    # A failed point 2 or 3 has no meaningful value: NaN in its design, RMS and criterion.
    rms2, val2, x2 = nan_where_failed(status, (out.rms, out.value[:, 0], out.x))
    rms = jax.tree_util.tree_map(lambda a, b: np.concatenate([a[None], b]), c1, rms2)
    val = np.concatenate([f1[None], val2])
    e2s, e4s = 1.0 + np.exp(x2[:, 0]), np.exp(x2[:, 1])
    pick = lambda i: Design(e1, jnp.asarray(e2s[i]), e3, jnp.asarray(e4s[i]))  # noqa: E731
    return Alternatives(
        design=design,
        same_objective=pick(0),
        same_Phi=pick(1),
        rms=_to_jax(rms),
        value=jnp.asarray(val),
        Phi_improvement=jnp.asarray(100.0 * (rms.Phi[0] - rms.Phi[1]) / rms.Phi[0]),
        value_improvement=jnp.asarray(100.0 * (val[0] - val[2]) / val[0]),
        on_bound=jnp.asarray(out.on_bound),
        converged=jnp.asarray(out.converged),
        status=jnp.asarray(status),
    )
