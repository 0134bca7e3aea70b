"""The Pareto front of a criterion against wheel travel Phi (docs/model.md §6)."""

from __future__ import annotations

from typing import NamedTuple

import jax
import numpy as np

from .. import _xarray
from .._cache import first_call_notice
from .._optimality import certify_1d
from .._status import nan_where_failed
from .._validate import check_range
from ._common import (
    GRAD_TOL,
    _box,
    _check_bounds,
    _check_criterion,
    _check_n,
    _check_refine,
    _check_scalar,
    _split_criterion,
    _to_jax,
)
from ._problems import _FD_CURVATURE, Mode, _best, _grid
from ._solve import _solve
from .minima import MinimaLine


class ParetoFront(NamedTuple):
    """Least criterion for each level of Phi over eps2 and eps4, and the line of minima.

    Fields have shape ``(n,)`` (``on_bound`` ``(n, 2)``); all are dimensionless.
    """

    level: jax.Array
    """The level of Phi: each point minimises the criterion subject to Phi <= level."""
    eps2: jax.Array
    """Stiffness ratio k_s / k_sv of the optimum."""
    eps4: jax.Array
    """Dissipation factor of the optimum."""
    U: jax.Array
    """Ride criterion at the optimum."""
    Phi: jax.Array
    """Wheel-travel criterion at the optimum."""
    gamma: jax.Array
    """Handling criterion at the optimum."""
    value: jax.Array
    """The criterion minimised."""
    multiplier: jax.Array
    """Lagrange multiplier of Phi <= level: -d value / d Phi along the front (>= 0)."""
    on_bound: jax.Array
    """(n, 2): eps2 and eps4 pressed against their bounds."""
    converged: jax.Array
    """KKT conditions hold to tolerance (stationarity 1e-8, constraint 1e-10, signs,
    complementarity, curvature along the free directions above the error of its
    difference Hessian)."""
    line: MinimaLine
    """The line of minima over the same eps2 range (n points), for comparison."""
    status: jax.Array = 0
    """(n,) `jaxsusp.Status` codes: OK where converged (on a bound too: a KKT point, see
    ``on_bound``), MAX_ITERATIONS where the evaluations ran out first, STALLED (the
    trust radius collapsed, or a Fritz-John point), FAILED (NaN)."""

    to_xarray = _xarray.to_xarray


