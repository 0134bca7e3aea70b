"""Every result exports to xarray (issue 15): values equal the fields, dims, coords, units, attrs.

Each converter's Dataset is checked against the result it came from: every
field equal exactly, on the named dimensions, with ``units`` and ``long_name``
on every variable and coordinate, the inputs as netCDF-safe attributes, and
lossless ``to_zarr``/``open_zarr``, ``to_netcdf`` (SciPy engine) and
``to_dataframe`` round trips.
"""

from __future__ import annotations

import numbers
import sys

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxsusp
import jaxsusp.optimise as opt
from jaxsusp import _xarray, criteria, optimise
from jaxsusp.nonlinear import (
    FrequencyResponse,
    Orifice,
    frequency_response,
    linear_frequency_response,
)
from jaxsusp.optimise.hardware_design import design_hardware

xr = pytest.importorskip("xarray")
pytest.importorskip("zarr")

CAR = jaxsusp.QuarterCar.paper_table1()
Z = np.array([[0.005], [0.01]])
F = np.array([1.0, 2.0, 3.0])


@pytest.fixture(scope="module")
def front():
    return opt.pareto_front(0.15, 0.2, n=8)


def _check_described(ds):
    """units and long_name on every variable and coordinate; attrs of netCDF-safe types."""
    for name, var in {**ds.data_vars, **ds.coords}.items():
        assert isinstance(var.attrs.get("units"), str) and var.attrs["units"], name
        assert isinstance(var.attrs.get("long_name"), str) and var.attrs["long_name"], name
    for key, value in ds.attrs.items():
        ok = isinstance(value, (str, numbers.Number)) and not isinstance(value, bool)
        ok = ok or (isinstance(value, list) and all(isinstance(v, numbers.Number) for v in value))
        assert ok, (key, value)


def _round_trips(ds, tmp_path, name):
    """Lossless to_zarr/open_zarr, and to_netcdf (SciPy, netCDF3) equal in values and attrs."""
    ds.to_zarr(tmp_path / f"{name}.zarr", mode="w", consolidated=False)
    back = xr.open_zarr(tmp_path / f"{name}.zarr", consolidated=False).load()
    xr.testing.assert_identical(ds, back)
    for var in ds.variables:
        assert back[var].dtype == ds[var].dtype, var
    ds.to_netcdf(tmp_path / f"{name}.nc", engine="scipy")
    with xr.open_dataset(tmp_path / f"{name}.nc", engine="scipy") as nc:
        xr.testing.assert_equal(ds, nc.load())
        assert nc.attrs.keys() == ds.attrs.keys()
        for key, value in ds.attrs.items():
            np.testing.assert_array_equal(nc.attrs[key], value, err_msg=key)


def _equal_fields(ds, fields):
    for name, value in fields.items():
        value = np.asarray(value)
        assert ds[name].shape == (value.shape and ds[name].shape), name
        np.testing.assert_array_equal(ds[name].values, np.broadcast_to(value, ds[name].shape))


def _cheap_frequency_response():
    """A 2 x 3 `FrequencyResponse` built by the solver's own result rule from made-up harmonics."""
    X = np.array([[1.5 - 0.2j, 0.3 + 1.0j, -0.1 + 0.05j], [1.2 - 0.1j, 0.8 + 0.4j, 0.2 - 0.3j]])
    Xu = 0.5 * X + 0.1
    fails = np.array([[False, False, True], [False, False, False]])
    RES = diffrax.RESULTS
    pick = lambda p: RES.where(p, RES.event_occurred, RES.successful)  # noqa: E731
    result = jax.vmap(jax.vmap(pick))(jnp.asarray(fails))
    periods = jnp.asarray([[3, 4, 12], [3, 3, 5]])
    good = jnp.asarray([[True, True, True], [True, False, True]])
    return FrequencyResponse.from_harmonics(
        X, Xu, converged=~jnp.asarray(fails), periods=periods, result=result, good=good
    )


