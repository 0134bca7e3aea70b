"""The period-by-period steady state: integrate whole periods until the harmonic settles.

``method="integrate"`` of `frequency_response` (docs/model.md §7). A small change
per period does not bound the distance to the periodic state when a mode decays
slowly (the reservoir's, on lightly damped designs). So the test estimates the
contraction rate ``rho = delta_k / delta_{k-1}`` from the successive changes
``delta_k = |X_k - X_{k-1}|`` of the complex first harmonic X = Z_s/Z (the
larger of the last two ratios), and stops when the estimated remaining error
of a geometric tail, ``delta_k rho / (1 - rho)``, is below ``tol |X_k|``.
"""

from __future__ import annotations

from typing import NamedTuple

import diffrax
import jax
import jax.numpy as jnp

from .._jit import lazy_filter_jit
from ._batch import _run_chunked
from ._steady import (
    _SUCCESS,
    _one_period,
    _periodic_programs,
    _response,
    _running,
    _running_now,
    _start_y0,
)
from .field import _runtime

_PERIODS_PER_CALL = 2


class _Periodic(NamedTuple):
    """State of one case of the period-by-period iteration."""

    k: jax.Array  # periods integrated
    y: jax.Array  # (5,) scaled state at the start of the next period
    amp: jax.Array  # |Z_s/Z| over the last period (-1 before the first)
    X: jax.Array  # complex Z_s/Z over the last period
    Xu: jax.Array  # complex Z_u/Z over the last period
    conv: jax.Array
    result: diffrax.RESULTS
    steps: jax.Array  # solver steps of the last period; groups cases of similar cost
    delta: jax.Array  # |X_k - X_{k-1}| (inf before two periods)
    rate: jax.Array  # last contraction-rate estimate delta_k / delta_{k-1}


def _start(car, orifice, Z, f, cfg):
    y0 = _start_y0(car, orifice, Z, f, cfg["start"])
    cz = jnp.zeros((), complex)
    zero = jnp.zeros((), int)
    inf = jnp.asarray(jnp.inf)
    return _Periodic(
        zero, y0, jnp.asarray(-1.0), cz, cz, jnp.asarray(False), _SUCCESS, zero, inf, inf
    )


def _periods(car, orifice, Z, f, c, n, cfg):
    """Integrate up to ``n`` more periods, stopping at convergence, failure or max_periods."""
    k_end = c.k + n

    def body(c):
        y, X, Xu, steps, result = _one_period(car, orifice, Z, f, c.y, cfg)
        new = jnp.abs(X)
        delta = jnp.where(c.k >= 1, jnp.abs(X - c.X), jnp.inf)
        ratio = jnp.where(c.k >= 2, delta / c.delta, jnp.inf)
        rho = jnp.maximum(ratio, c.rate)
        tail = jnp.where(rho < 1, delta * rho / (1 - rho), jnp.inf)
        # an exactly repeated period (delta = 0) is periodic whatever the rate
        conv = (c.k >= 1) & ((delta == 0) | ((c.k >= 3) & (tail < cfg["tol"] * new)))
        return _Periodic(c.k + 1, y, new, X, Xu, conv, result, steps, delta, ratio)

    return jax.lax.while_loop(lambda c: _running(c, cfg) & (c.k < k_end), body, c)


def _result(c, good=True):
    return _response(c.X, c.Xu, c.conv, c.k, c.result, good)


_all_in_one, _start_flat = _periodic_programs(_start, _periods)


@lazy_filter_jit(quick="loop")
def _advance_flat(params, state, cfg):
    n = _PERIODS_PER_CALL
    return jax.vmap(lambda p, c: _periods(*p, c, n, cfg))(params, state)


def _integrate(car, orifice, Z, f, cfg, traced):
    """Final `_Periodic` states of every case, chunked (or in one loop when traced)."""
    if traced:
        return _all_in_one(car, orifice, Z, f, _runtime(cfg))
    return _run_chunked(
        (car, orifice, Z, f),
        _start_flat,
        _advance_flat,
        lambda c: _running_now(c, cfg),
        _runtime(cfg),
    )
