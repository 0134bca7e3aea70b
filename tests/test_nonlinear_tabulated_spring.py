"""The nonlinear model on a tabulated spring: solve_ivp with SciPy's spline, and the small-amplitude limit."""

import jax.numpy as jnp
import numpy as np
from scipy.integrate import solve_ivp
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


def ref_flow(P_1, P_2, C, k, b=0.3, a=0.999):
    """ISO 6358 mass flow in plain Python (docs/model.md §7)."""
    P_U, P_D = max(P_1, P_2), min(P_1, P_2)
    x = P_D / P_U
    T_U = k["T_0"] * (P_U / k["P_0"]) ** ((k["n"] - 1) / k["n"])
    if x <= b:
        phi = 1.0
    elif x <= a:
        phi = np.sqrt(1 - ((x - b) / (1 - b)) ** 2)
    else:
        phi = np.sqrt(1 - ((a - b) / (1 - b)) ** 2) * (1 - x) / (1 - a)
    return np.sign(P_1 - P_2) * C * P_U * k["rho"] * np.sqrt(k["T_ANR"] / T_U) * phi


def ref_rhs(t, y, C, z, k, area, volume):
    z_s, v_s, z_u, v_u, P_1, P_2 = y
    h = k["h_0"] + z_s - z_u
    V_1, A = volume(h), area(h)
    F = (P_1 - k["P_A"]) * A
    G = ref_flow(P_1, P_2, C, k)
    e = (k["n"] - 1) / k["n"]
    nRT = k["n"] * k["R"] * k["T_0"]
    dV_1 = volume(h, 1) * (v_s - v_u)
    return [
        v_s,
        F / k["m_s"] - k["g"],
        v_u,
        (-F + k["m_s"] * k["g"] + k["k_t"] * (z(t) - z_u)) / k["m_u"],
        -nRT / V_1 * (P_1 / k["P_0"]) ** e * G - k["n"] * P_1 / V_1 * dV_1,
        nRT / k["V_20"] * (P_2 / k["P_0"]) ** e * G,
    ]


def test_trajectory_on_tabulated_spring_matches_solve_ivp():
    area, volume = CubicSpline(H, A_TAB), CubicSpline(H, V_TAB)
    k = dict(K, P_0=K["P_A"] + K["m_s"] * K["g"] / float(area(K["h_0"])))
    Z, f, C, t1 = 8e-3, 1.5, 5e-9, 2.0  # a large stroke, so the curvature of the table matters
    ts = np.linspace(0.0, t1, 41)
    sim = nl.simulate(CAR, nl.Orifice(C), nl.harmonic(Z, f), t1, ts, rtol=1e-11, atol=1e-11)
    assert bool(sim.ok)
    ref = solve_ivp(
        ref_rhs,
        (0.0, t1),
        [0, 0, 0, 0, k["P_0"], k["P_0"]],
        method="Radau",
        t_eval=ts,
        rtol=1e-10,
        atol=[1e-13, 1e-12, 1e-13, 1e-12, 1e-7, 1e-7],
        args=(C, lambda t: Z * np.sin(2 * np.pi * f * t), k, area, volume),
    )
    assert ref.success
    for i, name in enumerate(["z_s", "v_s", "z_u", "v_u"]):
        r = ref.y[i]
        assert_close(getattr(sim, name), r, rtol=1e-6, atol=1e-6 * np.abs(r).max(), what=name)
    for i, name in [(4, "P_1"), (5, "P_2")]:
        r = ref.y[i] - k["P_0"]
        got = np.asarray(getattr(sim, name)) - k["P_0"]
        assert_close(got, r, rtol=1e-6, atol=1e-6 * np.abs(r).max(), what=name + " - P_0")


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
