"""Linearisations of the nonlinear quarter car: the linear model and the describing function.

The linear model is docs/model.md §2 and §4 in SI units; the orifice enters
through one resistance R_F: the tangent one (small amplitude, docs/model.md §7),
the paper's secant one (eq. 21), or the describing-function one computed here.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from .. import _xarray
from .._jit import lazy_jit
from .._validate import check_positive
from ..model.car import QuarterCar
from ._batch import _broadcast_vmap
from .orifice import Orifice, _flow, _orifice_valid, tangent_resistance


def _linear_phasors(car, R_F, omega):
    """Complex amplitudes per unit road amplitude of the linear model in SI units.

    ``K(s) = k_a + k_v12 (1 + s R_F C_2) / (1 + s T)``, T = R_F C_2 k_v12 / k_v1,
    solves ``[m_s s² + K, -K; -K, m_u s² + K + k_t] [X_s; X_u] = [0; k_t]`` and
    returns X_s, X_u, P_1 - P_0 and P_2 - P_0 (per m of road).
    """
    s = 1j * omega
    C_2 = car.C_2
    T = R_F * C_2 * car.k_v12 / car.k_v1
    K = car.k_a + car.k_v12 * (1 + s * R_F * C_2) / (1 + s * T)
    a11 = car.m_s * s**2 + K
    a22 = car.m_u * s**2 + K + car.k_t
    det = a11 * a22 - K * K
    X_s = K * car.k_t / det
    X_u = a11 * car.k_t / det
    rho0 = car.P_0 / (car.R * car.T_0)
    C_1 = car.V_10 / (car.n * car.R * car.T_0)
    p_1 = -rho0 * car.v * (X_s - X_u) / (C_1 + C_2 / (1 + s * R_F * C_2))
    p_2 = p_1 / (1 + s * R_F * C_2)
    return X_s, X_u, p_1, p_2


class LinearFrequencyResponse(NamedTuple):
    """First-harmonic amplitude ratios and phases (rad) per unit road amplitude."""

    z_s: jax.Array
    """|Z_s / Z|."""
    z_u: jax.Array
    """|Z_u / Z|."""
    travel: jax.Array
    """|(Z_s - Z_u) / Z|."""
    tyre_force: jax.Array
    """|k_t (Z - Z_u)| / (k_t Z) = |1 - Z_u / Z|."""
    phase_z_s: jax.Array
    """Phase of Z_s / Z against ``z = Z sin(omega t)``, rad."""
    phase_z_u: jax.Array
    """Phase of Z_u / Z, rad."""
    phase_travel: jax.Array
    """Phase of (Z_s - Z_u) / Z, rad."""
    phase_tyre_force: jax.Array
    """Phase of 1 - Z_u / Z, rad."""
    to_xarray = _xarray.to_xarray


def _ratios(X_s, X_u, cls, **extra):
    parts = dict(z_s=X_s, z_u=X_u, travel=X_s - X_u, tyre_force=1.0 - X_u)
    out = {k: jnp.abs(v) for k, v in parts.items()}
    out.update({"phase_" + k: jnp.angle(v) for k, v in parts.items()})
    return cls(**out, **extra)


@lazy_jit()
def _linear_fr(car, R_F, f):
    X_s, X_u, _, _ = _linear_phasors(car, R_F, 2 * jnp.pi * f)
    out = _ratios(X_s, X_u, LinearFrequencyResponse)
    good = (R_F > 0) & (f > 0) & jnp.isfinite(R_F) & jnp.isfinite(f)
    return jax.tree_util.tree_map(lambda x: jnp.where(good, x, jnp.nan), out)


def linear_frequency_response(car: QuarterCar, R_F, frequencies) -> LinearFrequencyResponse:
    """The linear model of the same car (docs/model.md §2, §4) at frequencies f.

    Use ``R_F = tangent_resistance(car, orifice)`` for the small-amplitude limit of
    the nonlinear model, ``secant_resistance(car, orifice)`` for the paper's eq. 21.
    The magnitudes equal `jaxsusp.transmissibility(car.design(R_F), 2 pi f / omega_s)`
    (mu, mu_u, eta, tau); the phases use ``z = Z sin(2 pi f t)`` as reference.

    Parameters
    ----------
    car : QuarterCar
        The car.
    R_F : float or array
        Orifice resistance, Pa/(kg/s), > 0 (broadcasts with the frequencies).
    frequencies : float or array
        f, Hz, > 0.

    Returns
    -------
    LinearFrequencyResponse
        Fields of the broadcast shape; NaN for invalid inputs under `jax.jit`.

    Raises
    ------
    ValueError
        For a non-positive or non-finite R_F or frequency.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.nonlinear import linear_frequency_response
    >>> lin = linear_frequency_response(jaxsusp.QuarterCar(), 8e6, [0.01])
    >>> round(float(lin.z_s[0]), 3)
    1.0
    """
    check_positive("R_F (Pa/(kg/s))", R_F)
    check_positive("frequencies (Hz)", frequencies)
    return _linear_fr(car, jnp.asarray(R_F, float), jnp.asarray(frequencies, float))


def _equivalent_resistance(car, orifice, dp):
    """First-harmonic (describing-function) resistance of the orifice for ΔP = dp sin θ."""
    theta = (jnp.arange(64) + 0.5) * (2 * jnp.pi / 64)
    d = dp * jnp.sin(theta)
    G = _flow(
        car.P_0 + d / 2, car.P_0 - d / 2, orifice, car.T_0, car.P_0, car.n, car.rho_ANR, car.T_ANR
    )
    g1 = jnp.mean(G * jnp.sin(theta)) * 2.0
    return dp / g1


def _describing_one(car, orifice, amplitude, frequency, iterations=30):
    omega = 2.0 * jnp.pi * frequency
    R0 = tangent_resistance(car, orifice)

    def it(_, logR):
        _, _, p_1, p_2 = _linear_phasors(car, jnp.exp(logR), omega)
        dp = jnp.maximum(jnp.abs(p_1 - p_2) * jnp.abs(amplitude), 1e-12 * car.P_0)
        return 0.5 * logR + 0.5 * jnp.log(_equivalent_resistance(car, orifice, dp))

    return jnp.exp(jax.lax.fori_loop(0, iterations, it, jnp.log(R0)))


@lazy_jit()
def _describing(car, orifice, amplitude, frequency):
    R = _broadcast_vmap(_describing_one, car, orifice, amplitude, frequency)
    good = _orifice_valid(orifice) & (amplitude > 0) & (frequency > 0)
    good = good & jnp.isfinite(amplitude) & jnp.isfinite(frequency)
    return jnp.where(good, R, jnp.nan)


def describing_resistance(car: QuarterCar, orifice: Orifice, amplitude, frequency):
    """Equivalent linear resistance at road amplitude Z and frequency f, Pa/(kg/s).

    Harmonic balance on the orifice alone: the resistance R for which the linear
    model's pressure-drop amplitude |P_1 - P_2| = dp makes the first harmonic of
    the ISO 6358 flow G(dp sin θ) equal dp / R (fixed point, iterated in log R).
    Tends to `tangent_resistance` as Z -> 0 (docs/model.md §7). Used to start
    `frequency_response` close to its periodic state; also a sharper
    linearisation than eq. 21.

    Parameters
    ----------
    car : QuarterCar
        The car.
    orifice : Orifice
        The orifice (array fields broadcast with amplitude and frequency).
    amplitude : float or array
        Road amplitude Z, m, > 0.
    frequency : float or array
        f, Hz, > 0.

    Returns
    -------
    jax.Array
        R in Pa/(kg/s), broadcast shape; NaN for invalid inputs under `jax.jit`.

    Raises
    ------
    ValueError
        For a non-positive or non-finite amplitude or frequency.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.nonlinear import Orifice, describing_resistance
    >>> R = describing_resistance(jaxsusp.QuarterCar(), Orifice(5e-9), 2e-3, 2.0)
    >>> 3e6 < float(R) < 3e7
    True
    """
    check_positive("amplitude (m)", amplitude)
    check_positive("frequency (Hz)", frequency)
    return _describing(car, orifice, jnp.asarray(amplitude, float), jnp.asarray(frequency, float))
