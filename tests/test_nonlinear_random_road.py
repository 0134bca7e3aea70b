"""The nonlinear car on ISO 8608 random roads, as an SDE (jaxsusp.nonlinear.simulate_road).

References: the exact Lyapunov variances of the linear car with the tangent
resistance (docs/model.md §9) where the orifice stays laminar; closed forms
for the noise scaling of the integration core (the Brownian increments'
variance W dt, and the stationary variance W tau / 2 of a first-order lag
driven by a Brownian road), written here without jaxsusp code.
"""

import math

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from brownian_reference import TabulatedBrownian

import jaxsusp
from jaxsusp import Status, criteria
from jaxsusp.nonlinear import (
    Orifice,
    brownian_increments,
    integrate_sde,
    random_road_response,
    road_step_bias,
    simulate_road,
    tangent_resistance,
)

CAR = jaxsusp.QuarterCar.paper_table1()
ORIFICE = Orifice(5e-9)
FIELDS = ("acc_rms", "acc_wk_rms", "travel_rms", "tyre_force_rms", "tyre_load_ratio")
# One configuration for the default run: one compiled program.
RUN = dict(duration=8.0, n_paths=16, burn_in=2.0, dt=2e-3)


def _run(road_class, speed, seed, **kw):
    return simulate_road(CAR, ORIFICE, road_class, speed, key=jax.random.key(seed), **{**RUN, **kw})


@pytest.fixture(scope="module")
def small():
    # Class A at 1 mm/s: travel ~2 um, far inside the orifice's laminar range
    # (|P_1 - P_2| < (1 - a) P_0 ~ 270 Pa, i.e. ~0.1 mm of fast travel).
    return _run("A", 1e-3, 0)


def test_small_roughness_agrees_with_lyapunov(small):
    lin = criteria.road_response(
        CAR.design(float(tangent_resistance(CAR, ORIFICE))), CAR, "A", 1e-3
    )
    assert small.ok.shape == (RUN["n_paths"],) and bool(np.all(small.ok))
    assert bool(np.all(small.physical))
    for f in FIELDS:
        val, se, ref = (
            float(x) for x in (getattr(small, f), getattr(small, f + "_se"), getattr(lin, f))
        )
        assert 0 < se < 0.05 * val, (f, val, se)
        assert abs(val - ref) < 3.0 * se, (f, val, ref, se)
    assert small.burn_in == RUN["burn_in"] and small.duration == RUN["duration"]
    assert int(small.status) == Status.OK and small.dt == RUN["dt"]
    # No contacts: the tyre never leaves the road and no stop is reached.
    assert bool(np.all(small.contact_fraction == 1.0)) and bool(np.all(small.peak_stop_force == 0))


def test_step_bias_field_is_road_step_bias_at_the_tangent_resistance(small):
    r_t = float(tangent_resistance(CAR, ORIFICE))
    want = np.max(np.abs(np.asarray(road_step_bias(CAR, r_t, small.dt))))
    assert 0 < want < 1.5e-3
    # the same Stein solve in another program: rounding of a 169 x 169 solve only
    assert float(small.step_bias) == pytest.approx(want, rel=1e-6)


def test_old_name_warns_and_gives_the_same_result(small):
    with pytest.warns(DeprecationWarning, match="simulate_road"):
        old = random_road_response(CAR, ORIFICE, "A", 1e-3, key=jax.random.key(0), **RUN)
    assert float(old.acc_wk_rms) == float(small.acc_wk_rms)


def test_same_key_same_result_other_key_other_result(small):
    again = _run("A", 1e-3, 0)
    other = _run("A", 1e-3, 1)
    for f in FIELDS:
        assert np.asarray(getattr(again, f)) == np.asarray(getattr(small, f)), f
        assert np.asarray(getattr(again, f + "_se")) == np.asarray(getattr(small, f + "_se")), f
        assert np.asarray(getattr(other, f)) != np.asarray(getattr(small, f)), f


def test_only_v_gd_matters(small):
    # W = (2 pi n0)² Gd(n0) V / 2: class B (4x Gd of A) at V/4 is the same SDE on the same paths.
    b = _run("B", 1e-3 / 4.0, 0)
    for f in FIELDS:
        np.testing.assert_allclose(float(getattr(b, f)), float(getattr(small, f)), rtol=1e-9)


def test_unphysical_paths_are_flagged():
    # Class E at 30 m/s stretches the spring until its effective area vanishes
    # (A_0 + alpha x = 0 at x = 0.146 m): those paths are not physical.
    r = _run("E", 30.0, 0)
    assert not bool(np.all(r.ok))
    assert not bool(np.all(r.physical))
    assert bool(np.all(r.ok <= r.physical))
    for f in FIELDS:
        assert np.isnan(float(getattr(r, f))) and np.isnan(float(getattr(r, f + "_se")))
    assert int(r.status) == Status.FAILED


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(n_paths=1), "n_paths"),
        (dict(n_paths=4.0), "n_paths"),
        (dict(n_paths=True), "n_paths"),
        (dict(duration=0.0), "duration"),
        (dict(duration=1.0), "burn_in"),  # burn_in 2 s >= duration
        (dict(burn_in=0.0), "burn_in"),
        (dict(burn_in=-1.0), "burn_in"),
        (dict(dt=0.0), "dt"),
        (dict(dt=3.0), "dt"),  # dt > burn_in
        (dict(dt=float("nan")), "dt"),
        (dict(control=-1.0), "control"),
        (dict(control="exact"), "control"),
        (dict(control=True, n_paths=4), "n_paths"),
    ],
)
def test_bad_run_settings_raise(kw, match):
    with pytest.raises(ValueError, match=match):
        _run("A", 1.0, 0, **kw)


