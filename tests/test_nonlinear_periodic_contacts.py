"""frequency_response with contacts= (end stops, tyre lift-off) against simulate.

The periodic state found with the stops engaged has the first harmonic that `simulate`
(same contacts, Dopri8 at tight tolerances) settles to after many periods, computed
here by trapezoid quadrature over its last period; the stops are reached.
"""

import numpy as np

import jaxsusp
from jaxsusp import Status
from jaxsusp.nonlinear import Contacts, Orifice, frequency_response, harmonic, simulate

CAR = jaxsusp.QuarterCar.paper_table1()


def test_periodic_state_with_stops_is_simulates_steady_state():
    Z, f, n_per = 0.012, 3.0, 40
    ct = Contacts(unilateral_tyre=True, bump_travel=0.008, rebound_travel=0.008)
    o = Orifice(3e-8)
    fr = frequency_response(CAR, o, Z, f, contacts=ct)
    assert int(fr.status) == Status.OK, (fr.status, fr.periods)
    T = 1.0 / f
    ts = np.linspace((n_per - 1) * T, n_per * T, 801)
    sim = simulate(CAR, o, harmonic(Z, f), n_per * T, ts, contacts=ct, max_steps=400_000)
    assert bool(sim.ok)
    x = np.asarray(sim.z_s - sim.z_u)
    assert np.max(np.abs(x)) > 0.008  # a stop is reached
    w = 2.0 * np.pi * f
    for name, y in (("z_s", sim.z_s), ("z_u", sim.z_u), ("travel", sim.z_s - sim.z_u)):
        h = 2.0 / T * np.trapezoid(np.asarray(y) * np.exp(-1j * w * ts), ts) / Z
        np.testing.assert_allclose(float(getattr(fr, name)), abs(h), rtol=2e-3, err_msg=name)
