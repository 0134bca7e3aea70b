"""Sweep specs: which variables are swept over which values, which are fixed, and the options.

A spec is a TOML file (or the same mapping in Python) with up to four tables.
The text below is `SPEC_FORMAT`; ``jaxsusp sweep --help`` prints it.

A linear spec whose ``[axes]`` or ``[fixed]`` name ``V_20``, ``C`` or ``R_F``, or
``m_s`` sweeps the hardware of the car in ``[car]`` in SI units (``linear_si``,
docs/model.md §3, §11): each grid point is mapped to its design eps1-eps4 by
`jaxsusp.model.physical_designs`. The ``[car]`` table of every kind is read by
`jaxsusp.model.parse_car`, the one parser of a car description.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from .._validate import check_range
from ..model.car import QuarterCar
from ..model.car_mapping import car_from_mapping, parse_car
from ..model.sizing import conductance, orifice_resistance, physical_designs
from ._kinds import EPS as EPS
from ._kinds import MODELS, SI_FORMAT, SI_NAMES, _check_names, _number, _resolve

FORMAT = 1
"""Version of the spec digest and of the stores' layout."""

SPEC_FORMAT = """\
A spec is a TOML file with the tables [axes], [fixed], [options] and, for
nonlinear sweeps and sweeps in SI units (below), [car]:

  [axes]      the swept variables, in grid order (the result's dimensions):
              NAME = { geomspace = [start, stop, n] }   n values, log-spaced
              NAME = { linspace = [start, stop, n] }    n values, evenly spaced
              NAME = { values = [v1, v2, ...] }         the values as given
              NAME = [v1, v2, ...]                      the same
  [fixed]     every other variable: NAME = number
  [options]   model = "linear" (default) or "nonlinear"
              r_range = [r1, r2]  linear: frequency band of the RMS integrals,
                                  0 <= r1 < r2, r = omega / omega_s (default [0, 20])
              tol = 1e-4          nonlinear: periodicity tolerance (relative, > 0)
              max_periods = 200   nonlinear: periods integrated at most (>= 2)
  [car]       nonlinear and SI: the car (QuarterCar fields that differ from
              the Table 1 car, SI units, e.g. m_s = 300.0, and a spring table
              or datasheet; see the end of this text)

Variables of model = "linear" (dimensionless, docs/model.md §3): eps1, eps2 (> 1),
eps3, eps4 (all > 0). Each of them is in [axes] or in [fixed], not both.
Outputs: U, Phi, gamma (docs/model.md §6).

Variables of model = "nonlinear" (docs/model.md §7): C (sonic conductance,
m^3/(s Pa), > 0), b (critical pressure ratio, in (0, 1), default 0.3), V_20
(reservoir volume, m^3, > 0, default the car's), amplitude (road amplitude Z, m,
> 0), frequency (Hz, > 0). C, amplitude and frequency must be given.
Outputs: z_s, z_u, travel, tyre_force (first-harmonic ratios to Z, the tyre force
to k_t Z), status (the jaxsusp.Status code of each case: 0 OK, 1 MAX_ITERATIONS:
not periodic within max_periods, the last iterate kept, 4 FAILED: no periodic
state, every value NaN) and converged (status == OK).

Example (the shipped spec ride: jaxsusp sweep ride -o ride.npz):

  [axes]
  eps2 = { geomspace = [1.05, 20.0, 256] }
  eps4 = { geomspace = [0.02, 20.0, 256] }
  [fixed]
  eps1 = 0.15
  eps3 = 0.2
  [options]
  r_range = [0.0, 20.0]
"""
SPEC_FORMAT += SI_FORMAT


