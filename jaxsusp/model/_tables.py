"""Checks of a spring table's columns (`AirSpring.from_table`, `AirSpring.from_datasheet`)."""

from __future__ import annotations

import warnings

import numpy as np

VOLUME_SLOPE_RANGE = (0.5, 2.0)
"""Range of the median ratio (dV_1/dh) / A_e over a table's intervals outside which
`AirSpring.from_table` and `AirSpring.from_datasheet` warn (`ImplausibleSpringWarning`)."""


class ImplausibleSpringWarning(UserWarning):
    """A spring table that no bellows has: a volume that falls as the spring extends,
    or a volume slope far from the effective area (often a unit slip, e.g. litres)."""


def _table(name, x, *, n=None, minimum=4, unit="m"):
    """One column of a table as a float64 vector: 1-D, enough rows, finite and > 0."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name} must be an array of real numbers; got {x!r}") from err
    if a.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional; got shape {a.shape}")
    if n is not None and a.size != n:
        raise ValueError(f"{name} must have one row per height ({n}); got {a.size}")
    if a.size < minimum:
        raise ValueError(f"{name} needs at least {minimum} points (rows); got {a.size}")
    bad = np.flatnonzero(~(np.isfinite(a) & (a > 0.0)))
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"{name} must be finite and > 0 {unit}; row {i}: {name}[{i}] = {float(a[i])!r}"
        )
    return a


MAX_HEIGHT = 2.0
"""Largest spring height accepted, m: a table that goes higher is in other units."""

P_ATMOSPHERE = (1.0e5, 101325.0)
"""Atmospheric pressures (Pa) tried when a datasheet's pressures look absolute."""


def _check_height_unit(h):
    """Refuse heights that no air spring has (> `MAX_HEIGHT`), naming the likely unit."""
    top = float(np.max(h))
    if top <= MAX_HEIGHT:
        return
    unit, factor = "millimetres", 1000.0
    if top / 1000.0 < 0.05:  # a spring under 5 cm tall: centimetres are likelier
        unit, factor = "centimetres", 100.0
    raise ValueError(
        f"height goes up to {top:g} m, but an air spring is shorter than {MAX_HEIGHT:g} m: "
        f"the heights look like {unit}; give them in metres (divide by {factor:g})"
    )


def _slope_ratio(slope, a):
    """Median over the intervals of the volume slope dV_1/dh (m², per interval) over the
    interval's mean effective area A_e (m²): about 1 for a bellows."""
    return float(np.median(slope / (0.5 * (a[1:] + a[:-1]))))


def _check_absolute_pressure(h, p, f, v):
    """One pressure: warn if the volume slope fits the area of p - P_A, not that of p.

    With one pressure the forces fit F = p A_e exactly whatever P_A, so the fit cannot
    tell gauge from absolute; the bellows' dV_1/dh = A_e can: absolute pressures give
    areas short of the volume slope by the factor (p - P_A) / p.
    """
    slope = np.diff(v) / np.diff(h)

    def ratio(q):
        return _slope_ratio(slope, f[0] / q)

    given = ratio(p[0])
    for p_a in P_ATMOSPHERE:
        q = p[0] - p_a
        if q <= 0.0:
            continue
        shifted = ratio(q)
        if given > 1.1 and abs(shifted - 1.0) < min(0.1, 0.5 * abs(given - 1.0)):
            warnings.warn(
                f"gauge_pressures may be absolute: the volume slope dV_1/dh is {given:.3g} "
                f"times the area F / p as given (a bellows has about 1), but {shifted:.3g} "
                f"times with P_A = {p_a:g} Pa subtracted; one pressure cannot tell them apart "
                f"from the forces: if it is absolute, give the gauge pressure p - P_A, Pa",
                ImplausibleSpringWarning,
                stacklevel=3,
            )
            return


