"""The nonlinear model on a tabulated spring: solve_ivp with SciPy's spline, and the small-amplitude limit."""

import jax.numpy as jnp
import numpy as np
import pytest
from nonlinear_reference import assert_trajectory_matches, radau_trajectory, ref_rhs_table
from scipy.interpolate import CubicSpline
from tolerance import assert_close

from jaxsusp import QuarterCar
from jaxsusp import nonlinear as nl
from jaxsusp.model.spring import AirSpring

H = np.linspace(0.10, 0.23, 30)  # m
D = H - 0.165
A_TAB = 0.0167 - 0.11 * D + 0.8 * D**2 - 5.0 * D**3  # m²
V_TAB = 0.0029 + 0.0169 * D + 0.05 * D**2  # m³
CAR = QuarterCar(spring=AirSpring.from_table(H, A_TAB, V_TAB), h_0=0.16)
K = dict(P_A=1e5, g=9.81, n=1.4, R=287.05, T_0=293.15, rho=1.185, T_ANR=293.15)
K.update(m_s=285.0, m_u=50.0, k_t=80000.0, V_20=0.012, h_0=0.16)


def test_trajectory_on_tabulated_spring_matches_solve_ivp():
    area, volume = CubicSpline(H, A_TAB), CubicSpline(H, V_TAB)
    k = dict(K, P_0=K["P_A"] + K["m_s"] * K["g"] / float(area(K["h_0"])))
    Z, f, C, t1 = 8e-3, 1.5, 5e-9, 2.0  # a large stroke, so the curvature of the table matters
    ts = np.linspace(0.0, t1, 41)
    sim = nl.simulate(CAR, nl.Orifice(C), nl.harmonic(Z, f), t1, ts, rtol=1e-11, atol=1e-11)
    assert bool(sim.ok)
    road = lambda t: Z * np.sin(2 * np.pi * f * t)  # noqa: E731
    ref = radau_trajectory(ref_rhs_table, t1, ts, k["P_0"], (C, road, k, area, volume))
    assert_trajectory_matches(sim, ref, k["P_0"], rtol=1e-6)


@pytest.mark.slow
def test_small_amplitude_on_tabulated_spring_is_the_tangent_linearisation():
    """10 µm: the nonlinear model equals the linearised one (tangent R_F) to 0.5 % over 0.5-8 Hz."""
    f = np.array([0.5, 1.0, 1.5, 2.2, 3.0, 4.0, 6.0, 8.0])
    o = nl.Orifice(5e-9)
    fr = nl.frequency_response(CAR, o, 1e-5, f, rtol=1e-9, atol=1e-9, max_periods=300)
    assert bool(jnp.all(fr.ok)), (fr.converged, fr.periods)
    lin = nl.linear_frequency_response(CAR, nl.tangent_resistance(CAR, o), f)
    for name in ("z_s", "z_u", "travel", "tyre_force"):
        assert_close(getattr(fr, name), getattr(lin, name), rtol=5e-3, what=name + " 10 µm")
    # the tabulated car is not the paper's: its linearisation at h_0 differs from Table 1
    assert abs(float(CAR.k_s) / float(QuarterCar().k_s) - 1) > 0.01
