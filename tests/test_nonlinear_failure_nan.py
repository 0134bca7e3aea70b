"""Failure is NaN everywhere: a failed nonlinear case has status FAILED and NaN in every value.

For `FrequencyResponse` (frequency_response, FrequencyResponse.from_harmonics), `StepResponse` (the nonlinear step
response) and `RandomRoadResponse` (simulate_road): a property test of the rule that
builds the frequency response's status, over random harmonics, solver results and flags;
then each entry point on a batch with a failing and a good case, where the failed case
must be NaN in every value field and the good one finite.
"""

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import jaxsusp
from jaxsusp import Status
from jaxsusp.nonlinear import (
    FrequencyResponse,
    Orifice,
    frequency_response,
    simulate_road,
    step_response,
)

CAR = jaxsusp.QuarterCar.paper_table1()
# Fields that are not values of the case: flags, codes and the settings echoed back.
NOT_VALUES = {"result", "physical", "ok", "converged", "status", "periods", "ts"}
NOT_VALUES |= {"burn_in", "duration", "dt"}


def _value_fields(r):
    return {
        k: np.asarray(v)
        for k, v in r._asdict().items()
        if k not in NOT_VALUES and v is not None and np.asarray(v).dtype.kind == "f"
    }


def _check(r, expect_failed):
    """Each case: FAILED with every value NaN, or not FAILED with every value finite."""
    status = np.asarray(r.status)
    np.testing.assert_array_equal(status == Status.FAILED, expect_failed)
    values = _value_fields(r)
    assert values, "no value fields"
    for name, v in values.items():
        v = v.reshape(status.shape + (-1,))  # per case, then its own axes
        for i in np.ndindex(status.shape):
            if expect_failed[i]:
                assert np.all(np.isnan(v[i])), (name, i, v[i])
            else:
                assert np.all(np.isfinite(v[i])), (name, i, v[i])
        assert not np.any(np.asarray(r.ok)[np.asarray(expect_failed)]), name


_RESULTS = [diffrax.RESULTS.successful, diffrax.RESULTS.event_occurred]
_RESULTS += [diffrax.RESULTS.max_steps_reached, diffrax.RESULTS.singular]
# No subnormals: XLA's CPU code flushes them to zero, so |x| = 1e-308 would read back as 0.
_float = st.floats(-10.0, 10.0, allow_subnormal=False) | st.sampled_from([np.nan, np.inf])


@settings(max_examples=60, deadline=None)
@given(
    x=st.tuples(_float, _float, _float, _float),
    conv=st.booleans(),
    res=st.sampled_from(range(len(_RESULTS))),
    good=st.booleans(),
)
def test_frequency_response_status_rule(x, conv, res, good):
    X, Xu = complex(x[0], x[1]), complex(x[2], x[3])
    out = FrequencyResponse.from_harmonics(
        jnp.asarray(X), jnp.asarray(Xu), converged=jnp.asarray(conv), periods=jnp.asarray(3),
        result=_RESULTS[res], good=jnp.asarray(good),
    )  # fmt: skip
    finite = all(np.isfinite(v) for v in x)
    failed = res != 0 or not good or not finite
    values = np.array([float(getattr(out, k)) for k in out._fields[:8]])
    if failed:
        assert int(out.status) == Status.FAILED and np.all(np.isnan(values))
        assert not bool(out.ok)
    else:
        assert int(out.status) == (Status.OK if conv else Status.MAX_ITERATIONS)
        assert np.all(np.isfinite(values)) and bool(out.ok) == conv
        np.testing.assert_allclose(
            [float(out.z_s), float(out.tyre_force)], [abs(X), abs(1.0 - Xu)], rtol=1e-14
        )


@pytest.mark.slow
def test_frequency_response_failed_case_is_nan():
    # 30 mm at the body resonance stretches the Table 1 spring out of its physical range;
    # 10 mm does not.
    fr = frequency_response(CAR, Orifice(5e-9), jnp.array([0.01, 0.03]), 1.5)
    _check(fr, np.array([False, True]))
    assert int(fr.status[0]) == Status.OK


def test_step_response_failed_case_is_nan():
    # A 0.3 m step is far beyond the spring's range (its area vanishes at 0.146 m of
    # extension); a 1 cm step is not.
    r = step_response(CAR, Orifice(5e-9), jnp.array([0.01, 0.3]), 1.0, ts=jnp.linspace(0, 1, 21))
    _check(r, np.array([False, True]))
    assert np.all(np.isfinite(np.asarray(r.ts)))


def test_simulate_road_failed_case_is_nan():
    # Class E at 30 m/s without stops leaves the physical range; class A at 1 m/s does not.
    r = simulate_road(
        CAR,
        Orifice(5e-9),
        np.array(["A", "E"]),
        np.array([1.0, 30.0]),
        duration=3.0,
        n_paths=8,
        burn_in=1.0,
        key=jax.random.key(0),
        control="tangent",
    )
    _check(r, np.array([False, True]))
    assert not bool(np.all(np.asarray(r.physical)[1]))
