"""`equivalent_road_response` with a wide laminar branch (ISO 6358 laminar ratio ``a``
well below its default 0.999) against the linearisation written again with SciPy.

The equivalent resistance is a Gaussian expectation of the ISO 6358 flow, whose
laminar branch (pressure ratio above ``a``) joins the subsonic ellipse with a kink.
With the default ``a = 0.999`` the branch covers a tiny range of dp; with ``a = 0.8``
it covers |dp| up to a fifth of the upstream pressure, about the RMS of dp here, so the
expectation must resolve the kink where it is. The reference integrates with
`scipy.integrate.quad`, split at the kink of each mean-pressure node, found by
`scipy.optimize.brentq` on the written-again flow (no package code).
"""

import math

import numpy as np
import pytest
from scipy import integrate, optimize
from test_nonlinear_equivalent import B_CRIT, T1, at_mean, linear_covariance
from tolerance import assert_close

import jaxsusp
from jaxsusp.nonlinear import Orifice, equivalent_road_response


def flow(P1, P2, C, a, p):
    """ISO 6358 mass flow spring -> reservoir, kg/s, laminar ratio a (docs/model.md §7)."""
    P0 = p["P_A"] + p["m_s"] * p["g"] / p["A_0"]
    Pu, Pd = max(P1, P2), min(P1, P2)
    x = Pd / Pu
    Tu = p["T_0"] * (Pu / P0) ** ((p["n"] - 1) / p["n"])
    k = C * p["rho_ANR"] * math.sqrt(p["T_ANR"] / Tu)
    if x > a:  # laminar: linear in P1 - P2, continuous with the ellipse at x = a
        phi_a = math.sqrt(1 - ((a - B_CRIT) / (1 - B_CRIT)) ** 2)
        return k * phi_a / (1 - a) * (P1 - P2)
    phi = 1.0 if x <= B_CRIT else math.sqrt(1 - ((x - B_CRIT) / (1 - B_CRIT)) ** 2)
    return math.copysign(k * Pu * phi, P1 - P2)


def resistance(p, C, a, var_dp, c_m, v_m, n_xi=10):
    """E[dp²] / E[G dp] over dp, pm = (p_1 + p_2) / 2 jointly Gaussian: for each of n_xi
    Gauss-Hermite nodes of pm given dp, quad over u = dp / sigma split at u = 0 and where
    the pressure ratio crosses a (brentq)."""
    P0 = p["P_A"] + p["m_s"] * p["g"] / p["A_0"]
    s = math.sqrt(var_dp)
    beta = c_m / var_dp
    sc = math.sqrt(max(v_m - c_m * beta, 0.0))
    xi, wxi = np.polynomial.hermite_e.hermegauss(n_xi)
    wxi = wxi / math.sqrt(2 * math.pi)
    total = 0.0
    for z, wz in zip(xi, wxi):

        def pressures(u, z=z):
            dp = s * u
            pm = beta * dp + sc * z
            return P0 + pm + dp / 2, P0 + pm - dp / 2

        def integrand(u):
            return (
                flow(*pressures(u), C, a, p) * s * u * math.exp(-u * u / 2) / math.sqrt(2 * math.pi)
            )

        def ratio_gap(u):
            P1, P2 = pressures(u)
            return min(P1, P2) / max(P1, P2) - a

        edges = [-12.0, 0.0, 12.0]
        for side in (-1.0, 1.0):
            if ratio_gap(side * 12.0) < 0:  # the laminar branch ends inside the range
                edges.append(
                    optimize.brentq(
                        lambda t, side=side: ratio_gap(side * t), 1e-12, 12.0, xtol=1e-14
                    )
                )
                edges[-1] *= side
        edges = sorted(edges)
        total += wz * sum(
            integrate.quad(integrand, lo, hi, epsabs=0, epsrel=1e-13, limit=400)[0]
            for lo, hi in zip(edges[:-1], edges[1:])
        )
    return var_dp / total, s


def reference(p, C, a, road_class, speed):
    """(R_eq, dp RMS, travel std) of the fixed point R = R_eq(R) on the linear car at p."""

    def gap(log_R):
        _, moments, _ = linear_covariance(p, math.exp(log_R), road_class, speed)
        return math.log(resistance(p, C, a, *moments)[0]) - log_R

    R = math.exp(optimize.brentq(gap, math.log(1e5), math.log(1e9), xtol=1e-13, rtol=1e-13))
    P, moments, _ = linear_covariance(p, R, road_class, speed)
    return R, resistance(p, C, a, *moments)[1], math.sqrt(P[0, 0] - 2 * P[0, 1] + P[1, 1])


@pytest.mark.parametrize(
    "C, a, road_class, speed",
    [
        pytest.param(3e-8, 0.95, "B", 20.0, id="B20-3e-8-a0.95"),
        pytest.param(1e-7, 0.9, "D", 25.0, id="D25-1e-7-a0.9"),
    ],
)
def test_wide_laminar_branch_matches_scipy(C, a, road_class, speed):
    """R_eq, dp_rms and the travel's fluctuation at the fixed point within 1e-8 of the
    reference (both agree to about 5e-10 here). The responses are those of the car
    linearised at its mean ride height; the mean travel has its own tests
    (`test_nonlinear_equivalent.py`)."""
    r = equivalent_road_response(
        jaxsusp.QuarterCar.paper_table1(), Orifice(C, a=a), road_class, speed
    )
    assert bool(r.converged)
    R, s, std = reference(at_mean(dict(T1), float(r.mean_travel)), C, a, road_class, speed)
    # The laminar branch ends at |dp| = (1 - a) P_U, P_U about the rest pressure P_0:
    # well inside the spread of dp here.
    P0 = T1["P_A"] + T1["m_s"] * T1["g"] / T1["A_0"]
    assert 0.3 < (1 - a) * P0 / s < 3.0
    assert_close(r.R_eq, R, rtol=1e-8, what="R_eq")
    assert_close(r.dp_rms, s, rtol=1e-8, what="dp_rms")
    got = math.sqrt(float(r.travel_rms) ** 2 - float(r.mean_travel) ** 2)
    assert_close(got, std, rtol=1e-8, what="travel std")