@dataclasses.dataclass(frozen=True, eq=False)
class SweepSpec:
    """A validated sweep: ordered axes (name -> 1-D float64 array), fixed values and options.

    ``r_range`` is the linear sweeps' frequency band (r = omega / omega_s); ``model``
    is ``"linear"`` or ``"nonlinear"``; ``options`` holds the model's other options
    and ``car`` the QuarterCar fields given (nonlinear, SI). ``source`` is the JSON
    description recorded in every store.

    Examples
    --------
    >>> from jaxsusp.sweeps import parse_spec
    >>> s = parse_spec({"axes": {"eps4": [0.5, 1.0, 2.0]},
    ...                 "fixed": {"eps1": 0.15, "eps2": 3.0, "eps3": 0.2}})
    >>> s.names, s.shape, s.size
    (('eps4',), (3,), 3)
    """

    axes: dict[str, np.ndarray]
    fixed: dict[str, float]
    r_range: tuple[float, float]
    source: dict[str, Any]
    model: str = "linear"
    options: dict[str, Any] = dataclasses.field(default_factory=dict)
    car: dict[str, float] = dataclasses.field(default_factory=dict)
    spring_table: dict[str, np.ndarray] | None = None
    """The arrays of the car's spring (``spring_kind``'s, `jaxsusp.model.parse_car`), or None."""
    spring_kind: str | None = None
    """``"spring_table"``, ``"datasheet"`` or None (the linear laws)."""
    derived: dict[str, tuple] = dataclasses.field(default_factory=dict)
    """SI sweeps: coordinates that follow from an axis or fixed value, name -> (dims, values)."""

    @property
    def names(self) -> tuple[str, ...]:
        """Axis names, in grid order."""
        return tuple(self.axes)

    @property
    def shape(self) -> tuple[int, ...]:
        """Grid shape: one dimension per axis."""
        return tuple(int(v.size) for v in self.axes.values())

    @property
    def size(self) -> int:
        """Number of designs (cases) in the grid."""
        return math.prod(self.shape)

    @property
    def outputs(self) -> tuple[str, ...]:
        """Names of the computed fields: U, Phi, gamma, or z_s, ..., converged, status."""
        return MODELS[self.model].outputs

    @functools.cached_property
    def digest(self) -> str:
        """SHA-256 of the resolved axis values, fixed values and options (not of the TOML text)."""
        h = hashlib.sha256(f"jaxsusp-sweep-{FORMAT}".encode())
        for name, values in self.axes.items():
            h.update(f"|axis {name} {values.size}|".encode())
            h.update(np.ascontiguousarray(values, dtype="<f8").tobytes())
        for name in sorted(self.fixed):
            h.update(f"|fixed {name} {float(self.fixed[name]).hex()}|".encode())
        h.update(f"|r_range {self.r_range[0].hex()} {self.r_range[1].hex()}|".encode())
        if self.model != "linear":
            h.update(f"|model {self.model}|".encode())
            for table in (self.options, self.car):
                for name in sorted(table):
                    h.update(f"|{name} {float(table[name]).hex()}|".encode())
        if self.spring_kind == "datasheet":
            h.update(b"|datasheet|")
        if self.spring_table is not None:
            for name, values in self.spring_table.items():
                h.update(f"|table {name} {values.size}|".encode())
                h.update(np.ascontiguousarray(values, dtype="<f8").tobytes())
        return h.hexdigest()


def _options(model_name: str, options: Mapping, range_key: str) -> tuple[tuple, dict]:
    """Validate the options of a model; return (r_range, the other options resolved)."""
    allowed = MODELS[model_name].options
    bad = sorted(set(options) - set(allowed))
    if bad:
        raise ValueError(f"options.{bad[0]}: unknown option; allowed: {', '.join(allowed)}")
    r_range = (0.0, 20.0)
    if model_name == "linear":
        r_range = check_range(range_key, options.get("r_range", allowed["r_range"]))
        return r_range, {}
    tol = _number("options.tol", options.get("tol", allowed["tol"]))
    if not (math.isfinite(tol) and tol > 0):
        raise ValueError(f"options.tol must be finite and > 0; got {tol}")
    mp = options.get("max_periods", allowed["max_periods"])
    if isinstance(mp, bool) or not isinstance(mp, int | np.integer) or mp < 2:
        raise ValueError(f"options.max_periods must be an integer >= 2; got {mp!r}")
    return r_range, {"tol": tol, "max_periods": int(mp)}


