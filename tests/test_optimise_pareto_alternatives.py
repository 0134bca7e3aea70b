"""Pareto fronts and alternatives against SciPy SLSQP on quad integrals; honest flags.

The reference (first half of this file) shares no code with jaxsusp. The transfer
functions are written again from docs/model.md §4: with N = 1 + eps4 s and
P = eps2 + eps4 s, Q = eps1 eps3 s^4 P + (1 + eps1) eps3 s^2 N + s^2 P + N,
u = s^2 N / Q, eta = s^2 P / Q, tau = eps3 s^2 (eps1 s^2 P + (1 + eps1) N) / Q. Every
polynomial is affine in eps2 and eps4, so its derivative in either is the difference
of two evaluations. The criteria and their gradients in x = (log(eps2 - 1), log eps4),
from ∫ 2 Re(conj(F) dF) dr, are integrated by quad on intervals split at every
resonance, so SLSQP (same box) converges to ~1e-12. Each SLSQP run starts off the package's answer (0.1 away in both log
coordinates, or from the grid) and converges on its own problem; values must agree
to 1e-9 and designs to 1e-7. Cases that must report ``converged=False`` (an
unreachable level, no Newton steps) and ``on_bound`` (the fronts lie on eps2's upper
bound; an eps4 bound that cuts the front) are here too: a ``converged`` flag that is
always True, or a KKT polish switched off, fails them.
"""

import math

import numpy as np
import pytest
from numpy.polynomial import Polynomial as Poly
from scipy.integrate import quad
from scipy.optimize import minimize
from tolerance import assert_close

import jaxsusp
from jaxsusp.optimise import alternatives, pareto_front

# --------------------------------------------------------------------------- reference

S = Poly([0.0, 1.0])
NAMES = {"ride": "u", "handling": "tau", "travel": "eta"}


def _polys(e1, e2, e3, e4):
    n, p = Poly([1.0, e4]), Poly([e2, e4])
    q = e1 * e3 * S**4 * p + (1 + e1) * e3 * S**2 * n + S**2 * p + n
    nums = {"u": S**2 * n, "eta": S**2 * p, "tau": e3 * S**2 * (e1 * S**2 * p + (1 + e1) * n)}
    return q, nums


def _coefs(poly, size=6):
    c = list(poly.coef) + [0.0] * (size - len(poly.coef))
    return [float(v) for v in c[:size]]


def _horner(c, s):
    out = 0.0
    for a in reversed(c):
        out = out * s + a
    return out


def _breakpoints(q, r1, r2):
    """The resonances, and geometric steps of each pole's half-width either side."""
    pts = {r1, r2}
    for z in q.roots():
        centre, width = abs(z.imag), abs(z.real)
        pts.add(centre)
        for k in range(10):
            pts.update((centre - width * 4.0**k, centre + width * 4.0**k))
    return sorted(p for p in pts if r1 <= p <= r2)


def integrals(e1, e2, e3, e4, name, r_range=(0.0, 20.0)):
    """(∫ |F|² dr, its derivatives in eps2 and eps4) for F = u, eta or tau, by quad."""
    q, nums = _polys(e1, e2, e3, e4)
    base = [_coefs(q), _coefs(nums[name])]
    d2 = [_coefs(a) for a in _diff(e1, e2, e3, e4, name, 1.0, 0.0)]
    d4 = [_coefs(a) for a in _diff(e1, e2, e3, e4, name, 0.0, 1.0)]

    def parts(r):
        s = 1j * r
        qv, av = _horner(base[0], s), _horner(base[1], s)
        f = av / qv
        out = [abs(f) ** 2]
        for dq, da in (d2, d4):
            df = (_horner(da, s) - f * _horner(dq, s)) / qv
            out.append(2.0 * (f.conjugate() * df).real)
        return out

    pts = _breakpoints(q, *r_range)
    total = [0.0, 0.0, 0.0]
    for a, b in zip(pts[:-1], pts[1:]):
        for k in range(3):
            val, _ = quad(lambda r, k=k: parts(r)[k], a, b, epsabs=0.0, epsrel=1e-12, limit=200)
            total[k] += val
    return total


def squared_integral(e1, e2, e3, e4, name, r_range=(0.0, 20.0)):
    """∫ |F|² dr alone (F = u, eta or tau), by quad split at the resonances."""
    q, nums = _polys(e1, e2, e3, e4)
    cq, ca = _coefs(q), _coefs(nums[name])
    pts = _breakpoints(q, *r_range)
    f = lambda r: abs(_horner(ca, 1j * r) / _horner(cq, 1j * r)) ** 2  # noqa: E731
    return sum(
        quad(f, a, b, epsabs=0.0, epsrel=1e-12, limit=200)[0] for a, b in zip(pts[:-1], pts[1:])
    )


