"""The ride-and-handling optimum: where the two lines of minima cross (docs/model.md §6)."""

from __future__ import annotations

import warnings
from typing import NamedTuple

import jax
import numpy as np

from .. import _xarray
from .._cache import first_call_notice
from .._status import Status
from .._validate import check_positive, check_range
from ._common import _FIELDS, _LINE_GRID, GRAD_TOL, _box, _check_bounds, _check_n, _check_scalar
from ._secant import _illinois, _next_point
from .minima import _line

_N_SECANT = 40


class RideHandlingOptimum(NamedTuple):
    """Where the ride and handling lines of minima cross (NaN where they do not).

    Fields are dimensionless, of the shape of the eps3 values (``grad`` ``(..., 2)``).
    """

    eps3: jax.Array
    """Stiffness ratio k_s / k_t, as given."""
    eps2: jax.Array
    """Stiffness ratio k_s / k_sv at the crossing."""
    eps4: jax.Array
    """Dissipation factor at the crossing."""
    U: jax.Array
    """Ride criterion at the crossing."""
    Phi: jax.Array
    """Wheel-travel criterion at the crossing."""
    gamma: jax.Array
    """Handling criterion at the crossing."""
    grad: jax.Array
    """(..., 2): dU/dlog eps4 / U and dgamma/dlog eps4 / gamma at the crossing."""
    n_crossings: jax.Array
    """Number of crossings found on the eps2 grid; the one at the least eps2 is returned."""
    found: jax.Array
    """True if the lines cross inside the bounds."""
    converged: jax.Array
    """True if the crossing lies on both lines (|grad| <= 1e-8, curvatures > 0)."""
    status: jax.Array = 0
    """`jaxsusp.Status` codes: OK where converged, MAX_ITERATIONS where the secant ran
    out of steps first, FAILED where the lines do not cross (``found`` False, NaN)."""

    to_xarray = _xarray.to_xarray


def _both_lines(e1, e2, e3, lo, hi, r1, r2, n_grid):
    """Ride and handling lines at the points (e2, e3), in one call of the line kernel."""
    k = e2.shape[0]
    idx = np.repeat([_FIELDS.index("U"), _FIELDS.index("gamma")], k).astype(np.int32)
    batched = (np.full(2 * k, e1), np.tile(e2, 2), np.tile(e3, 2), idx)
    out = _line(*batched, float(r1), float(r2), float(lo[1]), float(hi[1]), None, n_grid)
    out = jax.tree_util.tree_map(np.asarray, out)
    ride = jax.tree_util.tree_map(lambda x: x[:k], out)
    hand = jax.tree_util.tree_map(lambda x: x[k:], out)
    return ride, hand, np.log(ride.eps4) - np.log(hand.eps4)


def _interior(line):
    """Converged at an interior minimum (a KKT point on a bound is not on the line)."""
    return line.converged & ~line.on_bound


def _bracket(e1, e3, lo, hi, r1, r2, n_eps2, n_grid):
    """Sign changes of D on a grid of a = log(eps2 - 1): (a_grid, d, change, n_cross)."""
    m = e3.shape[0]
    a_grid = np.linspace(lo[0], hi[0], n_eps2)
    e2 = np.tile(1.0 + np.exp(a_grid), m)
    ride, hand, d = _both_lines(e1, e2, np.repeat(e3, n_eps2), lo, hi, r1, r2, n_grid)
    d = d.reshape(m, n_eps2)
    valid = (_interior(ride) & _interior(hand)).reshape(m, n_eps2)
    change = valid[:, :-1] & valid[:, 1:] & (d[:, :-1] * d[:, 1:] <= 0)
    return a_grid, d, change, change.sum(axis=1)


