"""What the explorer computes for one design: curves, criteria, poles, references, hardware.

Everything here is plain Python over the library (no Panel): a `Snapshot` of one
design, the line of minima and the Pareto front for its (eps1, eps3) cached once,
the design moves behind the buttons, and the parsing of URL query parameters.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import NamedTuple

import numpy as np

from ... import optimise
from ...model import (
    Design,
    QuarterCar,
    car_from_mapping,
    orifice_resistance,
    parse_car,
    size_hardware,
    spring_from_csv,
)
from ...model.design import check_design
from . import _program
from ._program import R as R
from ._program import T as T

DEFAULT = Design(0.15, 5.18, 0.2, 1.8)
"""The design shown first: the paper's ride point 1 (its Table 3)."""
N_LINE = 32
"""Points on the cached line of minima and Pareto front."""


class Snapshot(NamedTuple):
    """One design's curves and numbers, as NumPy values (dimensionless, docs/model.md §4-§6)."""

    design: Design
    r: np.ndarray
    """Frequency ratios (–), shape (F,)."""
    curves: dict
    """``mu``, ``u``, ``tau``, ``eta`` on ``r`` (–)."""
    t: np.ndarray
    """Dimensionless times (–), shape (T,)."""
    step: dict
    """``z_s`` and ``holding_force`` after a unit road step (–)."""
    U: float
    Phi: float
    gamma: float
    frequencies: np.ndarray
    """Undamped natural frequencies |s~| of the oscillatory poles (as r, –)."""
    damping: np.ndarray
    """Their damping ratios -Re(s~) / |s~| (–)."""


FIELDS = ("eps1", "eps2", "eps3", "eps4")


def fields_of(design: Design) -> dict[str, float]:
    """``{"eps1": ..., "eps4": ...}`` as Python floats."""
    return {k: float(np.asarray(getattr(design, k))) for k in FIELDS}


def replaced(design: Design, **changes) -> Design:
    """A copy of ``design`` with some fields changed."""
    return Design(**{**fields_of(design), **changes})


def as_design(eps1, eps2, eps3, eps4) -> Design:
    """A checked `Design` of Python floats.

    Raises
    ------
    ValueError
        Naming the first field out of range (eps1, eps3, eps4 > 0; eps2 > 1).

    Examples
    --------
    >>> as_design(0.15, 5.18, 0.2, 1.8).eps2
    5.18
    """
    d = Design(float(eps1), float(eps2), float(eps3), float(eps4))
    for name in FIELDS:
        if not math.isfinite(getattr(d, name)):
            raise ValueError(f"{name} must be a finite number; got {getattr(d, name)!r}")
    check_design(d)  # `rms`'s own check: a ValueError naming the field and its range
    return d


def snapshot(design: Design) -> Snapshot:
    """Transmissibilities, step response, RMS criteria and poles of one design.

    Examples
    --------
    >>> from jaxsusp import rms
    >>> s = snapshot(DEFAULT)
    >>> round(s.U, 4) == round(float(rms(DEFAULT).U), 4)
    True
    """
    check_design(design)
    eps = (np.float64(v) for v in fields_of(design).values())
    out = dict(zip(_program.OUTPUTS, (np.asarray(x) for x in _program.program()(*eps))))
    poles = out["poles"]
    osc = poles[poles.imag > 1e-12]
    w = np.abs(osc)
    return Snapshot(
        design,
        R,
        {k: out[k] for k in ("mu", "u", "tau", "eta")},
        T,
        {k: out[k] for k in ("z_s", "holding_force")},
        float(out["U"]),
        float(out["Phi"]),
        float(out["gamma"]),
        w,
        -osc.real / w,
    )


def _refs_key(eps1, eps3) -> tuple[float, float]:
    return round(float(eps1), 9), round(float(eps3), 9)


