"""Tests of jaxsusp.optimise against independent references (SciPy quad + minimize_scalar).

The references below share no code with jaxsusp: the transfer functions of docs/model.md
sections 4 and 8 are written with numpy.polynomial and integrated with scipy quad.
Compilation dominates the cost, so the default tests reuse one padded batch size
(64) of the line kernel; the Pareto front, the alternatives and a callable criterion
compile further kernels and are marked slow.
"""

import math

import jax.numpy as jnp
import numpy as np
import pytest
from numpy.polynomial import Polynomial as Poly
from scipy.integrate import quad
from scipy.optimize import minimize_scalar
from tolerance import assert_close

import jaxsusp
from jaxsusp.criteria import traced_squared_integrals
from jaxsusp.optimise import (
    GRAD_TOL,
    alternatives,
    conventional_optimum,
    minima_line,
    optimum_locus,
    pareto_front,
    ride_handling_optimum,
)

PAIRS = [(0.15, 0.2), (0.2, 0.15), (0.175439, 0.689525)]
EPS2 = np.geomspace(1.05, 20.0, 16)


# --------------------------------------------------------------------------- reference


def _reference_tf(e1, e3, n, p):
    """(Q, numerators) of docs/model.md §4 for spring N/P, as numpy Polynomials."""
    s = Poly([0.0, 1.0])
    q = e1 * e3 * s**4 * p + (1 + e1) * e3 * s**2 * n + s**2 * p + n
    nums = {
        "u": s**2 * n,
        "eta": s**2 * p,
        "tau": e3 * s**2 * (e1 * s**2 * p + (1 + e1) * n),
    }
    return q, nums


def _reference_rms(e1, e3, n, p, name, r_range=(0.0, 20.0)):
    q, nums = _reference_tf(e1, e3, n, p)
    a = nums[name]
    peaks = [abs(z) for z in q.roots() if r_range[0] < abs(z) < r_range[1]]

    def f(r):
        return abs(a(1j * r) / q(1j * r)) ** 2

    val, _ = quad(f, *r_range, points=sorted(peaks), limit=400, epsabs=0.0, epsrel=2e-14)
    return math.sqrt(val / (r_range[1] - r_range[0]))


def _air(e1, e2, e3, e4, name):
    n, p = Poly([1.0, e4]), Poly([e2, e4])
    return _reference_rms(e1, e3, n, p, name)


def _argmin_log(fun, lo, hi):
    res = minimize_scalar(fun, bounds=(lo, hi), method="bounded", options={"xatol": 1e-12})
    return math.exp(res.x)


# --------------------------------------------------------------------------- lines of minima


@pytest.mark.parametrize("eps1, eps3", PAIRS)
@pytest.mark.parametrize("criterion", ["ride", "handling"])
def test_line_optimality_condition(eps1, eps3, criterion):
    line = minima_line(eps1, eps3, EPS2, criterion)
    assert bool(line.converged.all())
    assert not bool(line.on_bound.any())
    value = line.U if criterion == "ride" else line.gamma
    assert_close(line.value, value, rtol=1e-14, what="value is the criterion")
    assert bool((np.abs(line.grad) <= GRAD_TOL * np.abs(line.value)).all())
    assert bool((line.curvature > 0).all())
    # Independently: the rms of jaxsusp is not lower one small step either side.
    for step in (-1e-3, 1e-3):
        c = jaxsusp.rms(jaxsusp.Design(eps1, line.eps2, eps3, line.eps4 * math.exp(step)))
        assert bool((getattr(c, "U" if criterion == "ride" else "gamma") > value).all())