def _locus(e1, e3, lo, hi, r1, r2, n_eps2, n_grid):
    """Crossings of the ride and handling lines for each eps3 (Python driver, NumPy state).

    D(a) = log eps4_ride - log eps4_handling at eps2 = 1 + exp(a); a sign change of D
    on a grid of a brackets a crossing, which the safeguarded secant (Illinois) of
    `_secant` refines, every step one call of the compiled line kernel for all eps3
    together. Convergence test, at the point returned: both lines converged there at
    interior minima, |D| <= 1e-8 and the relative slopes of U and gamma in log eps4
    <= 1e-8 (the crossing is on both lines); else ``status`` is MAX_ITERATIONS.
    """
    a_grid, d, change, n_cross = _bracket(e1, e3, lo, hi, r1, r2, n_eps2, n_grid)
    found = n_cross > 0
    i = np.argmax(change, axis=1)
    rows = np.arange(e3.shape[0])
    d_lo, d_hi = d[rows, i], d[rows, i + 1]
    # The one Illinois secant of the line solver (`_secant`), on s D < 0 at the left end.
    s = np.where(d_lo < 0, 1.0, np.where(d_lo > 0, -1.0, np.where(d_hi >= 0, 1.0, -1.0)))
    br = (a_grid[i], s * d_lo, a_grid[i + 1], s * d_hi, np.zeros_like(s))
    for _ in range(_N_SECANT):
        a = np.asarray(_next_point(*br[:4]))
        ride, hand, da = _both_lines(e1, 1.0 + np.exp(a), e3, lo, hi, r1, r2, n_grid)
        done = (np.abs(da) <= 1e-12) | (np.abs(br[2] - br[0]) <= 1e-13)
        if np.all(done | ~found):
            break
        br = tuple(np.asarray(x) for x in _illinois(*br, a, s * da))
    # At the crossing, gamma's gradient at the ride minimiser is its curvature times D.
    g_hand = (hand.grad + hand.curvature * da) / hand.value
    grad = np.stack([ride.grad / ride.value, g_hand], axis=-1)
    ok = (
        found
        & _interior(ride)
        & _interior(hand)
        & (np.abs(da) <= GRAD_TOL)
        & np.all(np.abs(grad) <= GRAD_TOL, axis=-1)
    )
    nan = np.where(found, 1.0, np.nan)
    return RideHandlingOptimum(
        eps3=e3,
        eps2=(1.0 + np.exp(a)) * nan,
        eps4=ride.eps4 * nan,
        U=ride.U * nan,
        Phi=ride.Phi * nan,
        gamma=ride.gamma * nan,
        grad=grad * nan[:, None],
        n_crossings=n_cross,
        found=found,
        converged=ok,
        status=np.where(
            ok, int(Status.OK), np.where(found, int(Status.MAX_ITERATIONS), int(Status.FAILED))
        ).astype(np.int32),
    )


def _no_crossing_warning(e1, which, eps2_bounds, eps4_bounds):
    warnings.warn(
        f"the ride and handling lines of minima do not cross for eps1={e1:g}{which} within eps2_bounds={tuple(eps2_bounds)}, "
        f"eps4_bounds={tuple(eps4_bounds)}: no ride-and-handling optimum (NaN, found=False)",
        RuntimeWarning,
        stacklevel=3,
    )


