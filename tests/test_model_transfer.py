"""Transmissibilities and poles against numpy.polynomial, eigenvalues and physical limits."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
from reference import conventional_polys, magnitude, transfer_polys
from tolerance import assert_close

import jaxsusp
from jaxsusp import ConventionalDesign, Design

DESIGNS = [
    (0.15, 5.18, 0.2, 1.8),
    (0.2, 3.0, 0.15, 1.0),
    (0.05, 1.02, 0.05, 0.01),
    (0.5, 20.0, 1.0, 50.0),
    (0.15, 1.05, 0.2, 0.02),
]
R = np.concatenate([[0.0], np.geomspace(1e-3, 50.0, 301)])


@pytest.mark.parametrize("design", DESIGNS)
def test_transmissibility_against_numpy(design):
    got = jaxsusp.transmissibility(Design(*design), R)
    Q, nums = transfer_polys(*design)
    for name in ("mu", "mu_u", "tau", "eta"):
        assert_close(
            getattr(got, name), magnitude(Q, nums[name], R), rtol=1e-12, atol=1e-300, what=name
        )
    assert_close(got.u, R**2 * magnitude(Q, nums["mu"], R), rtol=1e-12, atol=1e-300, what="u")


@pytest.mark.parametrize("design", [(0.2, 0.3, 0.15), (1 / 3, 0.27, 0.05)])
def test_conventional_transmissibility_against_numpy(design):
    got = jaxsusp.transmissibility(ConventionalDesign(*design), R)
    Q, nums = conventional_polys(*design)
    for name in ("mu", "mu_u", "tau", "eta"):
        assert_close(
            getattr(got, name), magnitude(Q, nums[name], R), rtol=1e-12, atol=1e-300, what=name
        )


def test_static_and_high_frequency_limits():
    t = jaxsusp.transmissibility(Design(0.15, 3.0, 0.2, 1.0), jnp.array([0.0, 1e6]))
    assert_close(t.mu[0], 1.0, rtol=1e-15)  # the body follows a static road
    assert_close(t.mu_u[0], 1.0, rtol=1e-15)
    assert_close([t.tau[0], t.eta[0], t.u[0]], 0.0, rtol=0, atol=1e-15)
    assert_close(t.tau[1], 1.0, rtol=1e-6)  # the wheel stands still, the tyre takes the road


def test_transmissibility_shapes_and_batch():
    r = jnp.linspace(0.0, 10.0, 11)
    d = Design(jnp.array([0.1, 0.2, 0.3]), 3.0, 0.2, 1.0)
    t = jaxsusp.transmissibility(d, r)
    assert t.mu.shape == (3, 11)
    single = jaxsusp.transmissibility(Design(0.2, 3.0, 0.2, 1.0), r)
    assert_close(t.tau[1], single.tau, rtol=1e-14)


def test_transmissibility_bad_input():
    with pytest.raises(ValueError, match="eps2"):
        jaxsusp.transmissibility(Design(0.15, 1.0, 0.2, 1.0), jnp.array([1.0]))
    with pytest.raises(ValueError, match="r must be"):
        jaxsusp.transmissibility(Design(0.15, 3.0, 0.2, 1.0), jnp.array([-1.0]))
    out = jax.jit(lambda e: jaxsusp.transmissibility(Design(0.15, e, 0.2, 1.0), jnp.array([1.0])))(
        0.5
    )
    assert np.isnan(out.mu[0])


def _eig_frequencies(eps1, eps2, eps3):
    """r of the undamped 2-DOF with suspension stiffness k_s/eps2 (dimensionless, k_s = m_s = 1)."""
    M = np.diag([1.0, eps1])
    k, kt = 1.0 / eps2, 1.0 / eps3
    K = np.array([[k, -k], [-k, k + kt]])
    return np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True))


@pytest.mark.parametrize(
    "eps1, eps2, eps3", [(0.15, 3.0, 0.2), (0.2, 5.18, 0.15), (0.05, 1.02, 1.0), (0.5, 20.0, 0.05)]
)
def test_limit_frequencies_against_eigenvalues(eps1, eps2, eps3):
    lf = jaxsusp.limit_frequencies(eps1, eps2, eps3)
    assert_close(lf.closed, _eig_frequencies(eps1, 1.0, eps3), rtol=1e-12, what="closed")
    assert_close(lf.open, _eig_frequencies(eps1, eps2, eps3), rtol=1e-12, what="open")


def test_limit_frequencies_bad_input():
    with pytest.raises(ValueError, match="eps2"):
        jaxsusp.limit_frequencies(0.15, 1.0, 0.2)


@pytest.mark.parametrize("design", DESIGNS)
def test_natural_frequencies_against_numpy_roots(design):
    got = np.sort_complex(np.asarray(jaxsusp.natural_frequencies(Design(*design))))
    Q, _ = transfer_polys(*design)
    assert_close(got.real, np.sort_complex(Q.roots()).real, rtol=1e-9, atol=1e-12, what="Re")
    assert_close(got.imag, np.sort_complex(Q.roots()).imag, rtol=1e-9, atol=1e-12, what="Im")
    assert np.all(got.real < 0)


@pytest.mark.parametrize("eps1, eps2, eps3", [(0.15, 3.0, 0.2), (0.2, 5.18, 0.15)])
def test_natural_frequencies_tend_to_limits(eps1, eps2, eps3):
    lf = jaxsusp.limit_frequencies(eps1, eps2, eps3)
    for eps4, expect in ((1e6, lf.closed), (1e-6, lf.open)):
        z = np.asarray(jaxsusp.natural_frequencies(Design(eps1, eps2, eps3, eps4)))
        osc = np.sort(np.abs(z[z.imag > 1e-9].imag))
        assert_close(osc, expect, rtol=1e-4, what=f"eps4={eps4}")


def test_natural_frequency_jvp_against_finite_differences():
    def lowest(e4):
        z = jaxsusp.natural_frequencies(Design(0.15, 3.0, 0.2, e4))
        return jnp.max(jnp.where(z.imag > 0, -z.real / jnp.abs(z), -1.0))  # a damping ratio

    g = jax.grad(lowest)(1.0)
    h = 1e-5
    fd = (lowest(1.0 + h) - lowest(1.0 - h)) / (2 * h)
    assert_close(g, fd, rtol=1e-6)


def _state_space(e1, e2, e3, e4):
    """Dimensionless state-space form from the equations of motion (independent of Q).

    States: z_s, v_s, z_u, v_u, w (the Zener damper's internal displacement). The
    spring force on the body is k_sv (z_u - z_s) + (k_s - k_sv) (w - z_s) with
    c (dw/dt) = (k_s - k_sv)(z_u - z_s - (w - z_s)) ... written per unit k_s below.
    """
    kinf, k0 = 1.0, 1.0 / e2  # closed and open stiffness / k_s
    kd = kinf - k0  # Maxwell branch spring
    tau = e4 / e2  # = omega_s T, its time constant
    c = kd * tau
    # x = [zs, vs, zu, vu, y] with y the Maxwell spring's elongation (force kd y, y = zu - zs - d).
    A = np.zeros((5, 5))
    A[0, 1] = 1.0
    A[1] = [-k0, 0.0, k0, 0.0, kd]
    A[2, 3] = 1.0
    A[3] = [k0 / e1, 0.0, -(k0 + 1.0 / e3) / e1, 0.0, -kd / e1]
    A[4] = [0.0, -1.0, 0.0, 1.0, -kd / c]
    B = np.array([0.0, 0.0, 0.0, 1.0 / (e3 * e1), 0.0])
    return A, B


@pytest.mark.parametrize(
    "design", [(0.15, 5.18, 0.2, 1.8), (0.2, 3.0, 0.15, 1.0), (0.15, 1.05, 0.2, 0.02)]
)
def test_step_response_against_solve_ivp(design):
    from scipy.integrate import solve_ivp

    A, B = _state_space(*design)
    t = np.linspace(0.0, 30.0, 61)
    sol = solve_ivp(
        lambda _, x: A @ x + B,
        (0, 30),
        np.zeros(5),
        t_eval=t,
        rtol=1e-11,
        atol=1e-13,
        method="DOP853",
    )
    zs, vs, zu, vu, y = sol.y
    acc = A[1] @ sol.y
    got = jaxsusp.step_response(Design(*design), t)
    assert_close(got.z_s, zs, rtol=0, atol=1e-8, what="z_s")
    assert_close(got.z_u, zu, rtol=0, atol=1e-8, what="z_u")
    assert_close(got.travel, zs - zu, rtol=0, atol=1e-8, what="travel")
    assert_close(got.acceleration, acc, rtol=0, atol=1e-8, what="acceleration")
    assert_close(got.holding_force, 1.0 - zu, rtol=0, atol=1e-8, what="holding force")


def test_step_response_bad_time():
    with pytest.raises(ValueError, match="t must be"):
        jaxsusp.step_response(Design(0.15, 3.0, 0.2, 1.0), jnp.array([-1.0]))
