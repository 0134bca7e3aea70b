"""Safeguarded secant on f'(t) in one log coordinate: the default line-of-minima solver.

One loop, one evaluation of (f, f') per pass (forward mode; f' is exact), so the
compiled program holds a single copy of the criterion and its first derivative:

- passes 0 .. n_grid visit a coarse grid and a start point (the closed form of
  docs/model.md §10 for the ride criterion) and keep the best, with f' at each;
- the best and its neighbours bracket the minimiser, where f' changes sign; Illinois
  steps (regula falsi on f', halving the value kept at an end that stays twice)
  shrink the bracket, bisecting where f' does not change sign across it;
- the last two passes evaluate f' at t* +- delta around the point t* of least |f'|:
  f'' = (f'(t* + delta) - f'(t* - delta)) / (2 delta), exact to ~1e-8 relative.

A program with f'' in every pass (forward over forward mode) takes about twice as
long to trace and compile, which is most of a first call (benchmarks/first_call.py).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from .._optimality import certify_1d
from ._common import GRAD_TOL, _finite

_N_SECANT = 12
_DELTA = 1e-4


def _fg(fun, t):
    """f, f' at t of a function returning (f, aux); aux rides along (no second program)."""
    (f, aux), (g, _) = jax.jvp(fun, (t,), (1.0,))
    return f, g, aux


def _bracket(cand, g_c, best_t, best_g, lo, hi):
    """The neighbours of the best candidate on the side where f' changes sign, and f'
    there: (a, g(a), b, g(b)) with the best at one end."""
    below = jnp.where(cand < best_t[:, None], cand, -jnp.inf)
    above = jnp.where(cand > best_t[:, None], cand, jnp.inf)
    i_lo, i_hi = jnp.argmax(below, axis=1), jnp.argmin(above, axis=1)
    take = lambda x, i: jnp.take_along_axis(x, i[:, None], axis=1)[:, 0]  # noqa: E731
    has_lo, has_hi = jnp.isfinite(take(below, i_lo)), jnp.isfinite(take(above, i_hi))
    t_lo, t_hi = jnp.where(has_lo, take(cand, i_lo), lo), jnp.where(has_hi, take(cand, i_hi), hi)
    g_lo, g_hi = jnp.where(has_lo, take(g_c, i_lo), -1.0), jnp.where(has_hi, take(g_c, i_hi), 1.0)
    left = best_g > 0
    a = jnp.where(left, t_lo, best_t)
    b = jnp.where(left, best_t, t_hi)
    ga = jnp.where(left, g_lo, best_g)
    gb = jnp.where(left, best_g, g_hi)
    return a, ga, b, gb


def _illinois(a, ga, b, gb, side, t, g):
    """Replace the end of [a, b] on t's side by (t, g); where the same end was replaced
    the pass before, halve the value kept at the other one (Illinois)."""
    right = (g > 0) == (gb > 0)
    ga = jnp.where(right & (side > 0), 0.5 * ga, ga)
    gb = jnp.where(~right & (side < 0), 0.5 * gb, gb)
    a, ga = jnp.where(right, a, t), jnp.where(right, ga, g)
    b, gb = jnp.where(right, t, b), jnp.where(right, g, gb)
    return a, ga, b, gb, jnp.where(right, 1.0, -1.0)


def _next_point(a, ga, b, gb, side=None):
    """Regula falsi in [a, b]; the midpoint where f' does not change sign across it."""
    c = b - gb * (b - a) / jnp.where(gb == ga, 1.0, gb - ga)
    ok = (ga <= 0) & (gb >= 0) & (c >= jnp.minimum(a, b)) & (c <= jnp.maximum(a, b))
    return jnp.where(ok & jnp.isfinite(c), c, 0.5 * (a + b))