class References:
    """The ride line of minima and Pareto front per (eps1, eps3), each computed once.

    Parameters
    ----------
    store : str or Path, optional
        A folder that keeps them between runs, as ``refs-<key>-<eps1>-<eps3>.npz`` under
        the key of the program (`_program.digest`: every jaxsusp source file); default:
        the explorer's folder beside JAX's compilation cache, if one is set.
    """

    def __init__(self, store=None):
        self._cache = {}
        self._store = store

    def _path(self, key) -> Path | None:
        folder = Path(self._store) if self._store is not None else _program.store_dir()
        if folder is None:
            return None
        return folder / f"refs-{_program.digest()}-{key[0]!r}-{key[1]!r}.npz"

    def stored(self, eps1: float, eps3: float):
        """`get`'s result if already computed here or kept on disk, else None (never computes)."""
        key = _refs_key(eps1, eps3)
        path = self._path(key) if key not in self._cache else None
        if path is not None and path.exists():
            try:
                with np.load(path) as z:
                    self._cache[key] = tuple(
                        {"Phi": z[f"{n}_Phi"], "U": z[f"{n}_U"]} for n in ("line", "front")
                    )
            except (OSError, ValueError, KeyError):  # damaged: compute again
                pass
        return self._cache.get(key)

    def get(self, eps1: float, eps3: float):
        """``(line, front)`` as dicts of NumPy arrays ``Phi``, ``U`` (converged points only)."""
        key = _refs_key(eps1, eps3)
        if self.stored(*key) is None:
            e2 = np.geomspace(1.05, 20.0, N_LINE)
            line = optimise.minima_line(key[0], key[1], e2, "ride")
            front = optimise.pareto_front(key[0], key[1], "ride", n=N_LINE)
            self._cache[key] = tuple(
                {
                    "Phi": np.asarray(x.Phi)[np.asarray(x.converged)],
                    "U": np.asarray(x.U)[np.asarray(x.converged)],
                }
                for x in (line, front)
            )
            self._keep(key)
        return self._cache[key]

    def _keep(self, key):
        path = self._path(key)
        if path is None:
            return
        arrays = {f"{n}_{q}": r[q] for n, r in zip(("line", "front"), self._cache[key]) for q in r}
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            for old in path.parent.glob("refs-*.npz"):
                if not old.name.startswith(f"refs-{_program.digest()}-"):
                    old.unlink(missing_ok=True)
            with open(tmp, "wb") as f:
                np.savez(f, **arrays)
            os.replace(tmp, path)
        except OSError:  # a read-only cache: keep them in memory only
            tmp.unlink(missing_ok=True)


def to_line_of_minima(design: Design) -> Design:
    """The design on the ride line of minima at the same eps1, eps2, eps3 (least U over eps4).

    Raises
    ------
    ValueError
        If the minimisation did not converge.
    """
    line = optimise.minima_line(design.eps1, design.eps3, np.array([design.eps2]), "ride")
    if not bool(np.asarray(line.converged)[0]):
        raise ValueError("no minimum of U over eps4 found at this eps2")
    return replaced(design, eps4=float(np.asarray(line.eps4)[0]))


def to_point(design: Design, which: int) -> Design:
    """The paper's alternative 2 (equal U, least Phi) or 3 (equal Phi, least U) of ``design``."""
    alt = optimise.alternatives(design, "ride")
    d = alt.same_objective if which == 2 else alt.same_Phi
    return Design(**fields_of(d))


def parse_query(args: Mapping[str, object], current: Design) -> tuple[Design, str | None]:
    """The design that URL query parameters ``eps1..eps4`` ask for, or ``current`` and why not.

    Parameters
    ----------
    args : mapping of str to str, bytes or a list of them
        Query parameters (Panel's ``session_args`` or a parsed query string);
        missing ones keep ``current``'s value.
    current : Design
        The last valid design.

    Returns
    -------
    (Design, str or None)
        The new design and ``None``, or ``current`` and an error message.

    Examples
    --------
    >>> parse_query({"eps2": "0.5"}, DEFAULT)[1][:43]
    'eps2 = 0.5 in the URL is not a valid design'
    >>> parse_query({"eps2": "3"}, DEFAULT)
    (Design(eps1=0.15, eps2=3.0, eps3=0.2, eps4=1.8), None)
    """
    values = fields_of(current)
    for name in values:
        if name not in args:
            continue
        raw = args[name]
        raw = raw[-1] if isinstance(raw, list | tuple) else raw
        raw = raw.decode() if isinstance(raw, bytes) else str(raw)
        try:
            values[name] = float(raw)
        except ValueError:
            return current, f"{name} = {raw!r} in the URL is not a number"
    try:
        return as_design(**values), None
    except ValueError as err:
        bad = [f"{k} = {values[k]:g}" for k in values if values[k] != fields_of(current)[k]]
        return current, f"{', '.join(bad) or 'the design'} in the URL is not a valid design: {err}"


class PhysicalMode(NamedTuple):
    """A car, a reservoir and an orifice, and the design they make (SI units, docs/model.md §1-§3)."""

    car: QuarterCar
    V_20: float
    """Reservoir volume, m³."""
    C: float
    """ISO 6358 sonic conductance, m³/(s Pa)."""
    R_F: float
    """Linear orifice resistance (paper eq. 21), Pa/(kg/s)."""
    design: Design


