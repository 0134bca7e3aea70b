"""design_hardware against SciPy quad road integrals of an independently written linear car."""

import time

import numpy as np
import pytest
from hardware_reference import log_neighbours
from scipy.integrate import quad
from tolerance import assert_close

from jaxsusp import QuarterCar, Status
from jaxsusp.optimise.hardware_design import design_hardware

CAR = QuarterCar.paper_table1()
LOADS = [285.0, 400.0]  # kg
BOUNDS = dict(V_20_bounds=(2e-3, 1.5e-2), C_bounds=(1e-9, 1e-7))
ROAD = ("C", 20.0)


def phasors(m_s, V_20, C, f):
    """Sprung and unsprung displacement per unit road displacement, written from docs/model.md §2-§4."""
    P_A, g, n, R, T_0 = 1e5, 9.81, 1.4, 287.05, 293.15
    A_0, alpha, v, V_10, m_u, k_t = 0.01667, -0.1138, 0.01686, 0.00292, 50.0, 80000.0
    P_0 = P_A + m_s * g / A_0
    k_v1 = n * P_0 * v * A_0 / V_10
    k_v12 = n * P_0 * v * A_0 / (V_10 + V_20)
    k_a = -alpha * (P_0 - P_A)
    C_2 = V_20 / (n * R * T_0)
    R_F = (1 - 0.9526) / (1.185 * C)
    T = R_F * C_2 * k_v12 / k_v1
    s = 2j * np.pi * f
    K = k_a + k_v12 * (1 + s * R_F * C_2) / (1 + s * T)
    det = (m_s * s**2 + K) * (m_u * s**2 + K + k_t) - K**2
    return K * k_t / det, (m_s * s**2 + K) * k_t / det


def road_rms(m_s, V_20, C, road_class="C", speed=20.0):
    """(acc_rms m/s², travel_rms m) by quad over log-frequency, white road velocity (ISO 8608, w = 2)."""
    Gd = 16e-6 * 4.0 ** "ABCDEFGH".index(road_class)
    G_v = (2 * np.pi * 0.1) ** 2 * Gd * speed  # one-sided road-velocity PSD, m²/s² per Hz

    def integral(fn):
        def integrand(u):
            f = np.exp(u)
            return fn(f) * f

        pts = np.log([0.5, 1.0, 2.0, 5.0, 10.0, 20.0])
        return quad(
            integrand, np.log(1e-5), np.log(1e4), points=pts, limit=500, epsrel=1e-12, epsabs=0
        )[0]

    def acc(f):
        X_s, _ = phasors(m_s, V_20, C, f)
        return (2 * np.pi * f) ** 2 * abs(X_s) ** 2 * G_v

    def travel(f):
        X_s, X_u = phasors(m_s, V_20, C, f)
        return abs(X_s - X_u) ** 2 * G_v / (2 * np.pi * f) ** 2

    return np.sqrt(integral(acc)), np.sqrt(integral(travel))


def worst(V_20, C):
    vals = np.array([road_rms(m, V_20, C) for m in LOADS])  # (load, (acc, travel))
    return vals[:, 0].max(), vals[:, 1].max()


def design(travel_limit, **kwargs):
    return design_hardware(
        CAR, LOADS, *ROAD, objective="acc_rms", travel_limit=travel_limit, **BOUNDS,
        model="tangent", verify=False, **kwargs,
    )  # fmt: skip


# 16 mm: only the V_20 bound is active (C interior); 14 mm: the travel limit is active too.
@pytest.fixture(scope="module", params=[0.016, 0.014])
def optimum(request):
    return request.param, design(request.param)


def test_optimum_is_feasible_and_no_feasible_neighbour_is_better(optimum):
    TRAVEL, d = optimum
    assert d.feasible and d.converged, d.message
    acc, travel = worst(d.V_20, d.C)
    assert_close(d.objective, acc, rtol=1e-7, what="objective vs quad")
    assert_close(np.max(d.responses.travel_rms), travel, rtol=1e-7, what="travel vs quad")
    assert travel <= TRAVEL * (1 + 1e-7)
    checked = 0
    bounds = (BOUNDS["V_20_bounds"], BOUNDS["C_bounds"])
    for x in log_neighbours(d.V_20, d.C, bounds, 1e-3):  # 1e-3 relative steps
        acc_n, travel_n = worst(*x)
        if travel_n <= TRAVEL:
            checked += 1
            assert acc_n >= acc * (1 - 1e-5), (x, acc_n, acc)
    assert checked >= 1


