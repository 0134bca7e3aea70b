"""The time on a bump or rebound stop, against what must hold whatever the road: it is a
fraction in [0, 1], zero where the stops are never reached (a stop force of zero all the
way), and positive where they are. The shapes of tests/test_nonlinear_road_contacts.py
(three cases, three paths, 4 s): the same compiled program."""

import jax
import numpy as np

import jaxsusp
from jaxsusp.nonlinear import Contacts, Orifice, simulate_road

CAR = jaxsusp.QuarterCar.paper_table1()


def _run(travel, classes=("A", "D", "E"), speeds=(5.0, 20.0, 10.0)):
    ct = Contacts(unilateral_tyre=True, bump_travel=travel, rebound_travel=travel)
    return simulate_road(
        CAR,
        Orifice(1e-8),
        np.array(classes),
        np.array(speeds),
        duration=4.0,
        n_paths=3,
        burn_in=1.0,
        key=jax.random.key(0),
        contacts=ct,
    )


def test_stop_fraction_is_zero_without_stop_force_and_a_fraction_with_it():
    r = _run(0.04)
    frac, peak = np.asarray(r.stop_fraction), np.asarray(r.peak_stop_force)
    assert np.all((frac >= 0) & (frac <= 1)), frac
    assert np.all((frac > 0) == (peak > 0)), (frac, peak)
    assert np.all(frac[1:] > 0)  # classes D and E reach stops 40 mm away
    far = _run(0.2, ("A", "A", "B"), (5.0, 20.0, 10.0))  # smooth roads, stops 0.2 m away
    assert np.all(np.asarray(far.status) == jaxsusp.Status.OK)
    assert np.all(np.asarray(far.peak_stop_force) == 0)
    assert np.all(np.asarray(far.stop_fraction) == 0)
