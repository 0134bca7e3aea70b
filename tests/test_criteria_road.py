"""Tests of jaxsusp.road against references that share no code with it.

The reference transfer functions are written here in NumPy from docs/model.md §4
(Q, N, P in s~ = s / omega_s), the Wk weighting from the ISO 2631-1 formula, and
the variances are scipy.integrate.quad integrals of one-sided PSD x |H|².
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import integrate
from tolerance import assert_close

import jaxsusp
from jaxsusp import criteria, optimise

CAR = jaxsusp.QuarterCar.paper_table1()
M_S = 285.0
K_S = float(CAR.k_s)
G = 9.81

# ---------------------------------------------------------------- references


def ref_wk(f):
    """ISO 2631-1:1997 Annex A Wk transfer function at s = i 2 pi f, straight from the formula."""
    s = 2j * np.pi * np.asarray(f, dtype=float)
    w1, w2, w3, w4, w5, w6 = (2 * np.pi * x for x in (0.4, 100.0, 12.5, 12.5, 2.37, 3.35))
    q4, q5, q6 = 0.63, 0.91, 0.91
    hh = s**2 / (s**2 + np.sqrt(2) * w1 * s + w1**2)
    hl = 1 / (1 + np.sqrt(2) * s / w2 + (s / w2) ** 2)
    ht = (1 + s / w3) / (1 + s / (q4 * w4) + (s / w4) ** 2)
    hs = (1 + s / (q5 * w5) + (s / w5) ** 2) / (1 + s / (q6 * w6) + (s / w6) ** 2) * (w5 / w6) ** 2
    return hh * hl * ht * hs


def ref_transfer(eps, f):
    """Responses per unit road *velocity* (SI) at f Hz: acceleration, travel, tyre force."""
    e1, e2, e3, e4 = eps
    w_s = math.sqrt(K_S / M_S)
    k_t = K_S / e3
    st = 2j * np.pi * np.asarray(f, dtype=float) / w_s
    n = 1 + e4 * st
    p = e2 + e4 * st
    q = e1 * e3 * st**4 * p + (1 + e1) * e3 * st**2 * n + st**2 * p + n
    # Z = V_road / s: divide each displacement ratio by s = st w_s.
    acc = st * w_s * n / q  # s² Zs / (s Z)
    travel = -st * p / (q * w_s)  # (Zs - Zu) / (s Z)
    tyre = k_t * e3 * st * (e1 * st**2 * p + (1 + e1) * n) / (q * w_s)  # k_t (Z - Zu) / (s Z)
    return {"acc": acc, "wk": acc * ref_wk(f), "travel": travel, "tyre": tyre}


def ref_breakpoints(eps):
    """Resonances (Hz, from NumPy's roots of Q) and the Wk corners, for quad."""
    e1, e2, e3, e4 = eps
    # Q in descending powers of s~.
    q = [e1 * e3 * e4, e1 * e3 * e2, (1 + e1) * e3 * e4 + e4, (1 + e1) * e3 + e2, e4, 1.0]
    w_s = math.sqrt(K_S / M_S)
    poles = np.abs(np.roots(q)) * w_s / (2 * np.pi)
    pts = np.concatenate([poles, [0.4, 2.37, 3.35, 12.5, 100.0]])
    pts = np.sort(pts[(pts > 0) & (pts < 1e4)])
    return np.unique(np.concatenate([[0.0], pts, pts * 0.9, pts * 1.1, [2e3]]))


def ref_variance(eps, g_v, name):
    """∫_0^inf G_v |H(i 2 pi f)|² df, one-sided, by adaptive quadrature in segments."""

    def integrand(f):
        return g_v * abs(ref_transfer(eps, f)[name]) ** 2

    edges = ref_breakpoints(eps)
    total = 0.0
    for lo, hi in zip(edges[:-1], edges[1:]):
        total += integrate.quad(integrand, lo, hi, epsabs=0, epsrel=1e-13, limit=400)[0]
    total += integrate.quad(integrand, edges[-1], np.inf, epsabs=0, epsrel=1e-13, limit=400)[0]
    return total


DESIGNS = [
    pytest.param(
        (float(CAR.eps1), float(CAR.eps2), float(CAR.eps3), float(CAR.eps4(8e6))), id="table1-8e6"
    ),
    pytest.param(
        (float(CAR.eps1), float(CAR.eps2), float(CAR.eps3), float(CAR.eps4(0.5e6))),
        id="table1-0.5e6",
    ),
    pytest.param((0.15, 5.18, 0.2, 1.8), id="model-ref"),
    pytest.param((0.15, 1.05, 0.2, 0.02), id="lightly-damped"),
    pytest.param((0.2, 3.0, 0.15, 50.0), id="nearly-closed"),
]

# ---------------------------------------------------------------- exactness


@pytest.mark.parametrize("eps", DESIGNS)
def test_lyapunov_matches_quad(eps):
    """Every Lyapunov RMS equals the one-sided quad integral to 1e-8 (this also fixes W = G_v / 2)."""
    speed, cls = 20.0, "C"
    g_v = (2 * np.pi * 0.1) ** 2 * 256e-6 * speed  # one-sided (m/s)²/Hz, written out independently
    out = criteria.road_response(jaxsusp.Design(*eps), CAR, cls, speed)
    fields = {
        "acc": out.acc_rms,
        "wk": out.acc_wk_rms,
        "travel": out.travel_rms,
        "tyre": out.tyre_force_rms,
    }
    for name, got in fields.items():
        want = math.sqrt(ref_variance(eps, g_v, name))
        assert_close(got, want, rtol=1e-8, what=f"{name}_rms")
    static = (M_S + eps[0] * M_S) * G
    assert_close(out.tyre_load_ratio, float(out.tyre_force_rms) / static, rtol=1e-14, what="ratio")


def test_random_road_response_is_deprecated_for_road_response_of_the_car_design():
    """The deprecated random_road_response warns and is road_response of car.design: the car's
    own m_u and k_t."""
    with pytest.deprecated_call(match="road_response"):
        a = criteria.random_road_response(CAR, 8e6, "B", 20.0)
    b = criteria.road_response(CAR.design(8e6), CAR, "B", 20.0)
    for x, y in zip(a, b):
        assert_close(x, y, rtol=1e-14)
    static = (CAR.m_s + CAR.m_u) * CAR.g
    assert_close(a.tyre_load_ratio, float(a.tyre_force_rms) / static, rtol=1e-14)


def test_variances_scale_with_speed_and_class():
    """w = 2: every variance is proportional to V Gd(n0) (so optima cannot depend on V or class)."""
    d = CAR.design(2e6)
    base = criteria.road_response(d, CAR, "A", 10.0)
    fast = criteria.road_response(d, CAR, "A", 37.0)
    rough = criteria.road_response(d, CAR, "E", 10.0)  # 4**4 = 256 times Gd(n0)
    for b, f, r in zip(base, fast, rough):
        assert_close(np.asarray(f) ** 2 / np.asarray(b) ** 2, 3.7, rtol=1e-12, what="speed")
        assert_close(np.asarray(r) ** 2 / np.asarray(b) ** 2, 256.0, rtol=1e-12, what="class")


def test_psd_conventions():
    """ISO 8608 class values and the one-sided temporal PSDs (f = V n, G(f) = Gd(f/V) / V)."""
    want = {"A": 16e-6, "B": 64e-6, "C": 256e-6, "D": 1024e-6, "H": 16e-6 * 4**7}
    for c, v in want.items():
        assert_close(criteria.road_psd(c, 0.1), v, rtol=1e-15, what=c)
        assert_close(criteria.road_psd(c.lower(), 0.2), v / 4, rtol=1e-15, what=c)
    speed = 25.0
    f = np.array([0.3, 1.0, 7.0, 40.0])
    g_disp = np.asarray(criteria.road_psd("D", f / speed)) / speed  # m²/Hz, one-sided
    g_vel = (2 * np.pi * f) ** 2 * g_disp
    assert_close(criteria.road_velocity_psd("D", speed), g_vel, rtol=1e-13, what="velocity PSD")
    # Displacement variance in a band is the same counted in space or in time.
    n1, n2 = 0.05, 2.0
    spatial = integrate.quad(lambda n: float(criteria.road_psd("D", n)), n1, n2, epsrel=1e-12)[0]
    temporal = integrate.quad(
        lambda fr: 1024e-6 * (0.1 * speed / fr) ** 2 / speed, n1 * speed, n2 * speed, epsrel=1e-12
    )[0]
    assert_close(spatial, temporal, rtol=1e-10, what="band variance")


# ---------------------------------------------------------------- Wk

# ISO 2631-1:1997 Table 3: Wk weighting factors (x 1000) at the nominal one-third-octave
# centre frequencies 0.1 to 80 Hz (band numbers -10 to 19); the table is evaluated at
# these nominal values, not at the exact centres 10**(b/10).
TABLE3_F = [
    0.1, 0.125, 0.16, 0.2, 0.25, 0.315, 0.4, 0.5, 0.63, 0.8,
    1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3, 8.0,
    10.0, 12.5, 16.0, 20.0, 25.0, 31.5, 40.0, 50.0, 63.0, 80.0,
]  # fmt: skip
TABLE3_WK = [
    31.2, 48.6, 79.0, 121, 182, 263, 352, 418, 459, 477,
    482, 484, 494, 531, 631, 804, 967, 1039, 1054, 1036,
    988, 902, 768, 636, 513, 405, 314, 246, 186, 132,
]  # fmt: skip


def test_wk_matches_iso2631_table3():
    """Wk realisation vs ISO 2631-1:1997 Table 3 (Wk, 0.1-80 Hz, 30 one-third-octave bands).

    Table 3 is the exact Wk magnitude rounded to three significant figures, so the
    realisation is held to 0.5 % (0.04 dB), the table's own rounding: far inside
    the ±1 dB (+12 %/-11 %) that instrument tolerances for a frequency weighting
    allow in the nominal band (measured worst: 0.28 %, at 80 Hz). The state-space
    realisation must also equal the standard's analytic formula to rounding.
    """
    got = np.asarray(criteria.wk_weighting(np.array(TABLE3_F)))
    assert_close(got, np.array(TABLE3_WK) / 1000.0, rtol=0.005, what="Wk vs Table 3")
    fine = np.geomspace(0.01, 1000.0, 301)
    assert_close(
        criteria.wk_weighting(fine), np.abs(ref_wk(fine)), rtol=1e-11, what="Wk vs formula"
    )


# ---------------------------------------------------------------- gradients


@pytest.mark.parametrize("eps4", [0.1, 0.6, 5.0])
def test_grad_acc_wk_wrt_eps4(eps4):
    """jax.grad of acc_wk_rms in eps4 (and of the criterion factory) equals central differences."""
    f = criteria.road_criterion("comfort_iso2631", CAR, "C", 20.0)

    def fun(e4):
        return f(jaxsusp.Design(CAR.eps1, CAR.eps2, CAR.eps3, e4))

    g = float(jax.grad(fun)(jnp.asarray(eps4)))
    h = 1e-4 * eps4
    fd = (float(fun(eps4 + h)) - float(fun(eps4 - h))) / (2 * h)
    assert_close(g, fd, rtol=1e-6, atol=1e-12, what="d acc_wk / d eps4")


def test_grad_wrt_orifice_resistance():
    def fun(r_f):
        return criteria.road_response(CAR.design(r_f), CAR, "B", 15.0).acc_wk_rms

    r_f = 3e6
    g = float(jax.grad(fun)(jnp.asarray(r_f)))
    h = 1e-4 * r_f
    fd = (float(fun(r_f + h)) - float(fun(r_f - h))) / (2 * h)
    assert_close(g, fd, rtol=1e-6, what="d acc_wk / d R_F")


# ---------------------------------------------------------------- API


def test_batching_and_nan_for_invalid_under_jit():
    e4 = jnp.array([0.3, 1.0, 3.0])
    d = jaxsusp.Design(CAR.eps1, CAR.eps2, CAR.eps3, e4)
    batch = criteria.road_response(d, CAR, "C", jnp.array([[10.0], [20.0]]))
    assert batch.acc_wk_rms.shape == (2, 3)
    one = criteria.road_response(jaxsusp.Design(CAR.eps1, CAR.eps2, CAR.eps3, 1.0), CAR, "C", 20.0)
    assert_close(batch.acc_wk_rms[1, 1], one.acc_wk_rms, rtol=1e-13)
    f = jax.jit(criteria.road_criterion("travel", CAR, "C", 20.0))
    out = f(jaxsusp.Design(CAR.eps1, jnp.array([0.5, 2.0]), CAR.eps3, 1.0))  # eps2 = 0.5 invalid
    assert np.isnan(out[0]) and np.isfinite(out[1])


@pytest.mark.parametrize("bad", ["Z", "", "AB", 3, None])
def test_unknown_class_raises(bad):
    with pytest.raises(ValueError, match="road_class.*'A'.*'H'"):
        criteria.road_response(CAR.design(1e6), CAR, bad, 20.0)


@pytest.mark.parametrize("bad", [0.0, -5.0, float("nan"), float("inf")])
def test_bad_speed_raises(bad):
    with pytest.raises(ValueError, match=r"speed.*\(0, inf\)"):
        criteria.road_response(CAR.design(1e6), CAR, "B", bad)


def test_bad_names_and_designs_raise():
    with pytest.raises(ValueError, match="'comfort_iso2631'.*'tyre_load'"):
        criteria.road_criterion("comfort", CAR, "B", 20.0)
    with pytest.raises(ValueError, match="eps2"):
        criteria.road_response(jaxsusp.Design(0.2, 0.9, 0.2, 1.0), CAR, "B", 20.0)
    with pytest.deprecated_call(), pytest.raises(ValueError, match="R_F"):
        criteria.random_road_response(CAR, -1.0, "B", 20.0)
    with pytest.raises(ValueError, match="eps4_range"):
        optimise.comfort_optimum(CAR, "B", [20.0], eps4_range=(1.0, 0.1))


# ---------------------------------------------------------------- optimum


@pytest.mark.slow
def test_comfort_optimum_independent_of_speed_and_class():
    """The Wk-comfort optimum is one eps4 for every class and speed (w = 2), and is a true minimum."""
    speeds = np.array([5.0, 20.0, 40.0])
    o_b = optimise.comfort_optimum(CAR, "B", speeds)
    o_d = optimise.comfort_optimum(CAR, "D", speeds)
    assert np.all(o_b.interior)
    assert_close(o_b.eps4, o_b.eps4[0], rtol=1e-9, what="eps4 across speeds")
    assert_close(o_d.eps4, o_b.eps4, rtol=1e-9, what="eps4 across classes")
    assert_close(o_b.R_F, o_b.eps4 / float(CAR.eps4(1.0)), rtol=1e-14, what="R_F")
    assert_close(o_d.value / o_b.value, 4.0, rtol=1e-10, what="RMS ratio D/B = sqrt(16)")
    # Independent check of the minimum: scipy's bounded scalar search on the same measure.
    from scipy.optimize import minimize_scalar

    f = criteria.road_criterion("comfort_iso2631", CAR, "B", 20.0)

    def fun(x):
        return float(f(jaxsusp.Design(CAR.eps1, CAR.eps2, CAR.eps3, math.exp(x))))

    res = minimize_scalar(
        fun, bounds=(math.log(0.05), math.log(20.0)), method="bounded", options={"xatol": 1e-9}
    )
    assert_close(o_b.eps4[1], math.exp(res.x), rtol=1e-4, what="eps4 vs minimize_scalar")
    assert_close(o_b.value[1], res.fun, rtol=1e-10, what="value vs minimize_scalar")


def test_one_field_of_the_optimiser_is_that_field_of_the_response():
    # comfort_optimum evaluates only its criterion (`traced_road_field`, index an input of
    # its program); each index is the RoadResponse field of that position.
    d = jaxsusp.Design(CAR.eps1, CAR.eps2, CAR.eps3, 0.7)
    g_v = float(criteria.road_velocity_psd("C", 20.0))
    full = criteria.road_response(d, CAR, "C", 20.0)
    one = jax.jit(lambda k: criteria.traced_road_field(d, CAR, g_v, k))
    for k, name in enumerate(criteria.RoadResponse._fields):
        assert_close(one(k), getattr(full, name), rtol=1e-14, what=name)
        assert criteria.criterion_field(_NAME_OF[name]) == name
    assert np.isnan(float(criteria.traced_road_field(d, CAR, -1.0, 0)))  # a bad PSD: NaN


_NAME_OF = {field: name for name, field in criteria.ROAD_CRITERIA.items()}
