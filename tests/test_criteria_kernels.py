"""The exact RMS integrals' kernels (atan, atan2, the log-ratio integrals, squared integrals)
and the block Lyapunov solve.

References: numpy's arctan / arctan2 / complex log, scipy.integrate.quad, scipy.linalg
(solve_continuous_lyapunov, eigenvalues); no jaxsusp code on the reference side.
"""

import importlib

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
from reference import transfer_polys
from scipy.integrate import quad

import jaxsusp
from jaxsusp.criteria.lyapunov import lyapunov_block

# The module of `jaxsusp.criteria.rms`.
R = importlib.import_module("jaxsusp.criteria.integrals")


def test_atan_unit_to_a_few_ulp():
    """Cephes' rational arctan on [-1, 1], both sides of its 0.66 switch, against numpy."""
    t = np.concatenate([np.linspace(-1.0, 1.0, 2001), [0.66, -0.66, 0.6600001, 1e-300, 0.0]])
    got = np.asarray(R._atan_unit(jnp.asarray(t)))
    np.testing.assert_allclose(got, np.arctan(t), rtol=4e-16, atol=1e-300)


def test_atan2_upper_against_numpy():
    rng = np.random.default_rng(2)
    y = np.exp(rng.uniform(-5, 5, 400))
    x = rng.normal(size=400) * np.exp(rng.uniform(-5, 5, 400))
    np.testing.assert_allclose(
        R._atan2_upper(jnp.asarray(y), jnp.asarray(x)), np.arctan2(y, x), rtol=5e-16
    )


# quad flags roundoff on the near-zero imaginary parts; the 1e-9 check below is the test.
@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")
@pytest.mark.parametrize("r1, r2", [(0.0, 20.0), (0.7, 1.3), (2.0, np.inf)])
def test_log_ratio_integrals_against_quad_and_the_complex_log(r1, r2):
    poles = np.array([-0.05 + 1.0j, -0.3 - 2.0j, -1.5 + 0.0j, -0.01 + 9.0j])
    re, im = R.log_ratio_integrals(jnp.asarray(-poles.real), jnp.asarray(poles.imag), r1, r2)
    got = np.asarray(re) + 1j * np.asarray(im)
    for s, g in zip(poles, got):
        if np.isfinite(r2):
            pts = [s.imag] if r1 < s.imag < r2 else None
            ref = [
                quad(
                    lambda r, s=s, k=k: (
                        (1.0 / (1j * r - s)).imag if k else (1.0 / (1j * r - s)).real
                    ),
                    r1,
                    r2,
                    points=pts,
                    limit=200,
                    epsabs=0,
                    epsrel=1e-13,
                )[0]
                for k in (0, 1)
            ]
            np.testing.assert_allclose([g.real, g.imag], ref, rtol=1e-9, atol=1e-12)
        else:  # -i log((i R - s) / (i r1 - s)) + i log R as R -> inf: -i log(i / (i r1 - s))
            ref = -1j * np.log(1j / (1j * r1 - s))
            np.testing.assert_allclose(g, ref, rtol=1e-13)


@pytest.mark.parametrize(
    "design, r_range",
    [((0.15, 5.18, 0.2, 1.8), (0.0, 20.0)), ((0.3, 1.5, 0.6, 0.05), (0.4, 3.0))],
)
def test_squared_integrals_against_quad(design, r_range):
    """All three integrals (tau has the degree of Q: the constant d is non-zero)."""
    Q, nums = transfer_polys(*design)
    got = jaxsusp.squared_integrals(jaxsusp.Design(*design), r_range)
    for name, val in zip(("u", "eta", "tau"), got):
        f = lambda r, a=nums[name]: abs(a(1j * r) / Q(1j * r)) ** 2  # noqa: E731
        ref = quad(f, *r_range, limit=400, epsabs=0, epsrel=1e-12)[0]
        np.testing.assert_allclose(val, ref, rtol=1e-9, err_msg=name)
    rms = jaxsusp.rms(jaxsusp.Design(*design), r_range)
    np.testing.assert_allclose(rms.U**2 * (r_range[1] - r_range[0]), got.u2, rtol=1e-13)


def test_bad_ranges_under_jit_are_nan():
    f = jax.jit(lambda r1, r2: R._integrals(jaxsusp.Design(0.15, 3.0, 0.2, 1.0), r1, r2))
    for r1, r2 in [(-0.5, 2.0), (2.0, 2.0), (3.0, 2.0), (0.0, np.nan)]:
        assert all(np.isnan(np.asarray(x)) for x in f(r1, r2)), (r1, r2)
    assert all(np.isfinite(np.asarray(x)) for x in f(0.0, 2.0))


def test_lyapunov_block_against_scipy():
    rng = np.random.default_rng(4)
    a11 = rng.normal(size=(3, 3)) - 4.0 * np.eye(3)
    a22 = rng.normal(size=(2, 2)) - 3.0 * np.eye(2)
    a21 = rng.normal(size=(2, 3))
    q = rng.normal(size=(3, 3))
    q11 = q @ q.T
    a = np.block([[a11, np.zeros((3, 2))], [a21, a22]])
    qq = np.zeros((5, 5))
    qq[:3, :3] = q11
    ref = scipy.linalg.solve_continuous_lyapunov(a, -qq)
    got = lyapunov_block(*(jnp.asarray(x) for x in (a11, a21, a22, q11)))
    np.testing.assert_allclose(got, ref, rtol=1e-11, atol=1e-13)
