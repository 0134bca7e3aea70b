"""The control variate of simulate_road: the linear car on the same road, its mean known exactly.

References: SciPy's continuous Lyapunov solve and matrix exponentials (the linear car's
covariance from rest, averaged over the grid times by brute force); the plain Monte-Carlo
estimate on the same paths (the control-variate estimate is unbiased, so the two agree
within the plain standard error); and a linear-regime case, where the nonlinear car is
the linear one and the control removes nearly all the variance.
"""

import math

import jax
import numpy as np
import pytest
import scipy.linalg as sl

import jaxsusp
from jaxsusp.criteria import road_response, road_state_space, road_velocity_psd, wk_state_space
from jaxsusp.nonlinear import Orifice, road_window_mean_square, simulate_road, tangent_resistance

CAR = jaxsusp.QuarterCar.paper_table1()
FIELDS = ("acc_rms", "acc_wk_rms", "travel_rms", "tyre_force_rms", "tyre_load_ratio")
RUN = dict(duration=8.0, n_paths=16, burn_in=2.0, dt=2e-3)


def test_state_space_gives_road_response():
    a, b, c = (np.asarray(x) for x in road_state_space(CAR.design(2e6), CAR))
    w = 0.5 * float(road_velocity_psd("C", 15.0))
    p = sl.solve_continuous_lyapunov(a, -w * np.outer(b, b))
    ref = road_response(CAR.design(2e6), CAR, "C", 15.0)
    got = np.sqrt(np.einsum("ij,jk,ik->i", c, p, c))
    want = [float(x) for x in (ref.acc_rms, ref.acc_wk_rms, ref.travel_rms, ref.tyre_force_rms)]
    np.testing.assert_allclose(got, want, rtol=1e-9)
    wk = wk_state_space()
    assert wk.a.shape == (8, 8) and np.asarray(c)[1, 5:].tolist() == np.asarray(wk.c).tolist()


def test_window_mean_is_the_transient_covariance_averaged():
    a, b, c = (np.asarray(x) for x in road_state_space(CAR.design(1e6), CAR))
    t_b, h, m = 0.5, 2e-3, 400
    # W = (2 pi n0)² Gd(n0) V / 2 (ISO 8608, n0 = 0.1 cycle/m, class B: Gd = 64e-6 m³)
    w = 0.5 * (2 * math.pi * 0.1) ** 2 * 64e-6 * 20.0
    p_inf = sl.solve_continuous_lyapunov(a, -w * np.outer(b, b))
    acc = np.zeros(4)
    for k in range(m):
        e = sl.expm(a * (t_b + k * h))
        acc += np.einsum("ij,jk,ik->i", c, p_inf - e @ p_inf @ e.T, c)
    got = road_window_mean_square(CAR, 1e6, "B", 20.0, start=t_b, dt=h, n_times=m)
    np.testing.assert_allclose(np.asarray(got), acc / m, rtol=1e-8)


@pytest.fixture(scope="module")
def pair():
    # Class B at 20 m/s, C = 3e-8: the orifice is turbulent (a_w ~1.6x the tangent model);
    # R_c = 4e6 Pa/(kg/s) is near the best control here (benchmarks/nonlinear_random_road.py).
    args = (CAR, Orifice(3e-8), "B", 20.0)
    key = jax.random.key(2)
    return simulate_road(*args, key=key, **RUN), simulate_road(*args, key=key, control=4e6, **RUN)


@pytest.mark.slow
def test_control_variate_is_unbiased_and_tighter(pair):
    plain, cv = pair
    assert int(plain.status) == int(cv.status) == jaxsusp.Status.OK
    assert float(plain.variance_reduction) == 1.0 and np.isnan(float(plain.control_resistance))
    assert float(cv.control_resistance) == 4e6
    for f in FIELDS:
        p, p_se = float(getattr(plain, f)), float(getattr(plain, f + "_se"))
        c, c_se = float(getattr(cv, f)), float(getattr(cv, f + "_se"))
        assert abs(c - p) < 3.0 * p_se, (f, p, c, p_se)
        assert c_se < 0.6 * p_se, (f, p_se, c_se)
    # the reported factor is the least over the fields of (plain / control) variance
    ratios = [
        (float(getattr(plain, f + "_se")) * float(getattr(plain, f))) ** 2
        / (float(getattr(cv, f + "_se")) * float(getattr(cv, f))) ** 2
        for f in FIELDS
    ]
    assert math.isclose(float(cv.variance_reduction), min(ratios), rel_tol=1e-6)


def test_linear_regime_control_removes_the_variance():
    # Class A at 1 mm/s: the car is linear with the tangent resistance, so the control
    # (that linear car) tracks every path and the estimate is Lyapunov's.
    car, orifice = CAR, Orifice(5e-9)
    r_t = float(tangent_resistance(car, orifice))
    r = simulate_road(car, orifice, "A", 1e-3, key=jax.random.key(0), control="tangent", **RUN)
    lin = road_response(car.design(r_t), car, "A", 1e-3)
    assert float(r.control_resistance) == pytest.approx(r_t, rel=1e-12)
    assert float(r.variance_reduction) > 50.0
    for f in FIELDS:
        val, se, ref = (float(x) for x in (getattr(r, f), getattr(r, f + "_se"), getattr(lin, f)))
        assert se < 0.01 * val
        # within the steps' bias (Wk on the step grid, ShARK at 2 ms) and 3 SE
        assert abs(val - ref) < 3.0 * se + 3e-3 * ref, (f, val, ref, se)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(n_times=0), "n_times"),
        (dict(n_times=2.5), "n_times"),
        (dict(start=-1.0), "start"),
        (dict(dt=0.0), "dt"),
        (dict(road_class="Z"), "road_class"),
        (dict(speed=-1.0), "speed"),
        (dict(resistance=0.0), "resistance"),
    ],
)
def test_bad_window_input_raises(kw, match):
    args = dict(resistance=1e6, road_class="B", speed=20.0, start=0.5, dt=2e-3, n_times=10)
    args.update(kw)
    r, c, v = args.pop("resistance"), args.pop("road_class"), args.pop("speed")
    with pytest.raises(ValueError, match=match):
        road_window_mean_square(CAR, r, c, v, **args)
