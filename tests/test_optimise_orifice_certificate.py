"""`optimum_orifice`'s ``converged`` is a certificate (issue 29).

The reference shares no code with jaxsusp: the pressure-form equations of
docs/model.md §7 written out in `test_nonlinear.ref_rhs`, integrated with SciPy's
LSODA from rest until periodic, give J(C) at three conductances around the C
returned (log C steps of ``DELTA``); the parabola through them puts the minimum
at an offset from log C that must be within the stated ``xtol``. (The parabola's
own error is about DELTA² J''' / (6 J''), under 1e-4 here; the old Adam-only stop,
a step below xtol, left C 8 % low on the issue's case.)
"""

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from tolerance import assert_close

sys.path.insert(0, str(Path(__file__).parent))
from nonlinear_reference import ref_constants, ref_rhs  # noqa: E402

import jaxsusp  # noqa: E402
from jaxsusp import Status  # noqa: E402
from jaxsusp.optimise import optimum_orifice  # noqa: E402

CAR = jaxsusp.QuarterCar.paper_table1()
K = ref_constants()
Z = 3e-3
BAND = np.linspace(0.8, 3.0, 6)  # the issue's case: ride over six frequencies
DELTA = 0.01


def ref_z_s(Z, f, C, periods):
    """|Z_s/Z| of the last of ``periods`` periods from rest, LSODA (rtol 1e-10)."""
    w = 2 * np.pi * f

    def rhs(t, x):
        d = ref_rhs(t, x[:6], C, lambda t: Z * np.sin(w * t), K)
        return d + [x[0] * np.sin(w * t), x[0] * np.cos(w * t)]

    y = np.array([0.0, 0.0, 0.0, 0.0, K["P_0"], K["P_0"]])
    atol = [1e-14, 1e-13, 1e-14, 1e-13, 1e-6, 1e-6, 1e-16, 1e-16]
    for p in range(periods):
        sol = solve_ivp(rhs, (p / f, (p + 1) / f), np.r_[y, 0.0, 0.0], method="LSODA",
                        rtol=1e-10, atol=atol)  # fmt: skip
        assert sol.success
        y = sol.y[:6, -1]
    q = sol.y[6:, -1] * 2 * f / Z
    return abs(q[0] + 1j * q[1])


def ref_ride(Z, band, C, periods):
    """The ride criterion sqrt(mean (r² |Z_s/Z|)²), r = 2 pi f / omega_s, from LSODA."""
    P_0, n = K["P_0"], K["n"]
    k_s = n * P_0 * K["v"] * K["A_0"] / K["V_10"] - K["alpha"] * (P_0 - K["P_A"])
    r = 2 * np.pi * np.asarray(band) / np.sqrt(k_s / K["m_s"])
    z = np.array([ref_z_s(Z, f, C, periods) for f in band])
    return float(np.sqrt(np.mean((r**2 * z) ** 2)))


def ref_offset(C, band, periods):
    """Offset of the reference minimum from log C (parabola through log C +- DELTA), and
    the reference J at C."""
    Jm, J0, Jp = (ref_ride(Z, band, C * np.exp(s * DELTA), periods) for s in (-1, 0, 1))
    return -DELTA * (Jp - Jm) / (2.0 * (Jp - 2.0 * J0 + Jm)), J0


def check_against_lsoda(band, periods, xtol=1e-3):
    o = optimum_orifice(CAR, Z, band, "ride", xtol=xtol)
    assert o.converged and o.status == Status.OK and not o.on_bound
    assert o.log_C_error <= xtol and o.curvature > 0
    assert abs(o.gradient) <= xtol * o.curvature
    offset, J0 = ref_offset(o.C, band, periods)
    assert_close(o.value, J0, rtol=1e-5, what="J(C*) vs LSODA")
    assert abs(offset) <= xtol, (o.C, offset, o.log_C_error)
    return o, offset


@pytest.mark.slow
def test_issue_case_within_xtol_of_lsoda():
    """Table 1 car, Z = 3 mm, ride over 0.8-3 Hz: within xtol = 1e-3 of LSODA (the
    Adam-only answer was 8 % low in C with dJ/dlog C = -0.097 and converged=True).
    40 periods from rest: the transient left is common to the three C and cancels."""
    check_against_lsoda(BAND, periods=40)


