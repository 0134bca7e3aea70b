"""Hardware sizing: reservoir volume and ISO 6358 orifice for a dimensionless design (docs/model.md §2-§3)."""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from .. import _xarray
from .._validate import check_positive, is_traced
from .car import QuarterCar
from .design import Design

B_STAR = 0.9526
"""The secant factor b* of paper eq. 21 that reproduces both of the paper's (C, R_F) pairs."""

MAX_VOLUME_RATIO = 10.0
"""Reservoir-to-spring volume ratio V_20 / V_1(h_0) above which `size_hardware` warns (implausible)."""


class ImplausibleHardwareWarning(UserWarning):
    """A sized reservoir is larger than the stated multiple of the spring volume."""


class HardwareSizing(NamedTuple):
    """Reservoir and orifice that realise a design on a given car (SI units): `size_hardware`."""

    V_20: float | np.ndarray
    """Reservoir volume, m³."""
    R_F: float | np.ndarray
    """Linear orifice resistance, Pa/(kg/s)."""
    C: float | np.ndarray
    """ISO 6358 sonic conductance, m³/(s Pa), via paper eq. 21."""
    volume_ratio: float | np.ndarray = math.nan
    """Reservoir-to-spring volume ratio V_20 / V_1(h_0) (dimensionless)."""
    plausible: bool | np.ndarray = True
    """volume_ratio <= the stated `max_volume_ratio` (a reservoir that fits a car)."""
    to_xarray = _xarray.to_xarray


def orifice_resistance(C, b_star: float = B_STAR, rho_ANR: float = 1.185):
    """Linear (secant) orifice resistance of paper eq. 21, R_F = (1 - b*) / (rho_ANR C).

    Parameters
    ----------
    C
        ISO 6358 sonic conductance, m³/(s Pa), > 0.
    b_star
        secant factor, in (0, 1).
    rho_ANR
        reference air density, kg/m³.

    Returns
    -------
    out
        R_F in Pa/(kg/s), shaped like C.

    Raises
    ------
    ValueError
        if C is not positive and finite or b_star is outside (0, 1).

    Examples
    --------
    >>> import jaxsusp
    >>> round(float(jaxsusp.orifice_resistance(5e-9)))
    8000000
    """
    check_positive("C", C)
    _check_b_star(b_star)
    return (1.0 - b_star) / (rho_ANR * _positive_or_nan(C))


def conductance(R_F, b_star: float = B_STAR, rho_ANR: float = 1.185):
    """Inverse of `orifice_resistance`: C = (1 - b*) / (rho_ANR R_F), m³/(s Pa).

    Raises
    ------
    ValueError
        if R_F is not positive and finite or b_star is outside (0, 1).
    """
    check_positive("R_F", R_F)
    _check_b_star(b_star)
    return (1.0 - b_star) / (rho_ANR * _positive_or_nan(R_F))


def _positive_or_nan(x):
    # Under jit no check runs: a non-positive or non-finite value becomes NaN, never a number.
    if not is_traced(x):
        return x
    return jnp.where(jnp.isfinite(x) & (x > 0), x, jnp.nan)


def _check_b_star(b_star):
    if not (0.0 < float(b_star) < 1.0):
        raise ValueError(f"b_star must lie in (0, 1); got {b_star!r}")


