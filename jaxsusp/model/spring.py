"""Air springs: effective area A_e(h) and volume V_1(h) as smooth laws of the height (docs/model.md §11).

An `AirSpring` gives the effective area ``A_e(h)`` (m²) and the internal volume
``V_1(h)`` (m³) of the spring at a height ``h`` (m, extension positive), and their
slopes ``dA_e/dh`` (m) and ``dV_1/dh`` (m²) through JAX. Two kinds exist:

- `LinearAirSpring`, the paper's laws ``A_e = A_0 + alpha (h - h_0)``,
  ``V_1 = V_10 + v (h - h_0)`` (docs/model.md §1-§2); its five numbers are
  PyTree leaves, so they may be arrays (a batch of springs);
- `TabulatedAirSpring`, measured curves interpolated by not-a-knot cubic splines
  (C², built with ``interpax.CubicSpline``). The table is static (part of the
  PyTree structure, not leaves): a batch of cars then broadcasts over its scalar
  fields only, and a jitted function compiles once per table.

Build them with `AirSpring.linear`, `AirSpring.from_table` or
`AirSpring.from_datasheet`.
"""

from __future__ import annotations

from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._jit import lazy_jit
from .._validate import check_interval, is_traced
from ._tables import VOLUME_SLOPE_RANGE as VOLUME_SLOPE_RANGE
from ._tables import ImplausibleSpringWarning as ImplausibleSpringWarning
from ._tables import (
    _check_absolute_pressures,
    _check_height_unit,
    _check_increasing,
    _check_volume_slope,
    _table,
)


class DatasheetFit(NamedTuple):
    """How well one effective-area curve explains a datasheet's forces (`AirSpring.from_datasheet`)."""

    rms_residual: float
    """RMS of F - p_g A_e(h) over every pressure and height, N."""
    max_residual: float
    """Largest abs(F - p_g A_e(h)), N."""
    relative_residual: float
    """rms_residual divided by the RMS force (dimensionless)."""


