"""The optax path (``refine="optax"``): L-BFGS before the Newton polish.

The first version of the optimisers: a grid, optax L-BFGS with a zoom line search, then
Newton (1-D lines of minima), or L-BFGS on an augmented Lagrangian as the start of the
Newton-KKT core (2-D problems, `_solve`). The same answers as the Newton path, from
a program several times larger to trace and compile (benchmarks/first_call.py).
Coordinates: ``a = log(eps2 - 1)``, ``b = log(eps4)`` (or ``log xi``).
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import optax

from .._optimality import certify_1d
from ._common import GRAD_TOL, _clip, _crit_and_phi, _finite, _kernel, _to_design
from ._problems import Mode

_N_LBFGS = 12
_N_NEWTON = 4
_N_OUTER = 5
_N_INNER = 12


# --------------------------------------------------------------------------- 1-D refinement


def _lbfgs(fun, x0, n_steps):
    """optax L-BFGS (zoom line search) from x0; keeps the best finite iterate.

    The line search stores the value and gradient at the new point in the state; they
    are read from there directly (optax.value_and_grad_from_state would also trace a
    fallback evaluation, which under vmap runs at every step).
    """
    opt = optax.lbfgs()
    v0, g0 = jax.value_and_grad(fun)(x0)
    state0 = optax.tree_utils.tree_set(opt.init(x0), value=v0, grad=g0)

    def step(carry, _):
        x, state, best, best_v = carry
        v = optax.tree_utils.tree_get(state, "value")
        g = optax.tree_utils.tree_get(state, "grad")
        better = jnp.isfinite(v) & (v < best_v)
        best, best_v = jnp.where(better, x, best), jnp.where(better, v, best_v)
        upd, state = opt.update(g, state, x, value=v, grad=g, value_fn=fun)
        return (optax.apply_updates(x, upd), state, best, best_v), None

    init = (x0, state0, x0, jnp.inf)
    (x, state, best, best_v), _ = jax.lax.scan(step, init, None, length=n_steps)
    v = _finite(optax.tree_utils.tree_get(state, "value"))
    return jnp.where(v < best_v, x, best)


def _minimise_1d(fun, lo, hi, n_grid):
    """Minimise fun(t) on [lo, hi]: grid, optax L-BFGS, Newton.

    Returns (t, f, df/dt, d²f/dt², status, on_bound, converged); the convergence test
    is the one of `_secant._secant_1d` (`jaxsusp._optimality.certify_1d`) at t, except
    that a grid minimum on the edge is kept there; it is ``on_bound`` only where the
    certificate says so (the gradient points out of the box), else not converged.
    """
    grid = jnp.linspace(lo, hi, n_grid)
    vals = _finite(jax.vmap(fun)(grid))
    i = jnp.argmin(vals)
    edge = (i == 0) | (i == n_grid - 1)
    boxed = lambda t: fun(_clip(t, lo, hi))  # noqa: E731
    scale = jnp.where(jnp.isfinite(vals[i]) & (vals[i] != 0), jnp.abs(vals[i]), 1.0)
    t = _lbfgs(lambda t: boxed(t) / scale, grid[i], _N_LBFGS)

    def fgh(t):  # f, f', f'' by forward over forward mode
        (f, g), (_, h) = jax.jvp(lambda t: jax.jvp(boxed, (t,), (1.0,)), (t,), (1.0,))
        return f, g, h

    def newton(k, carry):
        t, _, _, _ = carry
        f, g, h = fgh(t)
        step = jnp.clip(jnp.where(h > 0, -g / h, -jnp.sign(g) * 0.1), -0.5, 0.5)
        t_new = jnp.where(edge, grid[i], _clip(t + step, lo, hi))
        return jnp.where(k < _N_NEWTON, t_new, t), f, g, h

    # The last pass only evaluates, so (f, g, h) belong to the returned t.
    t, f, g, h = jax.lax.fori_loop(0, _N_NEWTON + 1, newton, (t, 0.0 * t, 0.0 * t, 0.0 * t))
    cert = certify_1d(t, f, g, h, lo, hi, gtol=GRAD_TOL * jnp.abs(f))
    return t, f, g, h, cert.status, cert.on_bound, cert.converged


# --------------------------------------------------------------------------- 2-D refinement


def _augmented_lagrangian(scaled, x0, lo, hi, mode, use_con):
    """optax L-BFGS on an augmented Lagrangian (kept in the box by clipping): (x, lam)."""

    def outer(carry, _):
        x, lam, mu = carry

        def aug(x):
            f, c = scaled(x)
            eq = lam * c + 0.5 * mu * c**2
            le = (jnp.maximum(0.0, lam + mu * c) ** 2 - lam**2) / (2 * mu)
            return f + jnp.where(mode == int(Mode.EQ), eq, jnp.where(mode == int(Mode.LE), le, 0.0))

        x = _clip(_lbfgs(aug, x, _N_INNER), lo, hi)
        c = scaled(x)[1]
        lam = jnp.where(mode == int(Mode.EQ), lam + mu * c, jnp.maximum(0.0, lam + mu * c))
        return (x, jnp.where(use_con, lam, 0.0), mu * 10.0), None

    init = (_clip(x0, lo, hi), jnp.zeros(()), jnp.asarray(10.0))
    (x, lam, _), _ = jax.lax.scan(outer, init, None, length=_N_OUTER)
    return x, lam


def _al_start(pair, level, x0, lo, hi, mode, swap):
    """The augmented-Lagrangian point of one problem of `_problems` (scaled as `_solve` scales it)."""
    use_con = mode != int(Mode.FREE)

    def oc(x):
        f, p = pair(_clip(x, lo, hi))
        return jnp.where(swap, p, f), jnp.where(swap, f, p)

    o0, _ = oc(x0)
    fs = jnp.where(jnp.isfinite(o0) & (o0 != 0), jnp.abs(o0), 1.0)
    cs = jnp.where(use_con & (level != 0), jnp.abs(level), 1.0)

    def scaled(x):
        o, c = oc(x)
        return o / fs, jnp.where(use_con, (c - level) / cs, -1.0)

    return _augmented_lagrangian(scaled, x0, lo, hi, mode, use_con)[0]


@_kernel(static_argnames=("fn",))
def _al_kernel(level, x0, mode, swap, lo, hi, e1, e3, idx, r1, r2, fn):
    """Starts for `_solve._solve` by optax L-BFGS on an augmented Lagrangian."""
    pair = lambda x: _crit_and_phi(_to_design(e1, e3, x), fn, idx, r1, r2)  # noqa: E731
    one = lambda *a: _al_start(pair, *a)  # noqa: E731
    return jax.vmap(one)(level, x0, lo, hi, mode, swap)
