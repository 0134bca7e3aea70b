"""One description of a car for every entry point: a mapping of `QuarterCar` fields and a spring.

A ``[car]`` table of a sweep spec, the explorer's car inputs and a script's
``dict`` all go through `parse_car` (docs/model.md §11). Its keys are:

- every `FIELDS` name (SI units), e.g. ``m_s = 300.0``, ``A_0 = 0.018``;
- ``spring_table``: the spring's curves, interpolated by `AirSpring.from_table`:
  a ``.csv`` file (header ``height, area, volume``; a header cell may carry a
  unit, ``height [m]``), an ``.npz`` file (arrays ``height``, ``area``,
  ``volume``), or a mapping of those three arrays;
- ``datasheet``: force curves at constant gauge pressures and the volume curve,
  fitted by `AirSpring.from_datasheet`: a ``.csv`` file (header ``height,
  volume, F@P1, F@P2, ...``, one force column (N) per gauge pressure P, in Pa
  unless the cell names ``kPa``, ``MPa`` or ``bar``: ``F@3 bar``; ``F at 3e5 Pa``
  and a bare ``300000`` are read too), an ``.npz``
  file (arrays ``height``, ``gauge_pressures``, ``forces`` of shape (m, n),
  ``volume``), or a mapping of those four arrays.

`spring_from_csv` reads the same ``.csv`` contents without a file (the explorer's
upload). A spring from a table or datasheet replaces the linear laws, so it excludes
``A_0``, ``alpha``, ``v`` and ``V_10``. A relative file name is taken from
``base_dir`` (a spec file's folder), else the working directory.
"""

from __future__ import annotations

import hashlib
import os
import re
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .car import FIELDS, SPRING_VALUES, QuarterCar
from .spring import AirSpring

SPRING_KEYS = {
    "spring_table": ("height", "area", "volume"),
    "datasheet": ("height", "gauge_pressures", "forces", "volume"),
}
"""The keys that give a spring from data, and the arrays each one holds."""

CAR_KEYS = (*FIELDS, *SPRING_KEYS)
"""Every key of a car description."""

_PRESSURE_UNITS = {"pa": 1.0, "kpa": 1e3, "mpa": 1e6, "bar": 1e5}
# A force column's header: F@P, F at P or force@P, or the bare pressure P, with its unit.
_FORCE = re.compile(
    r"^\s*(?:f|force)\s*(?:@|\s+at\s+)\s*([0-9.eE+-]+)\s*([a-z]*)\s*$", re.IGNORECASE
)
_BARE_PRESSURE = re.compile(r"^\s*([+]?[0-9.]+(?:[eE][-+]?[0-9]+)?)\s*([a-z]*)\s*$", re.IGNORECASE)


class CarDescription(NamedTuple):
    """A parsed car description: the car, and what it was built from."""

    car: QuarterCar
    fields: dict[str, float]
    """The `FIELDS` values given, as floats."""
    spring: dict[str, np.ndarray] | None
    """The arrays of ``spring_kind`` (see `SPRING_KEYS`), or None: the linear laws."""
    spring_kind: str | None
    """``"spring_table"``, ``"datasheet"`` or None."""
    source: dict[str, Any]
    """A JSON record: the fields, and the spring's file and the SHA-256 of its arrays."""

    @property
    def mapping(self) -> dict[str, Any]:
        """A mapping that `parse_car` turns into the same car (the arrays inline, no file)."""
        out: dict[str, Any] = dict(self.fields)
        if self.spring_kind is not None:
            out[self.spring_kind] = dict(self.spring)
        return out


def _number(key: str, x) -> float:
    if hasattr(x, "ndim") and getattr(x, "ndim", 1) == 0 and hasattr(x, "item"):
        x = x.item()
    if isinstance(x, bool) or not isinstance(x, int | float | np.integer | np.floating):
        raise ValueError(f"{key} must be a number; got {x!r}")
    return float(x)


def _header_name(cell: str) -> str:
    return cell.strip().split(" ")[0].split("[")[0].split("(")[0].lower()