@pytest.mark.parametrize(
    "solve", [pytest.param(True, marks=pytest.mark.slow), False], ids=["solved", "assembled"]
)
def test_frequency_response_batch_maps_amplitude_and_frequency(tmp_path, solve):
    r = frequency_response(CAR, Orifice(5e-9), Z, F) if solve else _cheap_frequency_response()
    ds = r.to_xarray(
        coords={"amplitude": Z, "frequency": F}, car=CAR, orifice=Orifice(5e-9), method="shooting"
    )
    assert ds.z_s.dims == ("amplitude", "frequency") and ds.z_s.shape == (2, 3)
    np.testing.assert_array_equal(ds.amplitude.values, Z[:, 0])
    np.testing.assert_array_equal(ds.frequency.values, F)
    fields = {k: getattr(r, k) for k in r._fields if k != "result"}
    _equal_fields(ds, fields)
    (codes,) = jax.tree_util.tree_leaves(r.result)  # an item's one leaf: its int codes
    np.testing.assert_array_equal(ds.result.values, np.asarray(codes))
    meanings = ds.result.attrs["flag_meanings"].split()
    flag = dict(zip(meanings, ds.result.attrs["flag_values"]))
    np.testing.assert_array_equal(
        ds.result.values == flag["successful"], np.asarray(r.result == diffrax.RESULTS.successful)
    )
    (code,) = jax.tree_util.tree_leaves(diffrax.RESULTS.event_occurred)
    assert flag["event_occurred"] == int(code)
    assert ds.amplitude.attrs["units"] == "m" and ds.frequency.attrs["units"] == "Hz"
    assert ds.phase_z_s.attrs["units"] == "rad" and ds.z_s.attrs["units"] == "1"
    assert ds.attrs["car_m_s"] == 285.0 and ds.attrs["orifice_C"] == 5e-9
    assert ds.attrs["method"] == "shooting" and ds.attrs["jaxsusp_result"] == "FrequencyResponse"
    _check_described(ds)
    df = ds.to_dataframe()
    assert list(df.index.names) == ["amplitude", "frequency"] and len(df) == 6
    for i, j in np.ndindex(2, 3):
        row = df.loc[(Z[i, 0], F[j])]
        np.testing.assert_array_equal(
            row[["z_s", "travel"]].to_numpy(float), [r.z_s[i, j], r.travel[i, j]]
        )
        assert row["ok"] == r.ok[i, j] and row["periods"] == r.periods[i, j]
    _round_trips(ds, tmp_path, "fr")


def test_linear_response_dims_given_and_inferred(tmp_path):
    R_F = np.array([4e6, 8e6])
    r = linear_frequency_response(CAR, R_F[:, None], F)
    ds = r.to_xarray(coords={"R_F": R_F[:, None], "frequency": F, "amplitude": 0.01})
    assert ds.z_s.dims == ("R_F", "frequency") and ds.amplitude.dims == ()
    _equal_fields(ds, r._asdict())
    named = r.to_xarray(dims=("case", "f"), coords={"frequency": F})
    assert named.z_s.dims == ("case", "f") and named.frequency.dims == ("f",)
    bare = r.to_xarray()
    assert bare.z_s.dims == ("dim_0", "dim_1")
    _check_described(ds)
    _round_trips(ds, tmp_path, "lin")


def test_road_response_comfort_optimum_hardware(tmp_path):
    R_F = np.array([4e6, 8e6, 1.6e7])
    r = criteria.road_response(CAR.design(R_F), CAR, "B", 20.0)
    ds = r.to_xarray(coords={"R_F": R_F, "speed": 20.0}, car=CAR, road_class="B")
    assert ds.acc_rms.dims == ("R_F",) and float(ds.speed) == 20.0
    assert ds.acc_wk_rms.attrs["units"] == "m/s^2" and ds.tyre_force_rms.attrs["units"] == "N"
    assert ds.attrs["road_class"] == "B" and ds.attrs["car_k_t"] == 80000.0
    _equal_fields(ds, r._asdict())
    df = ds.to_dataframe()
    np.testing.assert_array_equal(df["travel_rms"].to_numpy(), np.asarray(r.travel_rms))
    _check_described(ds)
    _round_trips(ds, tmp_path, "road")

    o = optimise.comfort_optimum(CAR, "C", [10.0, 30.0], criterion="travel")
    ds = o.to_xarray(coords={"speed": [10.0, 30.0]}, criterion="travel", road_class="C")
    assert ds.value.attrs["units"] == "m" and ds.eps4.dims == ("speed",)
    assert "unknown" in o.to_xarray().value.attrs["units"]
    _equal_fields(ds, o._asdict())
    _check_described(ds)
    _round_trips(ds, tmp_path, "comfort")

    eps2, eps4 = np.array([1.5, 2.0]), np.array([0.5, 1.0, 2.0])
    hw = jaxsusp.size_hardware(CAR, eps2[:, None], eps4)
    ds = hw.to_xarray(coords={"eps2": eps2[:, None], "eps4": eps4})
    assert ds.V_20.dims == ("eps2", "eps4") and ds.V_20.attrs["units"] == "m^3"
    _equal_fields(ds, hw._asdict())
    _check_described(ds)
    _round_trips(ds, tmp_path, "hw")