def _car(model_name: str, car: Mapping, base_dir=None):
    """The `CarDescription` of a ``[car]`` table (`jaxsusp.model.parse_car`)."""
    if not isinstance(car, Mapping):
        raise ValueError(f"car must be a table of QuarterCar fields; got {car!r}")
    if car and model_name not in ("nonlinear", "linear_si"):
        raise ValueError('car: a [car] table needs options.model = "nonlinear" or SI axes')
    return parse_car(car, base_dir=base_dir, key="car")


def is_si(model_name: str, axes, fixed) -> bool:
    """Whether a spec is a sweep in SI units: model ``linear_si``, or linear over SI names."""
    if model_name == "linear_si":
        return True
    names = [
        *(axes if isinstance(axes, Mapping) else ()),
        *(fixed if isinstance(fixed, Mapping) else ()),
    ]
    return model_name == "linear" and any(n in SI_NAMES for n in names)


def _si_options(options: Mapping, range_key: str) -> tuple[tuple, bool]:
    allowed = MODELS["linear_si"].options
    bad = sorted(set(options) - set(allowed))
    if bad:
        raise ValueError(f"options.{bad[0]}: unknown option; allowed: {', '.join(allowed)}")
    r_range = check_range(range_key, options.get("r_range", allowed["r_range"]))
    levelled = options.get("levelled", True)
    if not isinstance(levelled, bool | np.bool_):
        raise ValueError(f"options.levelled must be true or false; got {levelled!r}")
    return r_range, bool(levelled)


def _check_reach(car, axes: dict, fixed: dict, orifice: str, levelled: bool) -> None:
    """Eager: every load must be carried by the spring (unlevelled; physical_designs checks)."""
    if levelled:
        return

    def values(n):
        return axes[n] if n in axes else np.array([fixed[n]])

    key = "axes.m_s" if "m_s" in axes else "fixed.m_s"
    try:
        physical_designs(
            car,
            V_20=values("V_20"),
            m_s=values("m_s"),
            levelled=False,
            **{orifice: values(orifice)[:1]},
        )
    except ValueError as err:
        raise ValueError(f"{key} (options.levelled = false): {err}") from err


def build_si_spec(axes, fixed, r_range, range_key, options, car, base_dir) -> SweepSpec:
    """Validate and resolve a spec in SI units (see `SPEC_FORMAT`); messages name the key."""
    model = MODELS["linear_si"]
    _check_names(model, axes, fixed)
    given = [n for n in ("C", "R_F") if n in axes or n in fixed]
    if len(given) != 1:
        where = " and ".join(f"{'axes' if n in axes else 'fixed'}.{n}" for n in given)
        raise ValueError(
            "the orifice must be given as exactly one of C (sonic conductance, m^3/(s Pa), > 0) "
            "or R_F (linear resistance, Pa/(kg/s), > 0), in axes or fixed; got "
            + (where if given else "neither")
        )
    orifice = given[0]
    options = dict(options)
    if r_range is not None:
        options.setdefault("r_range", r_range)
    r_range, levelled = _si_options(options, range_key)
    described = _car("linear_si", car or {}, base_dir)
    built = described.car
    resolved, source_axes, given = _resolve(model, axes, fixed)
    defaults = {n: float(getattr(built, n)) for n in ("V_20", "m_s") if n not in axes}
    fixed_values = {n: given.get(n, defaults.get(n)) for n in model.variables}
    fixed_values = {n: v for n, v in fixed_values.items() if v is not None}
    _check_reach(built, resolved, fixed_values, orifice, levelled)
    other = "R_F" if orifice == "C" else "C"
    convert = orifice_resistance if orifice == "C" else conductance
    given_values = resolved[orifice] if orifice in resolved else np.array(fixed_values[orifice])
    dims = (orifice,) if orifice in resolved else ()
    derived = {other: (dims, np.asarray(convert(given_values, rho_ANR=float(built.rho_ANR))))}
    opts = {"r_range": [r_range[0], r_range[1]], "levelled": levelled}
    return SweepSpec(
        axes=resolved,
        fixed=fixed_values,
        r_range=(float(r_range[0]), float(r_range[1])),
        source={
            "axes": source_axes,
            "fixed": fixed_values,
            "options": {"model": "linear_si", **opts},
            "car": described.source,
        },
        model="linear_si",
        options={"levelled": levelled},
        car=described.fields,
        spring_table=described.spring,
        spring_kind=described.spring_kind,
        derived=derived,
    )


