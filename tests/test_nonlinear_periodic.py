"""Periodic steady states of jaxsusp.nonlinear against SciPy references that share no code.

The references integrate the pressure-form equations of docs/model.md §7
(`test_nonlinear.ref_rhs`) with `solve_ivp`: run until periodic, and the
Newton-free check that the package's periodic initial state x0 returns to itself,
x(kT) = x0, over many periods (so that a slowly decaying mode cannot hide).
"""

import jax.numpy as jnp
import numpy as np
import pytest
from nonlinear_reference import ref_constants, ref_rhs
from scipy.integrate import solve_ivp
from tolerance import assert_close

import jaxsusp
from jaxsusp import nonlinear as nl

CAR = jaxsusp.QuarterCar()
K = ref_constants()
ATOL = [1e-14, 1e-13, 1e-14, 1e-13, 1e-6, 1e-6]


def ref_periods(y, Z, f, C, periods):
    """States at the start of each of ``periods`` periods and the harmonics of the last one."""

    def rhs(t, x):
        d = ref_rhs(t, x[:6], C, lambda t: Z * np.sin(2 * np.pi * f * t), K)
        w = 2 * np.pi * f
        s, c = np.sin(w * t), np.cos(w * t)
        return d + [x[0] * s, x[0] * c, x[2] * s, x[2] * c]

    states = [np.asarray(y, float)]
    for _ in range(periods):
        sol = solve_ivp(
            rhs, (0.0, 1 / f), np.r_[states[-1], np.zeros(4)], method="DOP853",
            rtol=1e-11, atol=ATOL + [1e-16] * 4,
        )  # fmt: skip
        assert sol.success
        states.append(sol.y[:6, -1])
    q = sol.y[6:, -1] * 2 * f / Z  # (2/T) ∫ z sin, (2/T) ∫ z cos, per unit road amplitude
    X, Xu = q[0] + 1j * q[1], q[2] + 1j * q[3]
    ratios = dict(z_s=abs(X), z_u=abs(Xu), travel=abs(X - Xu), tyre_force=abs(1 - Xu))
    return np.array(states), ratios


def periodic_x0(Z, f, C):
    """The package's periodic state at t = 0 (its shooting defaults: tol 1e-5, 12 Newton
    iterations, rtol = atol = 1e-8, from the describing-function start), SI."""
    s = nl.periodic_state(CAR, nl.Orifice(C), Z, f)
    assert bool(s.converged) and int(s.status) == jaxsusp.Status.OK
    return np.array([float(getattr(s, k)) for k in ("z_s", "v_s", "z_u", "v_u", "P_1", "P_2")])


def _relative_state_error(a, b, Z):
    """Max difference of two SI states in the package's scaled units (positions / Z ...)."""
    k_s = 55162.0  # N/m, Table 1; only a scale here
    w = np.sqrt(k_s / K["m_s"])
    s = np.array([Z, Z * w, Z, Z * w, k_s * Z / K["A_0"], k_s * Z / K["A_0"]])
    return np.max(np.abs(a - b) / s)


@pytest.mark.parametrize(
    "Z, f, C",
    [(4e-3, 5.5, 30e-9), (2e-3, 8.0, 5e-9), (2e-3, 1.0, 80e-9), (1e-3, 2.2, 10e-9)],
    ids=["issue-13-case", "8Hz-closed", "1Hz-open", "resonance"],
)
def test_shooting_state_returns_to_itself_over_many_periods(Z, f, C):
    """Newton-free: from the package's x0, SciPy integrates 25 periods; a state off the
    periodic one along a slow mode (rate 0.83 per period in the first case) would move
    by most of its error, so the drift bounds the distance. Harmonics of the last
    period against the package's."""
    x0 = periodic_x0(Z, f, C)
    states, ratios = ref_periods(x0, Z, f, C, 25)
    drift = max(_relative_state_error(s, x0, Z) for s in states[1:])
    # Half the 1e-5 contract: the drift of a converged state is step-control rounding,
    # 1e-6 to 4e-6 at neighbouring cases whichever way the period is integrated.
    assert drift < 5e-6, drift
    fr = nl.frequency_response(CAR, nl.Orifice(C), Z, f)
    assert bool(fr.converged) and bool(fr.ok)
    for name, want in ratios.items():
        assert_close(getattr(fr, name), want, rtol=1e-5, what=f"{name} vs SciPy periodic orbit")


