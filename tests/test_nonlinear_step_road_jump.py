"""A road `Step` is right-continuous: z(t) = 0 for t < 0 and z = height from t = 0 on.

Documented (`jaxsusp.nonlinear.Step`): "Road step of height (m) at t = 0", the ramp
``height (10 s³ - 15 s⁴ + 6 s⁵)`` with s = t / rise_time in [0, 1], z = 0 for t < 0, and a
jump (rise_time 0) is height from t = 0 on (z(0) = height), so a simulation from t = 0 sees
a constant road; a ramp starts from 0 at t = 0 (closed forms here).
Through `simulate_step` (which starts at rest, z_u = 0): the holding force k_t (z - z_u)
at t = 0 is k_t h for a jump. The call is the module's doctest (one compiled program).
"""

import jax.numpy as jnp
import numpy as np
import pytest

import jaxsusp
from jaxsusp.nonlinear import Orifice, Step, simulate_step, step


def test_a_jump_is_up_at_t_zero_and_a_ramp_starts_from_zero():
    jump, ramp = Step(0.01), step(0.01, rise_time=0.02)
    assert float(jump(0.0)) == 0.01 and float(jump(1e-12)) == 0.01
    assert float(jump(-1e-12)) == 0.0 and float(jump(-1.0)) == 0.0
    assert float(ramp(0.0)) == 0.0 and float(ramp(-1e-3)) == 0.0
    for t in (0.005, 0.01, 0.015):
        s = t / 0.02
        assert np.isclose(float(ramp(t)), 0.01 * s**3 * (10 - 15 * s + 6 * s**2), rtol=1e-14)
    assert float(ramp(0.02)) == 0.01 and float(ramp(0.5)) == 0.01


@pytest.mark.slow  # a simulate program: about 30 s to compile here
def test_simulate_step_holds_the_jump_from_the_first_saved_time():
    car = jaxsusp.QuarterCar()
    r = simulate_step(car, Orifice(jnp.array([5e-9, 80e-9])), 0.01, 1.0, ts=jnp.linspace(0, 1, 41))
    assert np.all(np.asarray(r.ok))
    np.testing.assert_allclose(np.asarray(r.holding_force[:, 0]), float(car.k_t) * 0.01, rtol=1e-12)
