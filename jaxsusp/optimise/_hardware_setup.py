"""The setting of one `design_hardware` call (private): its inputs checked, the road
cases, and the names of its (load, road case) pairs.

A setting holds the car, the loads (K,) and the road cases (N,) of a call; every
per-pair array is flat over the K N pairs, load-major (``p = k N + j``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ..criteria.road import ROAD_CLASSES, RoadResponse
from ..model.car import QuarterCar


def _nonlinear():
    """`jaxsusp.nonlinear`, loaded on first use (it imports diffrax; `import jaxsusp` does not)."""
    from .. import nonlinear

    return nonlinear


MODELS = ("equivalent", "tangent")
"""The models `design_hardware` designs on (``model=``)."""

_FIELDS = RoadResponse._fields
_LIMITS = ("travel_rms", "tyre_load_ratio")


def _road_cases(road_class, speed, roads):
    """The road cases as a tuple of (class, speed), and whether one was given as a pair."""
    if roads is not None and (road_class is not None or speed is not None):
        raise ValueError(
            "give either road_class and speed (one road case) or roads=[(class, speed), ...], "
            "not both"
        )
    if roads is None:
        if road_class is None or speed is None:
            raise ValueError(
                "give road_class and speed (one road case) or roads=[(class, speed), ...]; "
                f"got road_class={road_class!r}, speed={speed!r}"
            )
        roads, single = [(road_class, speed)], True
    else:
        single = False
        try:
            roads = [tuple(c) for c in roads]
        except TypeError:
            roads = None
        if not roads or any(len(c) != 2 for c in roads):
            raise ValueError(
                "roads must be a non-empty list of (ISO 8608 class 'A'..'H', speed m/s > 0) pairs"
            )
    out = []
    for i, (cls, v) in enumerate(roads):
        where = "road_class" if single else f"roads[{i}] class"
        if cls not in ROAD_CLASSES:
            raise ValueError(f"{where} must be one of {', '.join(ROAD_CLASSES)}; got {cls!r}")
        try:
            v = float(v)
        except (TypeError, ValueError):
            v = float("nan")
        if not (np.isfinite(v) and v > 0):
            where = "speed" if single else f"roads[{i}] speed"
            raise ValueError(f"{where} must be finite and > 0 m/s; got {roads[i][1]!r}")
        out.append((cls, v))
    return tuple(out), single


def _check_weights(name, weights, n, what):
    if weights is None:
        return None
    w = np.asarray(weights, dtype=np.float64)
    if w.shape != (n,) or np.any(~np.isfinite(w) | (w < 0)) or not np.sum(w) > 0:
        raise ValueError(
            f"{name} must be one finite value >= 0 per {what} ({n}; not all 0); got {weights!r}"
        )
    return w


def _check_inputs(car, loads, objective, limits, bounds, model, freq, k_se, verify_opts):
    if not isinstance(car, QuarterCar):
        raise ValueError(
            f"car must be a QuarterCar or a car description (a mapping, as parse_car); "
            f"got {type(car).__name__}"
        )
    if objective not in _FIELDS:
        raise ValueError(f"objective must be one of {', '.join(_FIELDS)}; got {objective!r}")
    if model not in MODELS:
        raise ValueError(f"model must be one of {', '.join(map(repr, MODELS))}; got {model!r}")
    if loads.ndim != 1 or loads.size == 0 or not np.all(np.isfinite(loads) & (loads > 0)):
        raise ValueError(f"loads must be sprung masses, kg, finite and > 0; got {loads}")
    for name, lim in limits.items():
        if lim is not None and not (np.isfinite(lim) and lim > 0):
            raise ValueError(f"{name} must be finite and > 0 (or None); got {lim!r}")
    for name, (lo, hi) in bounds.items():
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
            raise ValueError(f"{name} must be a pair (lo, hi) with 0 < lo < hi; got {(lo, hi)}")
    if freq is not None:
        try:
            f_lo, f_hi = (float(x) for x in freq)
        except (TypeError, ValueError):
            f_lo = f_hi = float("nan")
        if not (np.isfinite(f_lo) and np.isfinite(f_hi) and 0 < f_lo < f_hi):
            raise ValueError(
                "body_frequency_bounds must be a pair (f_lo, f_hi) in Hz with "
                f"0 < f_lo < f_hi < inf; got {freq!r}"
            )
    if not (isinstance(k_se, (int, float, np.integer, np.floating)) and not isinstance(k_se, bool)
            and np.isfinite(k_se) and k_se >= 0):  # fmt: skip
        raise ValueError(f"k_se must be a finite number >= 0 (standard errors); got {k_se!r}")
    n_paths, duration, burn_in, dt, rounds = verify_opts
    if isinstance(n_paths, bool) or not isinstance(n_paths, (int, np.integer)) or n_paths < 8:
        raise ValueError(
            f"verify_paths must be an integer >= 8 (the control variate's least); got {n_paths!r}"
        )
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"verify_duration must be finite and > 0 s; got {duration!r}")
    if not (np.isfinite(burn_in) and 0 < burn_in < duration):
        raise ValueError(f"verify_burn_in must lie in (0, verify_duration) s; got {burn_in!r}")
    if dt is not None and not (np.isfinite(dt) and 0 < dt < burn_in):
        raise ValueError(f"verify_dt must lie in (0, verify_burn_in) s; got {dt!r}")
    if isinstance(rounds, bool) or not isinstance(rounds, (int, np.integer)) or rounds < 0:
        raise ValueError(f"max_rounds must be an integer >= 0; got {rounds!r}")


@dataclasses.dataclass
class _Setup:
    """One call's checked inputs: the car, loads (K,), road cases (N,) as equivalent class-A
    speeds ``v_eff`` (N,), objective, model, limits, bounds and grid; ``shape`` is that of the
    responses in the result, ``solver`` the call's `_Solver` (set once it is built)."""

    car: QuarterCar
    loads: np.ndarray
    loads_in: object
    shape: tuple
    cases: tuple
    single: bool
    v_eff: np.ndarray
    objective: str
    model: str
    levelled: bool
    freq: tuple | None
    w: np.ndarray | None
    limits: dict
    bounds: dict
    grid: int
    max_volume_ratio: float
    contacts: object = None


def _index_labels(s):
    K, N = s.loads.size, len(s.cases)
    if s.single:
        return [f"[{k}]" for k in range(K)]
    return [f"[{k}, {j}]" for k in range(K) for j in range(N)]


def _where(s, k, j):
    """Load k on road case j in words: ``350 kg on class B at 20 m/s``."""
    cls, v = s.cases[j]
    return f"{s.loads[k]:g} kg on class {cls} at {v:g} m/s"


def _describe(s, label):
    """A constraint label in words: ``tyre_load_ratio at 350 kg on class B at 20 m/s``."""
    if "[" not in label:
        return label
    name, idx = label.split("[")
    parts = [int(x) for x in idx.rstrip("]").split(",")]
    return f"{name} at {_where(s, parts[0], 0 if len(parts) == 1 else parts[1])}"


def _flat(s, x):
    return np.asarray(x, dtype=float).reshape(s.loads.size * len(s.cases))


def _hardware_of(s, u):
    lo = np.log([s.bounds["V_20_bounds"][0], s.bounds["C_bounds"][0]])
    width = np.log([s.bounds["V_20_bounds"][1], s.bounds["C_bounds"][1]]) - lo
    return tuple(float(x) for x in np.exp(lo + width * np.clip(u, 0.0, 1.0)))