def _check_absolute_pressures(p, f, rel_residual, h=None, v=None):
    """Warn if the forces fit far better once the atmosphere is taken off the pressures
    (with one pressure, if the volume slope does: `_check_absolute_pressure`)."""
    if p.size == 1 and h is not None:
        _check_absolute_pressure(h, p, f, v)
        return
    for p_a in P_ATMOSPHERE:
        q = p - p_a
        if np.min(q) <= 0.0:
            continue
        a = q @ f / (q @ q)
        rel = float(np.sqrt(np.mean((f - q[:, None] * a[None, :]) ** 2) / np.mean(f**2)))
        if rel_residual > 1e-3 and rel < 0.5 * rel_residual:
            warnings.warn(
                f"gauge_pressures look absolute: the forces fit F = p A_e with a relative "
                f"residual of {rel_residual:.2%} as given, but {rel:.2%} with P_A = {p_a:g} Pa "
                f"subtracted (and areas {float(np.median(a / (p @ f / (p @ p)))) - 1:.0%} "
                f"larger); give gauge pressures p - P_A, Pa",
                ImplausibleSpringWarning,
                stacklevel=3,
            )
            return


def _unit_hint(a, v, ratio, datasheet):
    """The unit slip that a volume slope ``ratio`` times the area most likely comes from."""
    if ratio > 100.0 and float(np.max(v)) > 0.2:
        return f"; the volumes (up to {float(np.max(v)):g} m³) look like litres: divide by 1000"
    if float(np.max(a)) > 1.0:
        if datasheet:
            return (
                f"; the fitted areas (up to {float(np.max(a)):g} m²) are far above a car "
                "spring's (0.005-0.05 m²): the pressures look like bar or kPa, give Pa"
            )
        return f"; the areas (up to {float(np.max(a)):g} m²) look like cm²: divide by 10000"
    if float(np.max(a)) < 1e-3 and datasheet:
        return (
            f"; the fitted areas (up to {float(np.max(a)):g} m²) are far below a car "
            "spring's (0.005-0.05 m²): the forces look like kN, give N (multiply by 1000)"
        )
    return ""


def _check_increasing(h):
    bad = np.flatnonzero(np.diff(h) <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise ValueError(
            f"height must increase strictly; row {i}: height[{i}] = {float(h[i])!r} m "
            f"<= height[{i - 1}] = {float(h[i - 1])!r} m"
        )


def _check_volume_slope(h, a, v, datasheet=False):
    """Warn for a volume table that no bellows has (see `ImplausibleSpringWarning`).

    For a bellows at constant gauge pressure the work p dV_1 equals the work of the
    force p A_e dh, so dV_1/dh = A_e > 0 up to membrane losses.
    """
    slope = np.diff(v) / np.diff(h)  # m², per interval
    falls = np.flatnonzero(slope <= 0.0)
    if falls.size:
        i = int(falls[0])
        warnings.warn(
            f"volume must grow with height (dV_1/dh = A_e > 0 for a bellows); rows {i}-{i + 1}: "
            f"volume {v[i]:.6g} -> {v[i + 1]:.6g} m³ while height {h[i]:.6g} -> {h[i + 1]:.6g} m",
            ImplausibleSpringWarning,
            stacklevel=3,
        )
        return
    ratio = _slope_ratio(slope, a)
    lo, hi = VOLUME_SLOPE_RANGE
    if not lo <= ratio <= hi:
        # A datasheet's areas are fitted from its forces and pressures: name what was given.
        fitted = " (fitted from the forces, N, and gauge pressures, Pa)" if datasheet else ""
        warnings.warn(
            f"volume slope dV_1/dh is {ratio:.3g} times the effective area A_e (median over the "
            f"table; a bellows has about 1, allowed {lo}-{hi}): check the units of area (m²) "
            f"and volume (m³){fitted}{_unit_hint(a, v, ratio, datasheet)}",
            ImplausibleSpringWarning,
            stacklevel=3,
        )