def _diff(e1, e2, e3, e4, name, d2, d4):
    """(dQ, dA): the change of Q and A for a unit change of eps2 (d2) or eps4 (d4)."""
    q0, n0 = _polys(e1, e2, e3, e4)
    q1, n1 = _polys(e1, e2 + d2, e3, e4 + d4)
    return q1 - q0, n1[name] - n0[name]


class Problem:
    """Criterion and Phi with gradients in x = (log(eps2 - 1), log eps4), memoised on x."""

    def __init__(self, eps1, eps3, criterion, r_range=(0.0, 20.0)):
        self.e1, self.e3, self.name, self.r = eps1, eps3, NAMES[criterion], r_range
        self._x, self._val = None, None

    def _eval(self, x):
        x = tuple(float(v) for v in x)
        if x != self._x:
            e2, e4 = 1.0 + math.exp(x[0]), math.exp(x[1])
            w = self.r[1] - self.r[0]
            out = []
            for name in (self.name, "eta"):
                i, i2, i4 = integrals(self.e1, e2, self.e3, e4, name, self.r)
                v = math.sqrt(i / w)
                out.append((v, np.array([i2 * (e2 - 1.0), i4 * e4]) / (2.0 * w * v)))
            self._x, self._val = x, out
        return self._val

    def crit(self, x):
        return self._eval(x)[0]

    def phi(self, x):
        return self._eval(x)[1]


def slsqp(problem, x0, lo, hi, objective="crit", constraint=None, level=None):
    """SLSQP from x0 in the box [lo, hi]: minimise objective ("crit" or "phi") with the
    other one ``"eq"``ual to, or ``"le"``ss than, level (or no constraint)."""
    obj = getattr(problem, objective)
    con = problem.phi if objective == "crit" else problem.crit
    cons = []
    if constraint == "eq":
        cons = [{"type": "eq", "fun": lambda x: con(x)[0] - level, "jac": lambda x: con(x)[1]}]
    elif constraint == "le":
        cons = [{"type": "ineq", "fun": lambda x: level - con(x)[0], "jac": lambda x: -con(x)[1]}]
    res = minimize(
        lambda x: obj(x)[0],
        np.clip(x0, lo, hi),
        jac=lambda x: obj(x)[1],
        method="SLSQP",
        bounds=list(zip(lo, hi)),
        constraints=cons,
        options={"ftol": 1e-15, "maxiter": 200},
    )
    # Status 8 ("positive directional derivative in the line search") is SLSQP at the
    # end of its precision with ftol this small; the tests compare the point itself.
    res.success = res.success or res.status == 8
    return res.x, res


# --------------------------------------------------------------------------- tests

BOX = (np.array([math.log(0.02), math.log(0.01)]), np.array([math.log(19.0), math.log(50.0)]))


def _x(eps2, eps4):
    return np.array([math.log(float(eps2) - 1.0), math.log(float(eps4))])


def _off(x, lo, hi):
    """A start 0.1 away from x in both coordinates, inside the box."""
    step = np.where(x + 0.1 <= hi, 0.1, -0.1)
    return np.clip(x + step * np.array([1.0, -1.0]), lo, hi)


def _assert_design(eps2, eps4, x_ref, what):
    assert_close(eps2, 1.0 + math.exp(x_ref[0]), rtol=1e-7, what=f"{what}: eps2")
    assert_close(eps4, math.exp(x_ref[1]), rtol=1e-7, what=f"{what}: eps4")


@pytest.fixture(scope="module")
def ride_front():
    return pareto_front(0.15, 0.2, "ride", n=8)


@pytest.mark.parametrize("case", ["ride", "handling", "eps4_bound"])
def test_front_matches_slsqp(case, ride_front):
    eps1, eps3, criterion, bounds = {
        "ride": (0.15, 0.2, "ride", (0.01, 50.0)),
        "handling": (0.2, 0.15, "handling", (0.01, 50.0)),
        "eps4_bound": (0.15, 0.2, "ride", (0.5, 50.0)),
    }[case]
    front = (
        ride_front
        if case == "ride"
        else pareto_front(eps1, eps3, criterion, n=8, eps4_bounds=bounds)
    )
    assert bool(np.all(front.converged))
    lo, hi = BOX[0].copy(), BOX[1].copy()
    lo[1], hi[1] = math.log(bounds[0]), math.log(bounds[1])
    prob = Problem(eps1, eps3, criterion)
    # Every front of this box lies on eps2's upper bound, and says so.
    assert bool(np.all(front.on_bound[:, 0]))
    for k in (0, 3, 7):
        x_pkg = _x(front.eps2[k], front.eps4[k])
        if k == 0:  # the least Phi: a free problem
            x_ref, res = slsqp(prob, _off(x_pkg, lo, hi), lo, hi, "phi")
        else:
            x_ref, res = slsqp(
                prob, _off(x_pkg, lo, hi), lo, hi, "crit", "le", float(front.level[k])
            )
        assert res.success, res.message
        assert_close(front.value[k], prob.crit(x_ref)[0], rtol=1e-9, what=f"criterion at {k}")
        assert_close(front.Phi[k], prob.phi(x_ref)[0], rtol=1e-9, what=f"Phi at {k}")
        _assert_design(front.eps2[k], front.eps4[k], x_ref, f"level {k}")
        on = (np.abs(x_ref - lo) <= 1e-9) | (np.abs(x_ref - hi) <= 1e-9)
        assert np.array_equal(np.asarray(front.on_bound[k]), on), (k, front.on_bound[k], x_ref)
        if k == 3:  # -d value / d Phi along the front, as SLSQP's multiplier of Phi <= level
            assert_close(front.multiplier[k], res.multipliers[0], rtol=1e-6, what="multiplier")
    if case == "eps4_bound":
        # The least U of the box sits in its corner (eps2 = 20, eps4 = 0.5).
        assert bool(front.on_bound[-1, 1]) and not bool(front.on_bound[1, 1])


