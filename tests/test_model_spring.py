"""AirSpring (linear laws, tables, datasheets) and QuarterCar(spring=) against hand-derived references."""

import re
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from constants import TABLE1
from tolerance import assert_close

from jaxsusp import QuarterCar
from jaxsusp.model.spring import (
    AirSpring,
    ImplausibleSpringWarning,
    LinearAirSpring,
    TabulatedAirSpring,
)

H = np.linspace(0.10, 0.23, 30)  # m
LAW = {k: TABLE1[k] for k in ("h_0", "A_0", "alpha", "V_10", "v")}


def linear_area(h):
    return LAW["A_0"] + LAW["alpha"] * (h - LAW["h_0"])


def linear_volume(h):
    return LAW["V_10"] + LAW["v"] * (h - LAW["h_0"])


# A quartic spring and its derivatives, by hand (d = h - 0.165 m).
A_COEF = (0.0167, -0.11, 0.8, -5.0, 20.0)  # m², m, 1, 1/m, 1/m²
V_COEF = (0.0029, 0.0169, 0.05, 0.2, -1.0)


def poly(c, h, deriv=False):
    d = np.asarray(h) - 0.165
    if deriv:
        return c[1] + 2 * c[2] * d + 3 * c[3] * d**2 + 4 * c[4] * d**3
    return c[0] + c[1] * d + c[2] * d**2 + c[3] * d**3 + c[4] * d**4


def stiffnesses_by_hand(A, dA, V, dV, m_s=285.0, V_20=0.012, P_A=1e5, g=9.81, n=1.4):
    P_0 = P_A + m_s * g / A
    k_v1 = n * P_0 * A * dV / V
    k_v12 = n * P_0 * A * dV / (V + V_20)
    k_a = -dA * (P_0 - P_A)
    return dict(P_0=P_0, k_v1=k_v1, k_v12=k_v12, k_a=k_a, k_s=k_v1 + k_a, k_sv=k_v12 + k_a)


def test_linear_spring_is_the_paper_car_exactly():
    car = QuarterCar(spring=AirSpring.linear(**LAW))
    ref = QuarterCar.paper_table1()
    for name in ("P_0", "k_v1", "k_v12", "k_a", "k_s", "k_sv", "eps1", "eps2", "eps3", "omega_s"):
        assert float(getattr(car, name)) == float(getattr(ref, name)), name
    assert isinstance(ref.spring, LinearAirSpring)
    assert ref.A_0 == 0.01667 and ref.alpha == -0.1138 and ref.v == 0.01686 and ref.V_10 == 0.00292


def test_old_keyword_form_builds_the_linear_spring():
    car = QuarterCar(h_0=0.2, A_0=0.02, alpha=-0.05, v=0.02, V_10=0.004, m_s=300.0)
    assert (car.A_0, car.alpha, car.v, car.V_10) == (0.02, -0.05, 0.02, 0.004)
    assert_close(car.area(0.21), 0.02 - 0.05 * 0.01, rtol=1e-15)
    assert_close(car.k_a, 0.05 * 300.0 * 9.81 / 0.02, rtol=1e-14)


def test_linear_table_reproduces_linear_spring():
    """A table sampled from the linear laws on 30 points: stiffnesses and eps1-eps4 to 1e-6."""
    tab = QuarterCar(spring=AirSpring.from_table(H, linear_area(H), linear_volume(H)))
    ref = QuarterCar.paper_table1()
    for name in ("P_0", "k_v1", "k_v12", "k_a", "k_s", "k_sv", "C_2", "omega_s"):
        assert_close(getattr(tab, name), getattr(ref, name), rtol=1e-6, what=name)
    d, e = tab.design(8e6), ref.design(8e6)
    assert_close(
        [d.eps1, d.eps2, d.eps3, d.eps4], [e.eps1, e.eps2, e.eps3, e.eps4], rtol=1e-6, what="eps"
    )


