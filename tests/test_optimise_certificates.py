"""Every ``converged`` of the optimisers is a certificate (issue 29).

For each solver: starved (too few steps), it says ``converged=False``, returns its last
iterate's values and a `jaxsusp.Status` saying why; converged, its first-order residual
recomputed by a reference that shares no code with jaxsusp (SciPy quad of the transfer
functions of docs/model.md §4 and §8, `test_optimise_studies._reference_rms`, differenced in the
log coordinate with Richardson extrapolation) is within the solver's stated tolerance;
and over random problems (hypothesis, few examples: each one is a solve) no converged
answer has a residual above it. The comfort optimum is checked against SciPy's
``minimize_scalar`` on its criterion.
"""

import math
from types import SimpleNamespace

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from numpy.polynomial import Polynomial as Poly
from scipy.optimize import minimize_scalar
from test_optimise_studies import _air, _reference_rms
from tolerance import assert_close

import jaxsusp
from jaxsusp import Status
from jaxsusp.optimise import GRAD_TOL, conventional_optimum, minima_line, ride_handling_optimum

CAR = jaxsusp.QuarterCar.paper_table1()
NAME = {"ride": "u", "handling": "tau", "travel": "eta"}
SETTINGS = dict(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def slope(f, t, h=1e-3):
    """df/dt at t by Richardson-extrapolated central differences (error ~h^4 f^(5))."""

    def d(h):
        return (f(t + h) - f(t - h)) / (2.0 * h)

    return (4.0 * d(h) - d(2.0 * h)) / 3.0


# Richardson differences of quad values (relative error 2e-14) at h = 1e-3 carry about
# 3e-11 relative rounding: the slack on top of the solvers' own tolerance.
FD_SLACK = 1e-9


def check_line_point(e1, e2, e3, lo, hi, criterion, line, k):
    """The first-order test of lane k of a MinimaLine, recomputed by quad."""

    def f(b):
        return _air(e1, e2, e3, math.exp(b), NAME[criterion])

    b = math.log(float(line.eps4[k]))
    g = slope(f, b)
    value = f(b)
    if bool(line.on_bound[k]):
        assert math.isclose(b, lo, abs_tol=1e-12) or math.isclose(b, hi, abs_tol=1e-12)
        assert (g > 0) if math.isclose(b, lo, abs_tol=1e-12) else (g < 0), (k, g)
    else:
        assert abs(g) <= (GRAD_TOL + FD_SLACK) * value, (k, g / value)
    return abs(g) / value


# --------------------------------------------------------------------------- lines (secant)


def test_secant_starved_reports_max_iterations():
    from jaxsusp.optimise import minimise_1d  # the secant line solver

    def fun(t, i):
        return jnp.cosh(t - 0.3) + 0.0 * i, jnp.zeros(())

    for steps, status in ((1, Status.MAX_ITERATIONS), (12, Status.OK)):
        out = jax.jit(
            lambda t0, s=steps: minimise_1d(fun, -4.0, 4.0, t0, jnp.zeros(1), n_grid=4, n_steps=s)
        )(jnp.array([2.0]))
        t, f, g, h, _, code, on_bound, ok = (np.asarray(x)[0] for x in out)
        assert int(code) == status and bool(ok) is (status == Status.OK)
        assert np.isfinite(t) and np.isfinite(f) and np.isfinite(g) and not on_bound
        assert_close(f, np.cosh(t - 0.3), rtol=1e-14, what="the last iterate's value")


def test_line_residuals_against_quad():
    eps2 = np.geomspace(1.05, 20.0, 5)
    for criterion in ("ride", "handling"):
        line = minima_line(0.15, 0.2, eps2, criterion)
        assert bool(line.converged.all()) and np.all(np.asarray(line.status) == Status.OK)
        for k in range(eps2.size):
            check_line_point(0.15, eps2[k], 0.2, math.log(0.01), math.log(50.0), criterion, line, k)


@settings(**SETTINGS)
@given(
    e1=st.floats(0.08, 0.3),
    e3=st.floats(0.1, 0.7),
    e2=st.floats(1.05, 15.0),
    lo=st.floats(0.01, 0.5),
    width=st.floats(0.05, 5.0),
    criterion=st.sampled_from(["ride", "handling", "travel"]),
)
def test_no_line_converges_above_its_tolerance(e1, e3, e2, lo, width, criterion):
    """Random families and eps4 windows (some put the minimum on a bound)."""
    hi = lo * math.exp(width)
    line = minima_line(e1, e3, [e2], criterion, eps4_bounds=(lo, hi))
    if bool(line.converged[0]):
        check_line_point(e1, e2, e3, math.log(lo), math.log(hi), criterion, line, 0)
    else:
        assert int(line.status[0]) != Status.OK


# --------------------------------------------------------------------------- conventional


@settings(**SETTINGS)
@given(
    e1=st.floats(0.08, 0.3), e3=st.floats(0.1, 0.7), criterion=st.sampled_from(["ride", "handling"])
)
def test_no_conventional_optimum_converges_above_its_tolerance(e1, e3, criterion):
    opt = conventional_optimum(e1, e3, criterion)

    def f(t):
        return _reference_rms(e1, e3, Poly([1.0, 2.0 * math.exp(t)]), Poly([1.0]), NAME[criterion])

    if bool(opt.converged) and not bool(opt.on_bound):
        t = math.log(float(opt.xi))
        assert abs(slope(f, t)) <= (GRAD_TOL + FD_SLACK) * f(t)
    assert bool(opt.converged) is (int(opt.status) == Status.OK)


# --------------------------------------------------------------------------- crossing


def test_crossing_starved_reports_max_iterations(monkeypatch):
    from jaxsusp.optimise import crossing

    monkeypatch.setattr(crossing, "_N_SECANT", 1)
    o = ride_handling_optimum(float(CAR.eps1), float(CAR.eps3))
    assert bool(o.found) and not bool(o.converged) and int(o.status) == Status.MAX_ITERATIONS
    assert np.isfinite(float(o.eps2)) and np.isfinite(float(o.eps4))


def test_crossing_lies_on_both_lines_by_quad():
    e1, e3 = float(CAR.eps1), float(CAR.eps3)
    o = ride_handling_optimum(e1, e3)
    assert bool(o.converged) and int(o.status) == Status.OK
    e2, b = float(o.eps2), math.log(float(o.eps4))
    for name in ("u", "tau"):

        def f(b, name=name):
            return _air(e1, e2, e3, math.exp(b), name)

        # the documented test: |d criterion / d log eps4| / criterion <= 1e-8 on both lines
        assert abs(slope(f, b)) <= (GRAD_TOL + FD_SLACK) * f(b), name


# --------------------------------------------------------------------------- 2-D KKT


def test_kkt_starved_reports_max_iterations(monkeypatch):
    # The ends of a Pareto front: the least Phi (a free problem) and the least U (its last
    # level, where Phi <= level is inactive), from the grid starts of an 8 x 8 grid.
    from jaxsusp.optimise import newton_kkt, pareto_front

    lo = np.array([math.log(0.02), math.log(0.01)])
    solve = newton_kkt.solve
    with monkeypatch.context() as m:  # the Newton-KKT core allowed no evaluation past the start
        m.setattr(newton_kkt, "solve", lambda *a, **k: solve(*a, **{**k, "iters": 0}))
        none = pareto_front(0.15, 0.2, "ride", n=2, n_grid=8)
    assert not np.any(none.converged)
    assert np.all(none.status == Status.MAX_ITERATIONS) and np.all(np.isfinite(none.value))
    full = pareto_front(0.15, 0.2, "ride", n=2, n_grid=8)
    assert np.all(full.converged) and np.all(full.status == Status.OK)
    assert_close(full.multiplier[1], 0.0, rtol=0.0, atol=1e-12, what="inactive at the last level")
    # At a free minimum the gradient (quad, central differences) vanishes in each
    # coordinate that is off its bounds; on a bound it points out of the box.
    for k, name in ((0, "eta"), (1, "u")):
        x = np.array([math.log(float(full.eps2[k]) - 1.0), math.log(float(full.eps4[k]))])
        for j in range(2):

            def f(t, j=j, x=x, name=name):
                y = x.copy()
                y[j] = t
                return _air(0.15, 1.0 + math.exp(y[0]), 0.2, math.exp(y[1]), name)

            g = slope(f, x[j], h=1e-4)
            if bool(full.on_bound[k, j]):
                assert (g > 0) if x[j] <= lo[j] + 1e-12 else (g < 0), (k, j, g)
            else:
                assert abs(g) <= (GRAD_TOL + 1e-7) * f(x[j]), (k, j, g / f(x[j]))


def _grad_x(e1, e3, x, name, h=1e-4):
    """Gradient in x = (log(eps2 - 1), log eps4) of the quad criterion ``name``."""

    def along(j):
        def f(t):
            y = np.array(x, dtype=float)
            y[j] = t
            return _air(e1, 1.0 + math.exp(y[0]), e3, math.exp(y[1]), name)

        return slope(f, x[j], h)

    return np.array([along(0), along(1)])


@settings(max_examples=4, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(e2=st.floats(1.5, 12.0), e4=st.floats(0.3, 5.0))
def test_no_alternative_converges_above_its_tolerance(e2, e4):
    """Equality-constrained Newton-KKT on random points 1: at each converged point the
    constraint holds by quad (1e-10 relative) and the objective's gradient has no
    component along the constraint's level set beyond the tolerance (free coordinates),
    or, with eps2 or eps4 on a bound, the bound's multiplier has the sign of a minimum."""
    from jaxsusp.optimise import alternatives

    e1, e3 = 0.15, 0.2
    alt = alternatives(jaxsusp.Design(e1, e2, e3, e4), "ride")
    U1, P1 = _air(e1, e2, e3, e4, "u"), _air(e1, e2, e3, e4, "eta")
    lo = np.array([math.log(0.02), math.log(0.01)])
    points = ((alt.same_objective, "eta", "u", U1), (alt.same_Phi, "u", "eta", P1))
    for k, (d, obj, con, level) in enumerate(points):
        assert bool(alt.converged[k]) is (int(alt.status[k]) == Status.OK)
        if not bool(alt.converged[k]):
            continue
        x = np.array([math.log(float(d.eps2) - 1.0), math.log(float(d.eps4))])
        c = _air(e1, float(d.eps2), e3, float(d.eps4), con)
        assert abs(c - level) <= 1e-10 * level + 1e-12, (k, c, level)
        go, gc = _grad_x(e1, e3, x, obj), _grad_x(e1, e3, x, con)
        o = _air(e1, float(d.eps2), e3, float(d.eps4), obj)
        held = np.asarray(alt.on_bound)[k]
        if not held.any():
            # |go x gc| / |gc|: the part of grad obj that no multiplier of the constraint
            # removes; the solver scales obj by its value at the start (a factor < 10 here).
            perp = abs(go[0] * gc[1] - go[1] * gc[0]) / np.linalg.norm(gc)
            assert perp <= 10 * GRAD_TOL * o + 1e-9 * o, (k, perp / o)
        elif held.sum() == 1:
            free = int(np.flatnonzero(~held)[0])
            mu = -go[free] / gc[free]
            j = 1 - free
            g_bound = go[j] + mu * gc[j]
            at_lo = x[j] <= lo[j] + 1e-12
            assert (g_bound >= -1e-7 * o) if at_lo else (g_bound <= 1e-7 * o), (k, g_bound)


# --------------------------------------------------------------------------- comfort


def test_comfort_short_of_an_unreachable_tolerance_reports_max_iterations():
    """The default grid and Newton steps (the program of the next test) cannot certify a
    tolerance of 1e-300: not converged, MAX_ITERATIONS, the last iterate returned."""
    o = jaxsusp.optimise.comfort_optimum(CAR, "C", [20.0], xtol=1e-300)
    assert not bool(o.converged[0]) and int(o.status[0]) == Status.MAX_ITERATIONS
    assert np.isfinite(float(o.eps4[0])) and np.isfinite(float(o.value[0]))
    assert float(o.log_eps4_error[0]) > 1e-300


@pytest.mark.slow
def test_comfort_starved_reports_max_iterations():
    """A 5-point grid and no Newton step (a program of its own)."""
    o = jaxsusp.optimise.comfort_optimum(CAR, "C", [20.0], n_grid=5, n_newton=0)
    assert not bool(o.converged[0]) and int(o.status[0]) == Status.MAX_ITERATIONS
    assert np.isfinite(float(o.eps4[0])) and np.isfinite(float(o.value[0]))
    assert float(o.log_eps4_error[0]) > 1e-8


def test_comfort_within_xtol_of_minimize_scalar():
    xtol = 1e-6
    o = jaxsusp.optimise.comfort_optimum(CAR, "B", [20.0], xtol=xtol)
    assert bool(o.converged[0]) and int(o.status[0]) == Status.OK
    assert float(o.log_eps4_error[0]) <= xtol
    f = jaxsusp.criteria.road_criterion("comfort_iso2631", CAR, "B", 20.0)

    def fun(x):
        return float(f(jaxsusp.Design(CAR.eps1, CAR.eps2, CAR.eps3, math.exp(x))))

    res = minimize_scalar(fun, bounds=(math.log(0.05), math.log(20.0)), method="bounded",
                          options={"xatol": 1e-10})  # fmt: skip
    # Brent's own accuracy on a flat minimum is ~sqrt(eps) ~ 1e-8 in log eps4.
    assert abs(math.log(float(o.eps4[0])) - res.x) <= xtol + 1e-7


def test_comfort_on_a_bound_is_a_kkt_point():
    o = jaxsusp.optimise.comfort_optimum(CAR, "C", [20.0], eps4_range=(2.0, 5.0))
    assert bool(o.converged[0]) and bool(o.on_bound[0]) and int(o.status[0]) == Status.OK
    assert_close(o.eps4[0], 2.0, rtol=1e-12, what="eps4 on the lower end")
    assert float(o.log_eps4_error[0]) == 0.0


@settings(**SETTINGS)
@given(
    road_class=st.sampled_from(["A", "C", "E"]),
    speed=st.floats(5.0, 40.0),
    criterion=st.sampled_from(["comfort_iso2631", "travel", "tyre_load"]),
    lo=st.floats(0.02, 2.0),
    width=st.floats(0.5, 6.0),
)
def test_no_comfort_optimum_converges_above_its_tolerance(road_class, speed, criterion, lo, width):
    """Random roads, criteria and eps4 ranges (some put the minimum on an end): where
    converged, the slope of log(criterion) in log eps4, by central differences of the
    public criterion, gives a distance |g| / h within xtol (or points out at an end)."""
    xtol, hi = 1e-6, lo * math.exp(width)
    o = jaxsusp.optimise.comfort_optimum(
        CAR, road_class, [speed], criterion=criterion, eps4_range=(lo, hi), xtol=xtol
    )
    if not bool(o.converged[0]):
        assert int(o.status[0]) != Status.OK
        return
    f = jaxsusp.criteria.road_criterion(criterion, CAR, road_class, speed)

    def log_f(x):
        return math.log(float(f(jaxsusp.Design(CAR.eps1, CAR.eps2, CAR.eps3, math.exp(x)))))

    x = math.log(float(o.eps4[0]))
    g = slope(log_f, x, h=1e-3)
    if bool(o.on_bound[0]):
        assert (g > 0) if math.isclose(x, math.log(lo), abs_tol=1e-12) else (g < 0), g
    else:
        h = (log_f(x + 1e-3) - 2 * log_f(x) + log_f(x - 1e-3)) / 1e-6
        assert h > 0 and abs(g) / h <= xtol + 1e-8, (g, h)


# --------------------------------------------------------------------------- design_hardware


def _two_bowls():
    """min max(f1, f2) over u in the unit square, f1 = |u - (0.2, 0.5)|², f2 = |u - (0.8, 0.5)|²:
    the optimum is u = (0.5, 0.5), t = 0.09, with both pieces active."""
    centres = np.array([[0.2, 0.5], [0.8, 0.5]])

    def ev(u, hess=True):
        u = np.asarray(u, float)
        f = np.array([np.sum((u - c) ** 2) for c in centres] + [-u[0], u[0] - 1.0])
        g = np.array([2 * (u - c) for c in centres] + [[-1.0, 0.0], [1.0, 0.0]])
        H = np.array([2 * np.eye(2), 2 * np.eye(2), np.zeros((2, 2)), np.zeros((2, 2))])
        return f, g, (H if hess else None)

    labels = ("objective[0]", "objective[1]", "V_20 lower", "V_20 upper")
    return SimpleNamespace(n_pieces=2, labels=labels), ev


def _core(ev, u0, **kw):
    """The Newton-KKT core as `design_hardware` calls it: one lane from u0, the unit box,
    tol 1e-11 (its refinement's setting)."""
    from jaxsusp.optimise.newton_kkt import solve

    def evaluate(x, lanes):
        return tuple(np.stack(v) for v in zip(*[ev(u) for u in x]))

    n_rows = len(ev(np.asarray(u0, float), hess=False)[0])
    piece = np.arange(n_rows) < kw.pop("n_pieces")
    return solve(evaluate, np.asarray(u0, float)[None], piece, lo=0.0, hi=1.0, tol=1e-11, **kw)


def test_hardware_kkt_is_a_kkt_point_of_the_whole_problem():
    from jaxsusp.optimise.newton_kkt import kkt_residual

    prob, ev = _two_bowls()
    u0 = np.array([0.9, 0.5])  # f2 = 0.01 there, f1 = 0.49 the top
    # Starved: no evaluation past the start, which is no KKT point.
    starved = _core(ev, u0, n_pieces=prob.n_pieces, iters=0)
    assert not bool(starved.converged[0]) and int(starved.status[0]) == Status.MAX_ITERATIONS
    # The KKT point of {f1} alone, (0.2, 0.5) with lam = (1, 0), fails the test of the
    # whole problem: f2 = 0.36 is the max there, so lam_1 (t - f1) = 0.36.
    f, g, _ = ev(np.array([0.2, 0.5]))
    piece = np.array([True, True, False, False])
    r = kkt_residual(f[None], g[None], np.array([[1.0, 0, 0, 0]]), piece, np.ones((1, 4), bool))
    assert r[0] >= 0.36 - 1e-12
    # From either side, the true optimum with both pieces active.
    for start in (u0, np.array([0.45, 0.55])):
        best = _core(ev, start, n_pieces=prob.n_pieces)
        assert bool(best.converged[0])
        assert_close(best.x[0], [0.5, 0.5], rtol=0.0, atol=1e-9, what="u*")
        assert_close(best.t[0], 0.09, rtol=1e-9, what="t*")


def test_design_hardware_starved_is_not_certified(monkeypatch):
    """With the Newton-KKT refinement capped at 0 steps no KKT point is certified:
    converged is False, the status says why, and the best grid point is still returned."""
    from jaxsusp.optimise import newton_kkt

    kw = dict(
        objective="acc_rms", travel_limit=0.014, V_20_bounds=(2e-3, 1.5e-2),
        C_bounds=(1e-9, 1e-7), grid=10, model="tangent", verify=False,
    )  # fmt: skip
    full = jaxsusp.design_hardware(CAR, [285.0, 400.0], "C", 20.0, **kw)
    assert bool(full.converged) and int(full.status) == Status.OK
    solve = newton_kkt.solve
    monkeypatch.setattr(newton_kkt, "solve", lambda *a, **k: solve(*a, **{**k, "iters": 0}))
    starved = jaxsusp.design_hardware(CAR, [285.0, 400.0], "C", 20.0, **kw)
    assert not bool(starved.converged)
    assert int(starved.status) in (Status.MAX_ITERATIONS, Status.STALLED)
    assert np.isfinite(starved.V_20) and np.isfinite(starved.C)
    assert float(starved.objective) >= float(full.objective) * (1 - 1e-9)


def test_newton_kkt_gives_up_on_a_failed_evaluation():
    """A NaN in the pieces or their derivatives (a failed model evaluation) is no KKT
    point: no point is certified, and nothing raises (LinAlgError)."""

    def ev(u, hess=True):
        f = np.array([np.nan, -0.5])
        g = np.full((2, 2), np.nan)
        return f, g, np.full((2, 2, 2), np.nan)

    out = _core(ev, np.array([0.5, 0.5]), n_pieces=1)
    assert not bool(out.converged[0]) and int(out.status[0]) == Status.FAILED
