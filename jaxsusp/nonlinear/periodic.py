"""Periodic steady states of the nonlinear quarter car on a harmonic road (docs/model.md §7)."""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp

from .._cache import first_call_notice
from .._jit import LazyJit, lazy_jit
from .._status import nan_where_failed
from .._validate import as_array, check_positive, is_traced
from ..model.car import QuarterCar
from . import _integrate, _shooting
from ._batch import _broadcast_vmap
from ._steady import FrequencyResponse
from .contacts import Contacts
from .field import _cfg, _cfg_valid, _physical, _scales
from .orifice import Orifice, _orifice_valid

_STARTS = ("describing", "linear", "rest")
_METHODS = {
    # method: (driver, result, default tol, rtol = atol, max_periods)
    "shooting": (_shooting._shoot, _shooting._result, 1e-5, 1e-8, 12),
    "integrate": (_integrate._integrate, _integrate._result, 1e-5, 1e-10, 400),
}


@lazy_jit()
def _good(orifice, Z, f, rtol, atol, tol, max_periods):
    """Per case: the orifice, amplitude, frequency and settings are in range."""
    good = _orifice_valid(orifice) & (Z > 0) & (f > 0) & jnp.isfinite(Z) & jnp.isfinite(f)
    cfg_ok = _cfg_valid(dict(rtol=rtol, atol=atol))
    return good & cfg_ok & (jnp.asarray(tol) > 0) & (jnp.asarray(max_periods) >= 2)


@functools.cache
def _finish(result):
    """``result(state, good)`` as one small compiled program (not one per operation)."""

    def finish(c, good):
        return result(c, jnp.broadcast_to(good, c.k.shape))

    return LazyJit(finish)


def _check_max_periods(max_periods):
    if is_traced(max_periods):
        return max_periods
    try:
        m = int(max_periods)
    except (TypeError, ValueError) as err:
        raise ValueError(f"max_periods must be an integer >= 2; got {max_periods!r}") from err
    if m < 2 or m != max_periods:
        raise ValueError(f"max_periods must be an integer >= 2; got {max_periods!r}")
    return m


