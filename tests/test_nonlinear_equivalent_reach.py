"""The stop and table flags of `jaxsusp.nonlinear.equivalent_road_response` on a datasheet
spring (issue 26: the SDE left the table where ``mean + 3 std`` did not reach it).

The table's ends are the heights given to `AirSpring.from_datasheet` (here 0.10 and
0.22 m about h_0 = 0.16 m: 60 mm each way); the band is computed again here from the
returned mean and standard deviation of the travel.
"""

import math

import numpy as np
import pytest

import jaxsusp
from jaxsusp.model.spring import AirSpring
from jaxsusp.nonlinear import Contacts, Orifice, equivalent_road_response

HEIGHTS = np.linspace(0.10, 0.22, 13)
H_0 = 0.16


def datasheet_car(m_s, V_20):
    """Notebook 07's rolling-lobe spring (forces at 3, 5, 7 bar gauge), levelled at m_s."""
    gauge = np.array([3e5, 5e5, 7e5])
    d = HEIGHTS - H_0
    forces = np.round(gauge[:, None] * (0.0170 - 0.090 * d + 0.6 * d**2 - 4.0 * d**3), -1)
    spring = AirSpring.from_datasheet(HEIGHTS, gauge, forces, 0.0030 + 0.0172 * d + 0.02 * d**2)
    return jaxsusp.QuarterCar(spring=spring, h_0=H_0, m_s=m_s, m_u=45.0, k_t=2.5e5, V_20=V_20)


def _band(r):
    mu = float(r.mean_travel)
    return mu, math.sqrt(float(r.travel_rms) ** 2 - mu**2)


@pytest.mark.slow  # 47 s with an empty cache (the tabulated spring's programs); the
# default suite checks the same flags on the Table 1 car in test_nonlinear_equivalent.py
def test_band_against_the_table_ends_and_the_stops():
    """The issue's unflagged case (350 kg, 8 L, class C at 10 m/s, C = 3e-8): the flag is
    the band mean +- k std against the nearer of the stop and the table end, on both
    sides, with the mean offset; it switches where the band crosses 60 mm."""
    pytest.importorskip("interpax")
    car = datasheet_car(350.0, 0.008)
    r = equivalent_road_response(car, Orifice(3e-8), "C", 10.0)
    assert bool(r.converged)
    mu, std = _band(r)
    assert mu > 0  # rides high: the rebound end (h = 0.22 m) is the nearer
    up, down = HEIGHTS[-1] - H_0, H_0 - HEIGHTS[0]
    k_edge = min((up - mu) / std, (down + mu) / std)  # where the band first reaches an end
    assert 2.5 < k_edge < 4.0
    for k in (k_edge - 0.02, k_edge + 0.02):
        rk = equivalent_road_response(car, Orifice(3e-8), "C", 10.0, k_sigma=k)
        assert bool(rk.stops_within_reach) == (k > k_edge), k
    # A stop nearer than the table's end: it is the one that counts, with the mean.
    stop = 0.8 * (mu + 3 * std)
    rs = equivalent_road_response(
        car, Orifice(3e-8), "C", 10.0, contacts=Contacts(bump_travel=0.1, rebound_travel=stop)
    )
    assert bool(rs.stops_within_reach)
    assert bool(r.stops_within_reach) == (k_edge <= 3.0)
    # How often a drive reaches the table (Rice): that band edge is a few std out, and
    # the travel gets there often. Over the SDE's 40 s paths (11 of 12 left the table):
    assert float(r.reach_rate) * 40.0 > 1.0
    calm = equivalent_road_response(car, Orifice(3e-8), "A", 10.0)
    assert not bool(calm.stops_within_reach) and float(calm.reach_rate) * 3600.0 < 1e-3