@pytest.mark.parametrize(
    "road_class, speed, match",
    [
        ("Z", 10.0, "road_class"),
        ("A", 0.0, "speed"),
        ("A", -5.0, "speed"),
        ("A", [1.0, -2.0], "speed"),
        (["A", "Q"], 1.0, "road_class"),
    ],
)
def test_bad_road_raises(road_class, speed, match):
    with pytest.raises(ValueError, match=match):
        _run(road_class, speed, 0)


def _lag_drift(y):
    # y = (road height z, lagged height x): x' = (z - x) / tau, z = sqrt(W) B.
    return jnp.stack([0.0 * y[0], (y[0] - y[1]) / TAU]), y


TAU = 0.02


def test_noise_scaling_closed_forms():
    """Increments of the road state have variance W dt; e = x - z has variance W tau / 2."""
    W, h, n_steps, i_b, n_paths = 3.7e-4, 1e-3, 3000, 500, 16
    noise = jnp.array([math.sqrt(W), 0.0])

    def observe(obs, y, aux, in_window, counted):
        dz2, e2, prev = obs
        return (
            dz2 + counted * (y[0] - prev) ** 2,
            e2 + in_window * (y[1] - y[0]) ** 2,
            y[0],
        )

    @jax.jit
    def run(key):
        keys = jax.random.split(key, n_paths)
        return jax.vmap(
            lambda k: integrate_sde(
                _lag_drift, noise, jnp.zeros(2), dt=h, n_steps=n_steps, key=k,
                observe=observe, obs0=(0.0, 0.0, 0.0), burn_in_steps=i_b,
            )
        )(keys)  # fmt: skip

    dz2, e2, _ = (np.asarray(x) for x in run(jax.random.key(7)))
    m = n_paths * (n_steps - 1)
    assert abs(dz2.sum() / m / (W * h) - 1.0) < 4.0 * math.sqrt(2.0 / m)
    e2 = e2 / (n_steps - i_b)  # after 25 tau
    mean, se = e2.mean(), e2.std(ddof=1) / math.sqrt(n_paths)
    assert se < 0.05 * mean
    assert abs(mean - W * TAU / 2.0) < 3.5 * se, (mean, W * TAU / 2, se)


def test_scan_is_diffrax_shark_on_the_same_increments():
    """`integrate_sde` (simulate_road's scan) takes the steps `diffrax.ShARK` takes on the
    same W and H (`brownian_increments`)."""
    W, h, n_steps = 3.7e-4, 1e-3, 400
    noise = jnp.array([math.sqrt(W), 0.0])
    key = jax.random.key(5)

    def observe(obs, y, aux, in_window, counted):
        return jnp.where(counted > 0, y, obs)

    last = integrate_sde(
        _lag_drift, noise, jnp.zeros(2), dt=h, n_steps=n_steps, key=key, observe=observe,
        obs0=jnp.zeros(2), chunk=128,
    )  # fmt: skip
    dw, dh = brownian_increments(key, h, n_steps, chunk=128)
    grid = h * jnp.arange(n_steps + 1)
    bm = TabulatedBrownian(grid, dw, dh)
    terms = diffrax.MultiTerm(
        diffrax.ODETerm(lambda t, y, a: _lag_drift(y)[0]),
        diffrax.ControlTerm(lambda t, y, a: noise, bm),
    )
    sol = diffrax.diffeqsolve(
        terms, diffrax.ShARK(), 0.0, grid[-2], None, jnp.zeros(2),
        saveat=diffrax.SaveAt(t1=True), stepsize_controller=diffrax.StepTo(ts=grid[:-1]),
        max_steps=n_steps,
    )  # fmt: skip
    np.testing.assert_allclose(np.asarray(last), np.asarray(sol.ys[-1]), rtol=1e-10, atol=1e-13)


@pytest.mark.slow
def test_small_roughness_agrees_with_lyapunov_many_paths():
    r = simulate_road(
        CAR, ORIFICE, "A", 1e-3, duration=22.0, n_paths=64, burn_in=2.0, key=jax.random.key(11)
    )
    lin = criteria.road_response(
        CAR.design(float(tangent_resistance(CAR, ORIFICE))), CAR, "A", 1e-3
    )
    for f in FIELDS:
        val, se, ref = (float(x) for x in (getattr(r, f), getattr(r, f + "_se"), getattr(lin, f)))
        assert se < 0.015 * val, (f, val, se)
        assert abs(val - ref) < 3.0 * se, (f, val, ref, se)


@pytest.mark.slow
def test_under_jit_same_result_and_nan_for_bad_speed():
    def f(v):
        return simulate_road(
            CAR, ORIFICE, "A", v, duration=3.0, n_paths=2, burn_in=1.0, key=jax.random.key(0)
        )

    eager = f(1.0)
    jitted = jax.jit(f)
    # The same paths and steps: equal to rounding (XLA may order a sum differently under
    # jit; seen 1 ulp on jax 0.12.1).
    np.testing.assert_allclose(float(jitted(1.0).acc_wk_rms), float(eager.acc_wk_rms), rtol=1e-13)
    bad = jitted(-1.0)
    assert np.isnan(float(bad.acc_wk_rms)) and not bool(np.any(bad.ok))


def test_other_cars_and_roads_reuse_the_program(small):
    from compile_events import compiles

    # `small` compiled the program of RUN; another load, orifice, class and speed reuse it
    with compiles() as names:
        r = _run("B", 0.5, 0, **{})
        simulate_road(
            CAR.with_load(np.float64(400.0)), Orifice(2e-9), np.str_("C"), np.float64(2.0),
            key=jax.random.key(0), **RUN,
        )  # fmt: skip
    assert int(r.status) == Status.OK
    assert not [n for n in names if "simulate_road" in n], names
