"""Results as `xarray.Dataset`: named dimensions, coordinates, units and the inputs as attributes.

One converter per result type; `to_xarray` picks it by the result's type, and
the result classes use it as their ``to_xarray`` method. Every variable and
coordinate carries ``units`` (``"1"`` when dimensionless, as in the sweep
stores) and ``long_name``; the inputs given as keywords become attributes of
netCDF-safe types only (str, numbers, lists of numbers), so ``to_netcdf``,
``to_zarr`` and ``to_dataframe`` all work. xarray is imported only when a
converter runs: it comes with the ``distributed`` extra.
"""

from __future__ import annotations

import numpy as np

from ._units import UNITS as UNITS
from ._xarray_base import EXTRA as EXTRA
from ._xarray_base import _array, _plain, _split, dataset

_CRITERION_UNITS = {  # a road criterion's unit is that of its RoadResponse field
    "comfort_iso2631": UNITS["acc_wk_rms"],
    "acceleration": UNITS["acc_rms"],
    "travel": UNITS["travel_rms"],
    "tyre_force": UNITS["tyre_force_rms"],
    "tyre_load": UNITS["tyre_load_ratio"],
}

_HARMONICS = {
    "z_s": (
        UNITS["z_s"],
        "sprung-mass first-harmonic amplitude over the road amplitude, |Z_s / Z|",
    ),
    "z_u": (UNITS["z_u"], "wheel first-harmonic amplitude over the road amplitude, |Z_u / Z|"),
    "travel": (
        UNITS["travel"],
        "suspension travel amplitude over the road amplitude, |(Z_s - Z_u) / Z|",
    ),
    "tyre_force": (UNITS["tyre_force"], "dynamic tyre-force amplitude over k_t Z, |1 - Z_u / Z|"),
    "phase_z_s": (UNITS["phase_z_s"], "phase of Z_s / Z against z = Z sin(omega t)"),
    "phase_z_u": (UNITS["phase_z_u"], "phase of Z_u / Z"),
    "phase_travel": (UNITS["phase_travel"], "phase of (Z_s - Z_u) / Z"),
    "phase_tyre_force": (UNITS["phase_tyre_force"], "phase of 1 - Z_u / Z"),
}
_STEADY = {
    **_HARMONICS,
    "converged": ("1", "the periodic-state test passed"),
    "periods": ("1", "periods integrated (shooting: Newton iterations)"),
    "result": ("1", "diffrax result code of the last period (flag_meanings)"),
    "physical": ("1", "no volume, area or pressure became non-positive"),
    "ok": ("1", "successful, physical and converged"),
    "status": ("1", "jaxsusp.Status code (0 ok, 1 max iterations, 4 failed: values NaN)"),
}
_STATUS = (
    "1",
    "jaxsusp.Status code: 0 ok, 1 iteration cap, 2 stalled, 3 infeasible, 4 failed (NaN)",
)
_ROAD = {
    "acc_rms": (UNITS["acc_rms"], "RMS sprung-mass vertical acceleration"),
    "acc_wk_rms": (UNITS["acc_wk_rms"], "RMS sprung-mass acceleration weighted by ISO 2631-1 Wk"),
    "travel_rms": (UNITS["travel_rms"], "RMS suspension travel z_s - z_u"),
    "tyre_force_rms": (UNITS["tyre_force_rms"], "RMS dynamic tyre force k_t (z_r - z_u)"),
    "tyre_load_ratio": (
        UNITS["tyre_load_ratio"],
        "RMS tyre force over the static wheel load (m_s + m_u) g",
    ),
}
_HARDWARE = {
    "V_20": (UNITS["V_20"], "reservoir volume"),
    "R_F": (UNITS["R_F"], "linear orifice resistance"),
    "C": (UNITS["C"], "ISO 6358 sonic conductance"),
    "volume_ratio": ("1", "reservoir-to-spring volume ratio V_20 / V_1(h_0)"),
    "plausible": ("1", "volume_ratio <= the stated max_volume_ratio"),
}
_RMS = {
    "U": (UNITS["U"], "ride criterion (RMS sprung-mass acceleration, dimensionless)"),
    "Phi": (UNITS["Phi"], "wheel-travel criterion (RMS suspension travel, dimensionless)"),
    "gamma": (UNITS["gamma"], "handling criterion (RMS tyre force, dimensionless)"),
}
_LINE = {
    "eps2": (UNITS["eps2"], "stiffness ratio k_s / k_sv"),
    "eps4": (UNITS["eps4"], "dissipation factor of the minimiser"),
    **_RMS,
    "value": ("1", "the criterion minimised"),
    "grad": ("1", "d criterion / d log eps4 at the minimiser"),
    "curvature": ("1", "d^2 criterion / d (log eps4)^2 at the minimiser"),
    "on_bound": ("1", "the least value in eps4_bounds lies on a bound"),
    "converged": (
        "1",
        "an interior minimum with |grad| <= 1e-8 |value| and curvature > 0, or a KKT point "
        "on a bound",
    ),
    "status": _STATUS,
}


