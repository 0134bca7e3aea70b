"""Transmissibilities of the linear model at real frequencies (docs/model.md §4)."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from .._jit import lazy_jit
from .._validate import check_grid
from .design import broadcast_design, check_design, padded_design, sanitise
from .polynomials import polynomials, polyval

CRITERIA_NUMERATORS = ("u", "eta", "tau")
"""Numerators whose squared magnitude the RMS criteria U, Phi, gamma integrate."""


class Transmissibility(NamedTuple):
    """Magnitudes of the transfer functions at s~ = i r (docs/model.md §4), shaped like r."""

    mu: jax.Array
    """|Zs/Z|: sprung-mass displacement."""
    u: jax.Array
    """r² mu: sprung-mass acceleration / (omega_s² Z)."""
    mu_u: jax.Array
    """|Zu/Z|: unsprung-mass displacement."""
    tau: jax.Array
    """|1 - Zu/Z|: tyre deflection = dynamic holding force / (k_t Z)."""
    eta: jax.Array
    """|(Zs - Zu)/Z|: wheel travel."""


def _transmissibility_one(design, r):
    design, ok = sanitise(design)
    # Negative or non-finite r can reach here only under jit (no eager check runs): NaN.
    ok = ok & jnp.isfinite(r) & (r >= 0)
    r = jnp.where(ok, r, 0.0)
    q, nums = polynomials(design)
    s = 1j * r
    qs = polyval(q.astype(s.dtype), s)
    mags = {k: jnp.abs(polyval(v.astype(s.dtype), s) / qs) for k, v in nums.items()}
    nan = jnp.nan
    return Transmissibility(
        mu=jnp.where(ok, mags["mu"], nan),
        u=jnp.where(ok, mags["u"], nan),
        mu_u=jnp.where(ok, mags["mu_u"], nan),
        tau=jnp.where(ok, mags["tau"], nan),
        eta=jnp.where(ok, mags["eta"], nan),
    )


@lazy_jit()
def _transmissibility(design, r):
    flat, shape = broadcast_design(design)
    out = jax.vmap(_transmissibility_one, in_axes=(0, None))(flat, r)
    return jax.tree_util.tree_map(lambda x: x.reshape(shape + r.shape), out)


def transmissibility(design, r) -> Transmissibility:
    """Transmissibilities mu, u, mu_u, tau, eta of docs/model.md §4 at frequencies r.

    Parameters
    ----------
    design
        a `Design` or `ConventionalDesign` (scalar fields, or broadcastable
        arrays of batch shape B).
    r
        dimensionless frequencies omega / omega_s, any shape S, >= 0.

    Returns
    -------
    Transmissibility
        `Transmissibility`, each field of shape B + S (just S for a scalar design).
        All are dimensionless ratios (see the field docs).

    Raises
    ------
    ValueError
        outside jit, for an out-of-range design field or negative or
        non-finite r. Under jit no check runs, and an invalid design or
        frequency gives NaN.

    Examples
    --------
    >>> import jax.numpy as jnp, jaxsusp
    >>> t = jaxsusp.transmissibility(jaxsusp.Design(0.15, 3.0, 0.2, 1.0), jnp.array([0.0]))
    >>> float(t.mu[0])
    1.0
    """
    design, restore = padded_design(check_design(design))
    r = jnp.asarray(check_grid("r", r), dtype=float)
    return restore(_transmissibility(design, r))