class AirSpring(eqx.Module):
    """An air spring: effective area A_e(h) [m²] and volume V_1(h) [m³] of its height h [m].

    Build one with `AirSpring.linear`, `AirSpring.from_table` or
    `AirSpring.from_datasheet`. Every method accepts a scalar or an array of
    heights and works under `jax.jit`, `jax.vmap` and `jax.grad`.

    Examples
    --------
    >>> from jaxsusp.model.spring import AirSpring
    >>> s = AirSpring.linear(0.165, 0.01667, -0.1138, 0.00292, 0.01686)
    >>> round(float(s.area(0.175)), 6), round(float(s.volume_slope(0.175)), 5)
    (0.015532, 0.01686)
    """

    def area(self, h):
        """Effective area A_e(h), m², at the height h (m)."""
        raise NotImplementedError

    def volume(self, h):
        """Internal volume V_1(h), m³, at the height h (m)."""
        raise NotImplementedError

    def height_range(self) -> tuple:
        """(h_min, h_max), m: the heights where the laws are defined."""
        raise NotImplementedError

    def area_slope(self, h):
        """dA_e/dh at the height h (m), in m (negative: area stiffness)."""
        h = jnp.asarray(h, dtype=float)
        return jax.jvp(self.area, (h,), (jnp.ones_like(h),))[1]

    def volume_slope(self, h):
        """dV_1/dh at the height h (m), in m²."""
        h = jnp.asarray(h, dtype=float)
        return jax.jvp(self.volume, (h,), (jnp.ones_like(h),))[1]

    @staticmethod
    def linear(h_0, A_0, alpha, V_10, v) -> LinearAirSpring:
        """The paper's linear laws, A_e = A_0 + alpha (h - h_0) and V_1 = V_10 + v (h - h_0).

        Parameters
        ----------
        h_0
            Reference height of the laws, m, > 0.
        A_0
            Effective area at h_0, m², > 0.
        alpha
            dA_e/dh, m (finite; negative gives area stiffness).
        V_10
            Volume at h_0, m³, > 0.
        v
            dV_1/dh, m², > 0.

        Returns
        -------
        LinearAirSpring

        Raises
        ------
        ValueError
            naming the parameter and its range, for a value out of range (outside jit).

        Examples
        --------
        >>> from jaxsusp.model.spring import AirSpring
        >>> AirSpring.linear(0.165, 0.01667, -0.1138, 0.00292, 0.01686).area(0.165)
        0.01667
        """
        return LinearAirSpring(h_0, A_0, alpha, V_10, v)

    @staticmethod
    def from_table(height, area, volume) -> TabulatedAirSpring:
        """A spring from tabulated curves, interpolated by not-a-knot cubic splines (C²).

        Parameters
        ----------
        height
            Heights h_i, m, shape (n,), n >= 4, finite, > 0 and strictly increasing.
        area
            Effective areas A_e(h_i), m², shape (n,), finite and > 0.
        volume
            Volumes V_1(h_i), m³, shape (n,), finite and > 0.

        Returns
        -------
        TabulatedAirSpring
            Defined on [height[0], height[-1]]; a height outside raises a
            ValueError eagerly and gives NaN under `jax.jit`.

        Raises
        ------
        ValueError
            naming the array and its first offending row: a wrong shape, fewer
            than 4 points, a non-finite value, heights not strictly increasing,
            or a non-positive height, area or volume; or heights above 2 m
            (millimetres or centimetres, the message says which).

        Warns
        -----
        ImplausibleSpringWarning
            for a volume that falls as the spring extends, or a volume slope far
            from the area, naming the likely slip (litres, cm²).

        Examples
        --------
        >>> import numpy as np
        >>> from jaxsusp.model.spring import AirSpring
        >>> h = np.linspace(0.12, 0.21, 10)
        >>> s = AirSpring.from_table(h, 0.0167 - 0.11 * (h - 0.165), 0.0029 + 0.0169 * (h - 0.165))
        >>> round(float(s.area_slope(0.165)), 6)
        -0.11
        """
        h = _table("height", height)
        a = _table("area", area, n=h.size, unit="m²")
        v = _table("volume", volume, n=h.size, unit="m³")
        _check_increasing(h)
        _check_height_unit(h)
        _check_volume_slope(h, a, v)
        return TabulatedAirSpring._build(h, a, v, fit=None)

    @staticmethod
    def from_datasheet(height, gauge_pressures, forces, volume) -> TabulatedAirSpring:
        """A spring from a datasheet: forces at constant gauge pressures, and the volume curve.

        At each height h_j the effective area is the least-squares fit of
        ``F_ij = p_i A_e(h_j)`` over the pressures, ``A_e(h_j) = sum_i p_i F_ij /
        sum_i p_i²``; the curves are then tabulated as in `AirSpring.from_table`.
        The fit residual is kept in the spring's ``fit`` (a `DatasheetFit`).

        Parameters
        ----------
        height
            Heights h_j, m, shape (n,), n >= 4, strictly increasing.
        gauge_pressures
            Gauge pressures p_i = P - P_A of the force curves, Pa, shape (m,), > 0.
        forces
            Forces F_ij, N, shape (m, n), finite and > 0: row i at pressure p_i.
        volume
            Volumes V_1(h_j), m³, shape (n,), > 0.

        Returns
        -------
        TabulatedAirSpring
            with ``fit`` set.

        Raises
        ------
        ValueError
            naming the array and its first offending row (as `from_table`, and
            for forces not shaped (len(gauge_pressures), len(height))).

        Warns
        -----
        ImplausibleSpringWarning
            as `from_table` (and forces in kN, pressures in bar or kPa), and for
            pressures that look absolute: the forces fit far better (residual
            halved) with the atmosphere subtracted.

        Examples
        --------
        >>> import numpy as np
        >>> from jaxsusp.model.spring import AirSpring
        >>> h = np.linspace(0.12, 0.21, 10)
        >>> p = np.array([2e5, 4e5, 6e5])
        >>> F = p[:, None] * (0.0167 - 0.11 * (h - 0.165))
        >>> s = AirSpring.from_datasheet(h, p, F, 0.0029 + 0.0169 * (h - 0.165))
        >>> round(float(s.area(0.165)), 6), s.fit.max_residual < 1e-9
        (0.0167, True)
        """
        h = _table("height", height)
        p = _table("gauge_pressures", gauge_pressures, minimum=1, unit="Pa")
        f = np.asarray(forces, dtype=np.float64)
        if f.shape != (p.size, h.size):
            raise ValueError(
                f"forces must have shape (len(gauge_pressures), len(height)) = "
                f"({p.size}, {h.size}), N; got {f.shape}"
            )
        for i in range(p.size):
            _table(f"forces[{i}]", f[i], n=h.size, unit="N")
        v = _table("volume", volume, n=h.size, unit="m³")
        _check_increasing(h)
        _check_height_unit(h)
        a = p @ f / (p @ p)
        r = f - p[:, None] * a[None, :]
        rms = float(np.sqrt(np.mean(r**2)))
        fit = DatasheetFit(rms, float(np.max(np.abs(r))), rms / float(np.sqrt(np.mean(f**2))))
        _check_absolute_pressures(p, f, fit.relative_residual, h, v)
        _check_volume_slope(h, a, v, datasheet=True)
        return TabulatedAirSpring._build(h, a, v, fit=fit)


