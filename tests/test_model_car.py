"""QuarterCar's derived quantities (docs/model.md §1-§3), eq. 21, hardware round trips and SI designs."""

import warnings

import constants as c
import numpy as np
import pytest
from tolerance import assert_close

import jaxsusp
from jaxsusp import QuarterCar
from jaxsusp.model.sizing import ImplausibleHardwareWarning, physical_designs


def test_table1_derived_quantities():
    car = QuarterCar.paper_table1()
    assert_close(car.P_0, 2.67717e5, rtol=2e-6)
    assert_close(
        [car.k_v1, car.k_v12, car.k_a, car.k_s, car.k_sv],
        [36075.7, 7060.4, 19086.2, 55162.0, 26146.6],
        rtol=0,
        atol=0.051,
        what="stiffnesses",
    )
    assert_close(car.C_2, 1.0186e-7, rtol=5e-5)
    assert_close(car.omega_s, 13.9123, rtol=1e-5)
    assert_close(car.omega_s / (2 * np.pi), 2.214, rtol=2e-4)


def test_table1_dimensionless():
    car = QuarterCar.paper_table1()
    assert_close([car.eps1, car.eps2, car.eps3], [0.175439, 2.10972, 0.689525], rtol=3e-6)
    assert_close([car.eps4(8e6), car.eps4(0.5e6)], [4.68092, 0.292557], rtol=2e-6)
    d = car.design(8e6)
    assert_close(
        [d.eps1, d.eps2, d.eps3, d.eps4], [0.175439, 2.10972, 0.689525, 4.68092], rtol=3e-6
    )


def test_independent_stiffness_formulas():
    """k_s and k_sv straight from the gas law: F = (P - P_A) A with P V^n constant."""
    car = QuarterCar.paper_table1()
    P0 = car.P_A + car.m_s * car.g / car.A_0
    for volume, expect in ((car.V_10, car.k_s), (car.V_10 + car.V_20, car.k_sv)):
        dz = 1e-7  # a compression dz shrinks the volume by v dz and the area grows by -alpha dz
        P = P0 * (volume / (volume - car.v * dz)) ** car.n
        force = (P - car.P_A) * (car.A_0 - car.alpha * dz)
        assert_close((force - (P0 - car.P_A) * car.A_0) / dz, expect, rtol=1e-5)


def test_orifice_resistance_pairs():
    assert_close(jaxsusp.orifice_resistance(5e-9), 8e6, rtol=1e-12)
    assert_close(jaxsusp.orifice_resistance(80e-9), 0.5e6, rtol=1e-12)
    assert_close(jaxsusp.conductance(jaxsusp.orifice_resistance(3.3e-8)), 3.3e-8, rtol=1e-14)
    with pytest.raises(ValueError, match="C must be"):
        jaxsusp.orifice_resistance(-1e-9)
    with pytest.raises(ValueError, match="b_star"):
        jaxsusp.orifice_resistance(1e-9, b_star=1.5)


def test_hardware_reproduces_table1():
    car = QuarterCar.paper_table1()
    hw = jaxsusp.size_hardware(car, car.eps2, car.eps4(8e6))
    assert_close([hw.V_20, hw.R_F, hw.C], [0.012, 8e6, 5e-9], rtol=1e-12)


@pytest.mark.parametrize("eps2, eps4", [(1.05, 0.02), (1.5, 1.0), (2.5, 20.0), (2.85, 3.0)])
def test_hardware_round_trip(eps2, eps4):
    car = QuarterCar.paper_table1()
    hw = jaxsusp.size_hardware(car, eps2, eps4)
    assert hw.V_20 > 0 and hw.R_F > 0 and hw.C > 0
    d = car.with_reservoir(hw.V_20).design(hw.R_F)
    assert_close([d.eps2, d.eps4], [eps2, eps4], rtol=1e-12)
    assert_close([d.eps1, d.eps3], [car.eps1, car.eps3], rtol=1e-15)


@pytest.mark.parametrize("eps2", [1.0, 0.5, 2.9, 5.18])
def test_hardware_unreachable_says_range(eps2):
    car = QuarterCar.paper_table1()
    with pytest.raises(ValueError, match=r"eps2 must lie in \(1, 2.89"):
        jaxsusp.size_hardware(car, eps2, 1.0)


def test_hardware_bad_eps4():
    with pytest.raises(ValueError, match="eps4"):
        jaxsusp.size_hardware(QuarterCar.paper_table1(), 2.0, 0.0)


def test_hardware_reports_volume_ratio_and_warns_when_implausible():
    car = QuarterCar.paper_table1()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        hw = jaxsusp.size_hardware(car, car.eps2, car.eps4(8e6))
    assert_close(hw.volume_ratio, 0.012 / 0.00292, rtol=1e-12)
    assert hw.plausible
    with pytest.warns(
        ImplausibleHardwareWarning, match=r"times the spring volume \(more than the stated 10x\)"
    ):
        big = jaxsusp.size_hardware(car, 2.85, 1.0)
    assert big.volume_ratio > 10 and not big.plausible
    assert_close(big.volume_ratio, big.V_20 / 0.00292, rtol=1e-14)
    with pytest.warns(ImplausibleHardwareWarning, match="stated 2x"):
        jaxsusp.size_hardware(car, car.eps2, 1.0, max_volume_ratio=2.0)


def test_physical_designs_match_cars_built_by_hand():
    car = QuarterCar.paper_table1()
    V, C, m = [0.006, 0.012, 0.02], [5e-9, 8e-8], [250.0, 400.0]
    d, xy = physical_designs(car, V_20=V, C=C, m_s=m)
    assert d.eps2.shape == (3, 2, 2) and xy["R_F"].shape == (3, 2, 2)
    for i, j, k in [(0, 0, 0), (1, 0, 0), (2, 1, 1)]:
        P_0 = c.P_A + m[k] * c.G / c.A_0
        k_v1 = c.N * P_0 * c.V_SLOPE * c.A_0 / c.V_10
        k_v12 = c.N * P_0 * c.V_SLOPE * c.A_0 / (c.V_10 + V[i])
        k_s = k_v1 - c.ALPHA * (P_0 - c.P_A)
        R_F = (1 - c.B_STAR) / (c.RHO_ANR * C[j])
        T = R_F * V[i] / (c.N * c.R_GAS * c.T_0) * k_v12 / k_v1
        eps2 = k_s / (k_v12 - c.ALPHA * (P_0 - c.P_A))
        expect = [c.M_U / m[k], eps2, k_s / c.K_T, np.sqrt(k_s / m[k]) * T * eps2]
        assert_close(
            [d.eps1[i, j, k], d.eps2[i, j, k], d.eps3[i, j, k], d.eps4[i, j, k]], expect, rtol=1e-12
        )
        assert_close(xy["volume_ratio"][i, j, k], V[i] / 0.00292, rtol=1e-14)
    by_R, xy_R = physical_designs(car, V_20=V, R_F=xy["R_F"][0, :, 0], m_s=m)
    assert_close(by_R.eps4, d.eps4, rtol=1e-12, what="C and R_F axes agree")
    assert_close(xy_R["C"], xy["C"], rtol=1e-12)
    with pytest.raises(ValueError, match="exactly one of C or R_F"):
        physical_designs(car, V_20=V)
    with pytest.raises(ValueError, match="V_20 must be finite and > 0"):
        physical_designs(car, V_20=[-1.0], C=C)
