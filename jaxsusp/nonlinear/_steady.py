"""Pieces shared by the periodic-steady-state methods: the result type, the start, one period."""

from __future__ import annotations

from typing import NamedTuple

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

from .. import _xarray
from .._jit import lazy_filter_jit
from .._status import nan_where_failed, status_code
from ._batch import _broadcast_vmap
from .field import _scales, _solve
from .linearised import _describing_one, _linear_phasors, _ratios
from .orifice import tangent_resistance
from .profiles import Harmonic

_SUCCESS = diffrax.RESULTS.successful


def _running(c, cfg):
    """Cases of state ``c`` still iterating: not converged, under the period cap, no failure."""
    return (~c.conv) & (c.k < cfg["max_periods"]) & (c.result == _SUCCESS)


def _running_now(c, cfg):
    """`_running` of a concrete state, in NumPy (the outer loop's test between calls)."""
    ok = np.asarray(c.result == _SUCCESS)
    return ~np.asarray(c.conv) & (np.asarray(c.k) < cfg["max_periods"]) & ok


def _periodic_programs(start, run):
    """The compiled programs of a periodic method that only its per-case pieces set.

    ``start(car, orifice, Z, f, cfg)`` is a case's first state, ``run(car, orifice,
    Z, f, state, n, cfg)`` up to ``n`` more iterations of it. Returns
    ``(_all_in_one, _start_flat)``: every case in one compiled while loop (the path
    used under tracing), and the first states of a flat chunk of cases (never traced,
    so compiled with `jaxsusp._jit.LOOP_COMPILE`, as the advance steps are).
    """

    def _all_in_one(car, orifice, Z, f, cfg):
        def one(c, o, z, ff):
            return run(c, o, z, ff, start(c, o, z, ff, cfg), cfg["max_periods"], cfg)

        return _broadcast_vmap(one, car, orifice, Z, f)

    def _start_flat(params, cfg):
        return jax.vmap(lambda p: start(*p, cfg))(params)

    return lazy_filter_jit()(_all_in_one), lazy_filter_jit(quick="loop")(_start_flat)


class FrequencyResponse(NamedTuple):
    """Nonlinear first-harmonic ratios (as `LinearFrequencyResponse`) plus solver status."""

    z_s: jax.Array
    """|Z_s / Z|."""
    z_u: jax.Array
    """|Z_u / Z|."""
    travel: jax.Array
    """|(Z_s - Z_u) / Z|."""
    tyre_force: jax.Array
    """|1 - Z_u / Z| (dynamic tyre force over k_t Z)."""
    phase_z_s: jax.Array
    """Phase of Z_s / Z against ``z = Z sin(omega t)``, rad."""
    phase_z_u: jax.Array
    """Phase of Z_u / Z, rad."""
    phase_travel: jax.Array
    """Phase of (Z_s - Z_u) / Z, rad."""
    phase_tyre_force: jax.Array
    """Phase of 1 - Z_u / Z, rad."""
    converged: jax.Array
    """The periodic-state test of the method passed (see `frequency_response`)."""
    periods: jax.Array
    """Periods integrated (for shooting: Newton iterations, each one period)."""
    result: diffrax.RESULTS
    """diffrax result of the last period integrated."""
    physical: jax.Array
    """False if a volume, area or pressure became non-positive."""
    ok: jax.Array
    """Successful, physical and converged."""
    status: jax.Array = None
    """`jaxsusp.Status` per case: OK; MAX_ITERATIONS (not converged within max_periods: the
    last iterate is returned); FAILED (a solver error, an unphysical state, non-finite
    values or invalid input: every value is NaN)."""
    to_xarray = _xarray.to_xarray

    @classmethod
    def from_harmonics(cls, z_s, z_u, *, converged, periods, result=_SUCCESS, good=True):
        """The response of given first harmonics, with the status rule of `frequency_response`.

        The ratios are ``|X_s|``, ``|X_u|``, ``|X_s - X_u|`` and ``|1 - X_u|`` with
        their phases (X_s = Z_s/Z and X_u = Z_u/Z, complex, per unit road amplitude,
        against ``z = Z sin(omega t)``; docs/model.md §7). The status of each case is
        FAILED, with NaN in every value field, where ``result`` is not successful, the
        state left the physical range (``result`` is ``event_occurred``), ``good`` is
        False or a value is not finite; else OK where ``converged`` and MAX_ITERATIONS
        where not (the values are kept). ``ok`` is True only for OK.

        Parameters
        ----------
        z_s, z_u : complex array
            The first harmonics X_s and X_u, dimensionless; they broadcast with the
            other arguments.
        converged : bool array
            The periodic-state test passed.
        periods : int array
            Periods (or Newton iterations) integrated.
        result : diffrax.RESULTS, optional
            The solver's result per case (default successful).
        good : bool array, optional
            False for cases whose input was invalid (default True).

        Returns
        -------
        FrequencyResponse
            Fields of the broadcast shape.

        Examples
        --------
        >>> from jaxsusp.nonlinear import FrequencyResponse
        >>> fr = FrequencyResponse.from_harmonics(0.6 - 0.8j, 0.5, converged=True, periods=3)
        >>> round(float(fr.z_s), 12), round(float(fr.tyre_force), 12), int(fr.status)
        (1.0, 0.5, 0)
        """
        z_s, z_u = jnp.asarray(z_s, complex), jnp.asarray(z_u, complex)
        conv, k = jnp.asarray(converged, bool), jnp.asarray(periods)
        return _response(z_s, z_u, conv, k, result, jnp.asarray(good, bool))


