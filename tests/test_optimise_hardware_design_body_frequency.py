"""design_hardware's body frequency without frequency bounds: the model program leaves
the root finder out and the result finds the body mode from the poles' data in NumPy.

Reference that shares no code with the package: numpy.linalg.eigvals of the levelled
Table 1 car's state matrix, written here from docs/model.md §2-§4 (the air spring as a
Zener element), as in tests/test_optimise_design_hardware_nonlinear.py.
"""

import numpy as np
import pytest
from tolerance import assert_close

from jaxsusp import QuarterCar
from jaxsusp.optimise.hardware_design import design_hardware

P_A, G, N, R_GAS, T_0 = 1e5, 9.81, 1.4, 287.05, 293.15
TABLE1 = QuarterCar.paper_table1()
LOADS = [285.0, 400.0]
BOUNDS = dict(V_20_bounds=(2e-3, 1.5e-2), C_bounds=(1e-9, 1e-7))


def body_frequency(m_s, V_20, R):
    """Damped body-mode frequency, Hz: the complex eigenvalue of least modulus of A
    (states z_s, v_s, z_u, v_u, y; spring force k_1 x + k_2 (x - y), k_2 (x - y) = c y')."""
    A_0, alpha, v, V_10, m_u, k_t = 0.01667, -0.1138, 0.01686, 0.00292, 50.0, 80000.0
    P_0 = P_A + m_s * G / A_0
    k_v1 = N * P_0 * v * A_0 / V_10
    k_v12 = N * P_0 * v * A_0 / (V_10 + V_20)
    T = R * V_20 / (N * R_GAS * T_0) * k_v12 / k_v1
    k_1, k_2 = -alpha * (P_0 - P_A) + k_v12, k_v1 - k_v12
    k = k_1 + k_2
    A = np.array(
        [
            [0, 1, 0, 0, 0],
            [-k / m_s, 0, k / m_s, 0, k_2 / m_s],
            [0, 0, 0, 1, 0],
            [k / m_u, 0, -(k + k_t) / m_u, 0, -k_2 / m_u],
            [1 / T, 0, -1 / T, 0, -1 / T],
        ]
    )
    s = np.linalg.eigvals(A)
    s = s[s.imag > 1e-9 * np.abs(s)]
    return s[np.argmin(np.abs(s))].imag / (2 * np.pi)


@pytest.mark.parametrize("model", ["tangent", pytest.param("equivalent", marks=pytest.mark.slow)])
def test_body_frequency_without_bounds_matches_eigenvalues(model):
    d = design_hardware(TABLE1, LOADS, "C", 20.0, objective="acc_rms", grid=8, model=model,
                        verify=False, **BOUNDS)  # fmt: skip
    ref = [body_frequency(m, d.V_20, R) for m, R in zip(LOADS, d.R_model)]
    assert 0.5 < min(ref) and max(ref) < 3.0  # a body mode in the usual band
    assert_close(d.body_frequency, ref, rtol=1e-8, what="body frequency vs eigvals")
