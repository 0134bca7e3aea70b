"""One car everywhere (issue 27): `design_hardware` takes the car description of a sweep
spec's ``[car]`` table (`jaxsusp.model.parse_car`) as well as a `QuarterCar`, and refuses a
bad one before any work, naming its key."""

import numpy as np
import pytest

import jaxsusp
from jaxsusp.model import AirSpring
from jaxsusp.optimise import design_hardware

KW = dict(
    objective="acc_rms",
    travel_limit=0.014,
    V_20_bounds=(2e-3, 1.5e-2),
    C_bounds=(1e-9, 1e-7),
    grid=10,
    model="tangent",
    verify=False,
)
H = np.linspace(0.12, 0.21, 10)
AREA = 0.0167 - 0.11 * (H - 0.165) + 0.2 * (H - 0.165) ** 2
VOLUME = 0.0029 + 0.0169 * (H - 0.165)


@pytest.mark.parametrize(
    "car, match",
    [
        ({"m_s": -300.0}, r"car: QuarterCar\.m_s"),
        ({"spring": "mine.csv"}, r"car\.spring: give the spring as spring_table"),
        ({"m_ss": 300.0}, r"car\.m_ss: unknown QuarterCar field; allowed: .*spring_table"),
        ({"spring_table": "no_such_file.csv"}, r"car\.spring_table: no such file"),
        ("car.toml", r"car must be a QuarterCar or a car description"),
    ],
)
def test_a_bad_car_description_is_refused_naming_its_key(car, match):
    with pytest.raises(ValueError, match=match):
        design_hardware(car, [285.0, 400.0], "C", 20.0, **KW)


@pytest.mark.slow
def test_a_car_description_designs_as_its_quarter_car(tmp_path):
    table = tmp_path / "spring.csv"
    rows = "\n".join(",".join(repr(float(x)) for x in r) for r in zip(H, AREA, VOLUME))
    table.write_text("height [m], area [m2], volume [m3]\n" + rows + "\n")
    car = jaxsusp.QuarterCar(m_s=300.0, k_t=90000.0, spring=AirSpring.from_table(H, AREA, VOLUME))
    direct = design_hardware(car, [285.0, 400.0], "C", 20.0, **KW)
    described = design_hardware(
        {"m_s": 300.0, "k_t": 90000.0, "spring_table": str(table)}, [285.0, 400.0], "C", 20.0, **KW
    )
    assert direct.converged and described.converged
    assert (described.V_20, described.C, described.status) == (direct.V_20, direct.C, direct.status)
    np.testing.assert_array_equal(described.responses.travel_rms, direct.responses.travel_rms)
