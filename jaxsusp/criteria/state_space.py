"""The linear car and the ISO 2631-1 Wk filter as state-space systems (docs/model.md §2-§4, §9).

The matrices that `road_response` solves its Lyapunov equation with, for code
that integrates the linear car itself (the control variate of
`jaxsusp.nonlinear.simulate_road`).
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ..model.car import QuarterCar
from ..model.design import Design
from .road import _car_state_space
from .wk import _WK

ROAD_OUTPUTS = ("acc", "acc_wk", "travel", "tyre_force")
"""Names of the rows of `RoadStateSpace.c`, in order."""


class WkStateSpace(NamedTuple):
    """The ISO 2631-1 Wk weighting ``x' = a x + b u``, ``y = c x + d u`` (SI time, 8 states)."""

    a: jax.Array
    """(8, 8), 1/s."""
    b: jax.Array
    """(8,), input gain, 1/s (the states are scaled as the input)."""
    c: jax.Array
    """(8,)."""
    d: jax.Array
    """(), feedthrough."""


def wk_state_space() -> WkStateSpace:
    """The 8-state realisation of ISO 2631-1 Wk that `road_response` and `wk_weighting` use.

    Returns
    -------
    WkStateSpace
        ``(a, b, c, d)`` with ``Wk(s) = c (s I - a)^-1 b + d``, s in rad/s.

    Examples
    --------
    >>> import numpy as np
    >>> from jaxsusp.criteria import wk_state_space, wk_weighting
    >>> a, b, c, d = wk_state_space()
    >>> s = 2j * np.pi * 8.0
    >>> h = c @ np.linalg.solve(s * np.eye(8) - a, b) + d
    >>> bool(np.isclose(abs(h), float(wk_weighting(8.0))))
    True
    """
    return WkStateSpace(*(jnp.asarray(x) for x in _WK))


class RoadStateSpace(NamedTuple):
    """The linear quarter car with its Wk filter: ``x' = a x + b w``, outputs ``c x`` (SI).

    States ``(e, d, q, v_s, v_u, x_wk[0..7])``: suspension extension e = z_s - z_u (m),
    the Zener branch's damper extension d (m), tyre deflection q = z_u - z_r (m), the
    sprung and unsprung velocities (m/s), then the Wk filter driven by the sprung-mass
    acceleration. The input w is the road's vertical velocity (m/s). On an ISO 8608 road
    of waviness 2, w is white of two-sided intensity ``W = G_v / 2``
    (`road_velocity_psd`), and output j has the stationary variance ``c_j P c_j^T`` with
    ``a P + P a^T + W b b^T = 0``.
    """

    a: jax.Array
    """(13, 13), 1/s."""
    b: jax.Array
    """(13,): the road velocity enters q' = v_u - w only."""
    c: jax.Array
    """(4, 13): rows `ROAD_OUTPUTS` (a_s m/s², Wk-weighted a_s m/s², travel m, the dynamic
    tyre force N, up to its sign)."""


def road_state_space(design: Design, car: QuarterCar) -> RoadStateSpace:
    """State-space form of the linear car of `road_response` for one design (docs/model.md §9).

    Parameters
    ----------
    design : Design
        Scalar fields; put in SI units with the car's m_s and k_s as in `road_response`
        (``car.design(R_F)`` is the car itself with orifice resistance R_F, Pa/(kg/s)).
    car : QuarterCar
        Gives m_s and k_s.

    Returns
    -------
    RoadStateSpace
        ``(a, b, c)``; jittable and differentiable.

    Examples
    --------
    >>> import numpy as np, scipy.linalg, jaxsusp
    >>> from jaxsusp.criteria import road_response, road_velocity_psd, road_state_space
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> a, b, c = (np.asarray(x) for x in road_state_space(car.design(8e6), car))
    >>> w = 0.5 * float(road_velocity_psd("B", 20.0))
    >>> p = scipy.linalg.solve_continuous_lyapunov(a, -w * np.outer(b, b))
    >>> ref = float(road_response(car.design(8e6), car, "B", 20.0).acc_wk_rms)
    >>> bool(np.isclose(np.sqrt(c[1] @ p @ c[1]), ref))
    True
    """
    m_s = jnp.asarray(car.m_s, dtype=float)
    k_s = jnp.asarray(car.k_s, dtype=float)
    a_c, b_c, out, _ = _car_state_space(design, m_s, k_s)
    a_f, b_f, c_f, d_f = (jnp.asarray(x) for x in _WK)
    n_f = a_f.shape[0]
    a = jnp.block([[a_c, jnp.zeros((5, n_f))], [jnp.outer(b_f, out["acc"]), a_f]])
    b = jnp.concatenate([b_c, jnp.zeros(n_f)])
    pad = jnp.zeros(n_f)
    c = jnp.stack(
        [
            jnp.concatenate([out["acc"], pad]),
            jnp.concatenate([d_f * out["acc"], c_f]),
            jnp.concatenate([out["travel"], pad]),
            jnp.concatenate([out["tyre"], pad]),
        ]
    )
    return RoadStateSpace(a, b, c)
