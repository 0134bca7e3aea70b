"""The linear entry points compile one program per batch shape, whatever built the design.

Python floats enter JAX as weakly typed scalars and arrays as strongly typed ones; a
design of scalar and array fields has another signature than the same design
broadcast. `check_design` puts every concrete design in one form, so a second call
with another mix of the same batch shape compiles nothing (counted with JAX's compile
events), and gives the same bits. Concrete batches are padded to a few flat widths
(`jaxsusp._jit.BATCH_WIDTHS`), so one program also serves other batch shapes of up
to as many cases, each case with the bits it has in any other batch. The values themselves are checked against quad and
closed forms elsewhere (tests/test_criteria_rms.py, tests/test_model_transfer.py).
"""

import jax.numpy as jnp
import numpy as np
from compile_events import compiles

import jaxsusp
from jaxsusp import Design


def _same(a, b):
    for x, y in zip(a, b):
        np.testing.assert_array_equal(np.asarray(x), np.asarray(y))


# The padded outputs' slice back to a new batch shape: a program of its own, compiled
# in milliseconds.
_SLICE = "jit(_unpad)"
_FIRST = Design(0.137, jnp.array([2.3, 4.1, 7.7]), 0.21, 1.37)  # unusual values, batch of 3
_GRID = np.linspace(0.0, 9.0, 13)


def _calls(d, grid=_GRID):
    return jaxsusp.rms(d), jaxsusp.transmissibility(d, grid), jaxsusp.step_response(d, grid)


def test_floats_and_arrays_of_one_design_share_one_program():
    ref = _calls(_FIRST)
    mixes = [
        Design(np.full(3, 0.137), np.array([2.3, 4.1, 7.7]), np.float64(0.21), jnp.asarray(1.37)),
        Design(jnp.full(3, 0.137), _FIRST.eps2, jnp.full(3, 0.21), jnp.full((1,), 1.37)),
    ]
    for d in mixes:
        with compiles() as names:
            got = _calls(d)
        assert names == [], names
        for a, b in zip(got, ref):
            _same(a, b)


def test_a_new_time_or_frequency_grid_compiles_only_its_program():
    _calls(_FIRST)
    grid = jnp.linspace(0.0, 5.0, 23)
    with compiles() as names:
        jaxsusp.transmissibility(_FIRST, grid)
        jaxsusp.step_response(_FIRST, grid)
    programs = sorted(n for n in names if n != _SLICE)
    assert programs == ["jit(_step_response)", "jit(_transmissibility)"], names


def test_other_batch_shapes_of_one_width_share_its_program_and_bits():
    ref = _calls(_FIRST)  # 3 designs: compiles the programs of width 4
    e2 = np.asarray(_FIRST.eps2)
    others = {  # (a single design runs a program of its own, without the padding)
        (2,): Design(0.137, e2[1:], 0.21, 1.37),
        (2, 2): Design(0.137, e2[:2, None], 0.21, np.array([1.37, 1.37])),
    }
    with compiles() as names:
        got = {shape: _calls(d) for shape, d in others.items()}
    assert [n for n in names if n != _SLICE] == [], names
    for shape, (r, t, s) in got.items():
        assert r.U.shape == shape and t.mu.shape == s.z_s.shape == shape + _GRID.shape
    pick = {(2,): [1, 2], (2, 2): np.array([[0, 0], [1, 1]])}
    for shape, out in got.items():
        for a, b in zip(out, ref):
            for x, y in zip(a, b):
                np.testing.assert_array_equal(np.asarray(x), np.asarray(y)[pick[shape]])


def test_sweeps_of_other_sizes_share_one_piece_program_and_its_bits():
    # Each device's piece of a sweep is padded to a width of BATCH_WIDTHS: 21 and 50
    # designs both run pieces of 64.
    fixed = {"eps1": 0.151, "eps3": 0.197}
    jaxsusp.sweep(
        {"eps2": np.geomspace(1.05, 20.0, 3), "eps4": np.geomspace(0.02, 20.0, 7)},
        fixed,
        progress=False,
    )
    axes = {"eps2": np.geomspace(1.1, 9.0, 5), "eps4": np.geomspace(0.05, 5.0, 10)}
    with compiles() as names:
        got = jaxsusp.sweep(axes, fixed, progress=False)
    assert "jit(piece)" not in names, names
    # the same designs in pieces of 16 (chunks of 7) have the same bits
    ref = jaxsusp.sweep(axes, fixed, chunk_size=7, progress=False)
    for name in ("U", "Phi", "gamma"):
        np.testing.assert_array_equal(getattr(got, name), getattr(ref, name))


def test_comfort_optima_of_other_speeds_and_criteria_share_one_program():
    import math

    from scipy.optimize import minimize_scalar

    from jaxsusp import criteria, optimise

    car = jaxsusp.QuarterCar.paper_table1()
    two = optimise.comfort_optimum(car, "C", [10.0, 30.0])
    with compiles() as names:
        three = optimise.comfort_optimum(car, "C", [10.0, 30.0, 20.0])
        travel = optimise.comfort_optimum(car, "B", [15.0], criterion="travel")
    assert "jit(_optimum)" not in names, names
    for field in ("eps4", "value"):
        np.testing.assert_array_equal(getattr(three, field)[:2], getattr(two, field))
    # the other criterion is really minimised: scipy's bounded search on the same measure
    f = criteria.road_criterion("travel", car, "B", 15.0)
    res = minimize_scalar(
        lambda x: float(f(Design(car.eps1, car.eps2, car.eps3, math.exp(x)))),
        bounds=(math.log(1e-2), math.log(1e2)),
        method="bounded",
        options={"xatol": 1e-10},
    )
    assert travel.eps4.shape == (1,) and bool(travel.interior[0])
    np.testing.assert_allclose(float(travel.eps4[0]), math.exp(res.x), rtol=1e-4)
    np.testing.assert_allclose(float(travel.value[0]), res.fun, rtol=1e-10)
