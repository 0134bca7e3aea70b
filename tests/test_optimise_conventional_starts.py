"""conventional_optimum's starts: Jazar's documented start, and a criterion that is 0.

References that share no code with the package: a dense NumPy grid of the planted
criterion with SciPy ``minimize_scalar`` polishing its best point, and closed forms.

- The Newton path is "started also from Jazar's optimum over [0, inf), xi =
  sqrt(eps1 eps3) / 2" (docstring). A criterion with a narrow well centred there, which
  no point of the coarse grid sees, is minimised in that well only if that start is used.
- The optax path scales its L-BFGS objective by the least grid value. A criterion that
  is exactly 0 at its least grid point (the middle of a 3-point grid in log xi over
  (1/16, 16) is xi = 1) must still be minimised: (xi - 1)(xi - 14) has its least value
  -42.25 at xi = 7.5, and the grid point xi = 1 sits in its concave part (in log xi),
  2 log-units away.
- Uncertified answers are still honest: for a criterion with a kink at its minimum the
  optax path cannot certify; the value and grad it reports are the criterion's at the
  xi it returns (closed forms), and that xi is no worse than the best grid point.
"""

import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from tolerance import assert_close

from jaxsusp.optimise import conventional_optimum

E1, E3 = 0.15, 0.2
T_J = float(np.log(0.5 * np.sqrt(E1 * E3)))  # Jazar's optimum, log xi
WIDTH = 0.05  # of the well, in log xi
XI_BOUNDS = (1e-3, 10.0)
N_GRID = 8


def _well(t, xp):
    """A quartic background with minima at log xi = 0 and T_J (both 0), and a well of
    depth 1 at T_J: its global minimum is at T_J, value -1."""
    return 0.1 * t**2 * (t - T_J) ** 2 - xp.exp(-(((t - T_J) / WIDTH) ** 2))


def _reference_min(f, lo, hi):
    """Global minimum of f on [lo, hi] (log xi): a dense grid, then bounded Brent."""
    t = np.linspace(lo, hi, 2_000_001)
    k = int(np.argmin(f(t)))
    step = t[1] - t[0]
    r = minimize_scalar(f, bounds=(t[k] - step, t[k] + step), method="bounded",
                        options=dict(xatol=1e-12))  # fmt: skip
    return r.x, r.fun


def test_the_documented_jazar_start_finds_a_well_the_grid_misses():
    lo, hi = np.log(XI_BOUNDS)
    grid = np.linspace(lo, hi, N_GRID)
    # the premise: every grid point lies outside the well (its depth there < 1e-50) ...
    assert np.min(np.abs(grid - T_J)) > 9 * WIDTH
    t_ref, f_ref = _reference_min(lambda t: _well(t, np), lo, hi)
    # ... and the global minimum is the well's bottom, at Jazar's point
    assert abs(t_ref - T_J) < 1e-6 and f_ref < -0.99
    opt = conventional_optimum(E1, E3, lambda d: _well(jnp.log(d.xi), jnp), xi_bounds=XI_BOUNDS,
                               n_grid=N_GRID)  # fmt: skip
    assert bool(opt.converged) and not bool(opt.on_bound), opt
    assert_close(
        np.log(float(opt.xi)), t_ref, rtol=0.0, atol=1e-6, what="the well's bottom (log xi)"
    )
    assert_close(float(opt.value), f_ref, rtol=1e-9, what="the well's depth")


C_ROOT = 14.0


def _zero_at_one(xi):
    return (xi - 1.0) * (xi - C_ROOT)


@pytest.mark.slow
def test_optax_path_minimises_a_criterion_that_is_zero_at_its_least_grid_point():
    bounds = (1 / 16, 16.0)
    grid = np.exp(np.linspace(*np.log(bounds), 3))
    # the premise: the least grid value is exactly 0, at the interior point xi = 1
    assert grid[1] == 1.0 and _zero_at_one(grid[1]) == 0.0
    assert np.argmin(_zero_at_one(grid)) == 1
    xi_star = 0.5 * (1.0 + C_ROOT)  # closed form: the vertex of the parabola in xi
    ref = minimize_scalar(_zero_at_one, bounds=bounds, method="bounded",
                          options=dict(xatol=1e-12))  # fmt: skip
    assert_close(ref.x, xi_star, rtol=1e-8, what="SciPy agrees with the closed form")
    opt = conventional_optimum(E1, E3, lambda d: _zero_at_one(d.xi), xi_bounds=bounds,
                               n_grid=3, refine="optax")  # fmt: skip
    assert bool(opt.converged) and not bool(opt.on_bound), opt
    assert_close(float(opt.xi), xi_star, rtol=1e-8, what="minimiser")
    assert_close(float(opt.value), _zero_at_one(xi_star), rtol=1e-12, what="least value")


def _kinked(t, m, c, xp):
    """|t - m| + c (t - m)^2: a kink at its minimum m, where no curvature test can hold."""
    return xp.abs(t - m) + c * (t - m) ** 2


LINE_GRID = np.linspace(*np.log(XI_BOUNDS), N_GRID)  # the default grid in log xi
KINKS = [
    # near the 7th grid point, with a convex part: the polish's steps are clipped
    pytest.param(XI_BOUNDS, N_GRID, LINE_GRID[6] - 0.2, 0.5, id="convex-part"),
    # no convex part, in a box 0.5 wide in log xi: the fallback step of a flat curvature
    pytest.param((1.0, float(np.exp(0.5))), 3, 0.3, 0.0, id="narrow-box"),
]


@pytest.mark.slow
@pytest.mark.parametrize("bounds, n_grid, m, c", KINKS)
def test_optax_path_is_honest_when_it_cannot_certify(bounds, n_grid, m, c):
    # No point can be certified (the test asks for curvature > 0 where f' = 0; at the
    # kink f' jumps), and whatever point is returned, the value and grad reported are
    # the criterion's there, and it is no worse than the best point of the grid
    grid = np.linspace(*np.log(bounds), n_grid)
    least = float(np.min(_kinked(grid, m, c, np)))
    assert np.argmin(_kinked(grid, m, c, np)) not in (0, n_grid - 1)  # premise: interior
    crit = lambda d: _kinked(jnp.log(d.xi), m, c, jnp)  # noqa: E731
    opt = conventional_optimum(E1, E3, crit, xi_bounds=bounds, n_grid=n_grid, refine="optax")
    assert not bool(opt.converged) and int(opt.status) != 0, opt
    t = np.log(float(opt.xi))
    assert_close(float(opt.value), _kinked(t, m, c, np), rtol=0.0, atol=1e-12, what="value")
    slope = np.sign(t - m) * (1.0 + 2 * c * abs(t - m))
    if abs(t - m) > 1e-9:  # at the kink itself f' is one of the two one-sided slopes
        assert_close(float(opt.grad), slope, rtol=1e-9, what="grad at xi")
    assert float(opt.value) <= least, "no worse than the grid"