@first_call_notice("optimum_locus")
def optimum_locus(
    eps1,
    eps3_values,
    eps2_bounds=(1.02, 20.0),
    eps4_bounds=(0.01, 50.0),
    r_range=(0.0, 20.0),
    n_eps2: int = 32,
    n_grid: int = _LINE_GRID,
    warn: bool = True,
) -> RideHandlingOptimum:
    """The ride-and-handling optimum as eps3 varies (paper Fig. 12b), vmapped over eps3.

    For each eps3, both lines of minima (U and gamma, docs/model.md §6) are computed
    on ``n_eps2`` values of eps2 (log-spaced in eps2 - 1); where
    D = log eps4_ride - log eps4_handling changes sign, a safeguarded secant
    (Illinois) in log(eps2 - 1) drives D to 1e-13, each step refining both lines at
    the new eps2, so the crossing lies on both lines: ``converged`` requires both
    refinements to converge and ``|dU/dlog eps4| / U``,
    ``|dgamma/dlog eps4| / gamma <= 1e-8`` there. The lowest crossing in eps2 is
    returned (``n_crossings`` counts them). Where the lines do not cross in the
    bounds, ``found=False``, the point is NaN and a RuntimeWarning says so.

    Parameters
    ----------
    eps1
        Mass ratio m_u / m_s (dimensionless), scalar > 0.
    eps3_values
        Stiffness ratios k_s / k_t (dimensionless), array of shape (m,) (or any
        shape), each > 0.
    eps2_bounds
        ``(lo, hi)`` of eps2, ``1 < lo < hi < inf``.
    eps4_bounds
        ``(lo, hi)`` of eps4, ``0 < lo < hi < inf``.
    r_range
        Frequency range ``(r1, r2)`` of the RMS criteria, in units of omega_s.
    n_eps2
        Number of eps2 values searched for a sign change, >= 2.
    n_grid
        Coarse eps4 grid of each line point (static), >= 3.
    warn
        Warn (RuntimeWarning) where the lines do not cross.

    Returns
    -------
    RideHandlingOptimum
        Fields of the shape of ``eps3_values`` (``grad`` with a last axis of 2).

    Raises
    ------
    ValueError
        For eps1 not scalar > 0, eps3 values not > 0, or bad bounds.

    Examples
    --------
    >>> import jaxsusp.optimise as opt
    >>> loc = opt.optimum_locus(0.15, [0.1, 0.2])
    >>> bool(loc.found.all())
    True
    """
    e1 = _check_scalar("eps1", eps1)
    check_positive("eps3_values", eps3_values)
    lo, hi = _box(
        _check_bounds("eps2_bounds", eps2_bounds, 1.0),
        _check_bounds("eps4_bounds", eps4_bounds, 0.0),
    )
    r1, r2 = check_range("r_range", r_range)
    n_eps2 = _check_n("n_eps2", n_eps2)
    n_grid = _check_n("n_grid", n_grid, 3)
    e3 = np.asarray(eps3_values, dtype=np.float64)
    out = _locus(e1, e3.reshape(-1), np.asarray(lo), np.asarray(hi), r1, r2, n_eps2, n_grid)
    out = jax.tree_util.tree_map(lambda x: x.reshape(e3.shape + x.shape[1:]), out)
    if warn and not bool(np.all(out.found)):
        missing = np.asarray(e3)[~np.asarray(out.found)].ravel()
        _no_crossing_warning(e1, f" and eps3 in {missing.tolist()}", eps2_bounds, eps4_bounds)
    return out


@first_call_notice("ride_handling_optimum")
def ride_handling_optimum(
    eps1,
    eps3,
    eps2_bounds=(1.02, 20.0),
    eps4_bounds=(0.01, 50.0),
    r_range=(0.0, 20.0),
    n_eps2: int = 32,
    n_grid: int = _LINE_GRID,
    warn: bool = True,
) -> RideHandlingOptimum:
    """Where the ride (U) and handling (gamma) lines of minima cross (paper Fig. 12a).

    The design (eps2, eps4) where dU/deps4 = 0 and dgamma/deps4 = 0 together, for
    fixed eps1 and eps3 (docs/model.md §6); see `optimum_locus` for the method.
    If the lines do not cross inside the bounds: ``found=False``, NaN fields and
    a RuntimeWarning. Turn it into hardware with `jaxsusp.hardware`.

    Parameters
    ----------
    eps1
        Mass ratio m_u / m_s (dimensionless), scalar > 0.
    eps3
        Stiffness ratio k_s / k_t (dimensionless), scalar > 0.
    eps2_bounds, eps4_bounds, r_range, n_eps2, n_grid, warn
        As in `optimum_locus`.

    Returns
    -------
    RideHandlingOptimum
        Scalar fields (``grad`` of shape (2,)).

    Raises
    ------
    ValueError
        For eps1, eps3 not scalar > 0, or bad bounds.

    Examples
    --------
    >>> import jaxsusp, jaxsusp.optimise as opt
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> o = opt.ride_handling_optimum(float(car.eps1), float(car.eps3))
    >>> hw = jaxsusp.size_hardware(car, o.eps2, o.eps4)  # reservoir m³, orifice Pa/(kg/s)
    >>> bool(o.converged), round(float(o.eps2), 4), round(float(hw.V_20) * 1e3, 3)
    (True, 1.1108, 0.526)
    """
    e3 = _check_scalar("eps3", eps3)
    out = optimum_locus(eps1, e3, eps2_bounds, eps4_bounds, r_range, n_eps2, n_grid, warn=False)
    if warn and not bool(out.found):
        _no_crossing_warning(float(eps1), f", eps3={e3:g}", eps2_bounds, eps4_bounds)
    return out
