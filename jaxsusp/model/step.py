"""Exact step responses of the linear model by modal expansion (docs/model.md §4)."""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from .._jit import lazy_jit
from .._validate import check_grid
from .design import broadcast_design, check_design, padded_design, sanitise
from .polynomials import poly_roots, polyder, polynomials, polyval


class StepResponse(NamedTuple):
    """Responses to a unit road step z = H(t), in dimensionless time t~ = omega_s t, shaped B + T."""

    z_s: jax.Array
    """Sprung-mass displacement z_s / Z."""
    z_u: jax.Array
    """Unsprung-mass displacement z_u / Z."""
    acceleration: jax.Array
    """Sprung-mass acceleration / (omega_s² Z)."""
    travel: jax.Array
    """Wheel travel (z_s - z_u) / Z."""
    holding_force: jax.Array
    """Dynamic tyre force k_t (z - z_u) / (k_t Z) = 1 - z_u / Z."""


def _step_one(design, t):
    design, ok = sanitise(design)
    # Negative or non-finite t can reach here only under jit (no eager check runs): NaN.
    ok = ok & jnp.isfinite(t) & (t >= 0)
    t = jnp.where(ok, t, 0.0)
    q, nums = polynomials(design)
    z = poly_roots(q)
    dq = polyval(polyder(q.astype(z.dtype)), z)
    modes = jnp.exp(z[:, None] * t[None, :].astype(z.dtype))  # (poles, T)

    def response(a):
        # y(t) = G(0) + sum_k A(s_k) / (Q'(s_k) s_k) exp(s_k t), for G = A / Q and t >= 0.
        coef = polyval(a.astype(z.dtype), z) / (dq * z)
        return jnp.where(ok, a[0] / q[0] + jnp.sum(coef[:, None] * modes, axis=0).real, jnp.nan)

    travel_num = -nums["eta"]  # (Zs - Zu)/Z = -s~² P / Q
    accel_num = jnp.concatenate([jnp.zeros(2), nums["mu"]])  # s~² N
    return StepResponse(
        z_s=response(nums["mu"]),
        z_u=response(nums["mu_u"]),
        acceleration=response(accel_num),
        travel=response(travel_num),
        holding_force=response(nums["tau"]),
    )


@lazy_jit()
def _step_response(design, t):
    flat, shape = broadcast_design(design)
    out = jax.vmap(_step_one, in_axes=(0, None))(flat, t.reshape(-1))
    return jax.tree_util.tree_map(lambda x: x.reshape(shape + t.shape), out)


def step_response(design, t) -> StepResponse:
    """Exact responses of the linear model to a unit road step, by modal expansion.

    For each output G(s~) = A/Q, y(t~) = G(0) + sum_k A(s_k) / (Q'(s_k) s_k) exp(s_k t~),
    exact for simple poles s_k. The tyre deflection jumps to 1 at t~ = 0+ (the road
    steps under a wheel that has not moved yet); every other output starts at 0.

    Parameters
    ----------
    design
        a `Design` or `ConventionalDesign` (batch shape B).
    t
        dimensionless times t~ = omega_s t >= 0, any shape T.

    Returns
    -------
    StepResponse
        `StepResponse` with fields of shape B + T (dimensionless; see field docs).

    Raises
    ------
    ValueError
        outside jit, for an out-of-range design or a negative or non-finite
        time (NaN under jit).

    Examples
    --------
    >>> import jax.numpy as jnp, jaxsusp
    >>> y = jaxsusp.step_response(jaxsusp.Design(0.15, 3.0, 0.2, 1.0), jnp.array([0.0, 500.0]))
    >>> [round(float(v), 6) for v in y.z_s]
    [0.0, 1.0]
    """
    design, restore = padded_design(check_design(design))
    t = jnp.asarray(check_grid("t", t), dtype=float)
    return restore(_step_response(design, t))
