"""Unit slips in spring tables and datasheets are caught, naming the likely unit and the fix.

Heights in millimetres or centimetres (a spring taller than 2 m) are refused;
absolute instead of gauge pressures (the forces fit F = p A_e far better once the
atmosphere is subtracted), volumes in litres, areas in cm², forces in kN and
pressures in bar get an `ImplausibleSpringWarning` that says which and how to
fix it; a correct table and datasheet get none.
"""

import warnings

import numpy as np
import pytest

from jaxsusp.model import AirSpring, ImplausibleSpringWarning, parse_car

H = np.linspace(0.12, 0.37, 11)  # m: the spring, 120-370 mm
AREA = 0.0167 - 0.05 * (H - 0.2) + 0.1 * (H - 0.2) ** 2  # m²
VOLUME = 0.0029 + np.cumsum(np.r_[0.0, np.diff(H) * 0.5 * (AREA[1:] + AREA[:-1])])  # dV = A dh
P = np.array([3e5, 5e5, 7e5])  # Pa gauge
# A measured datasheet: forces within 0.5 % of p A_e (a deterministic scatter).
SCATTER = 1.0 + 0.005 * np.sin(np.arange(P.size * H.size)).reshape(P.size, H.size)
FORCES = P[:, None] * AREA[None, :] * SCATTER


def _clean(fn, *args):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return fn(*args)


def test_the_correct_table_and_datasheet_pass_without_warning():
    _clean(AirSpring.from_table, H, AREA, VOLUME)
    s = _clean(AirSpring.from_datasheet, H, P, FORCES, VOLUME)
    assert s.fit.relative_residual < 0.01


@pytest.mark.parametrize("factor, unit", [(1000.0, "millimetres"), (100.0, "centimetres")])
def test_heights_in_mm_or_cm_are_refused_naming_the_unit(factor, unit):
    message = rf"height goes up to {H[-1] * factor:g} m.*look like {unit}.*divide by {factor:g}"
    with pytest.raises(ValueError, match=message):
        AirSpring.from_table(H * factor, AREA, VOLUME)
    with pytest.raises(ValueError, match=message):
        AirSpring.from_datasheet(H * factor, P, FORCES, VOLUME)


def test_absolute_pressures_warn_with_both_residuals():
    absolute = P + 1e5
    with pytest.warns(ImplausibleSpringWarning, match=r"gauge_pressures look absolute") as rec:
        s = AirSpring.from_datasheet(H, absolute, FORCES, VOLUME)
    text = str(rec[0].message)
    assert "P_A = 100000 Pa" in text and "give gauge pressures p - P_A" in text
    # The fit on absolute pressures is poor and its areas are low, as the warning says.
    assert s.fit.relative_residual > 0.02
    assert float(s.area(0.2)) < 0.9 * float(AirSpring.from_table(H, AREA, VOLUME).area(0.2))


def test_volumes_in_litres_and_areas_in_cm2_warn_naming_the_unit():
    with pytest.warns(
        ImplausibleSpringWarning, match=r"volumes .* look like litres: divide by 1000"
    ):
        AirSpring.from_table(H, AREA, VOLUME * 1000.0)
    with pytest.warns(ImplausibleSpringWarning, match=r"areas .* look like cm²: divide by 10000"):
        AirSpring.from_table(H, AREA * 1e4, VOLUME)


def test_forces_in_kn_and_pressures_in_bar_warn_naming_the_unit():
    with pytest.warns(ImplausibleSpringWarning, match=r"forces look like kN, give N"):
        AirSpring.from_datasheet(H, P, FORCES / 1000.0, VOLUME)
    with pytest.warns(ImplausibleSpringWarning, match=r"pressures look like bar or kPa, give Pa"):
        AirSpring.from_datasheet(H, P / 1e5, FORCES, VOLUME)


def test_a_spec_car_with_a_table_in_mm_is_refused_naming_the_key(tmp_path):
    rows = "\n".join(f"{h * 1000:.6g},{a:.8g},{v:.8g}" for h, a, v in zip(H, AREA, VOLUME))
    (tmp_path / "mm.csv").write_text("height,area,volume\n" + rows + "\n")
    with pytest.raises(ValueError, match=r"car\.spring_table \(mm\.csv\): height .*millimetres"):
        parse_car({"spring_table": "mm.csv"}, base_dir=tmp_path)
