"""design_hardware with unlevelled load cases (levelled=False), against SciPy references.

The car is trimmed at 330 kg and carries 260 and 420 kg without a levelling
valve: each load settles at the height where the spring, with the trimmed
car's air mass (isothermal over spring and reservoir, docs/model.md §11),
carries it. The references (tests/hardware_reference.py, no jaxsusp code)
solve that height by brentq and integrate the road responses by quad.
"""

import numpy as np
import pytest
from hardware_reference import levelled_trim, log_neighbours, road_rms, unlevelled_trim
from tolerance import assert_close

from jaxsusp import QuarterCar
from jaxsusp.optimise.hardware_design import design_hardware

M_TRIM = 330.0  # kg, the car's own sprung mass (its trim at h_0)
CAR = QuarterCar(m_s=M_TRIM)
LOADS = [260.0, 420.0]  # kg
BOUNDS = dict(V_20_bounds=(2e-3, 1.5e-2), C_bounds=(1e-9, 1e-7))
TRAVEL = 0.0155  # m: the light load's travel limit is active, and V_20 at its upper bound


@pytest.fixture(scope="module")
def optimum():
    return design_hardware(
        CAR, LOADS, "C", 20.0, objective="acc_rms", travel_limit=TRAVEL, levelled=False,
        model="tangent", verify=False, **BOUNDS,
    )  # fmt: skip


def _per_load(V_20, C):
    """(loads, (acc, travel, tyre force)) by quad at the brentq trim of each load."""
    return np.array([road_rms(m, V_20, C, unlevelled_trim(m, V_20, M_TRIM)) for m in LOADS])


def test_the_static_height_and_pressure_of_each_load_are_the_brentq_ones(optimum):
    for V in (*BOUNDS["V_20_bounds"], optimum.V_20):
        for m in LOADS:
            h, P = unlevelled_trim(m, V, M_TRIM)
            car = CAR.with_reservoir(V).with_load(m, levelled=False)
            assert abs(float(car.h_0) - h) < 1e-12, (V, m)
            assert_close(float(car.P_0), P, rtol=1e-12, what=f"P_0 at V_20={V}, m_s={m}")
            assert abs(h - 0.165) > 5e-3  # the loads do move the spring


def test_the_responses_are_those_of_the_unlevelled_trims(optimum):
    d = optimum
    ref = _per_load(d.V_20, d.C)
    assert_close(d.responses.acc_rms, ref[:, 0], rtol=1e-7, what="acc_rms vs quad")
    assert_close(d.responses.travel_rms, ref[:, 1], rtol=1e-7, what="travel_rms vs quad")
    assert_close(d.responses.tyre_force_rms, ref[:, 2], rtol=1e-7, what="tyre force vs quad")
    ratio = ref[:, 2] / ((np.array(LOADS) + 50.0) * 9.81)
    assert_close(d.responses.tyre_load_ratio, ratio, rtol=1e-7, what="tyre load ratio")
    # A levelled trim would give other numbers: the check tells the two apart.
    levelled = np.array([road_rms(m, d.V_20, d.C, levelled_trim(m)) for m in LOADS])
    assert np.all(np.abs(levelled[:, :2] / ref[:, :2] - 1) > 1e-2)


def test_optimum_is_feasible_and_no_feasible_neighbour_is_better(optimum):
    d = optimum
    assert d.feasible and d.converged, d.message
    assert d.active == ("travel_rms[0]", "V_20 upper") and d.on_bound == ("V_20 upper",)
    ref = _per_load(d.V_20, d.C)
    acc, travel = ref[:, 0].max(), ref[:, 1].max()
    assert_close(d.objective, acc, rtol=1e-7, what="worst-case acc_rms vs quad")
    assert travel <= TRAVEL * (1 + 1e-7)
    assert_close(ref[0, 1], TRAVEL, rtol=1e-7, what="the active travel limit")
    checked = 0
    bounds = (BOUNDS["V_20_bounds"], BOUNDS["C_bounds"])
    for x in log_neighbours(d.V_20, d.C, bounds, 1e-3):  # 1e-3 relative steps
        nb = _per_load(*x)
        if nb[:, 1].max() <= TRAVEL:
            checked += 1
            assert nb[:, 0].max() >= acc * (1 - 1e-5), (x, nb[:, 0].max(), acc)
    assert checked >= 2


def test_a_load_out_of_reach_is_refused_with_the_range():
    with pytest.raises(ValueError, match=r"m_s = 2000 kg is out of reach unlevelled.*\(0, \d+"):
        design_hardware(
            CAR, [260.0, 2000.0], "C", 20.0, objective="acc_rms", levelled=False,
            model="tangent", verify=False, **BOUNDS,
        )  # fmt: skip
