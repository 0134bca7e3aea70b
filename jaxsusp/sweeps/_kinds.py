"""The kinds of sweep (their variables, outputs and options) and the kinds of axis.

Both are tables: `MODELS` maps a model name to its variables, and `AXIS_KINDS`
maps an axis kind (``geomspace``, ``linspace``, ``values``) to a small function.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any, NamedTuple

import numpy as np

EPS = ("eps1", "eps2", "eps3", "eps4")
"""The design variables of a linear sweep, in `Design` order (docs/model.md §3)."""


class _Variable(NamedTuple):
    lower: float
    upper: float
    required: bool
    unit: str


class _Model(NamedTuple):
    variables: dict[str, _Variable]
    outputs: tuple[str, ...]
    options: dict[str, Any]
    """Allowed options and their defaults."""


_INF = math.inf
MODELS = {
    "linear": _Model(
        variables={
            "eps1": _Variable(0.0, _INF, True, ""),
            "eps2": _Variable(1.0, _INF, True, ""),
            "eps3": _Variable(0.0, _INF, True, ""),
            "eps4": _Variable(0.0, _INF, True, ""),
        },
        outputs=("U", "Phi", "gamma"),
        options={"model": "linear", "r_range": (0.0, 20.0)},
    ),
    "nonlinear": _Model(
        variables={
            "C": _Variable(0.0, _INF, True, "m^3/(s Pa)"),
            "b": _Variable(0.0, 1.0, False, ""),
            "V_20": _Variable(0.0, _INF, False, "m^3"),
            "amplitude": _Variable(0.0, _INF, True, "m"),
            "frequency": _Variable(0.0, _INF, True, "Hz"),
        },
        outputs=("z_s", "z_u", "travel", "tyre_force", "converged", "status"),
        options={"model": "nonlinear", "tol": 1e-4, "max_periods": 200},
    ),
    "linear_si": _Model(
        variables={
            "V_20": _Variable(0.0, _INF, False, "m^3"),
            "C": _Variable(0.0, _INF, False, "m^3/(s Pa)"),
            "R_F": _Variable(0.0, _INF, False, "Pa/(kg/s)"),
            "m_s": _Variable(0.0, _INF, False, "kg"),
        },
        outputs=("U", "Phi", "gamma", *EPS, "h_0", "volume_ratio"),
        options={"model": "linear_si", "r_range": (0.0, 20.0), "levelled": True},
    ),
}
"""The kinds of sweep: their variables (bounds, default, unit), outputs and options.