def physical_mode(
    car_fields: Mapping[str, float], V_20: float, C: float, *, spring=None
) -> PhysicalMode:
    """The design of a car with reservoir V_20 (m³) and conductance C.

    ``car_fields`` is a car description, as every entry point takes it
    (`jaxsusp.model.parse_car`: QuarterCar fields, a spring table or a datasheet).
    ``spring``, an `AirSpring` already built (an uploaded table, `read_spring_csv`),
    replaces the description's spring; the other fields are checked as always.

    Raises
    ------
    ValueError
        From `jaxsusp.model.parse_car` or `orifice_resistance`, naming the field out of range,
        or for a car whose spring has no positive stiffness (an area slope alpha too large).

    Examples
    --------
    >>> p = physical_mode({}, 0.012, 5e-9)
    >>> round(p.R_F)
    8000000
    """
    fields = {**dict(car_fields), "V_20": float(V_20)}
    if spring is None:
        car = car_from_mapping(fields)
    else:
        checked = parse_car({k: v for k, v in fields.items() if k not in SPRING_LAW}).fields
        car = QuarterCar(**checked, spring=spring)
    R_F = float(orifice_resistance(float(C)))
    k_s, k_sv, k_a = (float(np.real(np.asarray(x))) for x in (car.k_s, car.k_sv, car.k_a))
    if not (k_s > 0.0 and k_sv > 0.0):
        raise ValueError(
            f"this car's air spring has no positive stiffness: k_s = {k_s:.4g} N/m, "
            f"k_sv = {k_sv:.4g} N/m, of which the area stiffness -alpha (P_0 - P_A) is "
            f"{k_a:.4g} N/m; check alpha (m, the Table 1 spring's is -0.1138) and A_0"
        )
    d = car.design(R_F)
    return PhysicalMode(car, float(V_20), float(C), R_F, as_design(**fields_of(d)))


def hardware_for(car: QuarterCar, design: Design) -> tuple[float, float] | None:
    """(V_20 in m³, C in m³/(s Pa)) that give ``car`` the design's eps2 and eps4, if reachable."""
    try:
        hw = size_hardware(car, design.eps2, design.eps4)
    except ValueError:
        return None
    return float(hw.V_20), float(hw.C)


# --- The page's whole state, and its URL (issue "the explorer keeps its state") -------------

CAR_DEFAULTS = {
    "P_A": 1.0e5,
    "g": 9.81,
    "n": 1.4,
    "R": 287.05,
    "T_0": 293.15,
    "rho_ANR": 1.185,
    "T_ANR": 293.15,
    "h_0": 0.165,
    "A_0": 0.01667,
    "alpha": -0.1138,
    "v": 0.01686,
    "V_10": 0.00292,
    "m_s": 285.0,
    "m_u": 50.0,
    "k_t": 80000.0,
}
"""The `QuarterCar` keyword fields the URL may carry, and their defaults (the paper's Table 1)."""
SPRING_LAW = ("A_0", "alpha", "v", "V_10")
"""The linear-law fields, which an uploaded spring replaces."""
HARDWARE_DEFAULTS = {"V_20": 0.012, "C": 5e-9}
"""Reservoir volume (m³) and ISO 6358 conductance (m³/(s Pa)) of the paper's car."""
ROAD_DEFAULTS = {"road": "B", "speed": 20.0}
"""ISO 8608 road class and speed (m/s) of the physical equivalents."""
MODES = ("dimensionless", "physical")


class PageState(NamedTuple):
    """Everything the page shows, as the URL carries it (SI units).

    ``spring`` is None for the linear laws, or the name of an uploaded spring file
    (which the URL marks as ``spring=custom`` but cannot carry).
    """

    mode: str
    design: Design
    car: dict
    V_20: float
    C: float
    road: str
    speed: float
    spring: str | None = None


DEFAULT_STATE = PageState(
    "dimensionless", DEFAULT, dict(CAR_DEFAULTS), **HARDWARE_DEFAULTS, **ROAD_DEFAULTS
)


def _arg(args, name):
    raw = args[name]
    raw = raw[-1] if isinstance(raw, list | tuple) else raw
    return raw.decode() if isinstance(raw, bytes) else str(raw)