def _secant_1d(fun, lo, hi, n_grid, t0, aux0, n_steps=_N_SECANT):
    """Minimise fun(t, i) over t in [lo, hi] for each lane i of t0 (shape (n,)).

    The loop runs over the batch, with `jax.vmap` inside its body (a loop inside vmap
    would be traced again by the batching rule); see the module doc for its passes.
    ``fun(t, i)`` returns ``(f, aux)`` for lane i; aux (shaped as aux0, with the
    leading axis n) is returned at the final point. Returns (t, f, df/dt, d²f/dt², aux,
    status, on_bound, converged), each with a leading axis n.

    Convergence test (`jaxsusp._optimality.certify_1d` at the returned t, with f' exact
    and f'' the central difference there): an interior point with
    |f'| <= GRAD_TOL |f| and f'' > 0, or a point on a bound with f' pointing out of
    the box (``on_bound``, a KKT point). Otherwise ``status`` is MAX_ITERATIONS (the
    ``n_steps`` secant steps did not reach it) or FAILED (non-finite f).
    """
    n = t0.shape[0]
    grid = jnp.broadcast_to(jnp.linspace(lo, hi, n_grid), (n, n_grid))
    cand = jnp.concatenate([grid, jnp.clip(t0, lo, hi)[:, None]], axis=1)
    n_c = n_grid + 1
    lanes = jnp.arange(n)
    evaluate = jax.vmap(lambda t, i: _fg(lambda t: fun(t, i), t))
    fit = lambda m, x, y: jnp.where(m.reshape(m.shape + (1,) * (x.ndim - 1)), x, y)  # noqa: E731

    def body(k, s):
        t, g_c, br, best, g_pm = s
        f, g, aux = evaluate(t, lanes)
        f = _finite(f)
        in_grid, in_search = k < n_c, (k >= n_c) & (k < n_c + n_steps)
        g_c = jnp.where(in_grid & (jnp.arange(n_c) == k), g[:, None], g_c)
        # The grid keeps the least f; the search keeps the least |f'|.
        better = jnp.where(in_grid, f < best[1], in_search & (jnp.abs(g) < jnp.abs(best[2])))
        best = jax.tree_util.tree_map(lambda x, y: fit(better, x, y), (t, f, g, aux), best)
        out = ((best[0] <= lo) & (best[2] >= 0)) | ((best[0] >= hi) & (best[2] <= 0))
        first = jnp.stack(_bracket(cand, g_c, best[0], best[2], lo, hi) + (0.0 * g,))
        br = jnp.where(k == n_c - 1, first, br)
        br = jnp.where(in_search, jnp.stack(_illinois(*br, t, g)), br)
        g_pm = jnp.where(k == n_c + n_steps, g, jnp.where(k == n_c + n_steps + 1, g_pm - g, g_pm))
        nxt = jnp.where(out, best[0], _next_point(*br))
        delta = _DELTA * jnp.maximum(1.0, jnp.abs(best[0]))
        t = jnp.where(k < n_c - 1, cand[:, jnp.minimum(k + 1, n_c - 1)], nxt)
        t = jnp.where(k == n_c + n_steps - 1, best[0] + delta, t)
        t = jnp.where(k == n_c + n_steps, best[0] - delta, t)
        return t, g_c, br, best, g_pm

    z = jnp.zeros(n)
    best0 = (z, jnp.inf + z, jnp.inf + z, aux0)
    s0 = (cand[:, 0], jnp.zeros((n, n_c)), jnp.zeros((5, n)), best0, z)
    s = jax.lax.fori_loop(0, n_c + n_steps + 2, body, s0)
    t, f, g, aux = s[3]
    h = s[4] / (2.0 * _DELTA * jnp.maximum(1.0, jnp.abs(t)))
    cert = certify_1d(t, f, g, h, lo, hi, gtol=GRAD_TOL * jnp.abs(f))
    return t, f, g, h, aux, cert.status, cert.on_bound, cert.converged


class Minimum1D(NamedTuple):
    """The result of `minimise_1d` for each lane (leading axis n); t in the units of the
    caller's coordinate, f in the function's."""

    t: jax.Array
    """The point returned (the certified one, or the last best iterate), (n,)."""
    f: jax.Array
    """f at t, (n,)."""
    df: jax.Array
    """df/dt at t (exact: forward mode), (n,)."""
    d2f: jax.Array
    """d²f/dt² at t (central difference of the exact df/dt), (n,)."""
    aux: object
    """The function's aux at t (leading axis n)."""
    status: jax.Array
    """`jaxsusp.Status` per lane: OK, MAX_ITERATIONS (the secant steps ran out) or
    FAILED (non-finite f)."""
    on_bound: jax.Array
    """t is on a bound with df/dt pointing out of the box (a KKT point), (n,)."""
    converged: jax.Array
    """status == OK: the convergence test held at t, (n,)."""


def minimise_1d(fun, lo, hi, t0, aux0, *, n_grid=8, n_steps=_N_SECANT) -> Minimum1D:
    """Minimise ``fun(t, i)`` over t in [lo, hi] for each lane i: the line-of-minima solver.

    The safeguarded secant of the module doc (`minima_line`, `conventional_optimum` and
    `optimum_orifice` use it): a coarse grid and a start point, then Illinois steps on the
    exact f'(t) in the bracket where it changes sign, then f'' by a central difference.
    JAX traceable (jit it for repeated use); one program, one evaluation of (f, f') a pass.

    Parameters
    ----------
    fun : callable
        ``fun(t, i) -> (f, aux)`` for a scalar t and lane index i; f a scalar,
        differentiable in t (forward mode); aux any pytree of arrays (shaped as aux0's
        rows), returned at the final point.
    lo, hi : float
        The bounds of t (the caller's units, e.g. log eps4).
    t0 : array (n,)
        A start point per lane (clipped to the bounds), visited after the grid.
    aux0 : pytree
        An aux for every lane (leading axis n), the initial value of the one returned.
    n_grid : int
        Points of the coarse grid over [lo, hi], >= 2.
    n_steps : int
        Secant steps after the grid, >= 0.

    Returns
    -------
    Minimum1D
        Status OK only where, at t itself, |f'| <= GRAD_TOL |f| and f'' > 0 inside the
        bounds, or f' points out of the box on a bound (``on_bound``).

    Raises
    ------
    ValueError
        If n_grid < 2, n_steps < 0 or not lo < hi.

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> m = minimise_1d(lambda t, i: (jnp.cosh(t - 0.3), jnp.zeros(())), -4.0, 4.0,
    ...                 jnp.array([2.0]), jnp.zeros(1), n_grid=4)
    >>> round(float(m.t[0]), 8), bool(m.converged[0])
    (0.3, True)
    """
    if int(n_grid) < 2:
        raise ValueError(f"n_grid must be an integer >= 2, got {n_grid}")
    if int(n_steps) < 0:
        raise ValueError(f"n_steps must be an integer >= 0, got {n_steps}")
    if not float(lo) < float(hi):
        raise ValueError(f"lo must be below hi, got lo={lo}, hi={hi}")
    t0 = jnp.asarray(t0)
    return Minimum1D(*_secant_1d(fun, lo, hi, int(n_grid), t0, aux0, int(n_steps)))
