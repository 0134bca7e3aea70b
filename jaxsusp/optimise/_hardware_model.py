"""The model program of `design_hardware` (private): every response and its gradient at
a few designs in one compiled call (docs/model.md §7, §9, §11).

The design is u in [0, 1]² (log V_20 and log C scaled to their bounds); `_Model`
returns, at each of its points, every `RoadResponse` field and the body frequency of
every (load, road case) pair with their Jacobians in u (forward mode), one compiled
program of one row per (point, load, case).
"""

from __future__ import annotations

import functools
import math

import jax
import jax.numpy as jnp
import numpy as np

from .._jit import LazyJit, batch_width, chunked
from ..criteria.road import RoadResponse, road_response
from ..model.poles import natural_frequencies
from ..model.polynomials import polynomials
from ..model.sizing import orifice_resistance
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


def _pole_data(car, R):
    """(8,): the coefficients of Q (ascending, docs/model.md §5) of the linear car at
    resistance R, omega_s (rad/s) and sqrt(r_wheel) of `_body_frequency`: what
    `_body_frequency_of` needs to find the body mode outside the compiled program."""
    q, _ = polynomials(car.design(R))
    r_wheel = jnp.sqrt((car.k_s + car.k_t) / car.m_u) / car.omega_s
    return jnp.concatenate([q, jnp.stack([car.omega_s, jnp.sqrt(r_wheel)])])


def _body_frequency_of(data):
    """`_body_frequency` from `_pole_data` (..., 8), in NumPy: the roots of Q by
    `numpy.roots` (companion-matrix eigenvalues), the body mode chosen as there, Hz
    (NaN where the data are not finite)."""
    data = np.asarray(data, float)
    out = np.full(data.shape[:-1], np.nan)
    for idx in np.ndindex(out.shape):
        q, omega, limit = data[idx][:6], data[idx][6], data[idx][7]
        if np.all(np.isfinite(data[idx])):
            s = np.roots(q[::-1])
            mod = np.where((s.imag > 1e-9 * np.abs(s)) & (np.abs(s) < limit), np.abs(s), np.inf)
            i = int(np.argmin(mod))
            out[idx] = (s.imag[i] if np.isfinite(mod[i]) else 0.0) * omega / (2.0 * math.pi)
    return out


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


def _row(u, m_s, v_eff, car, contacts, log_lo, log_w, *, levelled, model, with_freq):
    """Every `RoadResponse` field and f_body (6,) of one (load, road case) pair at u (2,):
    the car at sprung mass m_s (kg) with V_20 and C from u, on the road case of class-A
    speed v_eff; and the same values with (R, status, stops, `_pole_data`) as aux.

    Without ``with_freq`` (no body-frequency bounds: nothing differentiates f_body), f_body
    is 0 here and the pole data give it outside the program (`_body_frequency_of`): the
    root finder and its derivative are not compiled."""
    x = log_lo + log_w * u
    V, C = jnp.exp(x[0]), jnp.exp(x[1])
    one = car.with_reservoir(V).with_load(m_s, levelled=levelled)
    r, R, f, status, stops = _case(one, C, v_eff, model, with_freq, contacts)
    raw = jnp.stack([*r, f])
    poles = jnp.zeros(8) if with_freq else _pole_data(one, jax.lax.stop_gradient(R))
    return raw, (raw, (R, status, stops, poles))


@functools.cache
def _kernel(levelled, model, with_freq=True):
    """Jitted Jacobians (B, 6, 2), values (B, 6) and aux of `_row` over B rows
    (u (B, 2), m_s (B,), v_eff (B,)), the car, contacts and the log-bounds shared.

    One program per setting: one row per (point, load, road case), values and gradients
    together (forward mode), every field out (the objective and limits are rows of the
    problem's matrix, not part of the program); `_Model` calls it at one batch width
    through `jaxsusp._jit.chunked`.
    """
    row = functools.partial(_row, levelled=levelled, model=model, with_freq=with_freq)
    both = jax.jacfwd(row, has_aux=True)
    return LazyJit(jax.vmap(both, in_axes=(0, 0, 0, None, None, None, None)))


class _Model:
    """The model program of one setting at points u (n, 2): Jacobians (n, 6P, 2), values
    (n, 6P) (field-major: field i of pair p = k N + j at ``i P + p``) and (R, status,
    stops) each (n, K, N), with the `_pole_data` (n, K, N, 8) (f_body is 0 in the values
    and Jacobians without ``with_freq``).

    Every call runs the rows (point, load, case) in chunks of one width, the `batch_width`
    of the 3 P rows of one Newton evaluation (`jaxsusp._jit.chunked`, the one padding
    rule): one compiled program whatever the number of points. ``calls`` counts the
    program's calls (chunks).
    """

    def __init__(self, car, loads, v_eff, log_lo, log_w, contacts, *, levelled, model,
                 with_freq=True):  # fmt: skip
        self.K, self.N = loads.size, v_eff.size
        P = self.K * self.N
        self.m_s = np.repeat(np.asarray(loads, float), self.N)
        self.v_eff = np.tile(np.asarray(v_eff, float), self.K)
        self.rest = (car, contacts, jnp.asarray(log_lo), jnp.asarray(log_w))
        self.kernel = _kernel(levelled, model, with_freq)
        self.with_freq = with_freq
        self.width = batch_width(_STENCIL * P)
        self.calls = 0

    def __call__(self, U):
        U = np.asarray(U, float)
        n, P = len(U), self.K * self.N
        rows = (np.repeat(U, P, axis=0), np.tile(self.m_s, n), np.tile(self.v_eff, n))
        self.calls += -(-n * P // self.width)
        J, (raw, aux) = chunked(self.kernel, self.width, rows, *self.rest)
        J = J.reshape(n, P, 6, 2).transpose(0, 2, 1, 3).reshape(n, 6 * P, 2)
        raw = raw.reshape(n, P, 6).transpose(0, 2, 1).reshape(n, 6 * P)
        return J, raw, tuple(a.reshape(n, self.K, self.N, *a.shape[1:]) for a in aux)


_STENCIL = 3
"""Points of one Newton evaluation (`_hardware_solve._evaluate`): u and u + h e_i."""


def _grid_points(n):
    s = np.linspace(0.0, 1.0, n)
    a, b = np.meshgrid(s, s, indexing="ij")
    return np.stack([a.ravel(), b.ravel()], axis=1)