class LinearAirSpring(AirSpring):
    """The paper's linear air spring (docs/model.md §1-§2); build it with `AirSpring.linear`.

    Its fields ``h_0`` (m), ``A_0`` (m²), ``alpha`` (m), ``V_10`` (m³) and ``v``
    (m²) are leaves and may be broadcastable arrays. The laws are defined for
    every height; the nonlinear model stops a case whose area or volume is not
    positive.

    Examples
    --------
    >>> from jaxsusp.model.spring import AirSpring
    >>> s = AirSpring.linear(0.165, 0.01667, -0.1138, 0.00292, 0.01686)
    >>> round(float(s.volume(0.155)), 7)
    0.0027514
    """

    h_0: float
    A_0: float
    alpha: float
    V_10: float
    v: float

    def __check_init__(self):
        check_interval("AirSpring.h_0 (reference height, m)", self.h_0, 0.0, unit="m")
        check_interval("AirSpring.A_0 (effective area at h_0, m²)", self.A_0, 0.0, unit="m²")
        check_interval("AirSpring.alpha (dA_e/dh, m)", self.alpha, -np.inf, unit="m")
        check_interval("AirSpring.V_10 (volume at h_0, m³)", self.V_10, 0.0, unit="m³")
        check_interval("AirSpring.v (dV_1/dh, m²)", self.v, 0.0, unit="m²")

    def area(self, h):
        """Effective area A_e(h) = A_0 + alpha (h - h_0), m², at the height h (m)."""
        return self.A_0 + self.alpha * (h - self.h_0)

    def volume(self, h):
        """Volume V_1(h) = V_10 + v (h - h_0), m³, at the height h (m)."""
        return self.V_10 + self.v * (h - self.h_0)

    def area_slope(self, h):
        """dA_e/dh = alpha, m (broadcast to the shape of h)."""
        return self.alpha + 0.0 * h

    def volume_slope(self, h):
        """dV_1/dh = v, m² (broadcast to the shape of h)."""
        return self.v + 0.0 * h

    def height_range(self) -> tuple:
        """(-inf, inf), m: the laws hold at every height."""
        return (-np.inf, np.inf)

    def __repr__(self) -> str:
        return (
            f"LinearAirSpring(h_0={_show(self.h_0)}, A_0={_show(self.A_0)}, "
            f"alpha={_show(self.alpha)}, V_10={_show(self.V_10)}, v={_show(self.v)})"
        )


