"""jaxsusp.criteria.road_state_covariance: the linear car's 5-state stationary covariance.

Reference: the Zener-element car of docs/model.md §9 written again here in SI states
(e, d, q, v_s, v_u) and `scipy.linalg.solve_continuous_lyapunov`.
"""

import math

import numpy as np
import pytest
from scipy import linalg
from tolerance import assert_close

import jaxsusp
from jaxsusp.criteria import STATES, road_response, road_state_covariance

CAR = jaxsusp.QuarterCar.paper_table1()


def reference(R_F, gd0, speed):
    m_s, m_u, k_t = 285.0, 50.0, 80000.0
    k_s, k_sv = float(CAR.k_s), float(CAR.k_sv)
    T = float(CAR.relaxation_time(R_F))
    k_d = k_s - k_sv
    A = np.array(
        [
            [0, 0, 0, 1, -1],
            [1 / T, -1 / T, 0, 0, 0],
            [0, 0, 0, 0, 1],
            [-k_s / m_s, k_d / m_s, 0, 0, 0],
            [k_s / m_u, -k_d / m_u, -k_t / m_u, 0, 0],
        ]
    )
    B = np.array([0, 0, -1.0, 0, 0])
    W = 0.5 * (2 * math.pi * 0.1) ** 2 * gd0 * speed
    scale = np.diag([1.0, 1.0, 1.0, 0.1, 0.1])  # metres and decimetres/s: well conditioned
    Ps = linalg.solve_continuous_lyapunov(
        scale @ A @ np.linalg.inv(scale), -W * np.outer(scale @ B, scale @ B)
    )
    inv = np.linalg.inv(scale)
    return inv @ Ps @ inv


@pytest.mark.parametrize("R_F", [5e5, 8e6])
def test_matches_scipy_lyapunov(R_F):
    got = np.asarray(road_state_covariance(CAR.design(R_F), CAR, "C", 15.0))
    want = reference(R_F, 256e-6, 15.0)
    assert got.shape == (5, 5) and STATES == ("e", "d", "q", "v_s", "v_u")
    assert_close(got, want, rtol=1e-9, atol=1e-12 * np.abs(want).max(), what="P")
    r = road_response(CAR.design(R_F), CAR, "C", 15.0)
    assert_close(math.sqrt(got[0, 0]), r.travel_rms, rtol=1e-12, what="travel")
    assert_close(CAR.k_t * math.sqrt(got[2, 2]), r.tyre_force_rms, rtol=1e-12, what="tyre")


def test_batch_shape_and_bad_input():
    R = np.array([5e5, 1e6, 8e6])
    P = road_state_covariance(CAR.design(R), CAR, "B", np.array([[10.0], [20.0]]))
    assert P.shape == (2, 3, 5, 5)
    one = road_state_covariance(CAR.design(1e6), CAR, "B", 20.0)
    assert_close(P[1, 1], one, rtol=1e-12, what="batched")
    with pytest.raises(ValueError, match="road_class"):
        road_state_covariance(CAR.design(1e6), CAR, "Q", 20.0)
    with pytest.raises(ValueError, match="speed"):
        road_state_covariance(CAR.design(1e6), CAR, "B", 0.0)
