"""frequency_response with contacts= (end stops, tyre lift-off) against simulate.

The periodic state found with a stop engaged has the first harmonic that `simulate`
(same contacts, Dopri8 at tight tolerances) settles to, computed here by trapezoid
quadrature over each of its last periods (their mean: a slow mode still rings). With
stops the response can also be irregular (no stable periodic state: at 3 Hz, 12 mm on
8 mm stops, simulate's harmonic wanders from 0.36 to 0.83), so this is a settled case.
"""

import numpy as np

import jaxsusp
from jaxsusp import Status
from jaxsusp.nonlinear import Contacts, Orifice, frequency_response, harmonic, simulate

CAR = jaxsusp.QuarterCar.paper_table1()


def test_periodic_state_with_stops_is_simulates_steady_state():
    Z, f, n_per, m = 0.02, 1.0, 50, 200
    ct = Contacts(unilateral_tyre=True, bump_travel=0.005, rebound_travel=0.005)
    o = Orifice(5e-9)
    fr = frequency_response(CAR, o, Z, f, contacts=ct)
    assert int(fr.status) == Status.OK, (fr.status, fr.periods)
    T = 1.0 / f
    ts = np.linspace(0.0, n_per * T, n_per * m + 1)
    sim = simulate(CAR, o, harmonic(Z, f), n_per * T, ts, contacts=ct, max_steps=400_000)
    assert bool(sim.ok)
    x = np.asarray(sim.z_s - sim.z_u)
    assert np.max(np.abs(x[-m:])) > 0.0055  # the stops are reached
    w = 2.0 * np.pi * f
    for name, y in (("z_s", sim.z_s), ("travel", sim.z_s - sim.z_u)):
        y = np.asarray(y)
        h = [
            abs(2.0 / T * np.trapezoid(y[k * m : (k + 1) * m + 1] * np.exp(-1j * w * ts[k * m : (k + 1) * m + 1]), ts[k * m : (k + 1) * m + 1]) / Z)
            for k in range(n_per - 10, n_per)
        ]  # fmt: skip
        np.testing.assert_allclose(float(getattr(fr, name)), np.mean(h), rtol=3e-3, err_msg=name)