class TabulatedAirSpring(AirSpring):
    """A tabulated air spring; build it with `AirSpring.from_table` or `AirSpring.from_datasheet`.

    ``height`` (m), ``area_table`` (m²) and ``volume_table`` (m³) hold the table
    as tuples (static: part of the PyTree structure); ``fit`` is the
    `DatasheetFit` of a datasheet spring, else None.

    Examples
    --------
    >>> import numpy as np
    >>> from jaxsusp.model.spring import AirSpring
    >>> h = np.linspace(0.12, 0.21, 10)
    >>> s = AirSpring.from_table(h, 0.0167 - 0.11 * (h - 0.165), 0.0029 + 0.0169 * (h - 0.165))
    >>> s.height_range()
    (0.12, 0.21)
    """

    height: tuple = eqx.field(static=True)
    area_table: tuple = eqx.field(static=True)
    volume_table: tuple = eqx.field(static=True)
    fit: DatasheetFit | None = eqx.field(static=True)
    _area_c: tuple = eqx.field(static=True)
    _volume_c: tuple = eqx.field(static=True)

    @classmethod
    def _build(cls, h, a, v, fit):
        def coef(y):
            c = np.asarray(
                _spline_coefficients(jnp.asarray(h, dtype=float), jnp.asarray(y, dtype=float))
            )
            return tuple(tuple(float(x) for x in row) for row in c)

        as_tuple = lambda x: tuple(float(e) for e in x)  # noqa: E731
        return cls(as_tuple(h), as_tuple(a), as_tuple(v), fit, coef(a), coef(v))

    def height_range(self) -> tuple:
        """(height[0], height[-1]), m: the span of the table."""
        return (self.height[0], self.height[-1])

    def _eval(self, c, h, nu=0):
        if not is_traced(h):
            lo, hi = self.height_range()
            a = np.asarray(h, dtype=np.float64)
            bad = ~((a >= lo) & (a <= hi))
            if np.any(bad):
                raise ValueError(
                    f"height h = {float(a[bad].ravel()[0])!r} m is outside the spring's table "
                    f"[{lo:g}, {hi:g}] m"
                )
        return _spline(np.asarray(c), np.asarray(self.height), jnp.asarray(h, dtype=float), nu)

    def area(self, h):
        """Effective area A_e(h), m², by the cubic spline; NaN outside the table under jit."""
        return self._eval(self._area_c, h)

    def volume(self, h):
        """Volume V_1(h), m³, by the cubic spline; NaN outside the table under jit."""
        return self._eval(self._volume_c, h)

    def area_slope(self, h):
        """dA_e/dh, m, the spline's derivative; NaN outside the table under jit."""
        return self._eval(self._area_c, h, 1)

    def volume_slope(self, h):
        """dV_1/dh, m², the spline's derivative; NaN outside the table under jit."""
        return self._eval(self._volume_c, h, 1)

    def __repr__(self) -> str:
        lo, hi = self.height_range()
        return f"TabulatedAirSpring({len(self.height)} points, h in [{lo:g}, {hi:g}] m)"


@lazy_jit()
def _spline_coefficients(h, y):
    """The not-a-knot cubic spline's coefficients through (h, y), shape (4, n - 1): one program
    per table size (the inputs are checked before, by `AirSpring.from_table`)."""
    return _interpax().CubicSpline(h, y, bc_type="not-a-knot", check=False).c


@lazy_jit(static_argnames=("nu",))
def _spline(c, x, h, nu):
    """The piecewise cubic of coefficients ``c`` on breakpoints ``x`` (or its ``nu``-th
    derivative) at ``h``: one program per table size, where op-by-op evaluation of a
    concrete height compiled each of the spline's operations on its own."""
    return _interpax().PPoly.construct_fast(c, x, False)(h, nu)


def _interpax():
    """interpax, imported on first use (the ``tables`` extra: ``pip install 'jaxsusp[tables]'``)."""
    try:
        import interpax
    except ImportError as err:  # pragma: no cover - depends on the installation
        raise ImportError(
            "tabulated air springs need interpax: pip install 'jaxsusp[tables]'"
        ) from err
    return interpax


def _show(x):
    if is_traced(x):
        return "<traced>"
    a = np.asarray(x)
    return f"{float(a):.6g}" if a.ndim == 0 else f"array(shape={a.shape})"