def test_hardware_design_on_load(tmp_path):
    loads = [285.0, 400.0]
    d = design_hardware(
        CAR, loads, "C", 20.0, objective="acc_rms", travel_limit=0.014,
        V_20_bounds=(2e-3, 1.5e-2), C_bounds=(1e-9, 1e-7), grid=10, model="tangent", verify=False,
    )  # fmt: skip
    ds = d.to_xarray(coords={"load": loads}, objective="acc_rms", road_class="C", speed=20.0)
    assert ds.travel_rms.dims == ("load",) and ds.V_20.dims == ()
    np.testing.assert_array_equal(ds["load"].values, loads)
    assert ds["load"].attrs["units"] == "kg" and ds.objective.attrs["units"] == "m/s^2"
    scalars = {k: getattr(d, k) for k in ("V_20", "C", "R_F", "objective", "converged")}
    scalars.update(feasible=d.feasible, volume_ratio=d.volume_ratio, plausible=d.plausible)
    _equal_fields(ds, {**scalars, **d.responses._asdict()})
    assert ds.attrs["active"] == ", ".join(d.active) and ds.attrs["message"] == d.message
    assert ds.attrs["on_bound"] == ", ".join(d.on_bound) and ds.attrs["speed"] == 20.0
    df = ds.to_dataframe()
    np.testing.assert_array_equal(df["acc_rms"].to_numpy(), d.responses.acc_rms)
    assert (df["V_20"] == d.V_20).all()
    _check_described(ds)
    _round_trips(ds, tmp_path, "hd")


def test_minima_line_and_pareto_front(front, tmp_path):
    line = front.line
    ds = line.to_xarray(eps1=0.15, eps3=0.2, criterion="ride", r_range=(0.0, 20.0))
    assert ds.identical(_xarray.minima_line_to_xarray(
        line, eps1=0.15, eps3=0.2, criterion="ride", r_range=(0.0, 20.0)))  # fmt: skip
    assert ds.eps4.dims == ("eps2",)
    _equal_fields(ds, line._asdict())
    assert ds.attrs["r_range"] == [0.0, 20.0] and ds.attrs["criterion"] == "ride"
    df = ds.to_dataframe()
    np.testing.assert_array_equal(df.index.to_numpy(), np.asarray(line.eps2))
    np.testing.assert_array_equal(df["U"].to_numpy(), np.asarray(line.U))
    _check_described(ds)
    _round_trips(ds, tmp_path, "line")

    ds = front.to_xarray(eps1=0.15, eps3=0.2, criterion="ride")
    assert ds.identical(
        _xarray.pareto_front_to_xarray(front, eps1=0.15, eps3=0.2, criterion="ride")
    )
    assert ds.U.dims == ("point",) and ds.level.dims == ("point",)
    fields = {k: v for k, v in front._asdict().items() if k not in ("line", "on_bound")}
    fields.update({"line_" + k: v for k, v in line._asdict().items()})
    _equal_fields(ds, fields)
    ob = np.asarray(front.on_bound)
    np.testing.assert_array_equal(ds.on_bound_eps2.values, ob[:, 0])
    np.testing.assert_array_equal(ds.on_bound_eps4.values, ob[:, 1])
    df = ds.to_dataframe()
    assert len(df) == 8
    np.testing.assert_array_equal(df["multiplier"].to_numpy(), np.asarray(front.multiplier))
    _check_described(ds)
    _round_trips(ds, tmp_path, "front")