@pytest.mark.parametrize(
    "design, criterion",
    [
        (jaxsusp.Design(0.15, 5.18, 0.2, 1.8), "ride"),
        (jaxsusp.Design(0.2, 3.0, 0.15, 1.0), "handling"),
    ],
)
def test_alternatives_match_slsqp(design, criterion):
    alt = alternatives(design, criterion)
    assert bool(np.all(alt.converged))
    lo, hi = BOX
    e1, e3 = float(design.eps1), float(design.eps3)
    prob = Problem(e1, e3, criterion)
    x1 = _x(design.eps2, design.eps4)
    f1, p1 = prob.crit(x1)[0], prob.phi(x1)[0]
    assert_close(alt.value[0], f1, rtol=1e-10, what="criterion of point 1")
    assert_close(alt.rms.Phi[0], p1, rtol=1e-10, what="Phi of point 1")
    for k, (point, objective, level) in enumerate(
        [(alt.same_objective, "phi", f1), (alt.same_Phi, "crit", p1)]
    ):
        x_pkg = _x(point.eps2, point.eps4)
        x_ref, res = slsqp(prob, _off(x_pkg, lo, hi), lo, hi, objective, "eq", level)
        assert res.success, res.message
        _assert_design(point.eps2, point.eps4, x_ref, f"point {k + 2}")
        assert_close(alt.value[k + 1], prob.crit(x_ref)[0], rtol=1e-9, what="criterion")
        assert_close(alt.rms.Phi[k + 1], prob.phi(x_ref)[0], rtol=1e-9, what="Phi")
        on = (np.abs(x_ref - lo) <= 1e-9) | (np.abs(x_ref - hi) <= 1e-9)
        assert np.array_equal(np.asarray(alt.on_bound[k]), on)


def test_unreachable_level_is_not_converged():
    # U of point 1 (eps2 = 5, near its ride optimum) is below every U with eps2 <= 2, so
    # no design of the box has the same U: point 2 cannot exist and must not be claimed.
    design = jaxsusp.Design(0.15, 5.0, 0.2, 0.1732)
    alt = alternatives(design, "ride", eps2_bounds=(1.02, 2.0))
    assert not bool(alt.converged[0])
    assert abs(float(alt.value[1]) / float(alt.value[0]) - 1.0) > 1e-3
    # It stops at its least-violation point, the least U of the box, and says so: on
    # eps2's upper bound, where dU/d log eps4 (quad) vanishes.
    assert int(alt.status[0]) == jaxsusp.Status.INFEASIBLE and bool(alt.on_bound[0, 0])
    x = _x(alt.same_objective.eps2, alt.same_objective.eps4)
    grad = Problem(0.15, 0.2, "ride").crit(x)[1]
    assert abs(grad[1]) <= 1e-7 * float(alt.value[1]), grad
    # Point 3 (least U at the same Phi) does exist, on the eps2 bound.
    assert bool(alt.converged[1]) and bool(alt.on_bound[1, 0])


def _core_iterations(monkeypatch, scale):
    """Every call of the Newton-KKT core (`newton_kkt.solve`) with ``scale`` times its
    evaluations (0: none past the start)."""
    from jaxsusp.optimise import newton_kkt

    solve = newton_kkt.solve
    monkeypatch.setattr(
        newton_kkt, "solve", lambda *a, **k: solve(*a, **{**k, "iters": scale * k["iters"]})
    )