frequency_response_to_xarray = _plain("FrequencyResponse", _STEADY)
linear_frequency_response_to_xarray = _plain("LinearFrequencyResponse", _HARMONICS)
road_response_to_xarray = _plain("RoadResponse", _ROAD)
hardware_to_xarray = _plain("HardwareSizing", _HARDWARE)
_comfort = _plain(
    "ComfortOptimum",
    {
        "eps4": (UNITS["eps4"], "optimal dissipation factor"),
        "R_F": (UNITS["R_F"], "orifice resistance that gives eps4 on the car"),
        "value": ("unknown", "the criterion at the optimum"),
        "interior": ("1", "the grid minimum lay inside eps4_range"),
        "converged": ("1", "an interior minimum within xtol, or a KKT point on an end"),
        "on_bound": ("1", "eps4 is an end of eps4_range, the slope pointing out"),
        "log_eps4_error": ("1", "estimated distance to the minimiser in log eps4"),
        "status": _STATUS,
    },
)
conventional_optimum_to_xarray = _plain(
    "ConventionalOptimum",
    {
        "xi": (UNITS["xi"], "damping ratio c / (2 sqrt(k m_s)) of the optimum"),
        **{k: v for k, v in _LINE.items() if k not in ("eps2", "eps4", "curvature")},
        "grad": ("1", "d criterion / d log xi at the optimum"),
        "on_bound": ("1", "the least value in xi_bounds lies on a bound"),
        "converged": ("1", "an interior minimum or a KKT point on a bound"),
    },
)


def comfort_optimum_to_xarray(result, coords=None, dims=None, **inputs):
    """A `ComfortOptimum`; ``value`` has the unit of ``criterion=`` (a `road_criterion` name)."""
    out = _comfort(result, coords, dims, **inputs)
    unit = _CRITERION_UNITS.get(inputs.get("criterion"), "unknown (pass criterion=)")
    out["value"].attrs["units"] = unit
    return out