def parse_state(args: Mapping[str, object], current: PageState = DEFAULT_STATE):
    """The `PageState` that URL query parameters ask for, or ``current`` and why not.

    Parameters
    ----------
    args : mapping of str to str, bytes or a list of them
        ``mode`` (dimensionless or physical); ``eps1..eps4`` (dimensionless mode);
        any `CAR_DEFAULTS` field, ``V_20`` (m³) and ``C`` (m³/(s Pa)); ``road`` (A-H)
        and ``speed`` (m/s); ``spring=custom`` (an uploaded spring, which the URL
        cannot carry) with ``spring_name``. Missing ones keep ``current``'s value; any
        other name (a misspelt one) is refused with a message naming it.

    Returns
    -------
    (PageState, str or None)
        The new state and None, or ``current`` and a message naming what is wrong.
        In the physical mode the design is that of the car and hardware.

    Examples
    --------
    >>> s, err = parse_state({"mode": "physical", "m_s": "400", "V_20": "0.01", "C": "1e-8"})
    >>> s.mode, s.car["m_s"], s.V_20, err
    ('physical', 400.0, 0.01, None)
    >>> parse_state({"mode": "sideways"})[1]
    "mode = 'sideways' in the URL is not one of dimensionless, physical"
    """
    known = ("mode", *FIELDS, *CAR_DEFAULTS, "V_20", "C", "road", "speed", "spring", "spring_name")
    unknown = [str(k) for k in args if k not in known and not str(k).startswith("bokeh-")]
    if unknown:
        return current, (
            f"{unknown[0]} in the URL is not a parameter of the page; it takes "
            f"{', '.join(dict.fromkeys(known))}"
        )
    mode = _arg(args, "mode") if "mode" in args else current.mode
    if mode not in MODES:
        return current, f"mode = {mode!r} in the URL is not one of {', '.join(MODES)}"
    numbers = {}
    for name in (*CAR_DEFAULTS, "V_20", "C", "speed"):
        if name in args:
            raw = _arg(args, name)
            try:
                numbers[name] = float(raw)
            except ValueError:
                return current, f"{name} = {raw!r} in the URL is not a number"
            if not math.isfinite(numbers[name]):
                return current, f"{name} = {raw!r} in the URL is not a finite number"
    road = _arg(args, "road").upper() if "road" in args else current.road
    if road not in "ABCDEFGH" or len(road) != 1:
        return current, f"road = {road!r} in the URL is not an ISO 8608 class A to H"
    speed = numbers.pop("speed", current.speed)
    if not 0 < speed <= 100:
        return current, f"speed = {speed:g} m/s in the URL is not in (0, 100]"
    spring = current.spring
    if "spring" in args:
        kind = _arg(args, "spring")
        if kind not in ("custom", "linear"):
            return current, f"spring = {kind!r} in the URL is not custom or linear"
        spring = (
            None
            if kind == "linear"
            else _arg(args, "spring_name")
            if "spring_name" in args
            else "custom"
        )
    car = {**current.car, **{k: v for k, v in numbers.items() if k in CAR_DEFAULTS}}
    V_20 = numbers.get("V_20", current.V_20)
    C = numbers.get("C", current.C)
    if mode == "physical":
        try:
            design = physical_mode(_car_kwargs(car, None), V_20, C).design
        except ValueError as err:
            return current, f"the car or hardware in the URL is not valid: {err}"
    else:
        design, message = parse_query(args, current.design)
        if message:
            return current, message
    return PageState(mode, design, car, V_20, C, road, speed, spring), None


def _car_kwargs(car: Mapping[str, float], spring_obj):
    """`QuarterCar` keywords of the car fields, on ``spring_obj`` (an AirSpring) when given."""
    if spring_obj is None:
        return dict(car)
    return {k: v for k, v in car.items() if k not in SPRING_LAW}


def state_query(state: PageState) -> dict[str, str]:
    """The URL query parameters of ``state``: the mode, its design, and what differs from default.

    The dimensionless mode carries eps1..eps4; the physical mode V_20 and C (its design
    follows from the car). Both carry the car fields that differ from `CAR_DEFAULTS`
    (exactly, as ``repr``), the road when not the default, and ``spring=custom`` with
    the file's name for an uploaded spring.

    Examples
    --------
    >>> q = state_query(DEFAULT_STATE._replace(mode="physical", car={**CAR_DEFAULTS, "m_s": 400.0}))
    >>> q["mode"], q["m_s"], q["V_20"], "eps1" in q
    ('physical', '400.0', '0.012', False)
    """
    q = {}
    if state.mode == "physical":
        q["mode"] = "physical"
        q["V_20"], q["C"] = repr(float(state.V_20)), repr(float(state.C))
    else:
        q.update({k: repr(v) for k, v in fields_of(state.design).items()})
    for k, default in CAR_DEFAULTS.items():
        v = float(state.car.get(k, default))
        if v != default and not (state.spring is not None and k in SPRING_LAW):
            q[k] = repr(v)
    if (state.road, float(state.speed)) != (ROAD_DEFAULTS["road"], ROAD_DEFAULTS["speed"]):
        q["road"], q["speed"] = state.road, repr(float(state.speed))
    if state.spring is not None:
        q["spring"], q["spring_name"] = "custom", state.spring
    return q