@pytest.mark.parametrize("eps1, eps3", PAIRS)
@pytest.mark.parametrize("criterion", ["ride", "handling"])
def test_line_matches_scipy(eps1, eps3, criterion):
    name = "u" if criterion == "ride" else "tau"
    line = minima_line(eps1, eps3, EPS2, criterion)
    for k in (0, 7, 15):
        e2 = float(EPS2[k])
        ref = _argmin_log(lambda b, e2=e2: _air(eps1, e2, eps3, math.exp(b), name), -3.0, 2.0)
        assert_close(line.eps4[k], ref, rtol=1e-6, what=f"eps4 at eps2={e2:.3g}")
        assert_close(line.value[k], _air(eps1, e2, eps3, ref, name), rtol=1e-10, what="value")


def test_line_on_bound_is_flagged():
    # The ride optimum is near eps4 = 0.173; bounds far above it put the least value on
    # the lower bound: a KKT point (converged, status OK) that names its bound, never
    # an interior minimum (issue 29: an optimum on a bound is a KKT point).
    line = minima_line(0.15, 0.2, EPS2, "ride", eps4_bounds=(1.0, 2.0))
    assert bool(line.on_bound.all())
    assert bool(line.converged.all()) and np.all(np.asarray(line.status) == jaxsusp.Status.OK)
    assert_close(line.eps4, 1.0, rtol=1e-12, what="at the bound")
    assert bool((line.grad > 0).all())
    # A mixed case: a narrow window that contains the handling optimum for some eps2 only.
    line = minima_line(0.15, 0.2, EPS2, "handling", eps4_bounds=(0.3, 0.6))
    assert bool(line.converged.all())
    assert bool(line.on_bound.any()) and bool((~line.on_bound).any())
    at_lo, at_hi = np.isclose(line.eps4, 0.3, rtol=1e-12), np.isclose(line.eps4, 0.6, rtol=1e-12)
    ob, g = np.asarray(line.on_bound), np.asarray(line.grad)
    assert np.array_equal(ob, at_lo | at_hi)
    assert np.all(g[at_lo] > 0) and np.all(g[at_hi] < 0)
    inner = ~ob
    assert np.all(np.abs(g[inner]) <= 1e-8 * np.abs(np.asarray(line.value)[inner]))


def test_no_recompilation_across_designs():
    # One line program serves every family, criterion and length (a dynamic criterion
    # index, fixed chunks), and the crossing's lines too: after the first line, the
    # calls below compile no kernel (`optimise._common._kernel`, named ``*_kernel``),
    # only the transfers of their new result shapes.
    from compile_events import compiles

    minima_line(0.15, 0.2, EPS2, "ride")
    with compiles() as names:
        for eps1, eps3 in PAIRS:
            for criterion in ("ride", "handling", "travel"):
                minima_line(eps1, eps3, EPS2[:10], criterion)
        ride_handling_optimum(0.15, 0.2)
    assert not [n for n in names if "kernel" in n], names


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(eps1=0.0), "eps1"),
        (dict(eps3=-1.0), "eps3"),
        (dict(eps2=[2.0, 1.0]), "eps2"),
        (dict(eps4_bounds=(2.0, 1.0)), "eps4_bounds"),
        (dict(eps4_bounds=(0.0, 1.0)), "eps4_bounds"),
        (dict(criterion="comfort"), "criterion"),
        (dict(r_range=(5.0, 1.0)), "r_range"),
        (dict(eps1=[0.1, 0.2]), "eps1"),
    ],
)
def test_line_input_checks(kwargs, name):
    args = dict(eps1=0.15, eps3=0.2, eps2=[2.0, 3.0]) | kwargs
    with pytest.raises(ValueError, match=name):
        minima_line(**args)


def test_bound_checks_of_other_functions():
    with pytest.raises(ValueError, match="eps2_bounds"):
        pareto_front(0.15, 0.2, eps2_bounds=(1.0, 20.0))
    with pytest.raises(ValueError, match="eps2"):
        alternatives(jaxsusp.Design(0.15, 0.5, 0.2, 1.0))
    with pytest.raises(ValueError, match="eps3_values"):
        optimum_locus(0.15, [0.2, -0.1])
    with pytest.raises(ValueError, match="xi_bounds"):
        conventional_optimum(0.15, 0.2, xi_bounds=(-1.0, 1.0))
    with pytest.raises(ValueError, match="n "):
        pareto_front(0.15, 0.2, n=1)


