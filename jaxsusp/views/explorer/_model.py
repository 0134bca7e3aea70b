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
from ...model import Design, QuarterCar, car_from_mapping, orifice_resistance, size_hardware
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


class Physical(NamedTuple):
    """A car, a reservoir and an orifice, and the design they make (SI units, docs/model.md §1-§3)."""

    car: QuarterCar
    V_20: float
    """Reservoir volume, m³."""
    C: float
    """ISO 6358 sonic conductance, m³/(s Pa)."""
    R_F: float
    """Linear orifice resistance (paper eq. 21), Pa/(kg/s)."""
    design: Design


def physical(car_fields: Mapping[str, float], V_20: float, C: float) -> Physical:
    """The design of a car with reservoir V_20 (m³) and conductance C.

    ``car_fields`` is a car description, as every entry point takes it
    (`jaxsusp.model.parse_car`: QuarterCar fields, a spring table or a datasheet).

    Raises
    ------
    ValueError
        From `jaxsusp.model.parse_car` or `orifice_resistance`, naming the field out of range.

    Examples
    --------
    >>> p = physical({}, 0.012, 5e-9)
    >>> round(p.R_F)
    8000000
    """
    car = car_from_mapping({**dict(car_fields), "V_20": float(V_20)})
    R_F = float(orifice_resistance(float(C)))
    d = car.design(R_F)
    return Physical(car, float(V_20), float(C), R_F, as_design(**fields_of(d)))


def hardware_for(car: QuarterCar, design: Design) -> tuple[float, float] | None:
    """(V_20 in m³, C in m³/(s Pa)) that give ``car`` the design's eps2 and eps4, if reachable."""
    try:
        hw = size_hardware(car, design.eps2, design.eps4)
    except ValueError:
        return None
    return float(hw.V_20), float(hw.C)