def _csv_rows(where: str, text: str) -> tuple[list[str], np.ndarray]:
    """The header cells and the rows of numbers of a CSV text; ``where`` names it in errors."""
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise ValueError(f"{where} is empty (a header line and rows expected)")
    header = lines[0].split(",")
    try:
        rows = np.loadtxt(lines[1:], delimiter=",", ndmin=2, dtype=np.float64)
    except ValueError as err:
        raise ValueError(f"{where}: not a table of numbers below its header ({err})") from None
    if rows.size == 0:
        raise ValueError(f"{where} has a header but no rows")
    if rows.shape[1] != len(header):
        raise ValueError(f"{where}: {rows.shape[1]} columns, but {len(header)} header names")
    return header, rows


def _csv_text(where: str, data: bytes) -> str:
    try:
        return data.decode("utf-8-sig")  # a spreadsheet's CSV may start with a byte-order mark
    except UnicodeDecodeError:
        raise ValueError(f"{where} is not a text (CSV) file") from None


def _table_columns(header: list[str], rows: np.ndarray) -> dict[str, np.ndarray]:
    return {_header_name(c): rows[:, i] for i, c in enumerate(header)}


def _datasheet_columns(where: str, header: list[str], rows: np.ndarray) -> dict[str, np.ndarray]:
    cols, pressures, forces = {}, [], []
    for i, cell in enumerate(header):
        m = _FORCE.match(cell) or _BARE_PRESSURE.match(cell)
        if m is None:
            cols[_header_name(cell)] = rows[:, i]
            continue
        unit = m.group(2).lower() or "pa"
        if unit not in _PRESSURE_UNITS:
            raise ValueError(
                f"{where}: column {cell.strip()!r}: unknown pressure unit {m.group(2)!r}; "
                f"allowed: Pa, kPa, MPa, bar"
            )
        try:
            pressures.append(float(m.group(1)) * _PRESSURE_UNITS[unit])
        except ValueError:
            raise ValueError(f"{where}: column {cell.strip()!r}: not F@PRESSURE") from None
        forces.append(rows[:, i])
    if not forces:
        raise ValueError(
            f"{where} has no force column; a datasheet's header is "
            f"height, volume, F@P1, F@P2, ... (one force column per gauge pressure, Pa)"
        )
    return {**cols, "gauge_pressures": np.array(pressures), "forces": np.array(forces)}


def _csv_columns(where: str, kind: str, text: str) -> dict[str, np.ndarray]:
    header, rows = _csv_rows(where, text)
    if kind == "datasheet":
        return _datasheet_columns(where, header, rows)
    return _table_columns(header, rows)


def spring_from_csv(data, name: str = "spring.csv"):
    """The spring of a CSV file's contents: a spring table or a datasheet, read as `parse_car`
    reads a ``spring_table`` or ``datasheet`` ``.csv`` file (the one reader of both).

    A header with an ``area`` column is a spring table (``height, area, volume``: m, m²,
    m³; `AirSpring.from_table`); otherwise a datasheet (``height, volume, F@P1, ...``: one
    force column (N) per gauge pressure, in Pa unless the cell names ``kPa``, ``MPa`` or
    ``bar``, e.g. ``F@3 bar``; `AirSpring.from_datasheet`). A unit may follow a name
    (``height [m]``). This is how the explorer reads an uploaded file.

    Parameters
    ----------
    data : bytes or str
        The file's contents (UTF-8, a byte-order mark allowed).
    name : str
        The file's name, for messages.

    Returns
    -------
    (str, AirSpring)
        ``"spring_table"`` or ``"datasheet"``, and the spring.

    Raises
    ------
    ValueError
        Naming the file and what is wrong: not UTF-8 text, no header or rows, a cell that
        is not a number, missing columns, an unknown pressure unit, or what
        `AirSpring.from_table` / `AirSpring.from_datasheet` refuse (a unit slip among them).

    Examples
    --------
    >>> from jaxsusp.model.car_mapping import spring_from_csv
    >>> csv = "height [m],area [m^2],volume [m^3]\\n" + "\\n".join(
    ...     f"{h},{0.01667 - 0.1138 * (h - 0.165)},{0.00292 + 0.01686 * (h - 0.165)}"
    ...     for h in (0.12, 0.15, 0.18, 0.21))
    >>> kind, spring = spring_from_csv(csv, "s.csv")
    >>> kind, type(spring).__name__
    ('spring_table', 'TabulatedAirSpring')
    """
    text = _csv_text(name, data) if isinstance(data, bytes | bytearray) else data
    if not isinstance(text, str):
        raise TypeError(f"{name}: data must be bytes or str; got {type(data).__name__}")
    header, _ = _csv_rows(name, text)
    kind = "spring_table" if "area" in map(_header_name, header) else "datasheet"
    cols = _csv_columns(name, kind, text)
    missing = [c for c in SPRING_KEYS[kind] if c not in cols]
    if missing:
        raise ValueError(
            f"{name} lacks {', '.join(missing)}: a spring table has the columns height (m), "
            f"area (m²), volume (m³); a datasheet height (m), volume (m³), F@P1, F@P2, ... "
            f"(N, one per gauge pressure)"
        )
    arrays = {c: np.asarray(cols[c], dtype=np.float64) for c in SPRING_KEYS[kind]}
    try:
        return kind, _spring(kind, arrays)
    except ValueError as err:
        raise ValueError(f"{name}: {err}") from err