def hardware_design_to_xarray(design, coords=None, dims=None, **inputs):
    """A `HardwareDesign`: the road responses on ``load`` (kg; the design's loads by default)
    and, with several road cases, ``road`` (``"B 20 m/s"``, with ``road_class`` and ``speed``
    coordinates); the SDE check, when run, as ``nonlinear_<field>`` (and ``_se``)."""
    scalars = ("V_20", "C", "R_F", "objective", "converged", "feasible", "least_travel_rms",
               "least_violation", "status", "verified")  # fmt: skip
    fields = {k: getattr(design, k) for k in scalars + ("volume_ratio", "plausible")}
    fields.update(design.responses._asdict())
    spec_more = {}
    for name in ("R_model", "body_frequency"):
        if getattr(design, name, None) is not None:
            fields[name] = getattr(design, name)
    check = getattr(design, "nonlinear", None)
    if check is not None:
        for k in (*_ROAD, "ok"):
            for suffix in ("", "_se") if k != "ok" else ("",):
                fields[f"nonlinear_{k}{suffix}"] = getattr(check, k + suffix)
                units, long = _ROAD.get(k, ("1", "every SDE path was successful and physical"))
                what = (
                    "standard error of the SDE estimate of " if suffix else "nonlinear car (SDE): "
                )
                spec_more[f"nonlinear_{k}{suffix}"] = (units, what + long)
    unit = _ROAD.get(inputs.get("objective"), ("unknown (pass objective=)",))[0]
    spec = {
        **_HARDWARE,
        **_ROAD,
        **spec_more,
        "objective": (unit, "worst case over loads and cases (or weighted mean) of the objective"),
        "converged": ("1", "status == OK: the KKT conditions held (and the check passed)"),
        "feasible": ("1", "some design in the bounds meets the limits"),
        "least_travel_rms": ("m", "when infeasible: the least worst-case RMS travel; else NaN"),
        "least_violation": ("1", "when infeasible: the least worst-case response / limit - 1"),
        "status": ("1", "jaxsusp.Status code (0 OK, 1 MAX_ITERATIONS, 2 STALLED, 3 INFEASIBLE)"),
        "verified": ("1", "every limit held on the nonlinear car at estimate + k_se SE"),
        "R_model": ("Pa/(kg/s)", "orifice resistance of the model (R_F or equivalent R_eq)"),
        "body_frequency": ("Hz", "damped natural frequency of the body mode in the model"),
    }
    inputs = dict(active=design.active, on_bound=design.on_bound, message=design.message,
                  model=getattr(design, "model", "tangent"), **inputs)  # fmt: skip
    shape = np.shape(_array(design.responses.acc_rms))
    coords = dict(coords or {})
    loads = getattr(design, "loads", ())
    if loads and "load" not in coords and len(shape) >= 1 and shape[0] == len(loads):
        coords["load"] = np.asarray(loads)
    roads = getattr(design, "roads", ())
    defaults = ("load",)
    if len(shape) == 2 and roads and shape[1] == len(roads):
        defaults = ("load", "road")
        coords.setdefault("road", ([f"{c} {v:g} m/s" for c, v in roads], "1"))
        coords.setdefault("road_class", ([c for c, _ in roads], "1"))
        coords.setdefault("speed", np.array([v for _, v in roads]))
    if dims is None:
        dims = defaults[: len(shape)] if len(shape) <= 2 else None
    return dataset("HardwareDesign", fields, spec, shape=shape, coords=coords, dims=dims,
                   defaults=defaults, inputs=inputs)  # fmt: skip


def minima_line_to_xarray(line, coords=None, dims=None, **inputs):
    """A `MinimaLine` on dimension ``eps2`` (its values the coordinate)."""
    fields = line._asdict()
    eps2 = _array(fields.pop("eps2"))
    coords = {"eps2": eps2, **(coords or {})}
    return dataset("MinimaLine", fields, _LINE, shape=eps2.shape, coords=coords, dims=dims,
                   inputs=inputs)  # fmt: skip


def pareto_front_to_xarray(front, coords=None, dims=None, **inputs):
    """A `ParetoFront` on dimension ``point``, ``level`` a coordinate, its line as ``line_*``."""
    fields = front._asdict()
    fields.update({"line_" + k: v for k, v in fields.pop("line")._asdict().items()})
    level = _array(fields.pop("level"))
    _split(fields, "on_bound", ("eps2", "eps4"))
    spec = {"line_" + k: (u, "line of minima: " + n) for k, (u, n) in _LINE.items()}
    spec.update({k: (u, n.replace("minimiser", "optimum")) for k, (u, n) in _LINE.items()})
    spec.update(
        point=("1", "index of the point on the front"),
        level=("1", "level of Phi: the point minimises the criterion subject to Phi <= level"),
        multiplier=("1", "Lagrange multiplier of Phi <= level, -d value / d Phi"),
        on_bound_eps2=("1", "eps2 of the optimum on its bound"),
        on_bound_eps4=("1", "eps4 of the optimum on its bound"),
        converged=("1", "the KKT conditions hold to tolerance"),
    )
    coords = {"point": (np.arange(level.size), "1"), "level": level, **(coords or {})}
    return dataset("ParetoFront", fields, spec, shape=level.shape, coords=coords, dims=dims,
                   defaults=("point",), inputs=inputs)  # fmt: skip