def spec_orifice(spec: SweepSpec) -> str:
    """``"C"`` or ``"R_F"``: how the orifice of an SI spec is given."""
    return "C" if "C" in spec.axes or "C" in spec.fixed else "R_F"


_CARS: dict[str, Any] = {}


def spec_car(spec: SweepSpec) -> QuarterCar:
    """The car of a nonlinear or SI spec (built once per spec digest and process)."""
    car = _CARS.get(spec.digest)
    if car is None:
        mapping = dict(spec.car)
        if spec.spring_kind is not None:
            mapping[spec.spring_kind] = spec.spring_table
        car = _CARS[spec.digest] = car_from_mapping(mapping)
    return car


def _build_spec(
    axes, fixed, r_range, range_key: str, options=None, car=None, base_dir=None
) -> SweepSpec:
    """Validate and resolve a spec; messages name the offending key."""
    options = {} if options is None else dict(options)
    model_name = options.get("model", "linear")
    if model_name not in MODELS:
        raise ValueError(f"options.model must be one of {', '.join(MODELS)}; got {model_name!r}")
    if is_si(model_name, axes, fixed) and isinstance(axes, Mapping) and isinstance(fixed, Mapping):
        options.pop("model", None)
        return build_si_spec(axes, fixed, r_range, range_key, options, car, base_dir)
    if model_name == "linear" and r_range is not None:
        options.setdefault("r_range", r_range)
    model = MODELS[model_name]
    if not isinstance(axes, Mapping):
        raise ValueError(f"axes must be a table/dict of variable name -> range; got {axes!r}")
    if not isinstance(fixed, Mapping):
        raise ValueError(f"fixed must be a table/dict of variable name -> number; got {fixed!r}")
    _check_names(model, axes, fixed)
    r_range, opts = _options(model_name, options, range_key)
    described = _car(model_name, car or {}, base_dir)
    resolved, source_axes, fixed_values = _resolve(model, axes, fixed)
    if model_name == "nonlinear":
        if "b" not in axes:
            fixed_values.setdefault("b", 0.3)
        if "V_20" not in axes:
            fixed_values.setdefault("V_20", float(described.car.V_20))
    source = {"axes": source_axes, "fixed": fixed_values}
    if model_name == "linear":
        source["options"] = {"r_range": [r_range[0], r_range[1]]}
    else:
        source["options"] = {"model": model_name, **opts}
        source["car"] = described.source
    return SweepSpec(
        axes=resolved,
        fixed=fixed_values,
        r_range=(float(r_range[0]), float(r_range[1])),
        source=source,
        model=model_name,
        options=opts,
        car=described.fields,
        spring_table=described.spring,
        spring_kind=described.spring_kind,
    )