@first_call_notice("pareto_front")
def pareto_front(
    eps1,
    eps3,
    criterion="ride",
    n: int = 64,
    eps2_bounds=(1.02, 20.0),
    eps4_bounds=(0.01, 50.0),
    r_range=(0.0, 20.0),
    n_grid: int = 48,
    refine: str = "newton",
) -> ParetoFront:
    """Pareto front of the criterion against wheel travel Phi, over eps2 and eps4.

    The front is the lower envelope ``f*(L) = min f subject to Phi <= L``
    (docs/model.md §6) for ``n`` levels L spanning ``[min Phi, Phi at min f]``
    over the box (beyond that range the constraint is inactive and f* stays at its
    minimum). Each level starts from the best feasible point of an ``n_grid`` x
    ``n_grid`` grid in (log(eps2 - 1), log eps4) and is refined by the Newton-KKT
    core (`jaxsusp.optimise.newton_kkt`: trust-region SQP, Newton on the KKT
    conditions near the solution; at most 30 iterations, the first trust radius 0.5
    in the log coordinates) with exact first derivatives and their central
    differences as second derivatives, all levels in one batch; a level stops once its
    test holds. Convergence test, at the point returned: the KKT residual of the
    problem (objective scaled by its value at the start, Phi - level by the level):
    the gradient of the Lagrangian, bounds included, <= 1e-8, the constraint within
    1e-10 (relative), multipliers >= 0 and complementary (a point on a bound is a KKT
    point: ``converged`` and ``on_bound``); no Fritz-John point (no KKT multipliers);
    and curvature along the free directions above the difference Hessian's error.
    Where it fails, ``converged`` is False and ``status`` says why. The least level
    admits only the minimiser of Phi, where no multiplier exists: that point is the
    minimiser of Phi over the box (a free problem, certified as such), with
    ``multiplier`` inf.
    ``refine="optax"`` first refines each start by optax L-BFGS on an augmented
    Lagrangian. The front is not the line of minima in general; the line
    over the same eps2 range (n points, each refined by the same core with eps2
    held) is returned too (field ``line``), so a plot can show both.

    Parameters
    ----------
    eps1
        Mass ratio m_u / m_s (dimensionless), scalar > 0.
    eps3
        Stiffness ratio k_s / k_t (dimensionless), scalar > 0.
    criterion
        As in `minima_line`.
    n
        Number of levels (static), >= 2.
    eps2_bounds
        ``(lo, hi)`` of eps2 (dimensionless), ``1 < lo < hi < inf``.
    eps4_bounds
        ``(lo, hi)`` of eps4 (dimensionless), ``0 < lo < hi < inf``.
    r_range
        Frequency range ``(r1, r2)`` of the RMS criteria, in units of omega_s.
    n_grid
        Coarse grid size per axis (static), >= 3.
    refine
        ``"newton"`` (default) or ``"optax"``, as above.

    Returns
    -------
    ParetoFront
        Fields of shape ``(n,)`` (``on_bound`` ``(n, 2)``), dimensionless.

    Raises
    ------
    ValueError
        For out-of-range parameters, bounds, n, criterion or refine.

    Examples
    --------
    >>> import numpy as np
    >>> import jaxsusp.optimise as opt
    >>> front = opt.pareto_front(0.15, 0.2, n=8)
    >>> bool(front.converged.all()), bool((np.diff(front.U) < 0).all())
    (True, True)
    """
    e1 = _check_scalar("eps1", eps1)
    e3 = _check_scalar("eps3", eps3)
    _check_criterion(criterion)
    _check_refine(refine)
    n = _check_n("n", n)
    n_grid = _check_n("n_grid", n_grid, 3)
    lo, hi = _box(
        _check_bounds("eps2_bounds", eps2_bounds, 1.0),
        _check_bounds("eps4_bounds", eps4_bounds, 0.0),
    )
    r1, r2 = check_range("r_range", r_range)
    fn, idx = _split_criterion(criterion)
    rest = dict(e1=e1, e3=e3, idx=idx, r1=r1, r2=r2, fn=fn, refine=refine)
    xs, fg, pg, _, _ = _grid(e1, e3, idx, r1, r2, lo, hi, None, fn, n_grid)
    first = _solve(*_ends_and_line(xs, fg, pg, lo, hi, n, n_grid), **rest)
    line = _line_of(first, lo, hi)
    levels = np.linspace(first.value[0, 1], first.value[1, 1], n)
    # The least level admits only the minimiser of Phi, a Fritz-John point of its
    # problem with no KKT multiplier (Phi's gradient vanishes along eps4 there): the
    # front starts at the minimiser of Phi, a KKT point of its own (free) problem.
    starts = np.stack([_best(xs, fg, pg <= lv, first.x[0]) for lv in levels[1:]])
    m = n - 1
    out = _solve(levels[1:], starts, np.full(m, Mode.LE), np.zeros(m, bool), lo, hi, **rest)
    out = jax.tree_util.tree_map(lambda o, f: np.concatenate([f[:1], o]), out, first)
    x, c, lam = out.x, out.rms, out.multiplier.copy()
    lam[0] = np.inf
    e2, e4 = 1.0 + np.exp(x[:, 0]), np.exp(x[:, 1])
    # A failed level has no meaningful value: NaN in its design, RMS, criterion and multiplier.
    values = nan_where_failed(out.status, (e2, e4, *c, out.value[:, 0], lam))
    front = ParetoFront(levels, *values, out.on_bound, out.converged, line, out.status)
    return _to_jax(front)


def _ends_and_line(xs, fg, pg, lo, hi, n, n_grid):
    """The problems of the ends of the front (least Phi, least criterion) and of the line.

    Each line point holds eps2 (its box is a segment) and starts from the least
    criterion on the grid column nearest it.
    """
    a_line = np.linspace(lo[0], hi[0], n)
    a_grid = xs[::n_grid, 0]
    column = np.argmin(np.abs(a_line[:, None] - a_grid[None, :]), axis=1)
    b_line = xs[:n_grid, 1][np.argmin(fg.reshape(n_grid, n_grid)[column], axis=1)]
    x0 = np.concatenate(
        [np.stack([xs[np.argmin(pg)], xs[np.argmin(fg)]]), np.stack([a_line, b_line], -1)]
    )
    box_lo = np.concatenate([np.stack([lo, lo]), np.stack([a_line, np.full(n, lo[1])], -1)])
    box_hi = np.concatenate([np.stack([hi, hi]), np.stack([a_line, np.full(n, hi[1])], -1)])
    m = n + 2
    return np.zeros(m), x0, np.full(m, Mode.FREE), np.arange(m) == 0, box_lo, box_hi


def _line_of(first, lo, hi):
    """The `MinimaLine` of the eps2-held problems (all but the first two)."""
    res = jax.tree_util.tree_map(lambda t: t[2:], first)
    x, c = res.x, res.rms
    f, g, curv = res.value[:, 0], res.jac[:, 0, 1], res.hess[:, 0, 1, 1]
    least = _FD_CURVATURE * np.max(np.abs(res.hess[:, 0]), axis=(1, 2))
    cert = certify_1d(x[:, 1], f, g, curv, lo[1], hi[1], gtol=GRAD_TOL * np.abs(f), curvature=least)
    cert = jax.tree_util.tree_map(np.asarray, cert)
    e2, e4 = 1.0 + np.exp(x[:, 0]), np.exp(x[:, 1])
    line = MinimaLine(
        e2, e4, c.U, c.Phi, c.gamma, f, g, curv, cert.on_bound, cert.converged, cert.status
    )
    values = nan_where_failed(line.status, line[1:8])
    return line._replace(**{k: np.asarray(v) for k, v in zip(line._fields[1:8], values)})