def car_for_design(car: Mapping[str, float], design: Design, spring_obj=None):
    """The car fields and hardware (V_20 m³, C m³/(s Pa)) that realise ``design``, and a note.

    The mass ratio sets m_u = eps1 m_s and the stiffness ratio k_t = k_s / eps3 (k_s
    does not depend on m_u, k_t or the reservoir); `hardware` then sizes the reservoir
    and the orifice for eps2 and eps4 (docs/model.md §2). A reservoir can reach only
    eps2 < k_s / k_a; for a larger eps2 on the linear laws the area slope alpha is made
    shallower, so that k_a is half the largest area stiffness that reaches it, and the
    note says so.

    Returns
    -------
    (dict, float, float, str or None)
        The car fields, V_20, C and a note of what changed beyond m_u, k_t, V_20, C.

    Raises
    ------
    ValueError
        If an uploaded spring cannot reach the design's eps2 with a positive reservoir.

    Examples
    --------
    >>> car, V_20, C, note = car_for_design(CAR_DEFAULTS, Design(0.2, 5.18, 0.3, 1.0))
    >>> p = physical_mode(car, V_20, C)
    >>> [round(float(getattr(p.design, k)), 9) for k in FIELDS], note[:25]
    ([0.2, 5.18, 0.3, 1.0], 'the area slope alpha is -')
    """
    e = fields_of(design)
    fields, note = dict(car), None

    def build(f):
        kw = _car_kwargs(f, spring_obj)
        return QuarterCar(**kw, **({"spring": spring_obj} if spring_obj is not None else {}))

    c = build(fields)
    k_v1, k_a = float(c.k_v1), float(c.k_a)
    if spring_obj is None and k_a > 0 and e["eps2"] >= 0.999 * (1 + k_v1 / k_a):
        k_a = 0.5 * k_v1 / (e["eps2"] - 1)
        fields["alpha"] = -k_a / (float(c.P_0) - fields["P_A"])
        note = (
            f"the area slope alpha is -{abs(fields['alpha']):.4g} m (was {car['alpha']:.4g} m), "
            f"so that a reservoir reaches eps2 = {e['eps2']:.6g}"
        )
        c = build(fields)
    fields["m_u"] = e["eps1"] * fields["m_s"]
    fields["k_t"] = float(c.k_s) / e["eps3"]
    hw = size_hardware(build(fields), e["eps2"], e["eps4"])
    return fields, float(hw.V_20), float(hw.C), note


def physical_state(state: PageState, spring_obj=None) -> PhysicalMode:
    """The `PhysicalMode` car of a state (its car fields, V_20 and C, on ``spring_obj`` if given)."""
    return physical_mode(_car_kwargs(state.car, spring_obj), state.V_20, state.C, spring=spring_obj)


def read_spring_csv(data: bytes, name: str = "upload.csv"):
    """An `AirSpring` from an uploaded CSV: a spring table or a datasheet.

    Read by `jaxsusp.model.spring_from_csv`, the reader of a sweep spec's ``spring_table``
    and ``datasheet`` files, so a file gives the same spring on the page as in a spec.
    A **spring table** has the columns ``height`` (m), ``area`` (m²) and ``volume``
    (m³), read by `AirSpring.from_table`. A **datasheet** has ``height`` (m),
    ``volume`` (m³) and one force column (N) per gauge pressure, its header the
    pressure (``F@3 bar``, ``F@300 kPa``, ``F at 3e5 Pa``, or just ``300000``: Pa unless
    a unit is named), read by `AirSpring.from_datasheet`. A unit may follow a name
    (``height [m]``).

    Raises
    ------
    ValueError
        Naming the file and what is wrong (not UTF-8, no header, a cell that is not a
        number, missing columns, an unknown pressure unit), or from the readers (the
        first offending row, a unit slip).

    Examples
    --------
    >>> csv = "height [m],area [m^2],volume [m^3]\\n" + "\\n".join(
    ...     f"{h},{0.01667 - 0.1138 * (h - 0.165)},{0.00292 + 0.01686 * (h - 0.165)}"
    ...     for h in (0.12, 0.15, 0.18, 0.21))
    >>> type(read_spring_csv(csv.encode(), "s.csv")).__name__
    'TabulatedAirSpring'
    """
    return spring_from_csv(data, name)[1]
