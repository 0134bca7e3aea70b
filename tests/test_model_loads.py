"""Load cases (QuarterCar.with_load) against scipy.optimize.brentq and the gas law by hand."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from constants import P_A, G
from scipy.interpolate import CubicSpline
from scipy.optimize import brentq
from tolerance import assert_close

from jaxsusp import QuarterCar
from jaxsusp.model.spring import AirSpring

H = np.linspace(0.10, 0.23, 30)  # m
A_TAB = 0.0167 - 0.11 * (H - 0.165) + 0.8 * (H - 0.165) ** 2  # m²
V_TAB = 0.0029 + 0.0169 * (H - 0.165) + 0.05 * (H - 0.165) ** 2  # m³


def reference_height(area, volume, h_0, m_ref, V_20, m_new, lo, hi):
    """Unlevelled static height by brentq: fixed air mass, isothermal over spring + reservoir."""
    P_ref = P_A + m_ref * G / area(h_0)
    M = P_ref * (volume(h_0) + V_20)  # proportional to the air mass (R T_0 cancels)

    def residual(h):
        return (M / (volume(h) + V_20) - P_A) * area(h) - m_new * G

    return brentq(residual, lo, hi, xtol=1e-15, rtol=1e-15, maxiter=200)


def test_levelled_load_keeps_height_and_sets_pressure():
    car = QuarterCar.paper_table1()
    laden = car.with_load(400.0)
    assert laden.h_0 == car.h_0
    assert_close(laden.P_0, P_A + 400.0 * G / 0.01667, rtol=1e-15)
    n, A, v, V = 1.4, 0.01667, 0.01686, 0.00292
    assert_close(laden.k_v1, n * (P_A + 400.0 * G / A) * v * A / V, rtol=1e-14)
    assert_close(laden.eps1, 50.0 / 400.0, rtol=1e-15)


@pytest.mark.parametrize("m_new", [150.0, 285.0, 400.0, 600.0])
def test_unlevelled_linear_spring_matches_brentq(m_new):
    car = QuarterCar.paper_table1()
    new = car.with_load(m_new, levelled=False)

    def area(h):
        return 0.01667 - 0.1138 * (h - 0.165)

    def volume(h):
        return 0.00292 + 0.01686 * (h - 0.165)

    ref = reference_height(area, volume, 0.165, 285.0, 0.012, m_new, 0.0, 0.3)
    assert_close(new.h_0, ref, rtol=1e-12, what="static height")
    # the air mass is that of the trimmed car, and the new trim carries the load
    assert_close(new.air_mass, car.air_mass, rtol=1e-12, what="air mass")
    assert_close((new.P_0 - P_A) * area(new.h_0), m_new * G, rtol=1e-12, what="equilibrium")


@pytest.mark.parametrize("m_new", [200.0, 285.0, 350.0, 420.0])
def test_unlevelled_tabulated_spring_matches_brentq(m_new):
    car = QuarterCar(spring=AirSpring.from_table(H, A_TAB, V_TAB), h_0=0.17, V_20=0.008)
    new = car.with_load(m_new, levelled=False)
    area, volume = CubicSpline(H, A_TAB), CubicSpline(H, V_TAB)  # not-a-knot, like the package
    ref = reference_height(area, volume, 0.17, 285.0, 0.008, m_new, H[0], H[-1])
    assert_close(new.h_0, ref, rtol=1e-10, what="static height")
    assert_close(new.V_10, volume(ref), rtol=1e-10, what="V_1 at the new height")


def test_unreachable_load_names_load_and_range():
    car = QuarterCar(spring=AirSpring.from_table(H, A_TAB, V_TAB), h_0=0.17, V_20=0.008)
    lo_h, hi_h = H[0], H[-1]
    P_ref = P_A + 285.0 * G / float(car.A_0)
    M = P_ref * (float(car.V_10) + 0.008)

    def load(h):
        return (M / (CubicSpline(H, V_TAB)(h) + 0.008) - P_A) * CubicSpline(H, A_TAB)(h) / G

    with pytest.raises(ValueError, match=r"load m_s = 2000 kg is out of reach") as err:
        car.with_load(2000.0, levelled=False)
    msg = str(err.value)
    assert f"{load(hi_h):g}" in msg and f"{load(lo_h):g}" in msg, msg
    with pytest.raises(ValueError, match=r"load m_s = 50 kg is out of reach"):
        car.with_load(50.0, levelled=False)
    with pytest.raises(ValueError, match=r"m_s \(sprung mass, kg\)"):
        car.with_load(-1.0)


def test_unlevelled_under_jit_gives_nan_out_of_reach_and_derivatives():
    car = QuarterCar(spring=AirSpring.from_table(H, A_TAB, V_TAB), h_0=0.17, V_20=0.008)
    h = jax.jit(lambda m: car.with_load(m, levelled=False).h_0)(jnp.array([300.0, 5000.0]))
    assert np.isfinite(h[0]) and np.isnan(h[1])

    def height(V_20):
        return car.with_reservoir(V_20).with_load(350.0, levelled=False).h_0

    area, volume = CubicSpline(H, A_TAB), CubicSpline(H, V_TAB)

    def ref(V_20):
        return reference_height(area, volume, 0.17, 285.0, V_20, 350.0, H[0], H[-1])

    fd = (ref(0.008 + 1e-7) - ref(0.008 - 1e-7)) / 2e-7
    assert_close(jax.grad(height)(0.008), fd, rtol=1e-5, what="dh/dV_20")
    batch = car.with_load(jnp.array([250.0, 350.0]), levelled=False)
    assert_close(batch.h_0[1], ref(0.008), rtol=1e-10, what="batched load")


def test_unlevelled_load_on_a_spring_whose_force_rises_with_height_is_refused_as_unstable():
    # A table whose area grows 0.05 m^2/m: by an independent spline of the same table the
    # static force rises with height across it, so no height is a stable equilibrium.
    lin = QuarterCar(alpha=0.05)
    h0 = float(lin.h_0)
    h = np.linspace(h0 - 0.12, h0 + 0.12, 30)
    area = float(lin.A_0) + 0.05 * (h - h0)
    volume = float(lin.V_10) + float(lin.v) * (h - h0)
    car = QuarterCar(spring=AirSpring.from_table(h, area, volume), h_0=h0)
    P0, PA, V20 = float(car.P_0), float(car.P_A), float(car.V_20)
    hs = np.linspace(h[0], h[-1], 400)
    force = P0 * (CubicSpline(h, volume)(h0) + V20) / (CubicSpline(h, volume)(hs) + V20) - PA
    force *= CubicSpline(h, area)(hs)
    assert np.all(np.diff(force) > 0)
    with pytest.raises(ValueError, match="no height is a stable equilibrium.*levelled=True"):
        car.with_load(float(car.m_s), levelled=False)
    assert float(car.with_load(300.0).m_s) == 300.0  # levelled: fine