def alternatives_to_xarray(alt, coords=None, dims=None, **inputs):
    """`Alternatives` on dimension ``point`` = 1 (given), 2 (same objective), 3 (same Phi)."""
    designs = (alt.design, alt.same_objective, alt.same_Phi)
    eps = ("eps1", "eps2", "eps3", "eps4")
    fields = {k: np.array([_array(getattr(d, k)) for d in designs]) for k in eps}
    fields.update(alt.rms._asdict(), value=alt.value)
    fields.update(Phi_improvement=alt.Phi_improvement, value_improvement=alt.value_improvement)
    ob, conv = _array(alt.on_bound), _array(alt.converged)
    fields.update(on_bound_eps2=np.r_[False, ob[:, 0]], on_bound_eps4=np.r_[False, ob[:, 1]])
    fields["converged"] = np.r_[False, conv]
    fields["status"] = np.r_[0, _array(alt.status)]
    spec = {k: ("1", f"{k} of the point") for k in eps}
    spec.update(_RMS, value=("1", "the criterion of the point"))
    spec.update(
        point=("1", "the paper's point: 1 given, 2 same criterion and least Phi, 3 same Phi"),
        Phi_improvement=("%", "100 (Phi_1 - Phi_2) / Phi_1"),
        value_improvement=("%", "100 (value_1 - value_3) / value_1"),
        on_bound_eps2=("1", "eps2 of points 2, 3 on its bound (False for point 1, given)"),
        on_bound_eps4=("1", "eps4 of points 2, 3 on its bound (False for point 1, given)"),
        converged=("1", "points 2, 3 meet their KKT conditions (False for point 1, given)"),
        status=("1", _STATUS[1] + " (0 for point 1, given)"),
    )
    coords = {"point": (np.arange(1, 4), "1"), **(coords or {})}
    return dataset("Alternatives", fields, spec, shape=(3,), coords=coords, dims=dims,
                   defaults=("point",), inputs=inputs)  # fmt: skip


def ride_handling_optimum_to_xarray(opt, coords=None, dims=None, **inputs):
    """A `RideHandlingOptimum` on dimension ``eps3`` (its values the coordinate)."""
    fields = opt._asdict()
    eps3 = _array(fields.pop("eps3"))
    _split(fields, "grad", ("U", "gamma"))
    spec = {k: (u, n.replace("minimiser", "crossing")) for k, (u, n) in _LINE.items()}
    spec.update(
        eps3=("1", "stiffness ratio k_s / k_t"),
        grad_U=("1", "dU/dlog eps4 / U at the crossing"),
        grad_gamma=("1", "dgamma/dlog eps4 / gamma at the crossing"),
        n_crossings=("1", "crossings found on the eps2 grid (the least eps2 is returned)"),
        found=("1", "the lines cross inside the bounds"),
        converged=("1", "the crossing lies on both lines"),
    )
    coords = {"eps3": eps3, **(coords or {})}
    return dataset("RideHandlingOptimum", fields, spec, shape=eps3.shape, coords=coords,
                   dims=dims, inputs=inputs)  # fmt: skip


def random_road_response_to_xarray(r, coords=None, dims=None, **inputs):
    """A nonlinear `RandomRoadResponse`: RMS values and errors 0-d, per-path flags on ``path``."""
    spec = {**_ROAD, **{k + "_se": (u, "standard error of " + n) for k, (u, n) in _ROAD.items()}}
    spec.update(
        result=("1", "diffrax result code of the path (flag_meanings)"),
        physical=("1", "no volume, area or pressure became non-positive on the path"),
        ok=("1", "the path succeeded and stayed physical"),
        burn_in=("s", "time discarded at the start of each path"),
        duration=("s", "length of each path"),
        status=("1", "jaxsusp.Status code (0 ok, 4 failed: values NaN)"),
        contact_fraction=("1", "fraction of the window with the tyre on the road"),
        off_ground_time=("s", "time off the ground in the window"),
        stop_fraction=("1", "fraction of the window on a bump or rebound stop"),
        peak_stop_force=("N", "largest end-stop force in the window"),
        variance_reduction=("1", "plain over control-variate variance, least over the fields"),
        control_resistance=("Pa/(kg/s)", "orifice resistance of the linear control car"),
        step_bias=("1", "exact relative RMS bias of the step for the linear car"),
        dt=("s", "integration step"),
    )
    fields = {k: getattr(r, k) for k in r._fields if getattr(r, k) is not None}
    shape = _array(r.ok).shape
    return dataset("RandomRoadResponse", fields, spec, shape=shape, coords=coords, dims=dims,
                   defaults=("path",), inputs=inputs)  # fmt: skip


