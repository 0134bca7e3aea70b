"""design_hardware: no false "infeasible" on a coarse grid, and restarts past a wrong KKT root.

References: SciPy quad road integrals (tests/hardware_reference.py, no jaxsusp
code) and, for the datasheet car of notebook 07, the same transfer functions
(docs/model.md §2-§4) written here for any linearised spring, with an ISO
2631-1 Wk weighting written from the standard (checked at its 6.3 Hz value).
The datasheet spring's A_e, dA_e/dh, V_1, dV_1/dh at h_0 are the car's data.
"""

import re

import numpy as np
import pytest
from constants import B_STAR, P_A, R_GAS, RHO_ANR, T_0, TABLE1, G, N
from hardware_reference import _integral, log_neighbours, phasors, road_rms, unlevelled_trim
from tolerance import assert_close

import jaxsusp
from jaxsusp import QuarterCar
from jaxsusp.model.spring import AirSpring
from jaxsusp.optimise.hardware_design import design_hardware


def wk(f):
    """ISO 2631-1:1997 Wk weighting (Annex A), complex, at f (Hz)."""
    s = 2j * np.pi * f

    def quad2(fc, q):
        p = s / (2 * np.pi * fc)
        return p**2 + p / q + 1

    high = (s / (2 * np.pi * 0.4)) ** 2 / quad2(0.4, 1 / np.sqrt(2))
    low = 1 / quad2(100.0, 1 / np.sqrt(2))
    trans = (1 + s / (2 * np.pi * 12.5)) / quad2(12.5, 0.63)
    step = (2.37 / 3.35) ** 2 * quad2(2.37, 0.91) / quad2(3.35, 0.91)
    return high * low * trans * step


def general_phasors(c, m_s, V_20, C, f):
    """(X_s, X_u) per unit road displacement for a levelled car c: dict of its linearisation."""
    P = P_A + m_s * G / c["A"]
    k_v1 = N * P * c["v"] * c["A"] / c["V"]
    k_v12 = N * P * c["v"] * c["A"] / (c["V"] + V_20)
    k_a = -c["alpha"] * (P - P_A)
    C_2, R_F = V_20 / (N * R_GAS * T_0), (1 - B_STAR) / (RHO_ANR * C)
    s = 2j * np.pi * f
    K = k_a + k_v12 * (1 + s * R_F * C_2) / (1 + s * R_F * C_2 * k_v12 / k_v1)
    det = (m_s * s**2 + K) * (c["m_u"] * s**2 + K + c["k_t"]) - K**2
    return K * c["k_t"] / det, (m_s * s**2 + K) * c["k_t"] / det


def general_rms(c, m_s, V_20, C, road_class="B", speed=20.0):
    """(acc_wk_rms m/s², travel_rms m, tyre_load_ratio) by quad on an ISO 8608 road."""
    G_v = (2 * np.pi * 0.1) ** 2 * 16e-6 * 4.0 ** "ABCDEFGH".index(road_class) * speed

    def acc_wk(f):
        X_s, _ = general_phasors(c, m_s, V_20, C, f)
        return (2 * np.pi * f) ** 2 * abs(wk(f) * X_s) ** 2 * G_v

    def travel(f):
        X_s, X_u = general_phasors(c, m_s, V_20, C, f)
        return abs(X_s - X_u) ** 2 * G_v / (2 * np.pi * f) ** 2

    def tyre(f):
        _, X_u = general_phasors(c, m_s, V_20, C, f)
        return c["k_t"] ** 2 * abs(1 - X_u) ** 2 * G_v / (2 * np.pi * f) ** 2

    a, t, q = (np.sqrt(_integral(fn)) for fn in (acc_wk, travel, tyre))
    return a, t, q / ((m_s + c["m_u"]) * G)


# Notebook 07: a datasheet spring, levelled loads 300 and 420 kg, class B at 20 m/s.
NB_LOADS, NB_TRAVEL, NB_TYRE = [300.0, 420.0], 0.0085, 0.28
NB_BOUNDS = ((2e-3, 2.4e-2), (1e-9, 1e-7))


@pytest.fixture(scope="module")
def datasheet():
    height = np.linspace(0.10, 0.22, 13)
    gauge = np.array([3e5, 5e5, 7e5])
    dh = height - 0.16
    forces = np.round(gauge[:, None] * (0.0170 - 0.090 * dh + 0.6 * dh**2 - 4.0 * dh**3), -1)
    spring = AirSpring.from_datasheet(height, gauge, forces, 0.0030 + 0.0172 * dh + 0.02 * dh**2)
    car = QuarterCar(spring=spring, h_0=0.16, m_s=300.0, m_u=45.0, k_t=200_000.0, V_20=0.008)
    lin = dict(A=float(car.A_0), alpha=float(spring.area_slope(0.16)), V=float(car.V_10))
    lin.update(v=float(spring.volume_slope(0.16)), m_u=45.0, k_t=200_000.0)
    d = design_hardware(
        car, NB_LOADS, "B", 20.0, objective="acc_wk_rms", travel_limit=NB_TRAVEL,
        tyre_load_limit=NB_TYRE, V_20_bounds=NB_BOUNDS[0], C_bounds=NB_BOUNDS[1], grid=12,
        model="tangent", verify=False,
    )  # fmt: skip
    return lin, d