@first_call_notice("frequency_response")
def frequency_response(
    car: QuarterCar,
    orifice: Orifice,
    amplitude,
    frequencies,
    *,
    method: str = "shooting",
    tol: float | None = None,
    max_periods: int | None = None,
    start: str = "describing",
    rtol: float | None = None,
    atol: float | None = None,
    max_steps: int = 20_000,
    solver=None,
    contacts: Contacts | None = None,
) -> FrequencyResponse:
    """Periodic steady-state first-harmonic response to the road ``z = Z sin(2 pi f t)``.

    Harmonics are exact quadratures over one whole period of the periodic state,
    ``Z_s = (2/T) ∫ z_s e^{...} dt``, integrated with the states; amplitudes are
    divided by Z (tyre force by k_t Z); docs/model.md §7. Both methods start from
    the linear steady state (with the describing-function resistance, the
    tangent one for ``start="linear"``, or from rest for ``start="rest"``).

    - ``method="shooting"`` (default): Newton's method on the Poincaré map, the
      monodromy matrix by forward-mode differentiation through one period.
      ``converged`` when the residual ``|x(T) - x0|`` and the Newton step, in
      scaled states (positions / Z), are both at most ``tol`` (default 1e-5,
      with ``rtol = atol = 1e-8``): then |Z_s/Z|, |Z_u/Z|, travel and tyre
      force lie within 1e-5 relative of the periodic state. ``periods`` counts
      Newton iterations (each integrates one period with its tangents).
    - ``method="integrate"``: whole periods, one after another, until the
      estimated remaining error of the harmonic, from the contraction rate of
      its successive changes, is below ``tol`` relative (default 1e-5, with
      ``rtol = atol = 1e-10``).

    Parameters
    ----------
    car : QuarterCar
        The car (its fields may be arrays too).
    orifice : Orifice
        The orifice; its fields, ``amplitude`` and ``frequencies`` broadcast
        together into one batch.
    amplitude : float or array
        Road amplitude Z, m, > 0.
    frequencies : float or array
        f, Hz, > 0.
    method : {"shooting", "integrate"}
        How the periodic state is found.
    tol : float, optional
        Convergence test, > 0 (see above for its meaning per method).
    max_periods : int, optional
        Cap on the periods integrated, >= 2 (default 12 Newton iterations for
        shooting, 400 periods for integrate).
    start : {"describing", "linear", "rest"}
        Initial state.
    rtol, atol : float, optional
        Solver tolerances on the scaled states, > 0.
    max_steps : int
        Solver step cap per period.
    solver : diffrax solver, optional
        Default `diffrax.Dopri8()`.
    contacts : Contacts, optional
        A unilateral tyre and end stops, as in `simulate` (default: bilateral tyre,
        no stops). The start is still the linear steady state.

    Returns
    -------
    FrequencyResponse
        Every field of the broadcast batch shape; ``status`` per case (a failed case
        has NaN in every value field). The batch advances a step
        (an iteration or two periods) per compiled call for the cases not yet
        converged, in chunks of 16 or 64 cases of similar cost, so early
        cases stop costing time; each case's result is the same, bit for bit,
        as when solved alone. Under `jax.jit` (traced inputs) it is one
        compiled loop over all cases, and invalid inputs give NaN.

    Raises
    ------
    ValueError
        For non-positive amplitude, frequency or tolerances, max_periods < 2,
        an unknown method or start.
    TypeError
        For contacts that are not a `Contacts`.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.nonlinear import Orifice, frequency_response
    >>> fr = frequency_response(jaxsusp.QuarterCar(), Orifice(30e-9), 4e-3, [5.5])
    >>> round(float(fr.z_s[0]), 6), bool(fr.converged[0])
    (0.175845, True)
    """
    c, good, result, _ = _periodic_solve(
        car, orifice, amplitude, frequencies, method, tol, max_periods, start, rtol, atol,
        max_steps, solver, contacts,
    )  # fmt: skip
    return _finish(result)(c, good)


def _periodic_solve(
    car, orifice, amplitude, frequencies, method, tol, max_periods, start, rtol, atol,
    max_steps, solver, contacts,
):  # fmt: skip
    """Checks the arguments of `frequency_response` and runs its method: the final
    iteration states, the valid cases, the method's result step and the amplitudes."""
    if method not in _METHODS:
        raise ValueError(f"method must be one of {tuple(_METHODS)}; got {method!r}")
    driver, result, tol0, rtol0, periods0 = _METHODS[method]
    tol = tol0 if tol is None else tol
    rtol = rtol0 if rtol is None else rtol
    atol = rtol0 if atol is None else atol
    max_periods = periods0 if max_periods is None else max_periods
    check_positive("amplitude (m)", amplitude)
    check_positive("frequencies (Hz)", frequencies)
    check_positive("tol", tol)
    if start not in _STARTS:
        raise ValueError(f"start must be one of {_STARTS}; got {start!r}")
    max_periods = _check_max_periods(max_periods)
    cfg = _cfg(solver, rtol, atol, max_steps)
    if contacts is not None:
        if not isinstance(contacts, Contacts):
            raise TypeError(f"contacts must be a Contacts; got {contacts!r}")
        cfg["contacts"] = contacts
    cfg.update(tol=tol if is_traced(tol) else float(tol), max_periods=max_periods, start=start)
    Z, f = as_array(amplitude), as_array(frequencies)
    traced = is_traced(car, orifice, Z, f, tol, max_periods, rtol, atol)
    good = _good(orifice, Z, f, cfg["rtol"], cfg["atol"], tol, max_periods)
    if traced:  # invalid cases run on harmless values, then read NaN
        Z, f = jnp.where(good, Z, 1e-3), jnp.where(good, f, 1.0)
        cfg["tol"] = jnp.where(jnp.asarray(tol) > 0, tol, 1e-4) if is_traced(tol) else cfg["tol"]
    return driver(car, orifice, Z, f, cfg, traced), good, result, Z


