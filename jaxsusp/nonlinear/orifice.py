"""The ISO 6358 orifice between spring and reservoir and its linear resistances.

docs/model.md §7 gives the flow law; §2 the linear resistance R_F it replaces.
"""

from __future__ import annotations

from typing import Any

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._validate import check_positive, is_traced
from ..model.car import QuarterCar
from ..model.sizing import B_STAR

_P_0 = float(QuarterCar().P_0)


def _concrete(x):
    return np.asarray(x, dtype=np.float64)


class Orifice(eqx.Module):
    """An ISO 6358 orifice: sonic conductance C, critical ratio b, laminar ratio a.

    Fields may be floats or broadcastable arrays (batched by `frequency_response`
    and `step_response`); docs/model.md §7.

    Parameters
    ----------
    C : float or array
        Sonic conductance, m³/(s Pa); allowed range (0, inf).
    b : float or array
        Critical pressure ratio, dimensionless; allowed range (0, 1). Default 0.3.
    a : float or array
        Pressure ratio where the laminar branch starts, dimensionless; allowed
        range (b, 1). Default 0.999.

    Raises
    ------
    ValueError
        On construction with concrete values outside those ranges; the message
        names the parameter, its unit and its range. Under `jax.jit` the fields
        are not checked and every function of an invalid orifice returns NaN.

    Examples
    --------
    >>> from jaxsusp.nonlinear import Orifice
    >>> Orifice(5e-9).b
    0.3
    """

    C: Any
    b: Any = 0.3
    a: Any = 0.999

    def __check_init__(self):
        if is_traced(self.C, self.b, self.a):
            return
        C, b, a = _concrete(self.C), _concrete(self.b), _concrete(self.a)
        if C.size == 0 or not np.all(np.isfinite(C) & (C > 0)):
            raise ValueError(
                "C (sonic conductance, m³/(s Pa)) must be finite and > 0 "
                f"(allowed range (0, inf)); got {self.C!r}"
            )
        if not np.all(np.isfinite(b) & (b > 0) & (b < 1)):
            raise ValueError(
                "b (critical pressure ratio, dimensionless) must lie in the allowed range "
                f"(0, 1); got {self.b!r}"
            )
        if not np.all(np.isfinite(a) & (a > b) & (a < 1)):
            raise ValueError(
                "a (laminar pressure ratio, dimensionless) must lie in the allowed range "
                f"(b, 1) = ({self.b!r}, 1); got {self.a!r}"
            )


def _orifice_valid(orifice):
    """True where the orifice's fields are in range (the jit-side form of the checks)."""
    C, b, a = (jnp.asarray(x, float) for x in (orifice.C, orifice.b, orifice.a))
    return (C > 0) & jnp.isfinite(C) & (b > 0) & (b < 1) & (a > b) & (a < 1)


def _phi(x, b, a):
    """ISO 6358 flow function for x <= a (choked, then elliptic subsonic)."""
    xs = jnp.clip(x, b, a)  # keeps sqrt away from 0 so no NaN leaks into Jacobians
    return jnp.where(x <= b, 1.0, jnp.sqrt(1.0 - ((xs - b) / (1.0 - b)) ** 2))


def _phi_a(orifice):
    b, a = orifice.b, orifice.a
    return jnp.sqrt(jnp.maximum(1.0 - ((a - b) / (1.0 - b)) ** 2, 0.0))


def _flow(P_1, P_2, orifice, T_0, P_0, n, rho_ANR, T_ANR):
    """`iso6358_flow` without checks, for the vector field (pressures there are > 0)."""
    C, b, a = orifice.C, orifice.b, orifice.a
    P_U = jnp.maximum(jnp.maximum(P_1, P_2), 1e-300)
    P_D = jnp.minimum(P_1, P_2)
    x = P_D / P_U
    T_U = T_0 * (P_U / P_0) ** ((n - 1.0) / n)
    k = C * rho_ANR * jnp.sqrt(T_ANR / T_U)
    laminar = k * _phi_a(orifice) / (1.0 - a) * (P_1 - P_2)
    turbulent = jnp.sign(P_1 - P_2) * k * P_U * _phi(x, b, a)
    return jnp.where(x > a, laminar, turbulent)