def _read_file(key: str, kind: str, value, base_dir) -> dict[str, Any]:
    path = Path(value)
    if not path.is_absolute() and base_dir is not None:
        path = Path(base_dir) / path
    if not path.is_file():
        raise ValueError(
            f"{key}: no such file {path} (a relative path is taken from the spec file's folder)"
        )
    suffix = path.suffix.lower()
    if suffix == ".npz":
        try:
            with np.load(path, allow_pickle=False) as f:
                return {k: f[k] for k in f.files}
        except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as err:
            raise ValueError(f"{key}: {path.name} is not a readable .npz archive ({err})") from None
    if suffix != ".csv":
        what = "a spring table" if kind == "spring_table" else "a datasheet"
        raise ValueError(f"{key}: {path.name}: {what} is a .csv or .npz file")
    where = f"{key}: {path.name}"
    return _csv_columns(where, kind, _csv_text(where, path.read_bytes()))


def _arrays(key: str, kind: str, value, base_dir) -> tuple[dict[str, np.ndarray], dict]:
    """The arrays of a ``spring_table`` or ``datasheet`` entry, and its JSON record."""
    names = SPRING_KEYS[kind]
    if isinstance(value, Mapping):
        cols, record = dict(value), {"inline": True}
    elif isinstance(value, str | os.PathLike):
        cols = _read_file(key, kind, value, base_dir)
        record = {"path": os.fspath(value)}
    else:
        raise ValueError(
            f"{key} must be a file name (a .csv or .npz file) or a table of the arrays "
            f"{', '.join(names)}; got {value!r}"
        )
    missing = [c for c in names if c not in cols]
    if missing:
        where = record.get("path", "the table")
        units = {
            "height": "m",
            "area": "m^2",
            "volume": "m^3",
            "gauge_pressures": "Pa",
            "forces": "N",
        }
        raise ValueError(
            f"{key}: {Path(where).name} lacks {', '.join(missing)}; it has the columns "
            + ", ".join(f"{c} ({units[c]})" for c in names)
        )
    arrays = {}
    for c in names:
        try:
            arrays[c] = np.asarray(cols[c], dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"{key}: {c} must be an array of numbers; got {cols[c]!r}") from None
    h = hashlib.sha256()
    for c in names:
        a = np.ascontiguousarray(arrays[c], dtype="<f8")
        h.update(f"|{c} {a.size}|".encode())
        h.update(a.tobytes())
    record["sha256"] = h.hexdigest()
    return arrays, record


def _spring(kind: str, arrays: Mapping[str, np.ndarray]) -> AirSpring:
    if kind == "spring_table":
        return AirSpring.from_table(arrays["height"], arrays["area"], arrays["volume"])
    return AirSpring.from_datasheet(
        arrays["height"], arrays["gauge_pressures"], arrays["forces"], arrays["volume"]
    )


