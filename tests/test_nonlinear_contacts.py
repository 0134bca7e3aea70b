"""Unilateral tyre and end stops of jaxsusp.nonlinear.simulate."""

import numpy as np
import pytest
from tolerance import assert_close

import jaxsusp
from jaxsusp import nonlinear as nl

CAR = jaxsusp.QuarterCar()
STATIC = (CAR.m_s + CAR.m_u) * CAR.g  # N


@pytest.mark.slow
def test_wheel_lifts_off_at_10mm_8Hz_and_runs_through():
    """Bilateral: the tyre pulls the wheel down and the spring collapses (physical False).
    Unilateral with no stops: the wheel hops and the spring over-extends past A(h) = 0
    (truly unphysical); with 60 mm stops both ways it runs through."""
    o, road = nl.Orifice(20e-9), nl.harmonic(0.01, 8.0)
    kw = dict(ts=np.linspace(0.0, 3.0, 301), rtol=1e-8, atol=1e-8)
    glued = nl.simulate(CAR, o, road, 3.0, **kw)
    assert not bool(glued.physical)  # the bilateral tyre pulls the wheel down
    hop = nl.simulate(CAR, o, road, 3.0, contacts=nl.Contacts(unilateral_tyre=True), **kw)
    assert not bool(hop.physical)
    stops = nl.Contacts(unilateral_tyre=True, bump_travel=0.06, rebound_travel=0.06)
    sim = nl.simulate(CAR, o, road, 3.0, contacts=stops, **kw)
    assert bool(sim.ok) and bool(sim.physical)
    tyre = np.asarray(sim.tyre_force)
    # the tyre force reported is k_t (z - z_u); the wheel is off where it is below -static
    off = np.asarray(sim.z) - np.asarray(sim.z_u) < -STATIC / CAR.k_t
    assert off.mean() > 0.05 and tyre.min() < -STATIC
    assert 0.05 < float(sim.off_ground[-1]) < 0.6
    assert_close(sim.off_ground[-1], off[1:].mean(), rtol=0.0, atol=0.03, what="off fraction")


def test_contacts_off_change_nothing_and_stops_bound_travel():
    o, road = nl.Orifice(80e-9), nl.step(0.08, 0.02)
    # 61 save times (padded to 64), like the step checks of test_nonlinear_simulate and
    # test_nonlinear_reuse: both programs here are theirs, compiled once for the suite.
    ts = np.linspace(0.0, 1.0, 61)
    free = nl.simulate(CAR, o, road, 1.0, ts, rtol=1e-9, atol=1e-9)
    same = nl.simulate(CAR, o, road, 1.0, ts, rtol=1e-9, atol=1e-9, contacts=nl.Contacts())
    assert_close(same.z_s, free.z_s, rtol=0.0, atol=0.0, what="no stops, bilateral tyre")
    travel = np.asarray(free.z_s - free.z_u)
    bump = 0.5 * float(-travel.min())
    stopped = nl.simulate(
        CAR, o, road, 1.0, ts, rtol=1e-9, atol=1e-9, contacts=nl.Contacts(bump_travel=bump)
    )
    t2 = np.asarray(stopped.z_s - stopped.z_u)
    assert bool(stopped.ok) and -t2.min() < -travel.min()
    assert -t2.min() > bump  # the stop is compliant: it is passed, then pushes back


@pytest.mark.parametrize("kw", [dict(bump_travel=0.0), dict(k_stop=-1.0), dict(stop_length=0.0)])
def test_contacts_validated(kw):
    with pytest.raises(ValueError, match=next(iter(kw))):
        nl.Contacts(**kw)