``linear_si`` is a linear sweep over the hardware of a car (docs/model.md §3, §11):
its designs come from `jaxsusp.model.sizing.physical_designs`."""

SI_NAMES = tuple(MODELS["linear_si"].variables)
"""The variables that make a linear spec a sweep in SI units (``linear_si``)."""

SI_FORMAT = """
Sweeps in SI units (model "linear_si", chosen by naming any of these variables
in a linear spec): the hardware of a car instead of eps1-eps4 (docs/model.md §3, §11):
  V_20        reservoir volume, m^3, > 0 (default the car's)
  C  or R_F   the orifice: ISO 6358 sonic conductance C, m^3/(s Pa), or linear
              resistance R_F, Pa/(kg/s) (paper eq. 21 converts); exactly one, > 0
  m_s         sprung mass of a load case, kg, > 0 (default the car's)
  [options]   r_range as above; levelled = true (default): a levelling valve keeps
              the trim height (P_0 = P_A + m_s g / A_e(h_0)); false: the air mass
              of the trimmed car is kept and the spring settles (QuarterCar.with_load)
  [car]       the car, as for nonlinear sweeps (below)
Outputs: U, Phi, gamma, the design eps1-eps4 of each point, h_0 (trim height at
the load, m) and volume_ratio (V_20 / V_1(h_0)); the coordinates are V_20, C,
R_F and m_s (the orifice quantity not given is derived along the other's axis).
Shipped example: jaxsusp sweep si_reservoir -o si.zarr

The [car] table (nonlinear and SI sweeps; jaxsusp.model.parse_car reads it, as
it reads the car of every entry point): QuarterCar fields in SI units that
differ from the Table 1 car (P_A, g, n, R, T_0, rho_ANR, T_ANR, h_0, A_0, alpha,
v, V_10, V_20, m_s, m_u, k_t), and at most one spring from data instead of the
linear laws (A_0, alpha, v, V_10):
  spring_table = "spring.csv"   a .csv (header: height, area, volume) or .npz
                                (arrays height, area, volume): heights (m),
                                effective areas (m^2), volumes (m^3),
                                interpolated by AirSpring.from_table
  datasheet = "sheet.csv"       a .csv (header: height, volume, F@P1, F@P2, ...:
                                a force column (N) per gauge pressure P, in Pa,
                                or "F@3 bar", "F@300 kPa") or .npz (arrays height,
                                gauge_pressures, forces (m, n), volume), fitted
                                by AirSpring.from_datasheet
A relative path is taken from the spec's folder; the spec digest covers the
spring's values.
"""
"""`SPEC_FORMAT`'s part on sweeps in SI units."""


def _number(key: str, x) -> float:
    if hasattr(x, "ndim") and getattr(x, "ndim", 1) == 0 and hasattr(x, "item"):
        x = x.item()
    if isinstance(x, bool) or not isinstance(x, int | float | np.integer | np.floating):
        raise ValueError(f"{key} must be a number; got {x!r}")
    return float(x)


def _numbers(key: str, x) -> np.ndarray:
    if isinstance(x, str | bytes | Mapping):
        raise ValueError(f"{key} must be a 1-D sequence of numbers; got {x!r}")
    try:
        a = np.asarray(x)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{key} must be a 1-D sequence of numbers; got {x!r}") from err
    if a.dtype == bool or not (
        np.issubdtype(a.dtype, np.integer) or np.issubdtype(a.dtype, np.floating)
    ):
        raise ValueError(f"{key} must be a 1-D sequence of numbers; got {x!r}")
    if a.ndim != 1:
        raise ValueError(f"{key} must be 1-D; got shape {a.shape}")
    if a.size == 0:
        raise ValueError(f"{key} is empty; an axis needs at least one value")
    return a.astype(np.float64)


def _triple(key: str, arg) -> tuple[float, float, int]:
    if isinstance(arg, str | bytes | Mapping) or not hasattr(arg, "__len__") or len(arg) != 3:
        raise ValueError(f"{key} must be [start, stop, n]; got {arg!r}")
    a, b, n = _number(f"{key}[0]", arg[0]), _number(f"{key}[1]", arg[1]), arg[2]
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 1:
        raise ValueError(f"{key}: n (the third entry) must be an integer >= 1; got {n!r}")
    return a, b, int(n)


def _geomspace(key: str, arg) -> tuple[np.ndarray, list]:
    a, b, n = _triple(key, arg)
    if not (a > 0 and b > 0 and math.isfinite(a) and math.isfinite(b)):
        raise ValueError(f"{key}: start and stop must be finite and > 0; got {a}, {b}")
    return np.geomspace(a, b, n), [a, b, n]


def _linspace(key: str, arg) -> tuple[np.ndarray, list]:
    a, b, n = _triple(key, arg)
    return np.linspace(a, b, n), [a, b, n]


def _values(key: str, arg) -> tuple[np.ndarray, list]:
    values = _numbers(key, arg)
    return values, values.tolist()


AXIS_KINDS: dict[str, Callable[[str, Any], tuple[np.ndarray, list]]] = {
    "geomspace": _geomspace,
    "linspace": _linspace,
    "values": _values,
}
"""How an axis may be given: kind -> function of (key, argument) returning (values, JSON)."""


def _axis_values(key: str, entry) -> tuple[np.ndarray, dict]:
    """Resolve one axis entry to (values, JSON description)."""
    if not isinstance(entry, Mapping):
        return _values(key, entry)[0], {"values": _values(key, entry)[1]}
    if len(entry) != 1 or next(iter(entry)) not in AXIS_KINDS:
        raise ValueError(
            f"{key} must have exactly one of geomspace = [a, b, n], linspace = [a, b, n] "
            f"or values = [...]; got keys {sorted(entry)}"
        )
    ((kind, arg),) = entry.items()
    values, desc = AXIS_KINDS[kind](f"{key}.{kind}", arg)
    return values, {kind: desc}


def _check_bounds(key: str, name: str, var: _Variable, values: np.ndarray) -> None:
    bad = ~(np.isfinite(values) & (values > var.lower) & (values < var.upper))
    if np.any(bad):
        hi = "inf" if var.upper == _INF else f"{var.upper:g}"
        unit = f" {var.unit}" if var.unit else ""
        raise ValueError(
            f"{key}: {name} must be finite and > {var.lower:g}"
            + (f" and < {hi}" if var.upper != _INF else "")
            + f" (allowed range ({var.lower:g}, {hi}){unit}); got {values[bad][:3]}"
        )


def _resolve(model: _Model, axes: Mapping, fixed: Mapping) -> tuple[dict, dict, dict]:
    """(axis values, their source entries, fixed values) of a spec, each checked in range."""
    resolved, source_axes = {}, {}
    for name, entry in axes.items():
        key = f"axes.{name}"
        resolved[name], source_axes[name] = _axis_values(key, entry)
        _check_bounds(key, name, model.variables[name], resolved[name])
    fixed_values = {}
    for name, var in model.variables.items():
        if name in fixed:
            fixed_values[name] = _number(f"fixed.{name}", fixed[name])
            _check_bounds(f"fixed.{name}", name, var, np.array([fixed_values[name]]))
    return resolved, source_axes, fixed_values


def _check_names(model: _Model, axes: Mapping, fixed: Mapping) -> None:
    names = tuple(model.variables)
    for section, table in (("axes", axes), ("fixed", fixed)):
        for name in table:
            if name not in model.variables:
                raise ValueError(
                    f"{section}.{name}: unknown design variable; allowed: {', '.join(names)}"
                )
    both = [n for n in names if n in axes and n in fixed]
    if both:
        raise ValueError(
            f"{both[0]} is both swept (axes.{both[0]}) and fixed "
            f"(fixed.{both[0]}); give it in one place only"
        )
    missing = [n for n in names if n not in axes and n not in fixed and model.variables[n].required]
    if missing:
        raise ValueError(
            f"{', '.join(missing)} missing: give each of {', '.join(names)} in axes or fixed"
        )