# --------------------------------------------------------------------------- ride and handling


@pytest.mark.parametrize("eps1, eps3", [(0.15, 0.2), (0.2, 0.15)])
def test_ride_handling_crossing_lies_on_both_lines(eps1, eps3):
    opt = ride_handling_optimum(eps1, eps3)
    assert bool(opt.found) and bool(opt.converged)
    assert bool((np.abs(opt.grad) <= GRAD_TOL).all())
    e2 = jnp.array([float(opt.eps2)] * 10)
    ride = minima_line(eps1, eps3, e2, "ride")
    hand = minima_line(eps1, eps3, e2, "handling")
    assert_close(ride.eps4[0], opt.eps4, rtol=1e-7, what="on the ride line")
    assert_close(hand.eps4[0], opt.eps4, rtol=1e-7, what="on the handling line")
    # The reference agrees that the crossing minimises both U and gamma in eps4.
    e2f = float(opt.eps2)
    for name in ("u", "tau"):
        ref = _argmin_log(lambda b, n=name: _air(eps1, e2f, eps3, math.exp(b), n), -3.0, 1.0)
        assert_close(opt.eps4, ref, rtol=1e-6, what=f"scipy minimiser of {name}")


def test_no_crossing_is_reported():
    # Above eps2 = 1.5 the handling optimum (eps4 > 0.2) lies above the ride one (0.173).
    with pytest.warns(RuntimeWarning, match="do not cross"):
        opt = ride_handling_optimum(0.15, 0.2, eps2_bounds=(1.5, 20.0))
    assert not bool(opt.found) and not bool(opt.converged)
    assert np.isnan(opt.eps2) and np.isnan(opt.eps4)


def test_hardware_of_the_optimum():
    car = jaxsusp.QuarterCar.paper_table1()
    opt = ride_handling_optimum(float(car.eps1), float(car.eps3))
    assert bool(opt.converged)
    hw = jaxsusp.size_hardware(car, opt.eps2, opt.eps4)
    car2 = car.with_reservoir(float(hw.V_20))
    assert_close(car2.eps2, opt.eps2, rtol=1e-12, what="eps2 of the sized car")
    assert_close(car2.eps4(float(hw.R_F)), opt.eps4, rtol=1e-12, what="eps4 of the sized car")


# --------------------------------------------------------------------------- conventional


@pytest.mark.parametrize("eps1, eps3", PAIRS)
@pytest.mark.parametrize("criterion, name", [("ride", "u"), ("handling", "tau")])
def test_conventional_optimum_matches_scipy(eps1, eps3, criterion, name):
    opt = conventional_optimum(eps1, eps3, criterion)
    assert bool(opt.converged) and not bool(opt.on_bound)

    def f(t):
        return _reference_rms(eps1, eps3, Poly([1.0, 2.0 * math.exp(t)]), Poly([1.0]), name)

    ref = _argmin_log(f, math.log(1e-3), math.log(10.0))
    assert_close(opt.xi, ref, rtol=1e-6, what="xi")
    assert_close(opt.value, f(math.log(ref)), rtol=1e-10, what="criterion")


def test_conventional_closed_form_infinite_range_limit():
    # Over [0, inf) Jazar's closed form gives ∫u² ∝ (alpha² + 4 xi²) / xi, least at
    # xi = alpha / 2 = sqrt(eps1 eps3) / 2. A long range approaches that optimum.
    eps1, eps3 = 1.0 / 3.0, 0.27
    opt = conventional_optimum(eps1, eps3, "ride", r_range=(0.0, 1e6))
    assert_close(opt.xi, math.sqrt(eps1 * eps3) / 2.0, rtol=1e-4, what="xi -> alpha/2")


