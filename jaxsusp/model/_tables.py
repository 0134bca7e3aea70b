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


def _check_increasing(h):
    bad = np.flatnonzero(np.diff(h) <= 0.0)
    if bad.size:
        i = int(bad[0]) + 1
        raise ValueError(
            f"height must increase strictly; row {i}: height[{i}] = {float(h[i])!r} m "
            f"<= height[{i - 1}] = {float(h[i - 1])!r} m"
        )


def _check_volume_slope(h, a, v):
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
    ratio = float(np.median(slope / (0.5 * (a[1:] + a[:-1]))))
    lo, hi = VOLUME_SLOPE_RANGE
    if not lo <= ratio <= hi:
        warnings.warn(
            f"volume slope dV_1/dh is {ratio:.3g} times the effective area A_e (median over the "
            f"table; a bellows has about 1, allowed {lo}-{hi}): check the units of area (m²) "
            "and volume (m³)",
            ImplausibleSpringWarning,
            stacklevel=3,
        )
