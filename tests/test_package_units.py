"""One table of units (jaxsusp._units.UNITS): every exporter and the car's field table read it."""

import pytest

import jaxsusp
from jaxsusp import criteria
from jaxsusp._units import UNITS, display, unit
from jaxsusp.model.car import FIELDS

pytest.importorskip("xarray")


def test_the_car_fields_take_their_units_from_the_table():
    for name, (_, shown, *_) in FIELDS.items():
        assert shown == display(UNITS[name]), name
    assert FIELDS["rho_ANR"][1] == "kg/m³" and FIELDS["n"][1] == ""


def _units_of(ds):
    return {k: v.attrs["units"] for k, v in {**ds.data_vars, **ds.coords}.items()}


def _agree(ds):
    bad = {k: u for k, u in _units_of(ds).items() if k in UNITS and u != UNITS[k]}
    assert not bad, f"units that disagree with jaxsusp._units.UNITS: {bad}"


def test_result_exports_agree_with_the_table():
    car = jaxsusp.QuarterCar.paper_table1()
    hw = jaxsusp.size_hardware(car, 2.0, 1.0)
    ds = hw.to_xarray()
    _agree(ds)
    assert ds.V_20.attrs["units"] == "m^3" and ds.R_F.attrs["units"] == unit("R_F")
    r = criteria.road_response(car.design(2e6), car, "C", [10.0, 20.0])
    _agree(r.to_xarray(coords={"speed": [10.0, 20.0]}))


def test_sweep_stores_agree_with_the_table():
    r = jaxsusp.sweep(
        {"eps4": [0.5, 1.0]}, {"eps1": 0.15, "eps2": 3.0, "eps3": 0.2}, progress=False
    )
    ds = r.to_xarray()
    _agree(ds)
    assert {ds.U.attrs["units"], ds.eps4.attrs["units"]} == {"1"}
