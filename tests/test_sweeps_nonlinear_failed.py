"""Issue 27's "30 mm at 12 Hz": a failed nonlinear case is NaN in every value field, from
`frequency_response` and through a ``model = "nonlinear"`` sweep with the user's own car.

The car is the datasheet car of docs/design.md (350 kg, 45 kg, k_t = 2.5e5 N/m: its wheel
hop is at 11.9 Hz). At 30 mm and 12 Hz no periodic state is found inside the spring's
table (the solve fails); before 0.2.0's status convention that case reported ``ok=0``
with z_s = 0.16-0.38 (measured on the tree of commit d392ca3), a number that meant
nothing. At 3 mm the same car has a periodic state, which must stay finite.
"""

import numpy as np
import pytest

from jaxsusp import Status
from jaxsusp.model import car_from_mapping
from jaxsusp.nonlinear import FrequencyResponse, Orifice, frequency_response
from jaxsusp.sweeps import sweep

HEIGHT = np.linspace(0.10, 0.22, 13)
GAUGE = np.array([3e5, 5e5, 7e5])
D = HEIGHT - 0.16
SHEET = {
    "height": HEIGHT,
    "gauge_pressures": GAUGE,
    "forces": np.round(GAUGE[:, None] * (0.0170 - 0.090 * D + 0.6 * D**2 - 4.0 * D**3), -1),
    "volume": 0.0030 + 0.0172 * D + 0.02 * D**2,
}
CAR = {"datasheet": SHEET, "h_0": 0.16, "m_s": 350.0, "m_u": 45.0, "k_t": 2.5e5}
VALUES = FrequencyResponse._fields[:8]  # the ratios and their phases


@pytest.mark.slow  # a tabulated-spring car compiles its own periodic programs (454 s here)
def test_the_30_mm_12_hz_case_is_nan_in_a_nonlinear_sweep_and_in_frequency_response():
    r = sweep(
        {"amplitude": [0.003, 0.03]},
        {"C": 2e-8, "frequency": 12.0},
        model="nonlinear",
        car=CAR,
        progress=False,
    )
    for name in ("z_s", "z_u", "travel", "tyre_force"):
        v = np.asarray(getattr(r, name))
        assert np.isfinite(v[0]) and np.isnan(v[1]), (name, v)
    np.testing.assert_array_equal(np.asarray(r.converged, bool), [True, False])
    np.testing.assert_array_equal(np.asarray(r.status), [Status.OK, Status.FAILED])

    car = car_from_mapping(CAR)
    fr = frequency_response(car, Orifice(2e-8), np.array([0.003, 0.03]), 12.0)
    np.testing.assert_array_equal(np.asarray(fr.status), [Status.OK, Status.FAILED])
    np.testing.assert_array_equal(np.asarray(fr.ok), [True, False])
    for name in VALUES:
        v = np.asarray(getattr(fr, name))
        assert np.isfinite(v[0]) and np.isnan(v[1]), (name, v)
    # the sweep's values are the direct call's
    np.testing.assert_allclose(np.asarray(r.z_s)[0], np.asarray(fr.z_s)[0], rtol=1e-3)
