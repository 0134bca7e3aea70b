"""End stops and tyre lift-off on random roads (simulate_road with contacts=).

simulate_road's machinery (its vector field and observer, `road_sde`, and its ShARK
scan, `integrate_sde`) run on a deterministic harmonic road, the road height carried by an added oscillator with no
noise, against `simulate` (Dopri8, tight tolerances) with the same contacts on the
same road: time off the ground, time on a stop, peak stop force, the stop's work and
the mean squares, all over the same grid times. Then class C-E roads run through
with stops and lift-off and report per path.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxsusp
from jaxsusp import Status
from jaxsusp.nonlinear import (
    Contacts,
    Orifice,
    harmonic,
    integrate_sde,
    road_sde,
    simulate,
    simulate_road,
)

CAR = jaxsusp.QuarterCar.paper_table1()
ORIFICE = Orifice(1e-8)
H = 1e-4  # second order: the harder (lift-off) case is within 0.15 % here, 0.6 % at 2e-4
T_END, T_B = 3.0, 1.0


def _stop(ct, x):
    bump = np.maximum(-x - ct.bump_travel, 0.0)
    rebound = np.maximum(x - ct.rebound_travel, 0.0)
    return ct.k_stop * (bump**2 - rebound**2) / ct.stop_length


def _through_the_sde(ct, Z, f):
    """simulate_road's observer sums on z = Z sin(2 pi f t): window means of the squares,
    fractions off the ground and on a stop, the peak stop force."""
    omega = 2.0 * math.pi * f
    # The road's class and speed set the scales only: no noise here.
    sde = road_sde(CAR, ORIFICE, "A", 1.0, dt=H, contacts=ct)

    def with_road(y):  # y[6] = t (integrated exactly): y[5] = z(t), m
        return y[:6].at[5].set(Z * jnp.sin(omega * y[6]))

    def drift_det(y):
        d, aux = sde.drift(with_road(y))
        return jnp.concatenate([d[:5], jnp.zeros(1), jnp.ones(1)]), aux

    def obs(o, y, aux, in_window, counted):
        return sde.observe(o, with_road(y), aux, in_window, counted)

    n = int(round(T_END / H))
    i_b = int(round(T_B / H))
    y0 = jnp.zeros(7)
    run = jax.jit(
        lambda: integrate_sde(
            drift_det, jnp.zeros(7), y0, dt=H, n_steps=n, key=jax.random.key(0),
            observe=obs, obs0=sde.obs0, burn_in_steps=i_b,
        )
    )  # fmt: skip
    _, _, sums, peak, bad = run()
    assert float(bad) == 0
    return np.asarray(sums) / (n - i_b), float(peak)


def _through_simulate(ct, Z, f):
    ts = H * np.arange(int(round(T_END / H)) + 1)
    sim = simulate(CAR, ORIFICE, harmonic(Z, f), T_END, ts, contacts=ct, max_steps=200_000)
    assert bool(sim.ok)
    keep = slice(int(round(T_B / H)), len(ts) - 1)  # the observer's grid times
    x = np.asarray(sim.z_s - sim.z_u)
    stop = _stop(ct, x)
    # a_s with the stop force (docs/model.md §7: F_as = (P_1 - P_A) A(h))
    A = float(CAR.A_0) + float(CAR.alpha) * x
    a_s = ((np.asarray(sim.P_1) - float(CAR.P_A)) * A - float(CAR.m_s * CAR.g) + stop) / float(
        CAR.m_s
    )
    static = float((CAR.m_s + CAR.m_u) * CAR.g)
    tyre = np.maximum(float(CAR.k_t) * np.asarray(sim.z - sim.z_u), -static)
    t_off = np.asarray(sim.off_ground) * ts  # time off the ground since t = 0
    window = ts[keep][-1] + H - ts[keep][0]
    off_frac = (np.interp(ts[keep][-1] + H, ts, t_off) - np.interp(T_B, ts, t_off)) / window
    power = stop * np.asarray(sim.v_s - sim.v_u)  # stop force x travel rate
    work, gross = np.trapezoid(power, ts), np.trapezoid(np.abs(power), ts)
    return dict(
        ms=np.array([np.mean(a_s[keep] ** 2), np.mean(x[keep] ** 2), np.mean(tyre[keep] ** 2)]),
        off=off_frac,
        on_stop=np.mean(stop[keep] != 0),
        peak=np.max(np.abs(stop[keep])),
        work=work,
        gross=gross,
        x_end=x[-1],
    )


@pytest.mark.slow
@pytest.mark.parametrize(
    "Z, f, ct",
    [
        # the body mode against both stops
        (0.03, 1.3, Contacts(bump_travel=0.02, rebound_travel=0.02)),
        # wheel hop: the tyre leaves the road
        (0.025, 9.0, Contacts(unilateral_tyre=True, bump_travel=0.03, rebound_travel=0.03)),
    ],
)
def test_sde_machinery_agrees_with_simulate(Z, f, ct):
    sums, peak = _through_the_sde(ct, Z, f)
    ref = _through_simulate(ct, Z, f)
    ms = sums[[0, 2, 3]]
    np.testing.assert_allclose(ms, ref["ms"], rtol=3e-3)
    assert abs(sums[4] - ref["off"]) < 2e-3  # fraction of the window off the ground
    assert abs(sums[5] - ref["on_stop"]) < 2e-3  # fraction on a stop
    assert ref["peak"] > 100.0  # a stop is reached
    np.testing.assert_allclose(peak, ref["peak"], rtol=5e-3)
    if ct.unilateral_tyre:
        assert ref["off"] > 0.01
    else:
        assert ref["off"] == 0.0
    # The stops are elastic: their work over the run is the potential energy stored at
    # the end, k_stop e³ / (3 stop_length) (none once the travel is back inside).
    e_end = max(-ref["x_end"] - ct.bump_travel, ref["x_end"] - ct.rebound_travel, 0.0)
    stored = ct.k_stop * e_end**3 / (3.0 * ct.stop_length)
    assert ref["gross"] > 1.0
    assert abs(ref["work"] + stored) < 1e-3 * ref["gross"], (ref["work"], stored, ref["gross"])


def test_rough_roads_run_through_with_stops_and_lift_off():
    ct = Contacts(unilateral_tyre=True, bump_travel=0.04, rebound_travel=0.04)
    r = simulate_road(
        CAR,
        ORIFICE,
        np.array(["C", "D", "E"]),
        np.array([15.0, 20.0, 10.0]),
        duration=4.0,
        n_paths=3,
        burn_in=1.0,
        key=jax.random.key(0),
        contacts=ct,
    )
    assert r.status.shape == (3,) and r.contact_fraction.shape == (3, 3)
    assert np.all(np.asarray(r.status) == Status.OK), np.asarray(r.result._value)
    for f in ("acc_rms", "acc_wk_rms", "travel_rms", "tyre_force_rms", "tyre_load_ratio"):
        assert np.all(np.isfinite(np.asarray(getattr(r, f)))), f
    frac, off = np.asarray(r.contact_fraction), np.asarray(r.off_ground_time)
    assert np.all((frac > 0) & (frac <= 1))
    np.testing.assert_allclose(off, (1.0 - frac) * (r.duration - r.burn_in), rtol=1e-9)
    assert np.all(frac[2] < 1.0)  # class E at 10 m/s: the wheel leaves the road
    assert np.all(np.asarray(r.peak_stop_force)[1:] > 0)  # and the stops are reached
    assert np.all(np.asarray(r.stop_fraction)[1:] > 0)
