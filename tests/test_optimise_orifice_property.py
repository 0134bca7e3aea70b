"""Over random orifice problems, `optimum_orifice` never returns ``converged=True`` with a
first-order residual above its tolerance (issue 29).

Each example draws a car (the Table 1 spring with another sprung and unsprung mass, tyre
and reservoir), a road amplitude, three band frequencies, a criterion, bounds on C (two
in three wide, up to the default 300e-9; the others narrow, which often puts the optimum
on a bound) and ``xtol``. Where the answer says it converged, the
certificate is re-evaluated at the returned C by code that shares nothing with the
optimiser's gradient or curvature:

- default suite: J from the public `frequency_response` (its own shooting, tight
  tolerances) at theta = log C + k delta, k = -2..2; the five-point derivative g and
  curvature h (errors O(delta⁴), ~1e-9 here) give the distance |g| / h, which must be
  within ``xtol`` (an interior answer), or g must point out of the box (on a bound);
- slow: the same stencil from SciPy's LSODA on the pressure-form equations of
  docs/model.md §7 written out in `test_nonlinear_simulate.ref_rhs`, integrated from
  rest until periodic (cases that do not settle within 150 periods are rejected).

Shapes are fixed (three frequencies, one orifice; five for the check), so one compile
of each program serves every example.
"""

import math
import os
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).parent))
from constants import TABLE1  # noqa: E402
from nonlinear_reference import ref_constants, ref_rhs  # noqa: E402

import jaxsusp  # noqa: E402
from jaxsusp import Status  # noqa: E402
from jaxsusp import nonlinear as nl  # noqa: E402
from jaxsusp.optimise import optimum_orifice  # noqa: E402

DELTA = 0.01
"""Stencil step in log C of the re-evaluation."""
SLACK = 1.02
"""The re-evaluated distance may exceed xtol by 2 %: the optimiser's own estimate uses
its exact gradient (within 1e-4 relative of central differences,
tests/test_nonlinear_band.py) and a central-difference curvature of step 1e-3."""
KEY = {"ride": "z_s", "travel": "travel", "handling": "tyre_force"}


def _examples(default):
    return int(os.environ.get("JAXSUSP_HYPOTHESIS_EXAMPLES", default))


def _settings(n):
    return settings(
        max_examples=n,
        deadline=None,
        derandomize="JAXSUSP_HYPOTHESIS_RANDOM" not in os.environ,
        database=None,
        # No assume() here: the only rejections are Hypothesis's own redraws of the
        # unique frequencies, which trip filter_too_much in the 3-example LSODA run.
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )


def _log_uniform(lo, hi):
    return st.floats(math.log(lo), math.log(hi)).map(math.exp)


PROBLEMS = st.fixed_dictionaries(
    {
        "m_s": st.floats(200.0, 450.0),
        "m_u": st.floats(30.0, 70.0),
        "k_t": _log_uniform(6e4, 2e5),
        "V_20": _log_uniform(4e-3, 2e-2),
        "amplitude": _log_uniform(5e-4, 4e-3),
        "frequencies": st.lists(st.floats(0.5, 6.0), min_size=3, max_size=3, unique=True),
        "criterion": st.sampled_from(["ride", "travel", "handling"]),
        "wide": st.sampled_from([True, True, False]),  # mostly bounds that hold C* inside
        "C_lo": _log_uniform(1e-9, 3e-8),
        "width": st.floats(0.7, 5.7),
        "xtol": st.sampled_from([1e-3, 1e-2]),
    }
)


def _solve(p):
    fields = {k: p[k] for k in ("m_s", "m_u", "k_t", "V_20")}
    car = jaxsusp.QuarterCar(**dict(TABLE1, **fields))
    band = np.sort(np.asarray(p["frequencies"]))
    lo = p["C_lo"] / 10.0 if p["wide"] else p["C_lo"]  # wide: [1e-10, 3e-9] to 300e-9
    hi = 300e-9 if p["wide"] else min(lo * math.exp(p["width"]), 300e-9)
    kw = dict(C_bounds=(lo, hi), xtol=p["xtol"])
    return car, band, (lo, hi), optimum_orifice(car, p["amplitude"], band, p["criterion"], **kw)


def _band_J(q, band, car, criterion):
    """The band criterion from first-harmonic ratios q (..., F) at frequencies ``band``."""
    r = 2 * np.pi * band / float(car.omega_s)
    w = r**2 if criterion == "ride" else 1.0
    return np.sqrt(np.mean((w * np.asarray(q)) ** 2, axis=-1))


def _J_public(car, C, amplitude, band, criterion):
    """J at each C (shape (K,)) from the public periodic solve, tight tolerances."""
    o = nl.Orifice(np.asarray(C)[:, None])
    fr = nl.frequency_response(
        car, o, amplitude, band[None, :], tol=1e-8, rtol=1e-10, atol=1e-10, max_periods=40
    )
    assert bool(np.all(fr.converged)), "the reference periodic solves did not converge"
    return _band_J(getattr(fr, KEY[criterion]), band, car, criterion)