def _start_y0(car, orifice, Z, f, start):
    """Scaled initial state: the linear steady state at t = 0 (or rest for ``start='rest'``)."""
    if start == "rest":
        return jnp.zeros(5)
    omega = 2.0 * jnp.pi * f
    sc = _scales(car, jnp.abs(Z))
    R_F = tangent_resistance(car, orifice)
    if start == "describing":
        R_F = _describing_one(car, orifice, Z, f)
    X_s, X_u, _, p_2 = _linear_phasors(car, R_F, omega)
    rho0 = car.P_0 / (car.R * car.T_0)
    dm2 = rho0 * car.V_20 * ((1 + jnp.imag(p_2 * Z) / car.P_0) ** (1 / car.n) - 1)
    return jnp.stack(
        [
            jnp.imag(X_s * Z) / sc.L,
            jnp.real(X_s * Z) * omega / (sc.L * sc.w),
            jnp.imag(X_u * Z) / sc.L,
            jnp.real(X_u * Z) * omega / (sc.L * sc.w),
            -dm2 / sc.mc,
        ]
    )


def _one_period(car, orifice, Z, f, y, cfg, adjoint=None):
    """Integrate one road period from the scaled state y (5,).

    Returns the end state (5,), the complex first harmonics Z_s/Z and Z_u/Z over
    that period, the solver's step count and its result.
    """
    omega = 2.0 * jnp.pi * f
    period = 1.0 / f
    sc = _scales(car, jnp.abs(Z))
    contacts = cfg.get("contacts")
    # 4 first-harmonic quadratures, and the time off the ground with a unilateral tyre
    n_extra = 5 if contacts is not None and contacts.unilateral_tyre else 4
    sol = _solve(
        car,
        orifice,
        Harmonic(Z, f),
        sc,
        omega,
        jnp.concatenate([y, jnp.zeros(n_extra)]),
        0.0,
        1.0,
        diffrax.SaveAt(t1=True),
        1 / 64,
        cfg,
        adjoint,
        period=period,
    )
    ye = sol.ys[-1]
    X = (ye[5] + 1j * ye[6]) * sc.L / (jnp.pi * Z)
    Xu = (ye[7] + 1j * ye[8]) * sc.L / (jnp.pi * Z)
    return ye[:5], X, Xu, sol.stats["num_steps"], sol.result


def _response(X, Xu, conv, periods, result, good):
    """The `FrequencyResponse` of harmonics X, Xu; NaN and not ok where ``good`` is False."""
    physical = result != diffrax.RESULTS.event_occurred
    ok = (result == _SUCCESS) & conv & physical & good
    out = _ratios(
        X,
        Xu,
        FrequencyResponse,
        converged=conv & good,
        periods=periods,
        result=result,
        physical=physical,
        ok=ok,
    )
    good = jnp.asarray(good, bool)
    values = jnp.stack([getattr(out, k) for k in out._fields[:8]])
    finite = jnp.all(jnp.isfinite(values), axis=0)
    failed = (result != _SUCCESS) | ~physical | ~good | ~finite
    status = status_code(ok & ~failed, failed=failed)
    fix = nan_where_failed(status, {k: getattr(out, k) for k in out._fields[:8]})
    return out._replace(**fix, ok=ok & ~failed, status=status)
