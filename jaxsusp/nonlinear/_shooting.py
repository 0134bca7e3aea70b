"""Periodic steady states by shooting: Newton's method on the Poincaré map.

``method="shooting"`` of `frequency_response` (docs/model.md §7). With the
period map ``y0 -> P(y0) = y(T; y0)`` of the scaled state (one diffrax solve
over one road period T = 1/f), the periodic state is the fixed point
``P(y*) = y*``. Each Newton iteration integrates one period together with its
tangents (`jax.jvp` through the solve, vmapped over the five unit vectors, with
`diffrax.ForwardMode`), which gives the monodromy matrix ``M = dP/dy0`` and the
derivative of the first harmonics, and takes the step
``d = -(M - I)^{-1} (P(y0) - y0)``. After the first iteration the batched
driver updates M by Broyden's rank-one formula from a plain period (a fifth of
the cost) while the residual falls at least fourfold per iteration, and goes
back to forward mode when it does not. The harmonics are those of the period
from y0, corrected to first order to ``y0 + d``. It starts from the linear
steady state. Near a slowly decaying reservoir mode (an eigenvalue of M close
to 1) Newton converges where the period-by-period iteration crawls.

A case is converged when both the residual ``|P(y0) - y0|`` and the Newton
step ``|d|`` (max norm, scaled states: positions / Z, velocities / (Z omega_s),
air mass / (C_2 k_v1 Z / A_0)) are at most ``tol``. Both are evaluated at the last
iterate y0, the residual from its own period and ``|d|`` the estimated distance of
y0 to the fixed point (the Newton step of that iteration's Jacobian); a small
residual alone is not enough near a slowly decaying mode, where (M - I)^{-1} is
large. The state returned is y0 + d, closer still (second order in |d|). At the
``max_periods`` cap with the test failing the last iterate is returned with
``converged=False`` (and ``ok=False``).
"""

from __future__ import annotations

from typing import NamedTuple

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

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

# A Broyden iteration whose residual fell by less than this factor asks for a
# fresh monodromy matrix in the next iteration.
_CONTRACTION = 0.25


class _Shoot(NamedTuple):
    """State of one case of the Newton iteration."""

    k: jax.Array  # Newton iterations (periods integrated)
    y: jax.Array  # (5,) scaled initial state of the next iteration
    H: jax.Array  # (4,) Re, Im of Z_s/Z and Z_u/Z at y (first-order corrected)
    residual: jax.Array  # max |P(y0) - y0| of the last iterate
    step: jax.Array  # max |d| of the last Newton step
    conv: jax.Array
    result: diffrax.RESULTS
    steps: jax.Array  # solver steps of the last period; groups cases of similar cost
    J: jax.Array  # (9, 5) Jacobian (estimate) of P and the harmonics at the last iterate
    y_prev: jax.Array  # (5,) the last iterate
    out_prev: jax.Array  # (9,) P and the harmonics there
    fresh: jax.Array  # the next iteration computes the Jacobian by forward mode


def _evaluate(car, orifice, Z, f, y, cfg):
    """P(y) (5,) and the harmonics (4,) as one (9,) vector, with steps and result."""
    ye, X, Xu, steps, result = _one_period(
        car, orifice, Z, f, y, cfg, adjoint=diffrax.ForwardMode()
    )
    return jnp.concatenate([ye, jnp.stack([X.real, X.imag, Xu.real, Xu.imag])]), (steps, result)


def _period_map(car, orifice, Z, f, y, cfg):
    """P(y) and the harmonics (9,), with their Jacobian (9, 5) by forward mode."""

    def jvp(t):
        return jax.jvp(lambda y: _evaluate(car, orifice, Z, f, y, cfg), (y,), (t,), has_aux=True)

    (out, dout, (steps, result)) = jax.vmap(jvp, out_axes=(None, 0, None))(jnp.eye(5))
    return out, dout.T, steps, result


