"""The nonlinear car on ISO 8608 random roads, as an SDE (jaxsusp.nonlinear.random_road_response).

References: the exact Lyapunov variances of the linear car with the tangent
resistance (docs/model.md §9) where the orifice stays laminar; closed forms
for the noise scaling of the integration core (the Brownian increments'
variance W dt, and the stationary variance W tau / 2 of a first-order lag
driven by a Brownian road), written here without jaxsusp code.
"""

import functools
import math

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxsusp
from jaxsusp import criteria
from jaxsusp.nonlinear import Orifice, random_road_response, tangent_resistance
from jaxsusp.nonlinear._sde import _grid, _solve_paths, _TabulatedBrownian, _tree

CAR = jaxsusp.QuarterCar.paper_table1()
ORIFICE = Orifice(5e-9)
FIELDS = ("acc_rms", "acc_wk_rms", "travel_rms", "tyre_force_rms", "tyre_load_ratio")
# One configuration for the default run: one compiled program.
RUN = dict(duration=8.0, n_paths=16, burn_in=2.0, dt=1e-3)
_QUICK_COMPILE = (
    {"xla_cpu_use_fusion_emitters": False, "xla_backend_optimization_level": 0}
    if jax.default_backend() == "cpu"
    else None
)


def _run(road_class, speed, seed, **kw):
    return random_road_response(
        CAR, ORIFICE, road_class, speed, key=jax.random.key(seed), **{**RUN, **kw}
    )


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
        ("A", [1.0, 2.0], "speed"),
    ],
)
def test_bad_road_raises(road_class, speed, match):
    with pytest.raises(ValueError, match=match):
        _run(road_class, speed, 0)


def _lag_drift(t, y, args):
    # y = (road height z, lagged height x): x' = (z - x) / tau, z = sqrt(W) B.
    return jnp.stack([0.0 * y[0], (y[0] - y[1]) / args])


def test_noise_scaling_closed_forms():
    """Increments of the road state have variance W dt; e = x - z has variance W tau / 2."""
    W, tau, t_end, n_paths = 3.7e-4, 0.02, 3.0, 16
    grid = _grid(t_end, 0.5, 1e-3)
    noise = jnp.array([math.sqrt(W), 0.0])

    # A small program: compiled without XLA's backend optimisations (much quicker to build).
    @functools.partial(jax.jit, compiler_options=_QUICK_COMPILE)
    def run(key):
        sol = _solve_paths(_lag_drift, noise, jnp.zeros(2), tau, grid, None, key, n_paths)
        # The tabulated increments are those the tree itself gives, step by step.
        tree = _tree(grid, jax.random.key(3))
        tab = _TabulatedBrownian.of_tree(tree, grid)
        pairs = [
            (
                tab.evaluate(grid[i], grid[i + 1], True, True),
                tree.evaluate(grid[i], grid[i + 1], use_levy=True),
            )
            for i in (1700, 2999)
        ]
        return sol, jnp.array([[a.W - b.W, a.H - b.H] for a, b in pairs])

    sol, diff = run(jax.random.key(7))
    assert float(jnp.max(jnp.abs(diff))) < 1e-10  # W, H ~ 1e-2 here
    ys = np.asarray(sol.ys)[:, : grid.shape[0]]  # every step from t = 0
    dz = np.diff(ys[:, :, 0], axis=1) / np.sqrt(np.diff(np.asarray(grid)))
    m = dz.size
    assert abs(np.mean(dz**2) / W - 1.0) < 4.0 * math.sqrt(2.0 / m)
    keep = np.asarray(grid) >= 0.5  # after 25 tau
    e2 = np.mean((ys[:, keep, 1] - ys[:, keep, 0]) ** 2, axis=1)
    mean, se = e2.mean(), e2.std(ddof=1) / math.sqrt(n_paths)
    assert se < 0.05 * mean
    assert abs(mean - W * tau / 2.0) < 3.5 * se, (mean, W * tau / 2, se)
    assert bool(np.all(sol.result == diffrax.RESULTS.successful))


@pytest.mark.slow
def test_small_roughness_agrees_with_lyapunov_many_paths():
    r = random_road_response(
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
        return random_road_response(
            CAR, ORIFICE, "A", v, duration=3.0, n_paths=2, burn_in=1.0, key=jax.random.key(0)
        )

    eager = f(1.0)
    jitted = jax.jit(f)
    assert float(jitted(1.0).acc_wk_rms) == float(eager.acc_wk_rms)
    bad = jitted(-1.0)
    assert np.isnan(float(bad.acc_wk_rms)) and not bool(np.any(bad.ok))