def parse_spec(data: Mapping, base_dir=None) -> SweepSpec:
    """Validate a spec given as a mapping (the parsed TOML; the format is `SPEC_FORMAT`).

    Parameters
    ----------
    data : Mapping
        Tables ``axes``, ``fixed``, ``options`` and (nonlinear or SI) ``car``.
    base_dir : str or os.PathLike, optional
        Folder of a relative ``car.spring_table`` (default: the working directory).

    Returns
    -------
    SweepSpec
        The resolved spec (axis values as float64 arrays).

    Raises
    ------
    ValueError
        Naming the key, for an unknown table, option or variable, a variable both
        fixed and swept or given nowhere, an empty, malformed or non-numeric range,
        a value out of its range (eps2 <= 1, a value <= 0), or a bad
        ``options.r_range``; in SI units also neither or both of C and R_F, a
        missing or bad ``car.spring_table``, or an unlevelled load out of reach.

    Examples
    --------
    >>> from jaxsusp.sweeps import parse_spec
    >>> s = parse_spec({"axes": {"eps4": {"geomspace": [0.1, 10.0, 5]}},
    ...                 "fixed": {"eps1": 0.15, "eps2": 3.0, "eps3": 0.2}})
    >>> s.shape, s.axes["eps4"][2]
    ((5,), np.float64(1.0))
    """
    if not isinstance(data, Mapping):
        raise ValueError(f"a sweep spec must be a table/dict; got {type(data).__name__}")
    unknown = sorted(set(data) - {"axes", "fixed", "options", "car"})
    if unknown:
        raise ValueError(
            f"{unknown[0]}: unknown table; a spec has [axes], [fixed], [options] and [car]"
        )
    options = data.get("options", {})
    if not isinstance(options, Mapping):
        raise ValueError(f"options must be a table; got {options!r}")
    return _build_spec(
        data.get("axes", {}),
        data.get("fixed", {}),
        None,
        "options.r_range",
        options=options,
        car=data.get("car", {}),
        base_dir=base_dir,
    )


def spec_names() -> tuple[str, ...]:
    """Names of the specs shipped with jaxsusp (``jaxsusp sweep NAME`` runs one).

    Returns
    -------
    tuple of str
        Sorted file stems of ``jaxsusp/sweeps/specs/*.toml``.

    Examples
    --------
    >>> from jaxsusp.sweeps import spec_names
    >>> "ride" in spec_names()
    True
    """
    from importlib.resources import files

    folder = files(__package__) / "specs"
    return tuple(sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml")))


def spec_path(name_or_path) -> Any:
    """The file of a spec given by path, or by the name of a shipped spec (``"ride"``).

    Parameters
    ----------
    name_or_path : str or os.PathLike
        An existing file, or one of `spec_names` (with or without ``.toml``).

    Returns
    -------
    pathlib.Path or importlib.resources.abc.Traversable
        What `load_spec` reads.

    Raises
    ------
    ValueError
        If it is neither a file nor a shipped spec's name.

    Examples
    --------
    >>> from jaxsusp.sweeps import spec_path
    >>> spec_path("ride").name
    'ride.toml'
    """
    import os
    from importlib.resources import files
    from pathlib import Path

    path = Path(name_or_path)
    if path.is_file():
        return path
    name = os.fspath(name_or_path)
    stem = name[:-5] if name.endswith(".toml") else name
    if os.sep not in name and stem in spec_names():
        return files(__package__) / "specs" / f"{stem}.toml"
    raise ValueError(
        f"{name}: no such spec file, and not the name of a shipped spec ({', '.join(spec_names())})"
    )


def load_spec(path) -> SweepSpec:
    """Read and validate a TOML sweep spec: a file, or the name of a shipped one.

    Parameters
    ----------
    path : str or os.PathLike
        A TOML file (format: `SPEC_FORMAT`) or a name from `spec_names`.

    Returns
    -------
    SweepSpec

    Raises
    ------
    ValueError
        As `parse_spec`, prefixed with the file name, or for invalid TOML or an
        unknown name.
    OSError
        If the file cannot be read.

    Examples
    --------
    >>> from jaxsusp.sweeps import load_spec
    >>> load_spec("ride").shape
    (256, 256)
    """
    import tomllib

    source = spec_path(path)
    try:
        data = tomllib.loads(source.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as err:
        raise ValueError(f"{path}: invalid TOML: {err}") from err
    except UnicodeDecodeError as err:
        raise ValueError(f"{path}: not a TOML text file: {err}") from err
    try:
        return parse_spec(data, base_dir=getattr(source, "parent", None))
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from err


def as_spec(spec) -> SweepSpec:
    """A `SweepSpec` from a spec, a mapping (as `parse_spec`), a path or a shipped spec's name."""
    if isinstance(spec, SweepSpec):
        return spec
    import os

    if isinstance(spec, str | os.PathLike):
        return load_spec(spec)
    return parse_spec(spec)
