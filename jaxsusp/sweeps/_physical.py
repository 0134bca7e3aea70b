"""Sweeps in SI units: a car, and axes over its reservoir, orifice and load (docs/model.md §3, §11).

A linear spec whose ``[axes]`` or ``[fixed]`` name ``V_20``, ``C`` or ``R_F``, or
``m_s`` sweeps the hardware of the car in ``[car]`` (`QuarterCar` fields, or a
spring table file). Each grid point is mapped to its design eps1-eps4 by
`jaxsusp.model.hardware.physical_designs` (the one place that mapping lives),
and U, Phi, gamma are those of that design. The designs, the trim height h_0
and the volume ratio V_20 / V_1(h_0) are written beside the outputs; the
physical values are the coordinates (`PhysicalSweepResult`).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .._validate import check_range
from ._kinds import MODELS, SI_NAMES, _check_names, _number, _resolve
from .spec import SweepSpec
from .store import RESULTS, _Grid

TABLE_COLUMNS = ("height", "area", "volume")
"""Columns of a spring table file: heights (m), effective areas (m²) and volumes (m³)."""

_ORIFICE = ("C", "R_F")


def is_si(model_name: str, axes, fixed) -> bool:
    """Whether a spec is a sweep in SI units: model ``linear_si``, or linear over SI names."""
    if model_name == "linear_si":
        return True
    names = [
        *(axes if isinstance(axes, Mapping) else ()),
        *(fixed if isinstance(fixed, Mapping) else ()),
    ]
    return model_name == "linear" and any(n in SI_NAMES for n in names)


def _read_csv(key: str, path: Path) -> dict[str, np.ndarray]:
    lines = path.read_text(encoding="utf-8").splitlines()
    if not lines:
        raise ValueError(f"{key}: {path} is empty")
    # A header cell may carry a unit: "height [m]", "area (m^2)".
    names = [
        c.strip().split(" ")[0].split("[")[0].split("(")[0].lower() for c in lines[0].split(",")
    ]
    try:
        rows = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2, dtype=np.float64)
    except ValueError as err:
        raise ValueError(
            f"{key}: {path}: not a table of numbers below its header ({err})"
        ) from None
    if rows.shape[1] != len(names):
        raise ValueError(f"{key}: {path}: {rows.shape[1]} columns, but {len(names)} header names")
    return {n: rows[:, i] for i, n in enumerate(names)}


def read_table(key: str, value, base_dir=None) -> dict[str, np.ndarray]:
    """The columns height, area, volume of a spring table file (``.csv`` with a header, or ``.npz``).

    A relative path is taken from ``base_dir`` (the spec file's folder).
    """
    if not isinstance(value, str | os.PathLike):
        raise ValueError(f"{key} must be a file name (a .csv or .npz table); got {value!r}")
    path = Path(value)
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    if not path.is_file():
        raise ValueError(
            f"{key}: no such file {path} (a relative path is taken from the spec file's folder)"
        )
    suffix = path.suffix.lower()
    if suffix == ".npz":
        with np.load(path, allow_pickle=False) as f:
            cols = {k: f[k] for k in f.files}
    elif suffix == ".csv":
        cols = _read_csv(key, path)
    else:
        raise ValueError(f"{key}: {path.name}: a spring table is a .csv or .npz file")
    missing = [c for c in TABLE_COLUMNS if c not in cols]
    if missing:
        raise ValueError(
            f"{key}: {path.name} lacks {', '.join(missing)}; a spring table has the columns "
            f"height (m), area (m^2) and volume (m^3)"
        )
    return {c: np.asarray(cols[c], dtype=np.float64) for c in TABLE_COLUMNS}


def table_digest(table: Mapping[str, np.ndarray]) -> str:
    """SHA-256 of a spring table's values (what the spec digest covers)."""
    h = hashlib.sha256()
    for c in TABLE_COLUMNS:
        a = np.ascontiguousarray(table[c], dtype="<f8")
        h.update(f"|{c} {a.size}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def make_car(values: Mapping[str, float], table: Mapping[str, np.ndarray] | None):
    """The `QuarterCar` of the fields ``values`` on the tabulated spring ``table`` (or the linear laws)."""
    from ..model.car import QuarterCar
    from ..model.spring import AirSpring

    if table is None:
        return QuarterCar(**values)
    return QuarterCar(**values, spring=AirSpring.from_table(*(table[c] for c in TABLE_COLUMNS)))


_CARS: dict[str, Any] = {}


def spec_car(spec: SweepSpec):
    """The car of an SI spec (built once per spec digest and process)."""
    car = _CARS.get(spec.digest)
    if car is None:
        car = _CARS[spec.digest] = make_car(spec.car, spec.spring_table)
    return car


def _parse_car(car, base_dir) -> tuple[dict, dict | None, dict, Any]:
    """(fields, table, JSON description, QuarterCar) of a ``[car]`` table of an SI sweep."""
    from ..model.car import FIELDS

    if not isinstance(car, Mapping):
        raise ValueError(f"car must be a table of QuarterCar fields; got {car!r}")
    values = {}
    for name, value in car.items():
        if name != "spring_table" and name not in FIELDS:
            raise ValueError(
                f"car.{name}: unknown QuarterCar field; allowed: {', '.join(FIELDS)}, spring_table"
            )
        if name != "spring_table":
            values[name] = _number(f"car.{name}", value)
    source: dict[str, Any] = dict(values)
    table = None
    if "spring_table" in car:
        table = read_table("car.spring_table", car["spring_table"], base_dir)
        source["spring_table"] = {"path": str(car["spring_table"]), "sha256": table_digest(table)}
        from ..model.spring import AirSpring

        try:
            AirSpring.from_table(*(table[c] for c in TABLE_COLUMNS))
        except ValueError as err:
            raise ValueError(f"car.spring_table ({car['spring_table']}): {err}") from err
    try:
        built = make_car(values, table)
    except (TypeError, ValueError) as err:
        raise ValueError(f"car: {err}") from err
    return values, table, source, built


def _options(options: Mapping, range_key: str) -> tuple[tuple, bool]:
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
    from ..model.hardware import physical_designs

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
    from ..model.hardware import conductance, orifice_resistance

    model = MODELS["linear_si"]
    _check_names(model, axes, fixed)
    given = [n for n in _ORIFICE if n in axes or n in fixed]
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
    r_range, levelled = _options(options, range_key)
    car_values, table, car_source, built = _parse_car(car or {}, base_dir)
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
            "car": car_source,
        },
        model="linear_si",
        options={"levelled": levelled},
        car=car_values,
        spring_table=table,
        derived=derived,
    )


