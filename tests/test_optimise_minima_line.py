"""The Newton line solver: the closed-form ride optimum, callable criteria, the locus
over several eps3, the optax path, and flags that a solver cut short cannot fake.

Independent references: SciPy ``minimize_scalar`` on quad integrals
(tests/test_optimise_pareto_alternatives.py, from docs/model.md §4), and the closed form
eps4 = sqrt(eps1 eps3) of the ride line as r2 -> inf (docs/model.md §10).
"""

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from test_optimise_pareto_alternatives import squared_integral
from tolerance import assert_close

from jaxsusp.criteria import traced_squared_integrals
from jaxsusp.optimise import (
    GRAD_TOL,
    minima_line,
    optimum_locus,
    ride_eps4_limit,
    ride_handling_optimum,
)

PAIRS = [(0.15, 0.2), (0.2, 0.15), (0.175439, 0.689525), (0.1, 1.0), (0.3, 0.05)]
EPS2 = [1.05, 2.0, 5.0, 20.0]


@pytest.mark.parametrize("eps1, eps3", PAIRS)
def test_ride_line_tends_to_sqrt_eps1_eps3(eps1, eps3):
    limit = math.sqrt(eps1 * eps3)
    assert_close(ride_eps4_limit(eps1, eps3), limit, rtol=1e-15, what="the formula")
    # Over a long range the line is flat at the limit for every eps2 ...
    far = minima_line(eps1, eps3, EPS2, "ride", r_range=(0.0, 1e5))
    assert bool(far.converged.all())
    assert_close(far.eps4, limit, rtol=1e-12, what="eps4 at r2 = 1e5")
    # ... and over the default range [0, 20] it lies within 0.3 % of it.
    near = minima_line(eps1, eps3, EPS2, "ride")
    assert bool(near.converged.all())
    assert_close(near.eps4, limit, rtol=3e-3, what="eps4 at r2 = 20")


@pytest.mark.parametrize(
    "eps1, eps2, eps3, eps4", [(0.15, 3.0, 0.2, 0.5), (0.175439, 2.10972, 0.689525, 0.3478)]
)
def test_ride_integral_closed_form(eps1, eps2, eps3, eps4):
    # ∫_0^inf u² dr = pi (eps1 eps3 + eps4²) / (2 eps1 eps3² eps4 (eps2 - 1)) (a Lyapunov
    # solve in SymPy); its eps4-derivative vanishes at eps4² = eps1 eps3 for every eps2.
    # quad over [0, 1e4]; the tail beyond is 1 / (3 (eps1 eps3)² 1e12), added here.
    exact = math.pi * (eps1 * eps3 + eps4**2) / (2 * eps1 * eps3**2 * eps4 * (eps2 - 1))
    tail = 1.0 / (3.0 * (eps1 * eps3) ** 2 * 1e12)
    got = squared_integral(eps1, eps2, eps3, eps4, "u", (0.0, 1e4)) + tail
    assert_close(got, exact, rtol=1e-10, what="closed form of ∫ u²")


@pytest.mark.parametrize("eps1, eps3, eps2", [(0.15, 0.2, 3.0), (0.175439, 0.689525, 1.2)])
def test_closed_form_against_scipy(eps1, eps3, eps2):
    # minimize_scalar on quad's ∫ u² over [0, 1e4] (the tail beyond is ~1e-12 of it).
    res = minimize_scalar(
        lambda b: squared_integral(eps1, eps2, eps3, math.exp(b), "u", (0.0, 1e4)),
        bounds=(-4.0, 1.0),
        method="bounded",
        options={"xatol": 1e-10},
    )
    assert_close(math.exp(res.x), math.sqrt(eps1 * eps3), rtol=1e-7, what="scipy's minimiser")


def test_callable_criterion():
    def ride_u2(design):  # ∫ u², minimised by the same eps4 as U
        return traced_squared_integrals(design, 0.0, 20.0).u2

    eps2 = np.geomspace(1.05, 20.0, 10)
    line = minima_line(0.15, 0.2, eps2, ride_u2)
    ref = minima_line(0.15, 0.2, eps2, "ride")
    assert bool(line.converged.all()) and not bool(line.on_bound.any())
    assert_close(line.eps4, ref.eps4, rtol=1e-9, what="same minimiser as U")
    assert_close(line.value, ref.U**2 * 20.0, rtol=1e-12, what="value is the callable")
    assert_close(line.U, ref.U, rtol=1e-12, what="U beside it")


def test_locus_over_several_eps3():
    loc = optimum_locus(0.15, [0.1, 0.2, 0.4], n_eps2=8)
    assert bool(loc.found.all()) and bool(loc.converged.all())
    assert loc.eps2.shape == (3,) and loc.grad.shape == (3, 2)
    assert bool((np.abs(loc.grad) <= GRAD_TOL).all())
    one = ride_handling_optimum(0.15, 0.2, n_eps2=8)
    assert_close(loc.eps2[1], one.eps2, rtol=1e-10, what="locus at eps3 = 0.2")
    # Each crossing lies on both lines of minima.
    for k, e3 in enumerate((0.1, 0.2, 0.4)):
        e2 = [float(loc.eps2[k])] * 2
        ride = minima_line(0.15, e3, e2, "ride")
        hand = minima_line(0.15, e3, e2, "handling")
        assert_close(ride.eps4[0], loc.eps4[k], rtol=1e-7, what="on the ride line")
        assert_close(hand.eps4[0], loc.eps4[k], rtol=1e-7, what="on the handling line")


@pytest.mark.slow  # tracing the optax program alone takes ~10 s
@pytest.mark.parametrize("criterion", ["ride", "handling"])
def test_optax_path_agrees(criterion):
    eps2 = np.geomspace(1.05, 20.0, 6)
    new = minima_line(0.2, 0.15, eps2, criterion)
    old = minima_line(0.2, 0.15, eps2, criterion, refine="optax", n_grid=64)
    assert bool(old.converged.all()) and bool(new.converged.all())
    assert_close(new.eps4, old.eps4, rtol=1e-9, what="Newton and optax")


def test_secant_cut_short_is_not_converged():
    # The secant solver with one step from a coarse grid cannot reach |f'| <= 1e-8 f on
    # a smooth bowl away from the grid and the start; it must say so.
    import jax
    import jax.numpy as jnp

    from jaxsusp.optimise import minimise_1d  # the secant line solver

    def fun(t, i):
        return jnp.cosh(t - 0.3) + 0.0 * i, jnp.zeros(())

    for steps, expected in ((1, False), (12, True)):
        out = jax.jit(
            lambda t0, s=steps: minimise_1d(fun, -4.0, 4.0, t0, jnp.zeros(1), n_grid=4, n_steps=s)
        )(jnp.array([2.0]))
        t, converged = float(out[0][0]), bool(out[-1][0])
        assert converged is expected, (steps, t)
    assert abs(t - 0.3) < 1e-10


def test_refine_is_checked():
    with pytest.raises(ValueError, match="refine"):
        minima_line(0.15, 0.2, [2.0], refine="adam")