@pytest.mark.parametrize("h_0", [0.13, 0.165, 0.2])
def test_polynomial_table_matches_hand_derivatives(h_0):
    spring = AirSpring.from_table(H, poly(A_COEF, H), poly(V_COEF, H))
    car = QuarterCar(spring=spring, h_0=h_0)
    ref = stiffnesses_by_hand(
        poly(A_COEF, h_0), poly(A_COEF, h_0, True), poly(V_COEF, h_0), poly(V_COEF, h_0, True)
    )
    for name, value in ref.items():
        assert_close(getattr(car, name), value, rtol=1e-4, what=name)
    assert_close(car.alpha, poly(A_COEF, h_0, True), rtol=1e-4, what="A_e'")
    assert_close(car.v, poly(V_COEF, h_0, True), rtol=1e-4, what="V_1'")


def test_derivatives_through_jax_and_smoothness():
    spring = AirSpring.from_table(H, poly(A_COEF, H), poly(V_COEF, H))
    h = jnp.linspace(0.101, 0.229, 7)
    assert_close(jax.vmap(jax.grad(spring.area))(h), spring.area_slope(h), rtol=1e-12)
    assert_close(jax.vmap(jax.grad(spring.volume))(h), spring.volume_slope(h), rtol=1e-12)
    # C¹ (indeed C²) across an interior knot: one-sided slopes agree
    k, e = H[11], 1e-9
    assert_close(
        spring.area_slope(k - e), spring.area_slope(k + e), rtol=1e-6, what="slope at knot"
    )
    assert_close(spring.area(k), poly(A_COEF, k), rtol=1e-12, what="interpolates the table")


def test_outside_the_table_raises_eagerly_and_is_nan_under_jit():
    spring = AirSpring.from_table(H, linear_area(H), linear_volume(H))
    with pytest.raises(
        ValueError, match=r"height h = 0.25 m is outside the spring's table \[0.1, 0.23\]"
    ):
        spring.area(0.25)
    with pytest.raises(ValueError, match="outside the spring's table"):
        spring.volume(np.array([0.12, 0.05]))
    assert np.isnan(float(jax.jit(spring.area)(0.25)))
    assert np.isnan(float(jax.jit(spring.volume_slope)(0.05)))
    with pytest.raises(ValueError, match=r"QuarterCar.h_0 .* must lie in the spring's table"):
        QuarterCar(spring=spring, h_0=0.3)


GOOD = dict(height=H, area=linear_area(H), volume=linear_volume(H))


def _with(name, row, value):
    table = {k: np.array(v) for k, v in GOOD.items()}
    table[name][row] = value
    return table


@pytest.mark.parametrize(
    "table, message",
    [
        (dict(GOOD, height=H[:3], area=H[:3], volume=H[:3]), r"height needs at least 4 points"),
        (_with("height", 7, H[6]), r"height must increase strictly; row 7"),
        (_with("height", 3, 0.5), r"height must increase strictly; row 4"),
        (_with("area", 5, -0.01), r"area must be finite and > 0 m²; row 5: area\[5\] = -0.01"),
        (_with("area", 2, np.nan), r"area must be finite and > 0 m²; row 2"),
        (_with("volume", 9, 0.0), r"volume must be finite and > 0 m³; row 9"),
        (_with("height", 0, -0.1), r"height must be finite and > 0 m; row 0"),
        (dict(GOOD, area=linear_area(H)[:-1]), r"area must have one row per height \(30\)"),
        (dict(GOOD, volume=np.ones((30, 2))), r"volume must be one-dimensional"),
    ],
)
def test_bad_tables_name_the_array_and_row(table, message):
    with pytest.raises(ValueError, match=message):
        AirSpring.from_table(table["height"], table["area"], table["volume"])


def test_a_volume_that_falls_or_is_not_in_m3_warns_and_a_bellows_does_not():
    # dV_1/dh = A_e for a bellows (virtual work at constant gauge pressure)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        AirSpring.from_table(**GOOD)
        AirSpring.from_table(H, poly(A_COEF, H), poly(V_COEF, H))
    falls = _with("volume", 12, linear_volume(H)[11] * 0.999)
    with pytest.warns(ImplausibleSpringWarning, match=r"grow with height.*rows 11-12: volume"):
        s = AirSpring.from_table(falls["height"], falls["area"], falls["volume"])
    assert isinstance(s, TabulatedAirSpring)  # a warning: the spring is still built
    litres = 1e3 * linear_volume(H)
    ratio = np.median(np.diff(litres) / np.diff(H) / (0.5 * (GOOD["area"][1:] + GOOD["area"][:-1])))
    with pytest.warns(
        ImplausibleSpringWarning, match=re.escape(f"{ratio:.3g} times the effective area")
    ):
        AirSpring.from_table(H, GOOD["area"], litres)
    p = np.array([2e5, 4e5])
    with pytest.warns(ImplausibleSpringWarning, match=r"units of area \(m²\) and volume"):
        AirSpring.from_datasheet(H, p, p[:, None] * 1e4 * GOOD["area"][None, :], GOOD["volume"])


