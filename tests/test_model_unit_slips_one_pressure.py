"""Absolute pressures in a datasheet of one pressure (issue 27, unit slips): the forces fit
F = p A_e exactly whatever P_A, so the slip shows only in the volume slope, dV_1/dh = A_e
for a bellows; the warning names it and the fix, and the gauge datasheet passes."""

import warnings

import numpy as np
import pytest

from jaxsusp.model import AirSpring, ImplausibleSpringWarning

H = np.linspace(0.12, 0.21, 10)
AREA = 0.0167 - 0.11 * (H - 0.165)
VOLUME = 0.0029 + 0.0169 * (H - 0.165)  # dV/dh = 0.0169 m², about A_e


@pytest.mark.parametrize("gauge", [2e5, 4e5, 6e5])
def test_one_absolute_pressure_warns_and_the_gauge_one_does_not(gauge):
    forces = (gauge * AREA)[None, :]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        spring = AirSpring.from_datasheet(H, np.array([gauge]), forces, VOLUME)
    np.testing.assert_allclose(spring.area(H[1:-1]), AREA[1:-1], rtol=1e-9)
    with pytest.warns(ImplausibleSpringWarning, match=r"may be absolute") as rec:
        low = AirSpring.from_datasheet(H, np.array([gauge + 1e5]), forces, VOLUME)
    assert "give the gauge pressure p - P_A" in str(rec[0].message)
    # what the slip would cost: the area low by the factor (p - P_A) / p
    np.testing.assert_allclose(low.area(H[1:-1]), AREA[1:-1] * gauge / (gauge + 1e5), rtol=1e-9)