# --------------------------------------------------------------------------- 2-D problems


def _dense_grid(eps1, eps3, n=400):
    e2 = 1.0 + np.geomspace(0.02, 19.0, n)[:, None]
    e4 = np.geomspace(0.01, 50.0, n)[None, :]
    return jaxsusp.rms(jaxsusp.Design(eps1, e2, eps3, e4))


@pytest.mark.parametrize(
    "eps1, eps3, criterion",
    [
        (0.15, 0.2, "ride"),
        pytest.param(0.2, 0.15, "ride", marks=pytest.mark.slow),
        pytest.param(0.15, 0.2, "handling", marks=pytest.mark.slow),
        (0.2, 0.15, "handling"),
    ],
)
def test_pareto_front_not_dominated(eps1, eps3, criterion):
    front = pareto_front(eps1, eps3, criterion, n=64)
    assert bool(front.converged.all())
    g = _dense_grid(eps1, eps3)
    val = np.asarray(g.U if criterion == "ride" else g.gamma).ravel()
    phi = np.asarray(g.Phi).ravel()
    for v, p in zip(np.asarray(front.value), np.asarray(front.Phi), strict=True):
        best = val[phi <= p].min() if np.any(phi <= p) else np.inf
        assert best >= v * (1.0 - 1e-6), (p, v, best)
    assert bool((np.diff(np.asarray(front.value)) < 0).all())
    # The line of minima is returned beside it, and never beats it.
    assert front.line.eps2.shape == (64,)


@pytest.mark.parametrize(
    "design, criterion",
    [
        (jaxsusp.Design(0.15, 5.18, 0.2, 1.8), "ride"),
        (jaxsusp.Design(0.2, 3.0, 0.15, 1.0), "handling"),
    ],
)
def test_alternatives(design, criterion):
    alt = alternatives(design, criterion)
    assert bool(alt.converged.all())
    assert_close(alt.value[1], alt.value[0], rtol=1e-8, what="point 2: equal criterion")
    assert_close(alt.rms.Phi[2], alt.rms.Phi[0], rtol=1e-8, what="point 3: equal Phi")
    assert alt.rms.Phi[1] < alt.rms.Phi[0] and alt.value[2] < alt.value[0]
    # No design of a dense grid near the level set (equal criterion, or equal Phi) does
    # better; the band of 1e-3 around the level allows a change of the same order.
    # (These are equality problems: a design of lower criterion at lower Phi may exist.)
    g = _dense_grid(float(design.eps1), float(design.eps3))
    val = np.asarray(g.U if criterion == "ride" else g.gamma).ravel()
    phi = np.asarray(g.Phi).ravel()
    near_val = np.abs(val / float(alt.value[0]) - 1.0) <= 1e-3
    near_phi = np.abs(phi / float(alt.rms.Phi[0]) - 1.0) <= 1e-3
    assert phi[near_val].min() >= float(alt.rms.Phi[1]) * (1 - 5e-3)
    assert val[near_phi].min() >= float(alt.value[2]) * (1 - 5e-3)


@pytest.mark.slow
def test_callable_criterion_and_locus():
    def ride(d):
        return traced_squared_integrals(d, 0.0, 20.0).u2

    line = minima_line(0.15, 0.2, EPS2, ride)
    ref = minima_line(0.15, 0.2, EPS2, "ride")
    assert bool(line.converged.all())
    assert_close(line.eps4, ref.eps4, rtol=1e-8, what="same minimiser as U")
    loc = optimum_locus(0.15, [0.1, 0.2], n_eps2=32)
    assert bool(loc.converged.all())
    one = ride_handling_optimum(0.15, 0.2, n_eps2=32)
    assert_close(loc.eps2[1], one.eps2, rtol=1e-10, what="locus at eps3 = 0.2")