def size_hardware(
    car: QuarterCar,
    eps2,
    eps4,
    *,
    b_star: float = B_STAR,
    max_volume_ratio: float = MAX_VOLUME_RATIO,
) -> HardwareSizing:
    """Reservoir volume and orifice that give `car` the dimensionless eps2 and eps4.

    eps2 fixes k_v12 = k_s / eps2 - k_a and so V_20 = n P_0 v A_0 / k_v12 - V_10;
    eps4 then fixes R_F = eps4 k_v1 / (omega_s C_2 k_v12 eps2), and eq. 21 gives C.
    eps1 and eps3 are the car's own (masses, spring and tyre are not changed).
    The result reports V_20 / V_10 and warns (`ImplausibleHardwareWarning`) where
    it exceeds ``max_volume_ratio``.

    Parameters
    ----------
    car
        the vehicle; its V_20 is replaced.
    eps2
        target stiffness ratio, in (1, k_s / k_a) for this car.
    eps4
        target dissipation factor, > 0.
    b_star
        secant factor of eq. 21.
    max_volume_ratio
        the largest plausible V_20 / V_10 (default `MAX_VOLUME_RATIO`), > 0.

    Returns
    -------
    HardwareSizing
        `HardwareSizing(V_20 [m³], R_F [Pa/(kg/s)], C [m³/(s Pa)], volume_ratio, plausible)`,
        NumPy values.

    Warns
    -----
    ImplausibleHardwareWarning
        where V_20 > max_volume_ratio V_10.

    Raises
    ------
    ValueError
        if eps2 is outside the range reachable with a positive
    reservoir volume (the message gives that range), or eps4 is not positive.

    Examples
    --------
    >>> import jaxsusp
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> hw = jaxsusp.size_hardware(car, 2.10972, 4.68092)
    >>> round(float(hw.V_20), 4), round(float(hw.R_F) / 1e6, 3), round(float(hw.volume_ratio), 2)
    (0.012, 8.0, 4.11)
    """
    eps2 = np.asarray(eps2, dtype=np.float64)
    eps4 = np.asarray(eps4, dtype=np.float64)
    check_positive("eps4", eps4)
    k_s, k_a = float(car.k_s), float(car.k_a)
    eps2_max = k_s / k_a if k_a > 0 else math.inf
    if not np.all(np.isfinite(eps2)) or np.any(eps2 <= 1.0) or np.any(eps2 >= eps2_max):
        raise ValueError(
            f"eps2 must lie in (1, {eps2_max:.6g}) for this car (k_s / k_a; a positive "
            f"reservoir volume cannot reach other values); got {eps2}"
        )
    k_v12 = k_s / eps2 - k_a
    stiff = float(car.n * car.P_0 * car.v * car.A_0)
    V_20 = stiff / k_v12 - float(car.V_10)
    C_2 = V_20 / float(car.n * car.R * car.T_0)
    omega_s = math.sqrt(k_s / float(car.m_s))
    R_F = eps4 * float(car.k_v1) / (omega_s * C_2 * k_v12 * eps2)
    C = (1.0 - b_star) / (float(car.rho_ANR) * R_F)
    return HardwareSizing(V_20, R_F, C, *volume_check(V_20, car.V_10, max_volume_ratio))


def hardware(car, eps2, eps4, b_star=B_STAR, max_volume_ratio=MAX_VOLUME_RATIO):
    """Deprecated: `size_hardware` (this name goes in the next release)."""
    warnings.warn(
        "jaxsusp.hardware is deprecated and will be removed in the next release; use "
        "jaxsusp.size_hardware (it returns a HardwareSizing, the former Hardware).",
        DeprecationWarning,
        stacklevel=2,
    )
    return size_hardware(car, eps2, eps4, b_star=b_star, max_volume_ratio=max_volume_ratio)