CONVERTERS = {
    "FrequencyResponse": frequency_response_to_xarray,
    "LinearFrequencyResponse": linear_frequency_response_to_xarray,
    "RoadResponse": road_response_to_xarray,
    "HardwareSizing": hardware_to_xarray,
    "ComfortOptimum": comfort_optimum_to_xarray,
    "ConventionalOptimum": conventional_optimum_to_xarray,
    "HardwareDesign": hardware_design_to_xarray,
    "MinimaLine": minima_line_to_xarray,
    "ParetoFront": pareto_front_to_xarray,
    "Alternatives": alternatives_to_xarray,
    "RideHandlingOptimum": ride_handling_optimum_to_xarray,
    "RandomRoadResponse": random_road_response_to_xarray,
}
"""The converter of each result type, by class name."""


def to_xarray(result, coords=None, dims=None, **inputs):
    """The result as an `xarray.Dataset`: dimensions, coordinates, units, inputs as attributes.

    Every field becomes a variable with ``units`` and ``long_name``; fields with
    a trailing pair (``on_bound`` of a front, ``grad`` of a crossing) become two
    variables ``name_<part>``. Results that hold their own abscissa use it:
    `MinimaLine` on ``eps2``, `RideHandlingOptimum` on ``eps3``, `ParetoFront` on
    ``point`` (``level`` a coordinate), `Alternatives` on ``point`` 1, 2, 3;
    `HardwareDesign` puts its road responses on ``load``. The others (frequency
    and road responses, hardware, comfort optimum) hold only their outputs:
    name their batch axes with ``coords`` (or ``dims``).

    Parameters
    ----------
    result
        A jaxsusp result (`CONVERTERS` lists the types).
    coords : dict, optional
        Coordinates: name -> values broadcasting to the batch shape, or
        ``(values, units)`` for a name not in `UNITS`. One that varies along a
        single axis names that axis (e.g. amplitudes of shape (2, 1) and
        frequencies (3,) give dimensions ``("amplitude", "frequency")``); a
        scalar is a 0-d coordinate.
    dims : sequence of str, optional
        Names of the batch axes (default: from ``coords``, else ``dim_0``, ...).
    **inputs
        The inputs, as attributes: numbers, str, bools (as 0/1), arrays (as lists
        of numbers), tuples of str (joined), objects such as a `QuarterCar`
        (one attribute per field, ``car_m_s``). ``criterion=`` (`ComfortOptimum`)
        and ``objective=`` (`HardwareDesign`) also set the units of ``value``
        and ``objective``.

    Returns
    -------
    xarray.Dataset
        With ``attrs["jaxsusp_result"]`` the type and ``jaxsusp_version``.

    Raises
    ------
    ImportError
        without xarray (the ``distributed`` extra).
    TypeError
        for a type with no converter.
    ValueError
        for a coordinate that does not broadcast to the batch shape, or with
        no units, or ``dims`` of the wrong length.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.nonlinear import linear_frequency_response
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> r = linear_frequency_response(car, 8e6, [1.0, 2.0, 5.0])
    >>> ds = r.to_xarray(coords={"frequency": [1.0, 2.0, 5.0]}, R_F=8e6, car=car)
    >>> ds.z_s.dims, ds.frequency.attrs["units"], ds.attrs["car_m_s"]
    (('frequency',), 'Hz', 285.0)
    """
    kind = type(result).__name__
    if kind not in CONVERTERS:
        raise TypeError(f"no xarray converter for {kind}; known: {', '.join(CONVERTERS)}")
    return CONVERTERS[kind](result, coords, dims, **inputs)
