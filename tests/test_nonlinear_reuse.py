"""The nonlinear programs take their numeric settings as runtime inputs.

A call with new tolerances, a new period cap or new end-stop settings runs the
programs the first call compiled: no backend compilation of a nonlinear program
happens in the second call (counted with JAX's compile events). The settings of
the second calls are unusual values, so no other test can have compiled them
as constants. The values themselves are checked against SciPy elsewhere
(tests/test_nonlinear_simulate.py, tests/test_nonlinear_contacts.py); here the two calls
must agree to the looser of their tolerances. And the sensitivity program of
`band_criterion` (what `optimum_orifice` minimises) holds no host callback, which
would keep JAX's persistent compilation cache from storing it. Concrete `simulate` calls are padded to a few
batch widths and numbers of save times, so a new batch shape or ``ts`` length
reuses a compiled program too, with the same bits for each case.
"""

import re

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
from compile_events import compiles
from tolerance import assert_close

import jaxsusp
from jaxsusp import nonlinear as nl
from jaxsusp.nonlinear import band as op

CAR = jaxsusp.QuarterCar()
_NONLINEAR = ("_simulate", "_start_flat", "_advance_newton", "_advance_broyden", "_advance_flat")


def _nonlinear(names):
    return [n for n in names if any(p in n for p in _NONLINEAR)]


def test_new_tolerances_and_period_cap_reuse_the_periodic_programs():
    o, f = nl.Orifice(np.array([[8e-9], [40e-9]])), np.array([1.3, 4.1])
    first = nl.frequency_response(CAR, o, 2e-3, f, tol=1e-7, rtol=1e-9, atol=1e-9)
    with compiles() as names:
        second = nl.frequency_response(
            CAR, o, 2e-3, f, tol=3.7e-8, rtol=2.9e-10, atol=3.1e-10, max_periods=37
        )
    assert _nonlinear(names) == [], names
    assert bool(np.all(first.converged)) and bool(np.all(second.converged))
    assert_close(second.z_s, first.z_s, rtol=1e-6, what="z_s at two tolerances")
    with compiles() as names:
        nl.frequency_response(CAR, o, 2e-3, f, method="integrate", tol=1e-4, max_periods=41)
        nl.frequency_response(CAR, o, 2e-3, f, method="integrate", tol=2.3e-5, max_periods=43)
    assert sum("_advance_flat" in n for n in names) <= 1, names  # compiled once, then reused


def test_new_tolerances_and_stop_settings_reuse_the_simulation_program():
    road, ts = nl.step(0.06, 0.02), np.linspace(0.0, 0.6, 61)
    stops = nl.Contacts(bump_travel=0.02)
    a = nl.simulate(CAR, nl.Orifice(80e-9), road, 0.6, ts, rtol=1e-9, atol=1e-9, contacts=stops)
    other = nl.Contacts(bump_travel=0.0173, rebound_travel=0.09, k_stop=3.1e5, stop_length=0.013)
    with compiles() as names:
        b = nl.simulate(
            CAR, nl.Orifice(80e-9), road, 0.6, ts, rtol=3.3e-10, atol=2.7e-10, contacts=other
        )
    assert _nonlinear(names) == [], names
    assert bool(a.ok) and bool(b.ok)
    # the second stop acts (it is compliant, so it is passed) and changes the travel
    travel = np.asarray(b.z_s - b.z_u)
    assert -travel.min() > 0.0173 and not np.allclose(travel, np.asarray(a.z_s - a.z_u))


