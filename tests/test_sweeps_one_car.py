"""One car, everywhere (issue 27): every spec kind and entry point reads the same car description.

Every documented `QuarterCar` field, ``spring_table`` (.csv, .npz, inline) and
``datasheet`` (.csv, .npz, inline) goes through every spec kind that takes a
car (nonlinear, linear in SI units) and the explorer, all by
`jaxsusp.model.parse_car`; the springs are compared with ones built directly by
`AirSpring.from_table` / `from_datasheet`.
"""

import numpy as np
import pytest

from jaxsusp.model import AirSpring, QuarterCar, car_from_mapping, parse_car
from jaxsusp.model.car import FIELDS
from jaxsusp.sweeps import parse_spec
from jaxsusp.sweeps.spec import spec_car

KINDS = {
    "nonlinear": {
        "axes": {"frequency": [1.0, 2.0]},
        "fixed": {"C": 5e-9, "amplitude": 0.01},
        "options": {"model": "nonlinear"},
    },
    "linear_si": {"axes": {"V_20": [0.008, 0.012]}, "fixed": {"C": 5e-9}},
}
VALUES = {  # a value of each documented field other than the Table 1 car's, in its range
    "P_A": 1.013e5,
    "g": 9.80665,
    "n": 1.3,
    "R": 287.0,
    "T_0": 300.0,
    "rho_ANR": 1.2,
    "T_ANR": 290.0,
    "h_0": 0.17,
    "A_0": 0.018,
    "alpha": -0.1,
    "v": 0.017,
    "V_10": 0.003,
    "V_20": 0.010,
    "m_s": 300.0,
    "m_u": 45.0,
    "k_t": 90000.0,
}
H = np.linspace(0.12, 0.21, 10)
AREA = 0.0167 - 0.11 * (H - 0.165) + 0.2 * (H - 0.165) ** 2
VOLUME = 0.0029 + 0.0169 * (H - 0.165)
P = np.array([2e5, 4e5, 6e5])
FORCES = P[:, None] * AREA[None, :] * (1.0 + 0.002 * np.array([[-1.0], [0.5], [1.0]]))


def _spec(kind, car, base_dir=None):
    return parse_spec({**KINDS[kind], "car": car}, base_dir=base_dir)


def test_every_documented_field_is_a_values_table():
    assert set(VALUES) == set(FIELDS), "a documented QuarterCar field has no test value"
    default = QuarterCar()
    for name, value in VALUES.items():
        assert float(getattr(default, name)) != value, name


@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.parametrize("name", list(VALUES))
def test_every_documented_field_through_every_spec_kind(kind, name):
    spec = _spec(kind, {name: VALUES[name]})
    car = spec_car(spec)
    assert float(getattr(car, name)) == pytest.approx(VALUES[name], rel=1e-12, abs=0.0)
    assert spec.source["car"] == {name: VALUES[name]}
    if name == "V_20" and "V_20" not in spec.axes:
        assert spec.fixed["V_20"] == VALUES["V_20"]  # the car's reservoir is the default
    # All the fields at once, and the explorer's reader: the same car.
    if name == "k_t":
        every = {k: v for k, v in VALUES.items()}
        all_car = spec_car(_spec(kind, every))
        explorer = _explorer_car(every)
        for k in VALUES:
            want = VALUES[k]
            assert float(getattr(all_car, k)) == pytest.approx(want, rel=1e-12), k
            if k != "V_20":
                assert float(getattr(explorer, k)) == pytest.approx(want, rel=1e-12), k


def _explorer_car(car):
    from jaxsusp.views.explorer import physical_mode

    return physical_mode(car, 0.012, 5e-9).car


def _files(tmp_path):
    """The spring as a table and as a datasheet, each as .csv and .npz."""
    rows = "\n".join(",".join(repr(float(x)) for x in row) for row in zip(H, AREA, VOLUME))
    (tmp_path / "table.csv").write_text("height [m],area (m^2),volume [m^3]\n" + rows + "\n")
    np.savez(tmp_path / "table.npz", height=H, area=AREA, volume=VOLUME)
    head = "height [m],volume [m^3]," + ",".join(f"F@{p / 1e5:g} bar" for p in P)
    lines = [
        ",".join(repr(float(x)) for x in (h, v, *FORCES[:, j]))
        for j, (h, v) in enumerate(zip(H, VOLUME))
    ]
    (tmp_path / "sheet.csv").write_text(head + "\n" + "\n".join(lines) + "\n")
    np.savez(tmp_path / "sheet.npz", height=H, gauge_pressures=P, forces=FORCES, volume=VOLUME)


TABLE = {"height": H, "area": AREA, "volume": VOLUME}
SHEET = {"height": H, "gauge_pressures": P, "forces": FORCES, "volume": VOLUME}