def test_no_newton_steps_is_not_converged(ride_front, monkeypatch):
    # The same problems from the same grid starts: without the Newton-KKT steps no
    # level may be reported as converged, and with them every one is.
    assert bool(np.all(ride_front.converged))
    with monkeypatch.context() as m:
        _core_iterations(m, 0)
        none = pareto_front(0.15, 0.2, "ride", n=8)
    assert not bool(np.any(none.converged[:-1]))
    assert np.all(np.asarray(none.status[:-1]) == jaxsusp.Status.MAX_ITERATIONS)
    assert bool(np.all(np.isfinite(none.value)))
    # The last level is Phi at the grid's least U, which is also that level's start: on
    # eps2's upper bound with Phi = level, a vertex of its feasible set that can be a KKT
    # point of its own problem as it stands. Where it is certified, SLSQP agrees.
    if bool(none.converged[-1]):
        lo, hi = BOX
        x_pkg = _x(none.eps2[-1], none.eps4[-1])
        x_ref, res = slsqp(Problem(0.15, 0.2, "ride"), _off(x_pkg, lo, hi), lo, hi, "crit", "le",
                           float(none.level[-1]))  # fmt: skip
        assert res.success, res.message
        _assert_design(none.eps2[-1], none.eps4[-1], x_ref, "the last level, unrefined")
    # A level stops once it passes its test: three times the evaluations allowed give the
    # same points, multipliers and flags as the default.
    with monkeypatch.context() as m:
        _core_iterations(m, 3)
        more = pareto_front(0.15, 0.2, "ride", n=8)
    assert bool(np.all(more.converged)) and np.array_equal(more.on_bound, ride_front.on_bound)
    x_more = [_x(a, b) for a, b in zip(more.eps2, more.eps4)]
    x_ref = [_x(a, b) for a, b in zip(ride_front.eps2, ride_front.eps4)]
    assert_close(np.array(x_more), np.array(x_ref), rtol=0.0, atol=1e-9, what="points, more steps")
    assert_close(more.multiplier[1:], ride_front.multiplier[1:], rtol=1e-9, what="multipliers")


def test_no_recompilation_of_the_2d_kernels(ride_front):
    # One program (the criterion, Phi and their gradients at a fixed batch of points)
    # serves the grids and every Newton step of every front and alternative: the calls
    # below compile no kernel (`optimise._common._kernel`, named ``*_kernel``), only the
    # NumPy-to-JAX transfers of their new result shapes.
    from compile_events import compiles

    with compiles() as names:
        pareto_front(0.2, 0.15, "handling", n=5, eps2_bounds=(1.1, 9.0))
        alternatives(jaxsusp.Design(0.175439, 2.1, 0.689525, 0.3), "ride")
    assert not [n for n in names if "kernel" in n], names


def test_line_curvature_matches_quad(ride_front):
    # The Hessians are central differences of the exact gradients; the curvature of the
    # front's line of minima must still match a Richardson-extrapolated difference of
    # the quad gradients (error ~1e-11) to 1e-7.
    line = ride_front.line
    prob = Problem(0.15, 0.2, "ride")

    def slope(x, h):
        up, down = x + np.array([0.0, h]), x - np.array([0.0, h])
        return (prob.crit(up)[1][1] - prob.crit(down)[1][1]) / (2.0 * h)

    for k in (1, 4, 6):
        x = _x(line.eps2[k], line.eps4[k])
        ref = (4.0 * slope(x, 1e-3) - slope(x, 2e-3)) / 3.0
        assert_close(line.curvature[k], ref, rtol=1e-7, what=f"curvature at {k}")
        assert bool(line.converged[k])


def test_second_order_test_needs_curvature_above_the_difference_error():
    # A free problem at a stationary interior point: the core's test (with the margin the
    # 2-D problems use, 1e-6 of the Hessian's scale: 100 times the error of a central
    # difference of exact gradients) certifies only where the least curvature clears
    # it, so a flat or saddle point a difference Hessian cannot resolve is never claimed.
    from jaxsusp.optimise.newton_kkt import solve

    margin = 1e-6
    low = np.array([-1e-3, -1e-9, 0.0, 1e-9, 0.1 * margin, 10.0 * margin, 0.5])
    n = low.size

    def evaluate(x, lanes):
        h = np.zeros((len(x), 1, 2, 2))
        h[:, 0] = np.array([[1.0, 0.0], [0.0, 0.0]]) + low[lanes, None, None] * np.diag([0, 1])
        f = 2.0 + 0.5 * np.einsum("ni,nij,nj->n", x, h[:, 0], x)
        return f[:, None], np.einsum("nij,nj->ni", h[:, 0], x)[:, None], h

    sol = solve(evaluate, np.zeros((n, 2)), [True], lo=-1.0, hi=1.0, iters=0, curvature=margin)
    assert sol.converged.tolist() == [False, False, False, False, False, True, True]
    assert np.all(sol.residual <= 1e-14)  # first order holds everywhere: the test is the curvature