def test_alternatives_locus_conventional(tmp_path):
    design = jaxsusp.Design(0.15, 5.18, 0.2, 1.8)
    alt = opt.alternatives(design)
    ds = alt.to_xarray(design=design, criterion="ride")
    assert ds.identical(_xarray.alternatives_to_xarray(alt, design=design, criterion="ride"))
    assert ds.U.dims == ("point",) and list(ds.point.values) == [1, 2, 3]
    for i, d in enumerate((alt.design, alt.same_objective, alt.same_Phi)):
        for k in ("eps1", "eps2", "eps3", "eps4"):
            assert ds[k].values[i] == np.asarray(getattr(d, k)), (i, k)
    _equal_fields(ds, {**alt.rms._asdict(), "value": alt.value})
    _equal_fields(ds, {"Phi_improvement": alt.Phi_improvement})
    np.testing.assert_array_equal(ds.converged.values[1:], np.asarray(alt.converged))
    np.testing.assert_array_equal(ds.on_bound_eps4.values[1:], np.asarray(alt.on_bound)[:, 1])
    assert not ds.converged.values[0] and ds.attrs["design_eps2"] == 5.18
    assert ds.Phi_improvement.attrs["units"] == "%"
    _check_described(ds)
    _round_trips(ds, tmp_path, "alt")

    loc = opt.optimum_locus(0.15, [0.1, 0.2])
    ds = loc.to_xarray(eps1=0.15)
    assert ds.identical(_xarray.ride_handling_optimum_to_xarray(loc, eps1=0.15))
    assert ds.eps2.dims == ("eps3",)
    fields = {k: v for k, v in loc._asdict().items() if k != "grad"}
    _equal_fields(ds, fields)
    np.testing.assert_array_equal(ds.grad_gamma.values, np.asarray(loc.grad)[:, 1])
    _check_described(ds)
    _round_trips(ds, tmp_path, "locus")

    c = opt.conventional_optimum(0.15, 0.2)
    ds = c.to_xarray(eps1=0.15, eps3=0.2)
    assert ds.identical(_xarray.conventional_optimum_to_xarray(c, eps1=0.15, eps3=0.2))
    assert ds.xi.dims == ()
    _equal_fields(ds, c._asdict())
    _check_described(ds)
    _round_trips(ds, tmp_path, "conv")


def test_bad_input_and_missing_xarray(monkeypatch):
    r = linear_frequency_response(CAR, 8e6, F)
    with pytest.raises(ValueError, match="coords\\['speed_kmh'\\].*units"):
        r.to_xarray(coords={"speed_kmh": [1.0, 2.0, 3.0]})
    ds = r.to_xarray(coords={"speed_kmh": ([1.0, 2.0, 3.0], "km/h")})
    assert ds.z_s.dims == ("speed_kmh",) and ds.speed_kmh.attrs["units"] == "km/h"
    with pytest.raises(ValueError, match="coords\\['frequency'\\].*broadcast"):
        r.to_xarray(coords={"frequency": [1.0, 2.0]})
    with pytest.raises(ValueError, match="dims must name the 1"):
        r.to_xarray(dims=("a", "b"))
    with pytest.raises(TypeError, match="no xarray converter for tuple"):
        _xarray.to_xarray((1, 2))
    monkeypatch.setitem(sys.modules, "xarray", None)
    with pytest.raises(ImportError, match='pip install "jaxsusp\\[distributed\\]"'):
        r.to_xarray()


def test_random_road_response_paths(tmp_path):
    from jaxsusp.nonlinear.random_road import RandomRoadResponse

    n = 4
    rms = {k: np.float64(0.1 * (i + 1)) for i, k in enumerate(RandomRoadResponse._fields[:10])}
    flags = dict(
        result=np.array([0, 0, 11, 0], dtype=np.int32),
        physical=np.array([True, True, False, True]),
        ok=np.array([True, True, False, True]),
    )
    r = RandomRoadResponse(**rms, **flags, burn_in=2.0, duration=8.0)
    ds = r.to_xarray(road_class="A", speed=1.0, n_paths=n)
    assert ds.identical(_xarray.to_xarray(r, road_class="A", speed=1.0, n_paths=n))
    assert ds.ok.dims == ("path",) and ds.acc_rms.dims == () and ds.burn_in.attrs["units"] == "s"
    assert ds.travel_rms_se.attrs["units"] == "m" and ds.attrs["n_paths"] == n
    _equal_fields(ds, {**rms, **flags, "burn_in": 2.0, "duration": 8.0})
    np.testing.assert_array_equal(ds.to_dataframe()["physical"].to_numpy(), flags["physical"])
    _check_described(ds)
    _round_trips(ds, tmp_path, "random_road")