def spec_orifice(spec: SweepSpec) -> str:
    """``"C"`` or ``"R_F"``: how the orifice of an SI spec is given."""
    return "C" if "C" in spec.axes or "C" in spec.fixed else "R_F"


@functools.cache
def _kernel(orifice: str, levelled: bool):
    """The compiled evaluator: outputs of `PhysicalSweepResult` for flat V_20, orifice, m_s arrays."""
    import jax
    import jax.numpy as jnp

    from .._jit import LazyJit
    from ..criteria.rms import _rms
    from ..model.design import Design
    from ..model.hardware import physical_designs

    def one(car, V, o, m):
        d, xy = physical_designs(car, V_20=V, m_s=m, levelled=levelled, **{orifice: o})
        fields = (d.eps1, d.eps2, d.eps3, d.eps4, xy["h_0"], xy["volume_ratio"])
        return tuple(jnp.broadcast_to(x, (1, 1, 1)).reshape(()) for x in fields)

    def piece(car, V, o, m, r1, r2):
        e1, e2, e3, e4, h, ratio = jax.vmap(one, in_axes=(None, 0, 0, 0))(car, V, o, m)
        return (*_rms(Design(e1, e2, e3, e4), r1, r2), e1, e2, e3, e4, h, ratio)

    return LazyJit(piece)  # rms' compiler options, as the linear chunks


def launch_si(spec: SweepSpec, idx: np.ndarray, padded: int):
    """Dispatch one chunk of an SI sweep (padded to ``padded`` designs); return its fetcher."""
    from .runner import columns

    orifice = spec_orifice(spec)
    cols = columns(spec, idx, padded)
    f = _kernel(orifice, bool(spec.options["levelled"]))
    r1, r2 = (np.float64(r) for r in spec.r_range)
    out = f(spec_car(spec), cols["V_20"], cols[orifice], cols["m_s"], r1, r2)

    def fetch() -> np.ndarray:
        return np.stack([np.asarray(o, dtype=np.float64)[: idx.size] for o in out])

    return fetch


@dataclasses.dataclass(frozen=True, eq=False)
class PhysicalSweepResult(_Grid):
    """U, Phi, gamma over the hardware of a car (SI units), with each point's design.

    ``coords`` maps V_20 (m³), C (m³/(s Pa)), R_F (Pa/(kg/s)) and m_s (kg) to
    arrays: 1-D for an axis, 0-d for a fixed value; the orifice quantity that
    was not given is derived (eq. 21) and lies along the other's axis. ``U``,
    ``Phi``, ``gamma`` (docs/model.md §6), ``eps1``-``eps4`` (the design of each
    point, docs/model.md §3), ``h_0`` (trim height at the load, m) and
    ``volume_ratio`` (V_20 / V_1(h_0)) have the grid shape.

    Examples
    --------
    >>> from jaxsusp.sweeps import sweep
    >>> r = sweep({"V_20": [0.006, 0.012]}, {"R_F": 8e6}, progress=False)
    >>> r.axes, round(float(r.eps4[1]), 4), r.to_xarray().U.dims
    (('V_20',), 4.6809, ('V_20',))
    """

    OUTPUTS = MODELS["linear_si"].outputs
    VARIABLES = SI_NAMES
    coords: dict[str, np.ndarray]
    axes: tuple[str, ...]
    U: np.ndarray
    Phi: np.ndarray
    gamma: np.ndarray
    eps1: np.ndarray
    eps2: np.ndarray
    eps3: np.ndarray
    eps4: np.ndarray
    h_0: np.ndarray
    volume_ratio: np.ndarray
    metadata: dict[str, Any]

    def _dims(self, name: str, value) -> tuple[str, ...]:
        if name in self.axes:
            return (name,)
        if np.ndim(value) == 1:  # the derived orifice quantity, along the given one's axis
            return tuple(n for n in _ORIFICE if n != name)
        return ()


RESULTS["linear_si"] = PhysicalSweepResult
