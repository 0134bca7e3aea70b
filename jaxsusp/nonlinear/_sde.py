"""Fixed-step integration of an SDE with additive noise, one path per key.

    dy = f(y) dt + g dB(t),   g a constant vector, B a standard Brownian motion

The scheme is ShARK (`diffrax.ShARK`'s tableau), the additive-noise stochastic
Runge-Kutta method: two drift evaluations a step, strong order 1.5 for
additive noise. Beside the increment W of B over a step it uses the
space-time Lévy area H (the time integral of B over the step, centred), which
is what reaches a state that integrates the noisy one (the wheel velocity
integrates the road height). A scheme that sees only the increments
(Euler-Maruyama, Heun) misses that part of the variance, an error of order dt
in the variances.

`_shark_paths` writes the scheme out as a `jax.lax.scan` over uniform steps:
it draws each step's ``W ~ N(0, h)`` and ``H ~ N(0, h / 12)`` (independent, as
for a Brownian motion) from the path's key in blocks and hands each step's
state to an observer, so nothing is saved per step. On the same increments it
gives the states `diffrax.ShARK` gives (to rounding; the tests hand the same
increments to diffrax through their own tabulated Brownian path), at a small fraction of the
cost of `diffrax.diffeqsolve`'s loop and of a `diffrax.VirtualBrownianTree`.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

# ShARK's tableau (diffrax.ShARK, Foster, dos Reis and Strange 2023, eq. 6.1), additive noise:
# stage 1 at y + g H, stage 2 at y + (5/6) h k1 + g ((5/6) W + H), y' = y + h (0.4 k1 + 0.6 k2) + g W.
_C2 = 5.0 / 6.0
_B1, _B2 = 0.4, 0.6


def _shark_step(drift, noise, y, h, w, hh):
    """One ShARK step of ``dy = f(y) dt + noise dB`` with increment w and Lévy area hh.

    ``drift(y)`` returns ``(f(y), aux)``; returns the new state and the aux of the first
    stage (at ``y + noise hh``, which differs from y only in the noisy states).
    """
    k1, aux = drift(y + noise * hh)
    k2, _ = drift(y + (_C2 * h) * k1 + noise * (_C2 * w + hh))
    return y + h * (_B1 * k1 + _B2 * k2) + noise * w, aux


def _shark_paths(drift, noise, y0, h, i_b, n_steps, chunk, observe, obs0, key):
    """One path of ``dy = f(y) dt + noise dB`` on n_steps steps of h from t = 0, observed.

    Before step i (time i h) ``obs = observe(obs, y_i, aux_i, in_window, counted)``
    runs, with ``in_window`` 1.0 for i_b <= i < n_steps and ``counted`` 1.0 for
    i < n_steps (0.0 on the padding steps of the last block). B is drawn in blocks
    of ``chunk`` steps, block k from ``fold_in(key, k)``. Returns the final ``obs``.
    """
    n_blocks = -(-n_steps // chunk)
    root_h, root_h12 = jnp.sqrt(h), jnp.sqrt(h / 12.0)

    def block(carry, k):
        z = _block_normals(key, k, chunk, y0.dtype)
        idx = k * chunk + jnp.arange(chunk)

        def step(carry, inp):
            y, obs = carry
            i, zz = inp
            w, hh = root_h * zz[0], root_h12 * zz[1]
            y_new, aux = _shark_step(drift, noise, y, h, w, hh)
            counted = (i < n_steps).astype(y.dtype)
            in_window = counted * (i >= i_b).astype(y.dtype)
            return (y_new, observe(obs, y, aux, in_window, counted)), None

        return jax.lax.scan(step, carry, (idx, z))[0], None

    (_, obs), _ = jax.lax.scan(block, (y0, obs0), jnp.arange(n_blocks))
    return obs


def _block_normals(key, k, chunk, dtype):
    """The standard normals of block k of a path: (chunk, 2), columns for W and H."""
    return jax.random.normal(jax.random.fold_in(key, k), (chunk, 2), dtype=dtype)


def _increments(key, h, n_steps, chunk, dtype=float):
    """The (W, H) that `_shark_paths` draws for its first n_steps steps, shapes (n_steps,)."""
    n_blocks = -(-n_steps // chunk)
    z = jnp.concatenate([_block_normals(key, k, chunk, dtype) for k in range(n_blocks)])
    return jnp.sqrt(h) * z[:n_steps, 0], jnp.sqrt(h / 12.0) * z[:n_steps, 1]


_TAYLOR = 18  # terms of the exponential's series at norm <= 1/2: truncation below 1e-22
_SQUARINGS = 64  # enough for norms up to 2^63


def _expm(a):
    """e^a for a small square matrix, by scaling and squaring of its Taylor series.

    ``a / 2^s`` with ``||a / 2^s||_inf <= 1/2``, the series to degree 18 by Horner's rule,
    then s squarings: matrix products only, a fraction of the program of
    `jax.scipy.linalg.expm` (its Pade approximants of several orders and their solve).
    """
    norm = jnp.max(jnp.sum(jnp.abs(a), axis=-1))
    s = jnp.maximum(jnp.ceil(jnp.log2(jnp.maximum(norm, 1e-300) / 0.5)), 0.0)
    x = a * 2.0**-s
    eye = jnp.eye(a.shape[0], dtype=a.dtype)
    e = jax.lax.fori_loop(0, _TAYLOR, lambda k, e: eye + (x @ e) / (_TAYLOR - k), eye)
    # A fixed number of passes, the first s of them squaring: a loop of static length,
    # so reverse-mode differentiation works (as through `jax.scipy.linalg.expm`).
    return jax.lax.fori_loop(0, _SQUARINGS, lambda k, e: jnp.where(k < s, e @ e, e), e)


def _foh(a, b, h):
    """Exact discretisation of ``x' = a x + b u`` over a step h for u linear in the step.

    Returns ``(Phi, G0, G1)`` with ``x(t + h) = Phi x(t) + G0 u(t) + G1 u(t + h)``.
    """
    n = a.shape[0]
    m = jnp.zeros((n + 2, n + 2))
    m = m.at[:n, :n].set(a).at[:n, n].set(b).at[n, n + 1].set(1.0)
    e = _expm(m * h)
    f1, f2 = e[:n, n], e[:n, n + 1]
    return e[:n, :n], f1 - f2 / h, f2 / h