def test_issue_13_case_default_and_integrate():
    """5.5 Hz, Z = 4 mm, C = 30e-9: the old default was 0.34 % off with converged = True."""
    truth = 0.1758449
    fr = nl.frequency_response(CAR, nl.Orifice(30e-9), 4e-3, 5.5)
    assert bool(fr.converged) and int(fr.periods) <= 4
    assert_close(fr.z_s, truth, rtol=1e-6, what="|Z_s/Z|, shooting")
    it = nl.frequency_response(CAR, nl.Orifice(30e-9), 4e-3, 5.5, method="integrate")
    assert bool(it.converged)
    assert_close(it.z_s, truth, rtol=1e-5, what="|Z_s/Z|, integrate (contraction-rate rule)")
    loose = nl.frequency_response(CAR, nl.Orifice(30e-9), 4e-3, 5.5, method="integrate", tol=1e-4)
    assert_close(loose.z_s, truth, rtol=1e-4, what="|Z_s/Z|, integrate, tol = 1e-4")


def test_not_converged_is_reported():
    """A cap of 2 iterations from rest cannot reach tol: converged and ok are False."""
    fr = nl.frequency_response(CAR, nl.Orifice(30e-9), 4e-3, 5.5, start="rest", max_periods=2)
    assert not bool(fr.converged) and not bool(fr.ok) and int(fr.periods) == 2
    # not certified, not failed: the last iterate is returned with the reason
    assert int(fr.status) == jaxsusp.Status.MAX_ITERATIONS
    assert bool(jnp.isfinite(fr.z_s)) and bool(jnp.isfinite(fr.travel))


def test_one_failing_case_does_not_stop_the_batch():
    """10 cm at 8 Hz collapses the spring (physical False); the 2 mm case beside it is fine."""
    fr = nl.frequency_response(CAR, nl.Orifice(20e-9), jnp.array([2e-3, 0.1]), 8.0)
    assert fr.ok.tolist() == [True, False]
    assert fr.physical.tolist() == [True, False]
    solo = nl.frequency_response(CAR, nl.Orifice(20e-9), 2e-3, 8.0)
    assert_close(fr.z_s[0], solo.z_s, rtol=0.0, atol=0.0, what="z_s beside a failing case")
    # the periodic state of the same solve: the same status, NaN in the failed case
    s = nl.periodic_state(CAR, nl.Orifice(20e-9), jnp.array([2e-3, 0.1]), 8.0)
    assert s.status.tolist() == fr.status.tolist() == [jaxsusp.Status.OK, jaxsusp.Status.FAILED]
    assert s.ok.tolist() == [True, False] and s.converged.tolist() == fr.converged.tolist()
    for name in ("z_s", "v_s", "z_u", "v_u", "P_1", "P_2"):
        v = np.asarray(getattr(s, name))
        assert np.isfinite(v[0]) and np.isnan(v[1]), name


@pytest.mark.slow
def test_issue_13_case_against_solve_ivp_run_until_periodic():
    """SciPy from rest for 200 periods: the transient (rate 0.83 per period) has decayed;
    what is left of the per-period change is the reference's own integration drift."""
    Z, f, C = 4e-3, 5.5, 30e-9
    states, ratios = ref_periods([0, 0, 0, 0, K["P_0"], K["P_0"]], Z, f, C, 200)
    change = _relative_state_error(states[-1], states[-2], Z)
    assert change < 1e-7
    assert_close(ratios["z_s"], 0.1758449, rtol=1e-6, what="SciPy |Z_s/Z|")
    fr = nl.frequency_response(CAR, nl.Orifice(C), Z, f)
    for name, want in ratios.items():
        assert_close(getattr(fr, name), want, rtol=1e-5, what=f"{name} vs SciPy, 200 periods")