def _J_lsoda(car_fields, C, amplitude, band, criterion, max_periods=150):
    """J at each C from SciPy LSODA from rest, period after period until the first harmonic
    changes by less than 1e-9 of itself over a period (at least 20 periods). A case that
    has not settled by ``max_periods`` (a lightly damped one: a nearly closed or wide open
    orifice) is rejected (`hypothesis.assume`): the reference cannot speak there."""
    k = dict(ref_constants(), **car_fields)
    k["P_0"] = k["P_A"] + k["m_s"] * k["g"] / k["A_0"]
    out = []
    for c in C:
        q = []
        for f in band:
            w = 2 * np.pi * f

            def rhs(t, x, c=c, w=w):
                d = ref_rhs(t, x[:6], c, lambda t: amplitude * np.sin(w * t), k)
                zs, zu = x[0], x[2]
                chosen = {"ride": zs, "travel": zs - zu, "handling": amplitude * np.sin(w * t) - zu}
                y = chosen[criterion]
                return d + [y * np.sin(w * t), y * np.cos(w * t)]

            y = np.array([0.0, 0.0, 0.0, 0.0, k["P_0"], k["P_0"]])
            atol = [1e-14, 1e-13, 1e-14, 1e-13, 1e-6, 1e-6, 1e-16, 1e-16]
            last, settled = np.inf, False
            for n in range(max_periods):
                sol = solve_ivp(rhs, (n / f, (n + 1) / f), np.r_[y, 0.0, 0.0], method="LSODA",
                                rtol=1e-10, atol=atol)  # fmt: skip
                assert sol.success
                y = sol.y[:6, -1]
                h = sol.y[6:, -1] * 2 * f / amplitude
                h = h[0] + 1j * h[1]
                settled = n >= 20 and abs(h - last) <= 1e-9 * abs(h)
                if settled:
                    break
                last = h
            assume(settled)
            q.append(abs(h))
        out.append(_band_J(np.asarray(q), band, jaxsusp.QuarterCar(**dict(TABLE1, **car_fields)),
                           criterion))  # fmt: skip
    return np.asarray(out)


def _check(o, bounds, xtol, J_at, value_rtol):
    """The first-order test at o.C, re-evaluated from J_at(C array) on a five-point stencil
    (three points into the box on a bound); J(C) itself within ``value_rtol``."""
    assert o.converged is (o.status == Status.OK)
    event(f"{Status(o.status).name}{', on a bound' if o.on_bound else ''}")
    if o.status == Status.FAILED:
        assert all(np.isnan(x) for x in (o.C, o.value, o.gradient, o.log_C_error))
        return
    assert np.isfinite(o.C) and np.isfinite(o.value) and bounds[0] <= o.C <= bounds[1]
    if not o.converged:
        return
    lo, hi = (math.log(b) for b in bounds)
    t = math.log(o.C)
    if o.on_bound:
        side = -1.0 if t >= hi else 1.0  # stencil into the box
        Jk = J_at(o.C * np.exp(side * DELTA * np.arange(3)))
        g = side * (-3 * Jk[0] + 4 * Jk[1] - Jk[2]) / (2 * DELTA)  # one-sided, O(delta²)
        pointing_out = (g >= -1e-6 * Jk[0]) if t <= lo else (g <= 1e-6 * Jk[0])
        assert pointing_out, (o, g)
        assert abs(o.value - Jk[0]) <= value_rtol * Jk[0], (o.value, Jk[0])
        return
    Jk = J_at(o.C * np.exp(DELTA * np.arange(-2, 3)))
    g = (8 * (Jk[3] - Jk[1]) - (Jk[4] - Jk[0])) / (12 * DELTA)
    h = (-Jk[4] + 16 * Jk[3] - 30 * Jk[2] + 16 * Jk[1] - Jk[0]) / (12 * DELTA**2)
    assert h > 0, (o, h)
    assert abs(g) / h <= SLACK * xtol, (o, g, h, abs(g) / h)
    assert abs(o.value - Jk[2]) <= value_rtol * Jk[2], (o.value, Jk[2])


def _check_against_public(p):
    """Solve problem ``p`` and check its certificate on J from the public `frequency_response`."""
    car, band, bounds, o = _solve(p)
    J_at = lambda C: _J_public(car, C, p["amplitude"], band, p["criterion"])  # noqa: E731
    _check(o, bounds, p["xtol"], J_at, value_rtol=1e-6)


@_settings(_examples("1"))
@given(PROBLEMS)
def test_no_orifice_optimum_converges_above_its_tolerance(p):
    """One example in the default suite (7-28 s here, 95 s under a load of 13); the slow
    variants below run twelve and three (LSODA)."""
    _check_against_public(p)


@pytest.mark.slow
@pytest.mark.timeout(3600)
@_settings(_examples("12"))
@given(PROBLEMS)
def test_no_orifice_optimum_converges_above_its_tolerance_many(p):
    _check_against_public(p)


@pytest.mark.slow
@pytest.mark.timeout(3600)
@_settings(_examples("3"))
@given(PROBLEMS)
def test_no_orifice_optimum_converges_above_its_tolerance_lsoda(p):
    car, band, bounds, o = _solve(p)
    fields = {k: p[k] for k in ("m_s", "m_u", "k_t", "V_20")}
    J_at = lambda C: _J_lsoda(fields, C, p["amplitude"], band, p["criterion"])  # noqa: E731
    _check(o, bounds, p["xtol"], J_at, value_rtol=1e-6)
