"""Poles of the linear model and their undamped limits (docs/model.md §5)."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from .._jit import lazy_jit
from .._validate import check_greater, check_positive
from ._roots import _squared_limits
from .design import broadcast_design, check_design, padded_design, sanitise
from .polynomials import poly_roots, polynomials


class LimitFrequencies(NamedTuple):
    """Undamped natural frequencies r = omega/omega_s in the two orifice limits (section 5)."""

    closed: jax.Array
    """(..., 2): low and high frequency with the orifice closed (eps4 -> inf)."""
    open: jax.Array
    """(..., 2): low and high frequency with the orifice open (eps4 -> 0)."""


def _roots_one(design):
    design, ok = sanitise(design)
    q, _ = polynomials(design)
    z = poly_roots(q)
    z = z[jnp.lexsort((z.imag, jnp.abs(z)))]
    return jnp.where(ok, z, jnp.nan + 0j)


@lazy_jit()
def _natural_frequencies(design):
    flat, shape = broadcast_design(design)
    z = jax.vmap(_roots_one)(flat)
    return z.reshape(shape + z.shape[-1:])


def natural_frequencies(design) -> jax.Array:
    """Poles of the linear model: the complex roots s~ of Q (dimensionless, s / omega_s).

    Returns an array of shape B + (5,) for a `Design` (B + (4,) for a
    `ConventionalDesign`), sorted by modulus then imaginary part. A pole
    s~ = -zeta w + i w sqrt(1 - zeta²) has undamped frequency w = |s~| (as r) and
    damping ratio zeta = -Re(s~)/|s~|.

    Raises
    ------
    ValueError
        outside jit, for an out-of-range design field (NaN under jit).

    Examples
    --------
    >>> import jaxsusp
    >>> p = jaxsusp.natural_frequencies(jaxsusp.Design(0.15, 3.0, 0.2, 1.0))
    >>> bool((p.real < 0).all())
    True
    """
    design, restore = padded_design(check_design(design))
    return restore(_natural_frequencies(design))


def limit_frequencies(eps1, eps2, eps3) -> LimitFrequencies:
    """Undamped natural frequencies r in the closed- and open-orifice limits (paper eqs. 32-35).

    closed: r² = [(1 + eps3 + eps1 eps3) ∓ sqrt((1 + eps3 + eps1 eps3)² - 4 eps1 eps3)] / (2 eps1 eps3)
    open:   r² = [(eps2 + eps3 + eps1 eps3) ∓ sqrt((eps2 + eps3 + eps1 eps3)² - 4 eps1 eps2 eps3)]
                 / (2 eps1 eps2 eps3)

    Raises
    ------
    ValueError
        outside jit, if eps1 or eps3 is not positive or eps2 <= 1.

    Examples
    --------
    >>> import jaxsusp
    >>> lf = jaxsusp.limit_frequencies(0.15, 3.0, 0.2)
    >>> lf.closed.shape
    (2,)
    """
    check_positive("eps1", eps1)
    check_greater("eps2", eps2, 1.0)
    check_positive("eps3", eps3)
    e1, e2, e3 = (jnp.asarray(x, dtype=float) for x in (eps1, eps2, eps3))
    ok = (e1 > 0) & (e2 > 1) & (e3 > 0) & jnp.isfinite(e1) & jnp.isfinite(e2) & jnp.isfinite(e3)
    ok = ok[..., None]
    # Invalid input (possible only under jit, where no check runs) gives NaN, never a number.
    closed = jnp.where(ok, _pair(e1, 1.0, e3), jnp.nan)
    return LimitFrequencies(closed=closed, open=jnp.where(ok, _pair(e1, e2, e3), jnp.nan))


def _pair(e1, e2, e3):
    # r² solves eps1 eps2 eps3 T² - (eps2 + eps3 + eps1 eps3) T + 1 = 0: the same
    # quadratic the root finder starts from (its undamped limits of Q).
    lo, hi = _squared_limits(1.0, e2 + e3 + e1 * e3, e1 * e2 * e3)
    return jnp.sqrt(jnp.stack([lo, hi], axis=-1))
