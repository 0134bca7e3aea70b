"""``on_bound`` where the least grid value is on the edge but the criterion falls inward.

The public contract: ``ConventionalOptimum.on_bound`` is "True where the least value in
xi_bounds lies on a bound", and ``MinimaLine.on_bound`` adds "grad pointing out of the
box (a KKT point, not an interior minimum)". A planted criterion, a parabola in log xi
(or log eps4) whose vertex lies 0.3 grid cells inside the lower bound, has its least
grid value on that bound while its least value in the bounds is at the vertex, inside.
The reference is SciPy's bounded Brent on the same closed form (no jaxsusp code).

- The Newton path searches the bracket of the edge point and its neighbour: it must
  return the vertex, converged, not on a bound.
- The optax path keeps a grid minimum on the edge there (`_optax._minimise_1d`), which
  is allowed (not converged), but it must not flag it ``on_bound``: it used to
  (``cert.on_bound | edge``), contrary to both docstrings; fixed. (This is also what
  kills the mutant ``on_bound | edge -> &`` of tools/README.md.)
"""

import jax.numpy as jnp
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from jaxsusp.optimise import conventional_optimum, minima_line

E1, E2, E3 = 0.15, 4.0, 0.2
BOUNDS = (0.1, 1.0)  # of xi (or eps4)
N_GRID = 8
LO, HI = np.log(BOUNDS)
CELL = (HI - LO) / (N_GRID - 1)
VERTEX = LO + 0.3 * CELL  # log xi of the parabola's vertex, 0.3 cells inside the bound


def _parabola(t):
    return 1.0 + (t - VERTEX) ** 2


def _premise():
    grid = np.linspace(LO, HI, N_GRID)
    assert int(np.argmin(_parabola(grid))) == 0  # the least grid value is on the lower bound
    r = minimize_scalar(_parabola, bounds=(LO, HI), method="bounded", options=dict(xatol=1e-12))
    # the least value in the bounds is inside, lower than the bound's, and f' < 0 at LO
    assert r.x - LO > 0.25 * CELL and r.fun < _parabola(LO) - 1e-3
    return r.x, r.fun


def _check_contract(xi, value, on_bound, converged, t_ref, f_ref):
    # the least value in the bounds is not on a bound, so on_bound must be False
    assert not bool(on_bound), (float(xi), bool(on_bound), bool(converged))
    if bool(converged):
        assert abs(float(np.log(xi)) - t_ref) < 1e-6
        assert abs(float(value) - f_ref) <= 1e-10


def test_the_newton_path_finds_the_interior_minimum_next_to_an_edge_grid_point():
    t_ref, f_ref = _premise()
    opt = conventional_optimum(E1, E3, lambda d: _parabola(jnp.log(d.xi)), xi_bounds=BOUNDS,
                               n_grid=N_GRID)  # fmt: skip
    assert bool(opt.converged), opt
    _check_contract(opt.xi, opt.value, opt.on_bound, opt.converged, t_ref, f_ref)


@pytest.mark.slow
def test_the_optax_path_does_not_call_an_inward_falling_edge_a_bound_minimum():
    t_ref, f_ref = _premise()
    opt = conventional_optimum(E1, E3, lambda d: _parabola(jnp.log(d.xi)), xi_bounds=BOUNDS,
                               n_grid=N_GRID, refine="optax")  # fmt: skip
    # honest about convergence either way: never converged away from the vertex
    assert not bool(opt.converged) or abs(float(np.log(opt.xi)) - t_ref) < 1e-6
    _check_contract(opt.xi, opt.value, opt.on_bound, opt.converged, t_ref, f_ref)


@pytest.mark.slow
def test_the_optax_line_of_minima_does_not_call_an_inward_falling_edge_a_kkt_point():
    t_ref, f_ref = _premise()
    line = minima_line(E1, E3, [E2], lambda d: _parabola(jnp.log(d.eps4)), eps4_bounds=BOUNDS,
                       n_grid=N_GRID, refine="optax")  # fmt: skip
    assert not bool(line.converged[0]) or abs(float(np.log(line.eps4[0])) - t_ref) < 1e-6
    _check_contract(line.eps4[0], line.value[0], line.on_bound[0], line.converged[0], t_ref, f_ref)