@pytest.mark.slow
def test_issue_case_within_xtol_of_lsoda_80_periods():
    o, offset = check_against_lsoda(BAND, periods=80)
    assert abs(offset) <= 2e-4, offset  # measured: ~1e-4 (the parabola's own error)


@pytest.mark.parametrize(
    "kw", [dict(max_iterations=2), dict(learning_rate=1e-6, max_newton=0, max_iterations=3)]
)
def test_starved_is_not_certified(kw):
    """Too few optax steps (no Newton stage), or a stalled learning rate with no Newton
    steps: converged False, the last iterate and its values returned, status says why."""
    o = optimum_orifice(CAR, Z, BAND, "ride", **kw)
    assert not o.converged and o.status == Status.MAX_ITERATIONS
    assert np.isfinite(o.C) and np.isfinite(o.value) and np.isfinite(o.gradient)
    assert o.log_C_error > 1e-3
    assert 1e-9 < o.C < 300e-9


def test_optimum_on_a_bound_is_a_kkt_point():
    """Bounds below the optimum (C* ~ 38e-9): C on the upper bound, the gradient pointing
    out of the box (dJ/dlog C < 0), converged with status OK and on_bound."""
    o = optimum_orifice(CAR, Z, BAND, "ride", C_bounds=(1e-9, 2e-8))
    assert o.converged and o.status == Status.OK and o.on_bound
    assert_close(o.C, 2e-8, rtol=1e-12, what="C on the upper bound")
    assert o.gradient < 0 and o.log_C_error == 0.0


@pytest.mark.slow
def test_failed_periodic_solves_are_failed_not_a_crash():
    """At 3 mm a nearly closed orifice (C <= 2e-9) has no periodic solution the shooting
    finds (J is NaN): status FAILED and NaN values, not an exception."""
    o = optimum_orifice(CAR, Z, BAND, "ride", C_bounds=(1e-10, 2e-9))
    assert not o.converged and o.status == Status.FAILED
    assert np.isnan(o.C) and np.isnan(o.value) and np.isnan(o.gradient)
    assert np.isfinite(o.R_F_linear)  # the linear optimum is still meaningful


def test_invalid_caps():
    for kw, match in [(dict(xtol=0.0), "xtol"), (dict(max_newton=-1), "max_newton")]:
        with pytest.raises(ValueError, match=match):
            optimum_orifice(CAR, Z, [1.0], **kw)


@pytest.mark.parametrize("criterion", ["ride", "travel", "handling"])
def test_linear_start_matches_minimize_scalar(criterion):
    """The linear model's optimal R_F (the start, ``R_F_linear``), now the package's
    safeguarded secant (no golden section), against SciPy on the criterion written out
    from the public `linear_frequency_response` (another implementation of the linear
    model than the `transmissibility` the start minimises): bounded Brent on J (its own
    limit on a flat minimum is ~2e-8 in log R_F), and brentq on J's central difference,
    the sharper reference (measured: 4.7-8.3e-10 on this band; the golden section it
    replaces was 2.4-418e-9 on the bands tried). Read through the public optimiser with
    no optax or Newton step (three band evaluations at the start)."""
    from scipy.optimize import brentq, minimize_scalar

    from jaxsusp.nonlinear import linear_frequency_response

    o = optimum_orifice(CAR, Z, BAND, criterion, max_iterations=0, max_newton=0)
    assert o.iterations == 0 and o.newton_iterations == 0
    key = {"ride": "z_s", "travel": "travel", "handling": "tyre_force"}[criterion]
    r = 2 * np.pi * BAND / float(CAR.omega_s)
    w = r**2 if criterion == "ride" else 1.0

    def J(x):
        q = np.asarray(getattr(linear_frequency_response(CAR, np.exp(x), BAND), key))
        return float(np.sqrt(np.mean((w * q) ** 2)))

    x = np.log(o.R_F_linear)
    brent = minimize_scalar(J, bounds=(x - 0.05, x + 0.05), method="bounded",
                            options={"xatol": 1e-10})  # fmt: skip
    assert abs(x - brent.x) <= 5e-8, (x, brent.x)
    root = brentq(lambda t: (J(t + 1e-4) - J(t - 1e-4)) / 2e-4, x - 0.05, x + 0.05, xtol=1e-14)
    assert abs(x - root) <= 5e-9, (x, root)