@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.parametrize(
    "key, value",
    [
        ("spring_table", "table.csv"),
        ("spring_table", "table.npz"),
        ("spring_table", TABLE),
        ("datasheet", "sheet.csv"),
        ("datasheet", "sheet.npz"),
        ("datasheet", SHEET),
    ],
)
def test_spring_tables_and_datasheets_through_every_spec_kind(tmp_path, kind, key, value):
    _files(tmp_path)
    if key == "spring_table":
        want = AirSpring.from_table(H, AREA, VOLUME)
    else:
        want = AirSpring.from_datasheet(H, P, FORCES, VOLUME)
    spec = _spec(kind, {key: value, "m_u": 45.0}, base_dir=tmp_path)
    car = spec_car(spec)
    h = np.linspace(0.125, 0.205, 7)
    np.testing.assert_allclose(np.asarray(car.area(h)), np.asarray(want.area(h)), rtol=1e-13)
    np.testing.assert_allclose(np.asarray(car.volume(h)), np.asarray(want.volume(h)), rtol=1e-13)
    assert float(car.m_u) == 45.0
    assert (
        spec.source["car"][key]["sha256"]
        == parse_car({key: SHEET if key == "datasheet" else TABLE}).source[key]["sha256"]
    )
    # The same description through the explorer's reader and the public parser.
    d = parse_car({key: value}, base_dir=tmp_path)
    np.testing.assert_allclose(np.asarray(d.car.area(h)), np.asarray(want.area(h)), rtol=1e-13)
    # The digest covers the spring's values: another table, another spec.
    other = {
        k: (np.asarray(v) * 1.01 if k in ("area", "forces") else v)
        for k, v in (TABLE if key == "spring_table" else SHEET).items()
    }
    assert _spec(kind, {key: other, "m_u": 45.0}).digest != spec.digest


def test_the_explorer_takes_a_spring_table():
    from jaxsusp.views.explorer import physical_mode

    p = physical_mode({"spring_table": TABLE}, 0.012, 5e-9)
    assert float(p.car.A_0) == pytest.approx(
        float(AirSpring.from_table(H, AREA, VOLUME).area(0.165)), rel=1e-13
    )


@pytest.mark.parametrize("kind", list(KINDS))
@pytest.mark.parametrize(
    "car, match",
    [
        ({"spring": "myspring.csv"}, r"car\.spring: give the spring as spring_table"),
        ({"spring_table": TABLE, "A_0": 0.018}, r"car: spring_table gives the spring, so A_0"),
        ({"spring_table": TABLE, "datasheet": SHEET}, r"one of spring_table and datasheet"),
        (
            {"wheelbase": 2.7},
            r"car\.wheelbase: unknown QuarterCar field; allowed: .*A_0.*datasheet",
        ),
        ({"m_s": "heavy"}, r"car\.m_s must be a number"),
        ({"m_s": -1.0}, r"car: .*m_s"),
        (
            {"datasheet": {"height": H, "volume": VOLUME}},
            r"car\.datasheet: .*lacks gauge_pressures, forces",
        ),
        ({"spring_table": "nope.csv"}, r"car\.spring_table: no such file"),
    ],
)
def test_bad_cars_name_the_key_in_every_spec_kind(kind, car, match):
    with pytest.raises(ValueError, match=match):
        _spec(kind, car)


def test_a_datasheet_csv_with_unknown_pressure_unit_is_refused(tmp_path):
    (tmp_path / "s.csv").write_text(
        "height,volume,F@3 psi\n" + "\n".join(f"{h},{v},100" for h, v in zip(H, VOLUME))
    )
    with pytest.raises(
        ValueError, match=r"unknown pressure unit 'psi'; allowed: Pa, kPa, MPa, bar"
    ):
        car_from_mapping({"datasheet": "s.csv"}, base_dir=tmp_path)


def test_a_linear_eps_spec_still_refuses_a_car():
    with pytest.raises(ValueError, match=r"needs options.model"):
        parse_spec(
            {
                "axes": {"eps4": [1.0]},
                "fixed": {"eps1": 0.15, "eps2": 3.0, "eps3": 0.2},
                "car": {"m_s": 300.0},
            }
        )


@pytest.mark.slow
def test_a_nonlinear_sweep_runs_on_the_tabulated_car(tmp_path):
    """The sweep's responses are those of `frequency_response` on a car built directly."""
    from jaxsusp.nonlinear import Orifice, frequency_response
    from jaxsusp.sweeps import sweep

    _files(tmp_path)
    r = sweep(
        {"frequency": [1.5]},
        {"C": 5e-9, "amplitude": 0.005},
        model="nonlinear",
        car={"spring_table": str(tmp_path / "table.csv"), "m_s": 300.0},
        options={"tol": 1e-3, "max_periods": 30},
        progress=False,
    )
    car = QuarterCar(m_s=300.0, spring=AirSpring.from_table(H, AREA, VOLUME))
    ref = frequency_response(
        car, Orifice(5e-9, 0.3), 0.005, np.array([1.5]), tol=1e-3, max_periods=30
    )
    np.testing.assert_allclose(r.z_s, np.asarray(ref.z_s), rtol=1e-9)
    assert bool(r.converged[0]) == bool(np.asarray(ref.converged)[0])
