"""The cost of `equivalent_road_response`'s fixed point: the steps it takes (a bound).

The log R solves take secant steps, the mean equations Newton steps from a difference
Jacobian and Broyden updates after it (docs/nonlinear.md, "The solve"); each converges
superlinearly, so on ordinary cases the three together need few steps, and the
verification of `design_hardware` pays for every one. This is a cost test: the bound
(14 steps) is the count measured on these cases (9 and 10 on jax 0.9.2 and 0.12.1)
plus a margin, and a solver that needs more (say a Broyden update that no longer meets
the secant condition, which falls back on fresh-Jacobian Newton steps) fails it. Within
the bound the answer must still be the fixed point, against the SciPy reference of
`test_nonlinear_equivalent_laminar.py` (the default laminar ratio a = 0.999).
"""

import math

import pytest
from test_nonlinear_equivalent import T1, at_mean
from test_nonlinear_equivalent_laminar import reference
from tolerance import assert_close

import jaxsusp
from jaxsusp import Status
from jaxsusp.nonlinear import Orifice, equivalent_road_response

STEPS = 14


@pytest.mark.parametrize(
    "kw, C, road_class, speed",
    [
        pytest.param({}, 3e-8, "B", 20.0, id="B20-3e-8"),  # the docstring's example
        pytest.param({"V_20": 0.00725}, 7.63581646529336e-08, "D", 10.0, id="D10-7.6e-8-7.25L"),
    ],
)
def test_fixed_point_within_a_few_steps(kw, C, road_class, speed):
    car = jaxsusp.QuarterCar(V_20=kw.get("V_20", T1["V_20"]), m_s=T1["m_s"], m_u=T1["m_u"],
                             k_t=T1["k_t"])  # fmt: skip
    r = equivalent_road_response(car, Orifice(C), road_class, speed, max_iterations=STEPS)
    assert int(r.status) == Status.OK, (int(r.status), int(r.iterations))
    assert int(r.iterations) <= STEPS
    R, s, std = reference(at_mean({**T1, **kw}, float(r.mean_travel)), C, 0.999, road_class, speed)
    assert_close(r.R_eq, R, rtol=2e-5, what="R_eq")
    assert_close(r.dp_rms, s, rtol=2e-5, what="dp_rms")
    got = math.sqrt(float(r.travel_rms) ** 2 - float(r.mean_travel) ** 2)
    assert_close(got, std, rtol=2e-5, what="travel std")