def test_datasheet_fit_recovers_area_and_reports_residual():
    p = np.array([2e5, 3e5, 5e5, 7e5])  # Pa gauge
    F = p[:, None] * poly(A_COEF, H)[None, :]
    exact = AirSpring.from_datasheet(H, p, F, poly(V_COEF, H))
    assert isinstance(exact, TabulatedAirSpring)
    assert_close(exact.area_table, poly(A_COEF, H), rtol=1e-14)
    assert exact.fit.max_residual < 1e-9
    noise = np.random.default_rng(0).normal(0.0, 5.0, F.shape)  # N
    noisy = AirSpring.from_datasheet(H, p, F + noise, poly(V_COEF, H))
    a = np.array(
        [np.linalg.lstsq(p[:, None], (F + noise)[:, j], rcond=None)[0][0] for j in range(30)]
    )
    assert_close(noisy.area_table, a, rtol=1e-12, what="least-squares area")
    r = F + noise - p[:, None] * a[None, :]
    assert_close(noisy.fit.rms_residual, np.sqrt(np.mean(r**2)), rtol=1e-10)
    assert_close(noisy.fit.max_residual, np.abs(r).max(), rtol=1e-10)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(gauge_pressures=[2e5, -1e5]), r"gauge_pressures must be finite and > 0 Pa; row 1"),
        (dict(forces=np.ones((3, 30))), r"forces must have shape .* \(2, 30\)"),
        (
            dict(forces=np.r_[[np.ones(30)], [np.r_[np.ones(4), -1.0, np.ones(25)]]]),
            r"forces\[1\].*row 4",
        ),
    ],
)
def test_bad_datasheets(kwargs, message):
    args = dict(
        height=H, gauge_pressures=[2e5, 4e5], forces=np.ones((2, 30)), volume=linear_volume(H)
    )
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        AirSpring.from_datasheet(**args)


def test_spring_and_car_validation():
    with pytest.raises(ValueError, match=r"AirSpring.v \(dV_1/dh, m²\)"):
        AirSpring.linear(0.165, 0.01667, -0.1138, 0.00292, -0.01)
    with pytest.raises(ValueError, match="either spring= or the linear laws"):
        QuarterCar(spring=AirSpring.linear(**LAW), A_0=0.02)
    with pytest.raises(ValueError, match="QuarterCar.spring must be an AirSpring"):
        QuarterCar(spring="table")
    with pytest.warns(ImplausibleSpringWarning, match="grow with height"):
        falling = AirSpring.from_table(H, linear_area(H), linear_volume(H)[::-1].copy())
    with pytest.raises(ValueError, match=r"QuarterCar.v \(dV_1/dh at h_0, m²\)"):
        QuarterCar(spring=falling)


def test_batched_car_on_a_table_and_repr():
    spring = AirSpring.from_table(H, poly(A_COEF, H), poly(V_COEF, H))
    car = QuarterCar(spring=spring, m_s=jnp.array([250.0, 300.0]), h_0=jnp.array([0.15, 0.17]))
    assert car.k_s.shape == (2,)
    one = QuarterCar(spring=spring, m_s=300.0, h_0=0.17)
    assert_close(car.k_s[1], one.k_s, rtol=1e-14)
    assert "spring=TabulatedAirSpring(30 points, h in [0.1, 0.23] m)" in repr(one)
    assert "A_0=0.0161694" in repr(one)
    assert jax.jit(lambda c: c.k_s)(one) == pytest.approx(float(one.k_s), rel=1e-14)