def parse_car(mapping, *, base_dir=None, key: str = "car") -> CarDescription:
    """Validate a car description (see the module doc) and build its `QuarterCar`.

    Parameters
    ----------
    mapping : Mapping
        `FIELDS` values (SI units) and at most one of ``spring_table`` and
        ``datasheet``; missing fields keep the Table 1 car's values.
    base_dir : str or os.PathLike, optional
        Folder of a relative spring file (default: the working directory).
    key : str
        The name of the table in messages (``car`` gives ``car.m_s must be ...``).

    Returns
    -------
    CarDescription
        The car, its fields, the spring's arrays and a JSON record.

    Raises
    ------
    ValueError
        Naming the key: an unknown key, a value that is not a number or out of
        its range (`QuarterCar`), both ``spring_table`` and ``datasheet``, one of
        them with the linear-law values A_0, alpha, v, V_10, a missing or
        malformed file, or a table that `AirSpring.from_table` or
        `AirSpring.from_datasheet` refuses.

    Examples
    --------
    >>> from jaxsusp.model.car_mapping import parse_car
    >>> d = parse_car({"m_s": 300.0, "A_0": 0.018})
    >>> float(d.car.m_s), round(float(d.car.A_0), 6), d.spring_kind
    (300.0, 0.018, None)
    """
    if not isinstance(mapping, Mapping):
        raise ValueError(f"{key} must be a table of QuarterCar fields; got {mapping!r}")
    fields, spring_given = {}, []
    for name, value in mapping.items():
        if name in SPRING_KEYS:
            spring_given.append(name)
        elif name == "spring":
            raise ValueError(
                f'{key}.spring: give the spring as spring_table = "file.csv" (height, area, '
                f'volume) or datasheet = "file.csv" (height, volume, F@P...), or as the linear '
                f"laws A_0, alpha, v, V_10"
            )
        elif not isinstance(name, str) or name not in FIELDS:
            raise ValueError(
                f"{key}.{name}: unknown QuarterCar field; allowed: {', '.join(CAR_KEYS)}"
            )
        else:
            fields[name] = _number(f"{key}.{name}", value)
    if len(spring_given) > 1:
        raise ValueError(f"{key}: give one of spring_table and datasheet, not both")
    kind = spring_given[0] if spring_given else None
    source: dict[str, Any] = dict(fields)
    arrays = spring = None
    if kind is not None:
        laws = [n for n in SPRING_VALUES if n in fields]
        if laws:
            raise ValueError(
                f"{key}: {kind} gives the spring, so {', '.join(laws)} (the linear laws' values "
                f"at h_0) cannot be given too; drop {'them' if len(laws) > 1 else 'it'}"
            )
        arrays, source[kind] = _arrays(f"{key}.{kind}", kind, mapping[kind], base_dir)
        label = source[kind].get("path", "inline")
        try:
            spring = _spring(kind, arrays)
        except ValueError as err:
            raise ValueError(f"{key}.{kind} ({label}): {err}") from err
    try:
        car = QuarterCar(**fields) if spring is None else QuarterCar(**fields, spring=spring)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{key}: {err}") from err
    return CarDescription(car, fields, arrays, kind, source)


def car_from_mapping(mapping, *, base_dir=None) -> QuarterCar:
    """The `QuarterCar` of a car description (`parse_car`'s ``car``).

    Parameters
    ----------
    mapping : Mapping
        As `parse_car`.
    base_dir : str or os.PathLike, optional
        Folder of a relative spring file.

    Returns
    -------
    QuarterCar

    Raises
    ------
    ValueError
        As `parse_car`.

    Examples
    --------
    >>> import numpy as np
    >>> from jaxsusp.model.car_mapping import car_from_mapping
    >>> h = np.linspace(0.12, 0.21, 10)
    >>> table = {"height": h, "area": 0.0167 - 0.11 * (h - 0.165),
    ...          "volume": 0.0029 + 0.0169 * (h - 0.165)}
    >>> round(float(car_from_mapping({"spring_table": table, "m_u": 45.0}).A_0), 6)
    0.0167
    """
    return parse_car(mapping, base_dir=base_dir).car