def test_the_references_agree_with_the_standard_and_the_table1_reference():
    assert_close(abs(wk(6.3)), 1.054, rtol=2e-3, what="|Wk| at 6.3 Hz (ISO 2631-1 table)")
    table1 = {k: TABLE1[j] for k, j in dict(A="A_0", alpha="alpha", V="V_10", v="v").items()}
    table1.update(m_u=TABLE1["m_u"], k_t=TABLE1["k_t"])
    for f in (0.7, 3.0, 40.0):
        mine = general_phasors(table1, 350.0, 8e-3, 2e-8, f)
        ref = phasors(350.0, 8e-3, 2e-8, f, (0.165, P_A + 350.0 * G / 0.01667))
        mine, ref = np.array(mine), np.array(ref)
        assert np.all(np.abs(mine - ref) <= 1e-12 * np.abs(ref)), (f, mine, ref)


@pytest.mark.slow
def test_a_coarse_grid_with_no_feasible_point_still_finds_the_optimum(datasheet):
    lin, d = datasheet
    assert d.feasible and d.converged, d.message
    assert np.isnan(d.least_travel_rms) and np.isnan(d.least_violation)
    ref = np.array([general_rms(lin, m, d.V_20, d.C) for m in NB_LOADS])
    assert np.all(ref[:, 1] <= NB_TRAVEL * (1 + 1e-7)), ref[:, 1]
    assert np.all(ref[:, 2] <= NB_TYRE * (1 + 1e-7)), ref[:, 2]
    assert_close(d.objective, ref[:, 0].max(), rtol=1e-6, what="worst-case acc_wk_rms vs quad")
    checked = 0
    for V, C in log_neighbours(d.V_20, d.C, NB_BOUNDS, 0.01):
        nb = np.array([general_rms(lin, m, V, C) for m in NB_LOADS])
        if nb[:, 1].max() <= NB_TRAVEL and nb[:, 2].max() <= NB_TYRE:
            checked += 1
            assert nb[:, 0].max() >= ref[:, 0].max() * (1 - 1e-5), (V, C, nb[:, 0].max())
    assert checked >= 1


# Unlevelled: trimmed at 330 kg, loads 260 and 420 kg; the travel minimum over C is just
# below the limit, so the feasible C lie between two roots and Newton meets the wrong one first.
UN_LOADS, UN_TRAVEL, UN_BOUNDS = [260.0, 420.0], 0.015, ((2e-3, 1.5e-2), (1e-9, 1e-7))


def _unlevelled(V_20, C):
    return np.array([road_rms(m, V_20, C, unlevelled_trim(m, V_20, 330.0)) for m in UN_LOADS])


@pytest.mark.slow
def test_a_wrong_first_kkt_root_is_left_for_a_restart():
    # the default grid (30): its best feasible point lies between the two roots
    d = design_hardware(
        QuarterCar(m_s=330.0),
        UN_LOADS,
        "C",
        20.0,
        objective="acc_rms",
        travel_limit=UN_TRAVEL,
        levelled=False,
        V_20_bounds=UN_BOUNDS[0],
        C_bounds=UN_BOUNDS[1],
        model="tangent",
        verify=False,
    )
    assert d.feasible and d.converged, d.message
    assert d.active == ("travel_rms[0]", "V_20 upper")
    ref = _unlevelled(d.V_20, d.C)
    assert ref[:, 1].max() <= UN_TRAVEL * (1 + 1e-7)
    assert_close(d.objective, ref[:, 0].max(), rtol=1e-7, what="worst-case acc_rms vs quad")
    checked = 0
    for V, C in log_neighbours(d.V_20, d.C, UN_BOUNDS, 0.01):
        nb = _unlevelled(V, C)
        if nb[:, 1].max() <= UN_TRAVEL:
            checked += 1
            assert nb[:, 0].max() >= ref[:, 0].max() * (1 - 1e-5), (V, C, nb[:, 0].max())
    assert checked >= 1


def test_a_truly_infeasible_case_reports_the_least_violation():
    limit = 0.006  # m, half of what the bounds reach
    d = design_hardware(
        jaxsusp.QuarterCar.paper_table1(), [285.0, 400.0], "C", 20.0, objective="acc_rms",
        travel_limit=limit, tyre_load_limit=5.0, V_20_bounds=(2e-3, 1.5e-2),
        C_bounds=(1e-9, 1e-7), grid=8, model="tangent", verify=False,
    )  # fmt: skip
    assert not d.feasible and not d.converged and d.status == jaxsusp.Status.INFEASIBLE
    m = re.search(r"least worst-case violation of the limits .* is ([0-9.eE+-]+)", d.message)
    violation = float(m.group(1))
    assert_close(d.least_violation, violation, rtol=1e-3, what="least_violation field")
    # only travel can be violated here: the least violation is the least travel over the limit
    assert_close(violation, d.least_travel_rms / limit - 1, rtol=1e-3, what="violation")
    grid = [
        max(road_rms(m_s, V, C, (0.165, P_A + m_s * G / 0.01667))[1] for m_s in (285.0, 400.0))
        for V in np.geomspace(2e-3, 1.5e-2, 4)
        for C in np.geomspace(1e-9, 1e-7, 4)
    ]
    assert limit < d.least_travel_rms <= min(grid) * (1 + 1e-9)
    # issue 26: the returned hardware is the least-violation design, by quad
    here = max(
        road_rms(m_s, d.V_20, d.C, (0.165, P_A + m_s * G / 0.01667))[1] for m_s in (285.0, 400.0)
    )
    assert_close(
        here, limit * (1 + d.least_violation), rtol=1e-6, what="travel at the returned design"
    )