def volume_check(V_20, V_10, max_volume_ratio: float = MAX_VOLUME_RATIO):
    """Reservoir-to-spring volume ratio V_20 / V_10 and whether it is plausible; warn if not.

    Parameters
    ----------
    V_20
        Reservoir volume(s), m³.
    V_10
        Spring volume at trim, m³.
    max_volume_ratio
        The largest plausible ratio, > 0.

    Returns
    -------
    (ratio, plausible)
        NumPy values shaped like V_20.

    Warns
    -----
    ImplausibleHardwareWarning
        naming the largest volume and ratio, where a ratio exceeds ``max_volume_ratio``.

    Examples
    --------
    >>> from jaxsusp.model.sizing import volume_check
    >>> ratio, ok = volume_check(0.012, 0.00292)
    >>> round(float(ratio), 2), bool(ok)
    (4.11, True)
    """
    check_positive("max_volume_ratio", max_volume_ratio)
    ratio = np.asarray(V_20, dtype=np.float64) / np.asarray(V_10, dtype=np.float64)
    plausible = ratio <= max_volume_ratio
    if not np.all(plausible):
        i = np.argmax(np.where(plausible, -np.inf, ratio))
        worst_V = np.broadcast_to(np.asarray(V_20, dtype=np.float64), ratio.shape).ravel()[i]
        warnings.warn(
            f"the reservoir needs V_20 = {1e3 * worst_V:.4g} L, {ratio.ravel()[i]:.3g} times the "
            f"spring volume (more than the stated {max_volume_ratio:g}x): implausible hardware",
            ImplausibleHardwareWarning,
            stacklevel=3,
        )
    return ratio, plausible


def physical_designs(
    car: QuarterCar, *, V_20=None, C=None, R_F=None, m_s=None, levelled=True
) -> tuple[Design, dict]:
    """Designs (eps1-eps4) of a car over axes of physical hardware, for sweeps in SI units.

    Each given axis is a 1-D array (or a scalar); the result is their outer
    grid, axes in the order V_20, C (or R_F), m_s. An axis not given keeps the
    car's value (V_20, m_s); the orifice must be given, as a conductance C or
    a resistance R_F (eq. 21 converts, `orifice_resistance`). Each m_s is the car
    at that load (`QuarterCar.with_load`, levelled by default). Pure: jit-safe
    for levelled loads.

    Parameters
    ----------
    car
        The `QuarterCar` (spring, masses, tyre).
    V_20
        Reservoir volumes, m³, > 0.
    C
        ISO 6358 sonic conductances, m³/(s Pa), > 0 (not with R_F).
    R_F
        Linear orifice resistances, Pa/(kg/s), > 0 (not with C).
    m_s
        Sprung masses, kg, > 0.
    levelled
        Load cases with a levelling valve (True) or keeping the air mass (False).

    Returns
    -------
    (Design, coords)
        the `Design` on the grid, and a dict of the grid's physical coordinates:
        ``V_20`` (m³), ``C`` (m³/(s Pa)), ``R_F`` (Pa/(kg/s)), ``m_s`` (kg),
        ``h_0`` (m) and ``volume_ratio`` (V_20 / V_1(h_0)), each of the grid shape.

    Raises
    ------
    ValueError
        for neither or both of C and R_F, a non-positive value, or (unlevelled) a
        load out of the spring's reach.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.model.sizing import physical_designs
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> d, xy = physical_designs(car, V_20=[0.006, 0.012], C=[5e-9], m_s=[285.0, 400.0])
    >>> d.eps4.shape, round(float(d.eps4[1, 0, 0]), 4)
    ((2, 1, 2), 4.6809)
    """
    if (C is None) == (R_F is None):
        raise ValueError("physical_designs needs the orifice as exactly one of C or R_F")
    orifice = R_F if C is None else C
    axes = [car.V_20 if V_20 is None else V_20, orifice, car.m_s if m_s is None else m_s]
    names = ("V_20", "C" if R_F is None else "R_F", "m_s")
    for name, ax in zip(names, axes):
        check_positive(name, ax)
    grid = jnp.meshgrid(*(jnp.atleast_1d(jnp.asarray(a, dtype=float)) for a in axes), indexing="ij")
    V, o, m = grid
    R = orifice_resistance(o, rho_ANR=car.rho_ANR) if R_F is None else o
    cars = car.with_reservoir(V).with_load(m, levelled=levelled)
    coords = dict(V_20=V, C=conductance(R, rho_ANR=car.rho_ANR), R_F=R, m_s=m)
    coords.update(h_0=jnp.broadcast_to(cars.h_0, V.shape), volume_ratio=V / cars.V_10)
    return cars.design(R), coords