def _start(car, orifice, Z, f, cfg):
    y0 = _start_y0(car, orifice, Z, f, cfg["start"])
    inf = jnp.asarray(jnp.inf)
    zero = jnp.zeros((), int)
    return _Shoot(
        zero, y0, jnp.zeros(4), inf, inf, jnp.asarray(False), _SUCCESS, zero,
        jnp.zeros((9, 5)), y0, jnp.zeros(9), jnp.asarray(True),
    )  # fmt: skip


def _update(c, out, J, steps, result, cfg):
    """One Newton step from the evaluation (out, J) at c.y."""
    r = out[:5] - c.y
    d = jnp.linalg.solve(J[:5] - jnp.eye(5), -r)
    H = out[5:] + J[5:] @ d
    res, stp = jnp.max(jnp.abs(r)), jnp.max(jnp.abs(d))
    finite = jnp.all(jnp.isfinite(d)) & jnp.all(jnp.isfinite(H))
    bad = (result == _SUCCESS) & ~finite
    result = diffrax.RESULTS.where(bad, diffrax.RESULTS.singular, result)
    conv = (res <= cfg["tol"]) & (stp <= cfg["tol"]) & finite
    fresh = ~(res <= _CONTRACTION * c.residual)
    return _Shoot(c.k + 1, c.y + d, H, res, stp, conv, result, steps, J, c.y, out, fresh)


def _newton_step(car, orifice, Z, f, c, cfg):
    """A Newton iteration with the monodromy matrix by forward mode."""
    out, J, steps, result = _period_map(car, orifice, Z, f, c.y, cfg)
    return _update(c, out, J, steps, result, cfg)._replace(fresh=jnp.asarray(False))


def _broyden_step(car, orifice, Z, f, c, cfg):
    """A quasi-Newton iteration: one plain period, the Jacobian by Broyden's update."""
    out, (steps, result) = _evaluate(car, orifice, Z, f, c.y, cfg)
    s = c.y - c.y_prev
    ss = jnp.dot(s, s)
    J = c.J + jnp.outer(out - c.out_prev - c.J @ s, s) / jnp.where(ss > 0, ss, 1.0)
    return _update(c, out, J, steps, result, cfg)


def _newton(car, orifice, Z, f, c, n, cfg):
    """Up to ``n`` more Newton iterations (all by forward mode; the traced path)."""
    k_end = c.k + n

    def body(c):
        return _newton_step(car, orifice, Z, f, c, cfg)

    return jax.lax.while_loop(lambda c: _running(c, cfg) & (c.k < k_end), body, c)


def _result(c, good=True):
    X = c.H[..., 0] + 1j * c.H[..., 1]
    Xu = c.H[..., 2] + 1j * c.H[..., 3]
    return _response(X, Xu, c.conv, c.k, c.result, good)


_all_in_one, _start_flat = _periodic_programs(_start, _newton)


@lazy_filter_jit(quick="loop")
def _advance_newton(params, state, cfg):
    return jax.vmap(lambda p, c: _newton_step(*p, c, cfg))(params, state)


@lazy_filter_jit(quick="loop")
def _advance_broyden(params, state, cfg):
    return jax.vmap(lambda p, c: _broyden_step(*p, c, cfg))(params, state)


def _active(c, cfg):
    """-1 for finished cases, 0 for a forward-mode iteration, 1 for a Broyden one."""
    run = _running_now(c, cfg)
    return np.where(run, np.where(np.asarray(c.fresh), 0, 1), -1)


def _shoot(car, orifice, Z, f, cfg, traced):
    """Final `_Shoot` states of every case, chunked (or in one loop when traced)."""
    if traced:
        return _all_in_one(car, orifice, Z, f, _runtime(cfg))
    return _run_chunked(
        (car, orifice, Z, f),
        _start_flat,
        (_advance_newton, _advance_broyden),
        lambda c: _active(c, cfg),
        _runtime(cfg),
    )
