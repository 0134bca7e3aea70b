"""The model program of `design_hardware` (private): every response and its gradient at
a few designs in one compiled call (docs/model.md §7, §9, §11).

The design is u in [0, 1]² (log V_20 and log C scaled to their bounds); one call of
`_kernel` returns, at each of its points, every `RoadResponse` field and the body
frequency of every (load, road case) pair with their Jacobians in u (forward mode).
"""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np

from .._jit import LazyJit
from ..criteria.road import RoadResponse, road_response
from ..model.hardware import orifice_resistance
from ..model.poles import natural_frequencies
from ._hardware_setup import _FIELDS, _nonlinear


def _body_frequency(car, R):
    """Damped natural frequency (Hz) of the body mode of the linear car at resistance R.

    The body mode is the complex pole pair with the least modulus below the
    geometric mean of omega_s and the wheel-hop frequency sqrt((k_s + k_t) / m_u);
    when there is none (an overdamped body) the frequency is 0.
    """
    s = natural_frequencies(car.design(R))  # s / omega_s
    r_wheel = jnp.sqrt((car.k_s + car.k_t) / car.m_u) / car.omega_s
    body = (s.imag > 1e-9 * jnp.abs(s)) & (jnp.abs(s) < jnp.sqrt(r_wheel))
    mod = jnp.where(body, jnp.abs(s), jnp.inf)
    i = jnp.argmin(mod)
    return jnp.where(jnp.any(body), s.imag[i], 0.0) * car.omega_s / (2.0 * math.pi)


def _case(car, C, v_eff, model, with_freq, contacts=None):
    """(RoadResponse, R, f_body, status, stops) of one car (at its load and reservoir) on one
    road case: R the model's orifice resistance, status its `Status` code, stops whether the
    model's Gaussian statistics put the stops (or lift-off) within reach.

    The road enters as an equivalent class-A speed v_eff = V Gd(class) / Gd(A): the
    responses depend on the road only through G_v = (2 pi n0)² Gd V, so one compiled
    program serves every mix of classes and speeds.
    """
    if model == "tangent":
        R = orifice_resistance(C, rho_ANR=car.rho_ANR)
        r = road_response(car.design(R), car, "A", v_eff)
        status, stops = jnp.zeros((), jnp.int32), jnp.zeros((), bool)
    else:
        e = _nonlinear().equivalent_road_response(
            car, _nonlinear().Orifice(C), "A", v_eff, contacts=contacts
        )
        r, R, status = RoadResponse(*(getattr(e, k) for k in _FIELDS)), e.R_eq, e.status
        stops = e.stops_within_reach | e.lift_off_within_reach
    f = _body_frequency(car, R) if with_freq else jnp.zeros(())
    return r, R, f, status, stops


def _per_case(car, loads, v_eff, C, *, levelled, model, with_freq, contacts=None):
    """`_case` at every load (K,) and road case (N,): every output shaped (K, N)."""

    def one(m_s, v):
        return _case(car.with_load(m_s, levelled=levelled), C, v, model, with_freq, contacts)

    return jax.vmap(lambda m: jax.vmap(lambda v: one(m, v))(v_eff))(loads)


def _raw_kernel(car, loads, v_eff, log_lo, log_w, contacts, u, *, levelled, model):
    """Every `RoadResponse` field and f_body per (load, case), flat (6 K N,), at u (2,); and
    (R, status, stops) shaped (K, N) as aux."""
    x = log_lo + log_w * u
    V, C = jnp.exp(x[0]), jnp.exp(x[1])
    opts = dict(levelled=levelled, model=model, with_freq=True, contacts=contacts)
    r, R, f, status, stops = _per_case(car.with_reservoir(V), loads, v_eff, C, **opts)
    raw = jnp.concatenate([p.reshape(-1) for p in (*r, f)])
    return raw, (raw, (R, status, stops))


@functools.cache
def _kernel(levelled, model):
    """Jitted Jacobians (5, 6P, 2), values (5, 6P) and aux at 5 points u (5, 2).

    One program per setting: one batch size (u and its 4 neighbours), values and
    gradients together, every field out (the objective and limits are rows of the
    problem's matrix, not part of the program); the grid is evaluated 5 points a call.
    """

    def raw(args, u):
        return _raw_kernel(*args, u, levelled=levelled, model=model)

    both = jax.jacfwd(raw, argnums=1, has_aux=True)
    return LazyJit(jax.vmap(both, in_axes=(None, 0)))


_BATCH = 5


def _grid_values(kernel, args, U):
    """Raw values (n, 6P) at the points U (n, 2), ``_BATCH`` points a call."""
    out = []
    for i in range(0, len(U), _BATCH):
        chunk = U[i : i + _BATCH]
        n = len(chunk)
        if n < _BATCH:
            chunk = np.concatenate([chunk, np.repeat(chunk[-1:], _BATCH - n, axis=0)])
        out.append(np.asarray(kernel(args, jnp.asarray(chunk))[1][0])[:n])
    return np.concatenate(out)


def _grid_points(n):
    s = np.linspace(0.0, 1.0, n)
    a, b = np.meshgrid(s, s, indexing="ij")
    return np.stack([a.ravel(), b.ravel()], axis=1)
