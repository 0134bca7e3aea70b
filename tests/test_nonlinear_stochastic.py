"""The random-road SDE's public pieces (jaxsusp.nonlinear.stochastic) on their own.

`brownian_increments` against the closed-form moments of a Brownian motion's increment
and space-time Lévy area; `road_sde`'s drift in SI against Newton's law for the two
masses (kinematics, the tyre's stiffness k_t / m_u, the static equilibrium) and its noise
against W = G_v / 2 = (2 pi n0)² Gd(n0) V / 2 with ISO 8608's class C Gd(n0) = 256e-6 m³;
the inputs each refuses. The integrator itself
is checked against diffrax and closed forms in tests/test_nonlinear_random_road.py, and the
SDE's machinery against `simulate` in tests/test_nonlinear_road_contacts.py.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxsusp
from jaxsusp.nonlinear import (
    ROAD_SDE_STATE,
    ROAD_SDE_SUMS,
    Orifice,
    brownian_increments,
    integrate_sde,
    road_sde,
)

CAR = jaxsusp.QuarterCar.paper_table1()


def test_increments_have_the_moments_of_a_brownian_motion():
    dt, n = 2e-3, 20000
    W, H = (np.asarray(x) for x in brownian_increments(jax.random.key(3), dt, n, chunk=1000))
    se = math.sqrt(2.0 / n)  # of a sample variance over its value
    assert abs(np.var(W) / dt - 1.0) < 4.0 * se
    assert abs(np.var(H) / (dt / 12.0) - 1.0) < 4.0 * se
    assert abs(np.corrcoef(W, H)[0, 1]) < 4.0 / math.sqrt(n)
    assert abs(np.mean(W)) < 4.0 * math.sqrt(dt / n)
    # a path is its blocks: the first block's draws do not depend on how many follow
    W2, _ = brownian_increments(jax.random.key(3), dt, 1000, chunk=1000)
    np.testing.assert_array_equal(np.asarray(W2), W[:1000])


def test_road_sde_drift_is_newtons_law_in_si_units():
    sde = road_sde(CAR, Orifice(5e-9), "C", 10.0, dt=1e-3)
    assert len(ROAD_SDE_STATE) == 6 and len(ROAD_SDE_SUMS) == 6
    w = 0.5 * (2.0 * math.pi * 0.1) ** 2 * 256e-6 * 10.0  # ISO 8608 class C at 10 m/s
    np.testing.assert_allclose(float(sde.intensity), w, rtol=1e-14)
    np.testing.assert_allclose(np.asarray(sde.noise), [0, 0, 0, 0, 0, math.sqrt(w)], rtol=1e-14)
    dy0, (acc0, valid0) = sde.drift(jnp.zeros(6))
    assert bool(valid0) and float(jnp.max(jnp.abs(dy0))) < 1e-9  # static equilibrium
    y = jnp.array([0.0, 0.3, 0.0, -0.2, 0.0, 0.0])  # velocities only, m/s
    dy, _ = sde.drift(y)
    np.testing.assert_allclose(np.asarray(dy)[[0, 2, 5]], [0.3, -0.2, 0.0], atol=1e-15)
    # The road height pushes only the wheel, through the tyre: d(dv_u/dt)/dz_r = k_t / m_u.
    jac = jax.jacfwd(lambda z: sde.drift(jnp.zeros(6).at[5].set(z))[0])(0.0)
    np.testing.assert_allclose(float(jac[3]), float(CAR.k_t / CAR.m_u), rtol=1e-12)
    np.testing.assert_allclose(np.asarray(jac)[[0, 1, 2, 4, 5]], 0.0, atol=1e-9)
    # The sprung mass's acceleration in aux is dv_s/dt.
    dy, (acc, _) = sde.drift(jnp.array([0.01, 0.0, 0.0, 0.0, 0.0, 0.0]))
    np.testing.assert_allclose(float(acc[0]), float(dy[1]), rtol=1e-14)
    assert float(dy[1]) < 0.0  # a raised body falls back


def _drift(y):
    return -y, None


def _last(obs, y, aux, in_window, counted):
    return jnp.where(counted > 0, y, obs)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(dt=0.0), r"dt \(s\)"),
        (dict(n_steps=0), r"n_steps must be an integer >= 1"),
        (dict(n_steps=2.5), r"n_steps must be an integer >= 1"),
        (dict(burn_in_steps=10), r"burn_in_steps must be in \[0, n_steps = 10\)"),
        (dict(chunk=0), r"chunk must be an integer >= 1"),
        (dict(noise=jnp.ones(2)), r"noise and y0 must be vectors of one shape"),
    ],
)
def test_integrate_sde_refuses_bad_settings(kw, match):
    args = dict(dt=1e-2, n_steps=10, key=jax.random.key(0), observe=_last, obs0=jnp.zeros(1))
    noise = kw.pop("noise", jnp.ones(1))
    with pytest.raises(ValueError, match=match):
        integrate_sde(_drift, noise, jnp.ones(1), **{**args, **kw})


def test_road_sde_and_increments_refuse_bad_input():
    with pytest.raises(ValueError, match=r"speed \(m/s\)"):
        road_sde(CAR, Orifice(5e-9), "A", 0.0, dt=1e-3)
    with pytest.raises(ValueError, match=r"dt \(s\)"):
        road_sde(CAR, Orifice(5e-9), "A", 1.0, dt=-1.0)
    with pytest.raises(ValueError, match="road_class"):
        road_sde(CAR, Orifice(5e-9), ["A"], 1.0, dt=1e-3)
    with pytest.raises(TypeError, match="orifice"):
        road_sde(CAR, 5e-9, "A", 1.0, dt=1e-3)
    with pytest.raises(ValueError, match="n_steps"):
        brownian_increments(jax.random.key(0), 1e-3, 0)
