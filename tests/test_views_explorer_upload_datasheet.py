"""One parser (issue 27): a datasheet or spring table uploaded to the explorer is read as a
sweep spec reads the same file (`jaxsusp.model.spring_from_csv`, `parse_car`), pressure
units included, and a unit slip its reader warns about is shown on the page."""

import numpy as np
import pytest

from jaxsusp.model import AirSpring, parse_car, spring_from_csv
from jaxsusp.views.explorer import Explorer

H = np.linspace(0.12, 0.21, 10)
AREA = 0.0167 - 0.11 * (H - 0.165) + 0.2 * (H - 0.165) ** 2
VOLUME = 0.0029 + 0.0169 * (H - 0.165)
P = np.array([2e5, 4e5, 6e5])  # gauge, Pa
NOISE = 1.0 + 0.002 * np.array([[-1.0], [0.5], [1.0]])
FORCES = P[:, None] * AREA[None, :] * NOISE


def _csv(heads, pressures=P):
    forces = pressures[:, None] * AREA[None, :] * NOISE
    rows = [
        ",".join(repr(float(x)) for x in (h, v, *forces[:, i]))
        for i, (h, v) in enumerate(zip(H, VOLUME))
    ]
    return "height [m],volume [m^3]," + ",".join(heads) + "\n" + "\n".join(rows) + "\n"


def _upload(text, name):
    ex = Explorer({"mode": "physical"})
    ex.controls.upload.filename = name
    ex.controls.upload.value = text.encode()
    assert not ex.error.visible, ex.error.object
    return ex


@pytest.mark.parametrize(
    "heads",
    [
        ["F@2 bar", "F@400 kPa", "F@0.6 MPa"],
        ["F at 2e5 Pa", "F at 4e5 Pa", "F at 6e5 Pa"],
        ["200000", "400000", "600000"],
    ],
)
def test_every_force_header_reads_the_same_gauge_pressures(heads):
    kind, spring = spring_from_csv(_csv(heads), "sheet.csv")
    direct = AirSpring.from_datasheet(H, P, FORCES, VOLUME)
    assert kind == "datasheet"
    h = np.linspace(0.13, 0.2, 7)
    np.testing.assert_allclose(spring.area(h), direct.area(h), rtol=1e-12)
    np.testing.assert_allclose(spring.volume(h), direct.volume(h), rtol=1e-12)


def test_an_uploaded_datasheet_is_the_spec_cars_spring(tmp_path):
    text = _csv(["F@2 bar", "F@400 kPa", "F@0.6 MPa"])
    (tmp_path / "sheet.csv").write_text(text)
    spec_spring = parse_car({"datasheet": "sheet.csv"}, base_dir=tmp_path).car.spring
    ex = _upload(text, "sheet.csv")
    h = np.linspace(0.13, 0.2, 7)
    np.testing.assert_allclose(ex.spring.area(h), spec_spring.area(h), rtol=1e-12)
    np.testing.assert_allclose(ex.spring.volume(h), spec_spring.volume(h), rtol=1e-12)
    # the area the datasheet's forces give: F / p at each pressure (noise of 0.2 % at most)
    np.testing.assert_allclose(ex.spring.area(H[1:-1]), AREA[1:-1], rtol=3e-3)
    assert "uploaded, sheet.csv" in ex.controls.spring_label.object
    assert "Check:" not in ex.controls.spring_label.object


def test_an_uploaded_datasheet_in_absolute_pressures_is_flagged_on_the_page():
    absolute = P + 1e5
    text = _csv([f"F@{p / 1e5:g} bar" for p in absolute])  # forces of P, heads of P + P_A
    ex = _upload(text, "abs.csv")
    label = ex.controls.spring_label.object
    assert "uploaded, abs.csv" in label and "Check:" in label
    assert "look absolute" in label and "gauge pressures p - P_A" in label, label


def test_a_csv_with_neither_area_nor_force_columns_names_what_it_needs():
    with pytest.raises(ValueError, match=r"x\.csv has no force column"):
        spring_from_csv("height,volume\n0.1,0.001\n0.2,0.002\n", "x.csv")
    with pytest.raises(ValueError, match=r"x\.csv is not a text \(CSV\) file"):
        spring_from_csv(b"\xff\xfe\x00", "x.csv")