class PeriodicState(NamedTuple):
    """The periodic steady state on ``z = Z sin(2 pi f t)`` at t = 0 (the start of a period).

    The states of docs/model.md §7 in SI: positions from the static equilibrium, up
    positive; pressures absolute. A failed case has NaN in every value field.
    """

    z_s: jax.Array
    """Sprung-mass position, m."""
    v_s: jax.Array
    """Sprung-mass velocity, m/s."""
    z_u: jax.Array
    """Unsprung-mass position, m."""
    v_u: jax.Array
    """Unsprung-mass velocity, m/s."""
    P_1: jax.Array
    """Spring pressure, Pa."""
    P_2: jax.Array
    """Reservoir pressure, Pa."""
    converged: jax.Array
    """The periodic-state test of the method passed (as in `FrequencyResponse`)."""
    ok: jax.Array
    """Successful, physical and converged."""
    status: jax.Array
    """`jaxsusp.Status` per case, as in `FrequencyResponse`: OK, MAX_ITERATIONS (the last
    iterate) or FAILED (every value NaN)."""


def _state_si(car, Z, y):
    """The SI state of one case from its scaled state y (5,) at road amplitude Z."""
    sc = _scales(car, jnp.abs(Z))
    q = _physical(car, sc, y)
    v = sc.L * sc.w
    return dict(
        z_s=sc.L * y[0], v_s=v * y[1], z_u=sc.L * y[2], v_u=v * y[3],
        P_1=car.P_0 + q["p_1"], P_2=car.P_0 + q["p_2"],
    )  # fmt: skip


@functools.cache
def _finish_state(result):
    """The `PeriodicState` of the final iteration states, as one small compiled program."""

    def finish(car, Z, c, good):
        fr = result(c, jnp.broadcast_to(good, c.k.shape))
        cols = tuple(c.y[..., i] for i in range(5))
        values = _broadcast_vmap(lambda cr, z, ys: _state_si(cr, z, jnp.stack(ys)), car, Z, cols)
        values = nan_where_failed(fr.status, values)
        return PeriodicState(**values, converged=fr.converged, ok=fr.ok, status=fr.status)

    return LazyJit(finish, filter=True)


@first_call_notice("periodic_state")
def periodic_state(
    car: QuarterCar,
    orifice: Orifice,
    amplitude,
    frequencies,
    *,
    method: str = "shooting",
    tol: float | None = None,
    max_periods: int | None = None,
    start: str = "describing",
    rtol: float | None = None,
    atol: float | None = None,
    max_steps: int = 20_000,
    solver=None,
    contacts: Contacts | None = None,
) -> PeriodicState:
    """The state at t = 0 of the periodic steady state on the road ``z = Z sin(2 pi f t)``.

    The fixed point ``x0 = x(T; x0)``, T = 1/f, of the period map that
    `frequency_response` finds (same methods, arguments and convergence test, same
    solve: with the same arguments its ``converged`` and ``status`` are those of
    `frequency_response`): integrating the car of docs/model.md §7 from x0 over whole
    periods returns to x0. By shooting the state is the last Newton iterate plus its
    step; by integration, the state at the start of the period after the last one.

    Parameters
    ----------
    car, orifice, amplitude, frequencies, method, tol, max_periods, start, rtol, atol, \
max_steps, solver, contacts
        As in `frequency_response` (amplitude Z in m, frequencies in Hz).

    Returns
    -------
    PeriodicState
        Fields of the broadcast batch shape.

    Raises
    ------
    ValueError
        As `frequency_response`.
    TypeError
        For contacts that are not a `Contacts`.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.nonlinear import Orifice, periodic_state
    >>> s = periodic_state(jaxsusp.QuarterCar(), Orifice(30e-9), 4e-3, 5.5)
    >>> bool(s.converged), bool(abs(float(s.z_s)) < 4e-3)
    (True, True)
    """
    c, good, result, Z = _periodic_solve(
        car, orifice, amplitude, frequencies, method, tol, max_periods, start, rtol, atol,
        max_steps, solver, contacts,
    )  # fmt: skip
    return _finish_state(result)(car, Z, c, good)