def test_result_reports_hardware_and_constraints(optimum):
    TRAVEL, d = optimum
    assert d.responses.travel_rms.shape == (2,)
    assert_close(d.R_F, (1 - 0.9526) / (1.185 * d.C), rtol=1e-14, what="R_F of C")
    assert_close(d.volume_ratio, d.V_20 / 0.00292, rtol=1e-14)
    assert d.on_bound == ("V_20 upper",) and set(d.on_bound) <= set(d.active)
    assert any(a.startswith("travel_rms") for a in d.active) == (TRAVEL < 0.015), d.active
    for name in d.active:
        if name.startswith("travel_rms"):
            k = int(name[-2])
            assert_close(d.responses.travel_rms[k], TRAVEL, rtol=1e-9, what=name)


def test_two_loads_on_30x30_grid_under_10_s(optimum):
    TRAVEL, d = optimum
    t = time.perf_counter()
    again = design(TRAVEL)
    elapsed = time.perf_counter() - t
    assert elapsed < 10.0, elapsed
    assert_close([again.V_20, again.C], [d.V_20, d.C], rtol=1e-12)


def test_evaluations_count_the_program_calls_of_one_design(optimum):
    # The 30 x 30 grid alone is 900 points x 2 loads = 1800 rows, 16 a call (the batch
    # width of the 3 x 2 rows of one Newton evaluation); then at least one refinement step
    # and the responses at the result. Counted per call, not over the process.
    TRAVEL, d = optimum
    calls = lambda points: -(-points * 2 // 16)  # noqa: E731
    assert d.evaluations >= calls(900) + 2, d.evaluations
    assert design(TRAVEL).evaluations == d.evaluations
    assert design(TRAVEL, grid=10).evaluations < d.evaluations - (calls(900) - calls(100)) + 50


def test_weighted_mean_is_not_above_worst_case(optimum):
    TRAVEL, worst_case = optimum
    d = design(TRAVEL, weights=[3.0, 1.0])
    assert d.feasible and d.converged
    acc = np.array([road_rms(m, d.V_20, d.C)[0] for m in LOADS])
    assert_close(d.objective, (3 * acc[0] + acc[1]) / 4, rtol=1e-7, what="weighted mean")
    assert d.objective <= worst_case.objective


def test_infeasible_says_so_with_the_least_travel():
    d = design(0.012)
    assert not d.feasible and not d.converged and d.status == Status.INFEASIBLE
    assert "infeasible" in d.message and "least worst-case travel_rms" in d.message
    # issue 26: the least-violation design is returned with its hardware and responses
    assert 2e-3 <= d.V_20 <= 1.5e-2 and 1e-9 <= d.C <= 1e-7, (d.V_20, d.C)
    acc, travel = worst(d.V_20, d.C)
    assert_close(d.objective, acc, rtol=1e-7, what="objective at the least-violation design")
    assert_close(travel, 0.012 * (1 + d.least_violation), rtol=1e-7, what="its violation")
    assert d.binding.startswith("travel_rms at ") and " kg on class C at 20 m/s" in d.binding
    # nothing on a fine grid (by quad) reaches less travel than reported
    grid = [
        worst(V, C)[1] for V in np.geomspace(2e-3, 1.5e-2, 6) for C in np.geomspace(1e-9, 1e-7, 6)
    ]
    assert 0.012 < d.least_travel_rms <= min(grid) * (1 + 1e-9)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(objective="comfort"), "objective must be one of"),
        (dict(travel_limit=-1.0), "travel_limit must be finite and > 0"),
        (dict(V_20_bounds=(1e-2, 1e-3)), "V_20_bounds must be a pair"),
        (dict(weights=[1.0]), "weights must be one finite value"),
    ],
)
def test_bad_inputs(kwargs, message):
    args = dict(objective="acc_rms", model="tangent", verify=False, **BOUNDS)
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        design_hardware(CAR, LOADS, *ROAD, **args)