def iso6358_flow(
    P_1, P_2, orifice: Orifice, T_0=293.15, P_0=_P_0, n=1.4, rho_ANR=1.185, T_ANR=293.15
):
    """Mass flow G from spring (P_1) to reservoir (P_2) through an ISO 6358 orifice, kg/s.

    ``G = sign(P_1 - P_2) C P_U rho_ANR sqrt(T_ANR / T_U) phi(P_D / P_U)`` with
    ``P_U, P_D = max, min(P_1, P_2)``, ``T_U = T_0 (P_U / P_0)^((n-1)/n)`` and
    ``phi = 1`` (x <= b), ``sqrt(1 - ((x - b)/(1 - b))²)`` (b < x <= a),
    ``phi(a) (1 - x)/(1 - a)`` (laminar, a < x <= 1); docs/model.md §7.
    The laminar branch is evaluated as ``k phi(a)/(1-a) (P_1 - P_2)``, smooth
    through equal pressures; G is continuous at b and a and odd in P_1 - P_2.

    Parameters
    ----------
    P_1, P_2 : float or array
        Absolute pressures of spring and reservoir, Pa, > 0 (broadcastable).
    orifice : Orifice
        The orifice.
    T_0 : float
        Gas temperature at rest, K (> 0).
    P_0 : float
        Rest pressure, Pa (> 0); the Table 1 car's by default.
    n : float
        Polytropic index (>= 1).
    rho_ANR, T_ANR : float
        ISO 8778 reference air: density, kg/m³, and temperature, K (> 0).

    Returns
    -------
    jax.Array
        G in kg/s, broadcast shape of the inputs. NaN where an input is out of
        range under `jax.jit`.

    Raises
    ------
    ValueError
        For concrete non-positive or non-finite pressures, temperatures or
        densities, or n < 1; the message names the parameter.

    Examples
    --------
    >>> from jaxsusp.nonlinear import Orifice, iso6358_flow
    >>> round(float(iso6358_flow(3e5, 1e5, Orifice(5e-9))) * 1e3, 6)
    1.74684
    """
    for name, x in (("P_1 (Pa)", P_1), ("P_2 (Pa)", P_2), ("T_0 (K)", T_0), ("P_0 (Pa)", P_0)):
        check_positive(name, x)
    check_positive("rho_ANR (kg/m³)", rho_ANR)
    check_positive("T_ANR (K)", T_ANR)
    if not is_traced(n) and not np.all(np.isfinite(_concrete(n)) & (_concrete(n) >= 1)):
        raise ValueError(f"n (polytropic index) must lie in [1, inf); got {n!r}")
    P_1 = jnp.asarray(P_1, dtype=float)
    P_2 = jnp.asarray(P_2, dtype=float)
    ok = _orifice_valid(orifice) & (P_1 > 0) & (P_2 > 0) & jnp.isfinite(P_1 + P_2)
    ok = ok & (jnp.asarray(T_0) > 0) & (jnp.asarray(P_0) > 0) & (jnp.asarray(n) >= 1)
    ok = ok & (jnp.asarray(rho_ANR) > 0) & (jnp.asarray(T_ANR) > 0)
    G = _flow(P_1, P_2, orifice, T_0, P_0, n, rho_ANR, T_ANR)
    return jnp.where(ok, G, jnp.nan)


def tangent_resistance(car: QuarterCar, orifice: Orifice):
    """Small-amplitude resistance of the orifice, Pa/(kg/s) (docs/model.md §7).

    ``R_F = (1 - a) / (C rho_ANR sqrt(T_ANR / T_0) phi(a))``: the inverse slope
    dG/d(P_1 - P_2) of the laminar branch at equal pressures P_0.

    Parameters
    ----------
    car : QuarterCar
        Supplies ``T_0`` (K), ``rho_ANR`` (kg/m³) and ``T_ANR`` (K).
    orifice : Orifice
        The orifice (array fields broadcast).

    Returns
    -------
    jax.Array
        R_F in Pa/(kg/s); NaN for an invalid orifice under `jax.jit`.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.nonlinear import Orifice, tangent_resistance
    >>> round(float(tangent_resistance(jaxsusp.QuarterCar(), Orifice(5e-9))) / 1e6, 3)
    3.159
    """
    R = (1.0 - orifice.a) / (
        orifice.C * car.rho_ANR * jnp.sqrt(car.T_ANR / car.T_0) * _phi_a(orifice)
    )
    return jnp.where(_orifice_valid(orifice), R, jnp.nan)


def secant_resistance(car: QuarterCar, orifice: Orifice, b_star: float = B_STAR):
    """The paper's eq. 21 resistance ``R_F = (1 - b*) / (rho_ANR C)``, Pa/(kg/s).

    Parameters
    ----------
    car : QuarterCar
        Supplies ``rho_ANR`` (kg/m³).
    orifice : Orifice
        The orifice; only C (m³/(s Pa)) enters.
    b_star : float
        The secant factor b* of docs/model.md §2 (default 0.9526).

    Returns
    -------
    jax.Array
        R_F in Pa/(kg/s).

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.nonlinear import Orifice, secant_resistance
    >>> round(float(secant_resistance(jaxsusp.QuarterCar(), Orifice(5e-9))) / 1e6, 3)
    8.0
    """
    R = (1.0 - b_star) / (car.rho_ANR * orifice.C)
    return jnp.where(_orifice_valid(orifice), R, jnp.nan)
