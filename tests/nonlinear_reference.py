"""Independent reference for the nonlinear car: docs/model.md §7 written out in plain Python.

Shares no code with jaxsusp. `ref_rhs` is the car on the linear spring laws (Table 1's
A_0, alpha, V_10, v), `ref_rhs_table` the car on a tabulated spring given as SciPy splines;
both in the pressure form, for `scipy.integrate.solve_ivp`. `radau_trajectory` integrates
one from rest and `assert_trajectory_matches` compares a `jaxsusp.nonlinear.simulate`
result with it.
"""

import numpy as np
from constants import TABLE1
from scipy.integrate import solve_ivp
from tolerance import assert_close


def ref_constants():
    """Table 1 (tests/constants.py) under the reference's names, and the rest pressure P_0."""
    c = dict(TABLE1)
    c["rho"] = c.pop("rho_ANR")
    return dict(c, P_0=c["P_A"] + c["m_s"] * c["g"] / c["A_0"])


def ref_flow(P_1, P_2, C, b, a, k):
    """ISO 6358 mass flow, written out from docs/model.md §7 in plain Python."""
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


def _derivatives(y, z_r, C, k, A, V_1, dV_1, b, a):
    """dy/dt for the state y = (z_s, v_s, z_u, v_u, P_1, P_2), the road height z_r, the
    effective area A, the spring volume V_1 and its rate dV_1/dt."""
    z_s, v_s, z_u, v_u, P_1, P_2 = y
    F = (P_1 - k["P_A"]) * A
    G = ref_flow(P_1, P_2, C, b, a, k)
    e = (k["n"] - 1) / k["n"]
    nRT = k["n"] * k["R"] * k["T_0"]
    return [
        v_s,
        F / k["m_s"] - k["g"],
        v_u,
        (-F - k["m_u"] * k["g"] + k["k_t"] * (z_r - z_u) + (k["m_s"] + k["m_u"]) * k["g"])
        / k["m_u"],
        -nRT / V_1 * (P_1 / k["P_0"]) ** e * G - k["n"] * P_1 / V_1 * dV_1,
        nRT / k["V_20"] * (P_2 / k["P_0"]) ** e * G,
    ]


def ref_rhs(t, y, C, road, k, b=0.3, a=0.999):
    """The car on the linear spring laws, on the road height ``road(t)`` (m)."""
    x = y[0] - y[2]
    V_1 = k["V_10"] + k["v"] * x
    A = k["A_0"] + k["alpha"] * x
    return _derivatives(y, road(t), C, k, A, V_1, k["v"] * (y[1] - y[3]), b, a)


def ref_rhs_table(t, y, C, road, k, area, volume, b=0.3, a=0.999):
    """The car on a tabulated spring: ``area(h)`` and ``volume(h, nu)`` are SciPy splines."""
    h = k["h_0"] + y[0] - y[2]
    return _derivatives(y, road(t), C, k, area(h), volume(h), volume(h, 1) * (y[1] - y[3]), b, a)


def radau_trajectory(rhs, t1, ts, P_0, args):
    """``rhs`` integrated from rest (pressures P_0) to ``t1`` by Radau, saved at ``ts``."""
    ref = solve_ivp(
        rhs,
        (0.0, t1),
        [0, 0, 0, 0, P_0, P_0],
        method="Radau",
        t_eval=ts,
        rtol=1e-10,
        atol=[1e-13, 1e-12, 1e-13, 1e-12, 1e-7, 1e-7],
        args=args,
    )
    assert ref.success
    return ref


def assert_trajectory_matches(sim, ref, P_0, rtol=1e-6):
    """Every state of ``sim`` (a `simulate` result) within ``rtol`` of ``ref``, the
    pressures as their excess over P_0; each with an absolute floor of rtol times its
    largest reference value."""
    for i, name in enumerate(["z_s", "v_s", "z_u", "v_u"]):
        r = ref.y[i]
        assert_close(getattr(sim, name), r, rtol=rtol, atol=rtol * np.abs(r).max(), what=name)
    for i, name in [(4, "P_1"), (5, "P_2")]:
        r = ref.y[i] - P_0
        got = np.asarray(getattr(sim, name)) - P_0
        assert_close(got, r, rtol=rtol, atol=rtol * np.abs(r).max(), what=name + " - P_0")
