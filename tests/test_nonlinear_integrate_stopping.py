"""The stopping rule of ``frequency_response(method="integrate")`` against SciPy's harmonics.

docs/model.md §7 and the method's docstring: after each whole period k the change
``delta_k = |X_k - X_{k-1}|`` of the first harmonic X = Z_s/Z gives a contraction rate
``delta_k / delta_{k-1}``; rho is the larger of the last two, and the integration stops
at the first period where the geometric tail ``delta_k rho / (1 - rho)`` (rho < 1) is
below ``tol |X_k|``. The harmonics here come from `solve_ivp` on the reference equations
(tests/nonlinear_reference.py, no jaxsusp code), period by period from rest, and the rule
is written out again in plain Python: the package must stop at the same period, not
later (a more cautious rule costs periods and is not the documented one) and not earlier.
"""

import numpy as np
import pytest
from nonlinear_reference import ref_constants, ref_rhs
from scipy.integrate import solve_ivp
from tolerance import assert_close

import jaxsusp
from jaxsusp import nonlinear as nl

K = ref_constants()
ATOL = [1e-14, 1e-13, 1e-14, 1e-13, 1e-6, 1e-6, 1e-16, 1e-16]
Z, F, C = 4e-3, 5.5, 30e-9  # the issue-13 case; from rest its transient contracts ~0.7/period


def reference_harmonics(periods):
    """X_k (complex Z_s/Z over period k, k = 1..periods) from rest, by DOP853."""
    w = 2 * np.pi * F

    def rhs(t, x):
        d = ref_rhs(t, x[:6], C, lambda t: Z * np.sin(w * t), K)
        return d + [x[0] * np.sin(w * t), x[0] * np.cos(w * t)]

    y, out = np.array([0, 0, 0, 0, K["P_0"], K["P_0"]], float), []
    for k in range(periods):
        sol = solve_ivp(
            rhs, (k / F, (k + 1) / F), np.r_[y, 0, 0], method="DOP853", rtol=1e-11, atol=ATOL
        )
        assert sol.success
        y = sol.y[:6, -1]
        q = sol.y[6:, -1] * 2 * F / Z  # (2/T) ∫ z_s sin, (2/T) ∫ z_s cos, per unit Z
        out.append(q[0] + 1j * q[1])
    return np.array(out)


def tails(X):
    """The documented geometric-tail estimate over |X_k| after each period (inf: no test)."""
    out, ratios = [], []
    for k in range(1, len(X) + 1):
        delta = abs(X[k - 1] - X[k - 2]) if k >= 2 else np.inf
        prev = abs(X[k - 2] - X[k - 3]) if k >= 3 else np.inf
        ratios.append(delta / prev if k >= 3 else np.inf)
        rho = max(ratios[-2:]) if k >= 4 else np.inf  # the larger of the last two ratios
        out.append(delta * rho / (1 - rho) / abs(X[k - 1]) if rho < 1 else np.inf)
    return np.array(out), np.array(ratios)


@pytest.mark.slow
def test_integrate_stops_at_the_first_period_where_the_tail_bound_holds():
    """Two tolerances between SciPy's tail estimates: the package stops where the rule
    written out here first holds, with the harmonic of that period. The tolerances sit
    at least 15 % from every estimate, far above the ~1e-9 relative error of either
    integration, and tol = 1.0 makes the rule hold at period 4, the first with two ratios."""
    X = reference_harmonics(7)
    tail, ratios = tails(X)
    # the premise of the case: two contracting ratios before period 4's test
    assert 0.6 < ratios[2] < 0.8 and 0.6 < ratios[3] < 0.8, ratios
    car, orifice = jaxsusp.QuarterCar(), nl.Orifice(C)
    for tol in (1.0, 0.7):
        assert np.all(np.abs(tail[np.isfinite(tail)] / tol - 1) > 0.15), (tail, tol)
        want = int(np.argmax(tail < tol)) + 1
        assert tail[want - 1] < tol
        fr = nl.frequency_response(car, orifice, Z, F, method="integrate", start="rest", tol=tol)
        assert bool(fr.converged) and int(fr.status) == jaxsusp.Status.OK
        assert int(fr.periods) == want, (tol, int(fr.periods), want, tail)
        assert_close(fr.z_s, abs(X[want - 1]), rtol=1e-6, what=f"|X_{want}|, tol {tol}")
    assert [int(np.argmax(tail < t)) + 1 for t in (1.0, 0.7)] == [4, 5]