def test_a_new_batch_shape_and_number_of_save_times_reuse_the_simulation_program():
    # Three cases and 23 save times compile the widths 4 and 64; one case, two
    # cases as a 2 x 1 grid, and 41 save times of another span then fit in them.
    road = nl.harmonic(0.004, 2.7)
    C = np.array([9e-9, 33e-9, 71e-9])
    three = nl.simulate(CAR, nl.Orifice(C), road, 0.9, np.linspace(0.0, 0.9, 23))
    ts = np.linspace(0.0, 0.7, 41)
    with compiles() as names:
        one = nl.simulate(CAR, nl.Orifice(C[1]), road, 0.9, np.linspace(0.0, 0.9, 23))
        grid = nl.simulate(CAR, nl.Orifice(C[[0, 2], None]), road, 0.7, ts)
    assert _nonlinear(names) == [], names
    assert one.z_s.shape == (23,) and grid.z_s.shape == grid.ts.shape == (2, 1, 41)
    assert grid.ok.shape == (2, 1) and bool(np.all(grid.ok)) and bool(one.ok)
    # A case has the same bits alone as in a batch, at any number of save times.
    np.testing.assert_array_equal(np.asarray(one.z_s), np.asarray(three.z_s[1]))
    np.testing.assert_array_equal(np.asarray(one.P_1), np.asarray(three.P_1[1]))
    again = nl.simulate(CAR, nl.Orifice(C), road, 0.7, ts)
    np.testing.assert_array_equal(np.asarray(grid.z_s[:, 0]), np.asarray(again.z_s)[[0, 2]])
    np.testing.assert_array_equal(np.asarray(grid.ts[1, 0]), ts)
    # and at another width: five cases run at 16 lanes
    five = nl.simulate(CAR, nl.Orifice(np.r_[C, 2e-8, 5e-8]), road, 0.9, np.linspace(0.0, 0.9, 23))
    np.testing.assert_array_equal(np.asarray(five.z_s)[:3], np.asarray(three.z_s))


def test_sensitivity_program_holds_no_host_callback():
    # The settings band_criterion hands the program: its solver, step cap and
    # tolerances, these as arrays (runtime inputs).
    rc = dict(solver=diffrax.Dopri8(), rtol=jnp.asarray(1e-9), atol=jnp.asarray(1e-9))
    rc.update(max_steps=20_000, tol=jnp.asarray(1e-7), max_periods=jnp.asarray(16))
    rc.update(start="describing")
    f, y = jnp.array([1.0, 2.0]), jnp.zeros((2, 5))
    theta = jnp.asarray(np.log(15e-9))
    low = op._sensitivity.lower(CAR, 0.3, 0.999, jnp.asarray(2e-3), f, y, theta, rc)
    targets = set(re.findall(r"custom_call @(\w+)", low.as_text()))
    assert targets and not any("callback" in t for t in targets), targets
    assert jax.default_backend() != "cpu" or "lapack_dgetrf_ffi" in targets  # the text was read


def test_chunks_reuse_a_compiled_bucket_within_four_times_the_lanes():
    from jaxsusp._jit import chunks

    def sizes(n, ran=frozenset()):
        out = chunks(np.arange(n), ran)
        assert sorted(np.concatenate([idx[:m] for idx, m in out])) == list(range(n))
        return [len(idx) for idx, _ in out]

    assert sizes(5) == [16]  # no chunk is narrower than 16 lanes
    assert sizes(10, {64}) == [64]  # 64 lanes (4 x 16) rather than compile 16 lanes
    assert sizes(20) == [16, 16]  # 20 cases: 16 lanes twice rather than 64 once
    assert sizes(17, {64}) == [64]
    assert sizes(40, {16}) == [64]  # 40 cases fill most of 64 lanes: the best fit
    assert sizes(16, {64}) == [64]
    assert sizes(70, {16}) == [64, 16]
    assert sizes(18) == [16, 16]  # a bucket chosen for the first chunk serves the rest


def test_a_small_frequency_response_compiles_each_iteration_at_one_width():
    """A first call of 18 cases runs every iteration at one bucket size (16 lanes, not
    16 and then 4), and each case's result does not depend on its lane: the same cases
    in the reverse order give the same bits."""
    C = np.array([11e-9, 23e-9, 61e-9])
    f = np.array([0.9, 1.7, 2.6, 3.3, 4.4, 6.1])
    with compiles() as names:
        got = nl.frequency_response(CAR, nl.Orifice(C[:, None]), 1.7e-3, f, max_periods=33)
    for prog in ("_advance_newton", "_advance_broyden"):
        assert sum(prog in n for n in names) <= 1, names
    back = nl.frequency_response(CAR, nl.Orifice(C[::-1, None]), 1.7e-3, f[::-1], max_periods=33)
    np.testing.assert_array_equal(np.asarray(back.z_s)[::-1, ::-1], np.asarray(got.z_s))
    assert bool(np.all(got.ok))
