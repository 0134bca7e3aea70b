"""Property-based tests (Hypothesis) over the design box of docs/model.md §3.

The box: eps1 in [0.05, 0.5], eps2 in [1.02, 20], eps3 in [0.05, 1], eps4 in
[0.01, 50] (log-uniform but eps1). The references are written here from
docs/model.md §4 and share no code with jaxsusp. Every array handed to a jitted
function has a fixed shape, so each property compiles once per session.

Examples are derandomised (the same every run, no example database); set
JAXSUSP_HYPOTHESIS_RANDOM=1 to explore new ones, JAXSUSP_HYPOTHESIS_EXAMPLES to
change their number.
"""

import os

import jax
import jax.numpy as jnp
import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from tolerance import assert_close

import jaxsusp
from jaxsusp import Design
from jaxsusp.criteria import lyapunov_block

SETTINGS = settings(
    max_examples=int(os.environ.get("JAXSUSP_HYPOTHESIS_EXAMPLES", "25")),
    deadline=None,
    derandomize="JAXSUSP_HYPOTHESIS_RANDOM" not in os.environ,
    database=None,
)


def _log_uniform(lo, hi):
    return st.floats(np.log(lo), np.log(hi)).map(np.exp)


EPS1 = st.floats(0.05, 0.5)
EPS2 = _log_uniform(1.02, 20.0)
EPS3 = _log_uniform(0.05, 1.0)
EPS4 = _log_uniform(0.01, 50.0)
DESIGNS = st.tuples(EPS1, EPS2, EPS3, EPS4)


def _design(x):
    """A Design of 0-d float64 arrays (one compiled shape for every example)."""
    return Design(*(jnp.asarray(float(v)) for v in x))


# ---------------------------------------------------------------- independent references


def _undamped(e1, e3, kappa, r):
    """The five transmissibilities of docs/model.md §4 with K / k_s = N / P replaced by kappa.

    Dividing N, P and Q by P: Q / P = eps1 eps3 s~⁴ + ((1 + eps1) eps3 kappa + 1) s~² + kappa,
    with s~² = -r² on the imaginary axis (every factor is real).
    """
    s2 = -(r**2)
    q = e1 * e3 * s2**2 + ((1 + e1) * e3 * kappa + 1) * s2 + kappa
    return {
        "mu": np.abs(kappa / q),
        "u": np.abs(r**2 * kappa / q),
        "mu_u": np.abs((s2 + kappa) / q),
        "eta": np.abs(s2 / q),
        "tau": np.abs(e3 * s2 * (e1 * s2 + (1 + e1) * kappa) / q),
    }


def _undamped_frequencies(e1, e3, kappa):
    """r of the two undamped modes: the roots in r² of the quadratic Q / P above."""
    r2 = np.roots([e1 * e3, -((1 + e1) * e3 * kappa + 1), kappa])
    return np.sqrt(np.sort(r2.real))


def _q_descending(e1, e2, e3, e4):
    return [e1 * e3 * e4, e1 * e3 * e2, (1 + e1) * e3 * e4 + e4, (1 + e1) * e3 + e2, e4, 1.0]


# ---------------------------------------------------------------- limit laws

R_LIMIT = np.geomspace(0.1, 30.0, 64)


@SETTINGS
@given(EPS1, EPS2, EPS3)
def test_orifice_limits_are_the_undamped_systems(e1, e2, e3):
    """eps4 -> 0: the open orifice (kappa = 1 / eps2); eps4 -> inf: the closed one (kappa = 1).

    Away from each limit's resonances (|r - r_k| > 5 % of r_k) the transmissibilities
    at eps4 = 1e-7 and 1e7 equal the undamped ones; the deviation is O(eps4 r) and
    O(eps2 / (eps4 r)), amplified at most ~20 x so near a resonance.
    """
    r = jnp.asarray(R_LIMIT)
    for eps4, kappa in ((1e-7, 1.0 / e2), (1e7, 1.0)):
        got = jaxsusp.transmissibility(_design((e1, e2, e3, eps4)), r)
        want = _undamped(e1, e3, kappa, R_LIMIT)
        r_k = _undamped_frequencies(e1, e3, kappa)
        away = np.min(np.abs(R_LIMIT[:, None] - r_k) / r_k, axis=1) > 0.05
        for name, ref in want.items():
            scale = np.max(ref[away])
            assert_close(
                np.asarray(getattr(got, name))[away],
                ref[away],
                rtol=1e-4,
                atol=1e-9 * scale,
                what=f"{name} at eps4={eps4:g}",
            )
        # The damped poles tend to the undamped modes, too.
        z = np.asarray(jaxsusp.natural_frequencies(_design((e1, e2, e3, eps4))))
        osc = np.sort(np.abs(z[np.abs(z.imag) > 1e-3 * np.abs(z)]))[::2]
        assert_close(osc, r_k, rtol=1e-4, what=f"modes at eps4={eps4:g}")


@SETTINGS
@given(DESIGNS)
def test_transmissibility_static_and_high_frequency(x):
    """At r = 0 the car rides the road (mu = mu_u = 1, the rest 0); at r -> inf tau -> 1."""
    t = jaxsusp.transmissibility(_design(x), jnp.array([0.0, 1e7]))
    assert_close([t.mu[0], t.mu_u[0]], 1.0, rtol=1e-14, what="static mu, mu_u")
    assert_close([t.u[0], t.eta[0], t.tau[0]], 0.0, rtol=0, atol=1e-14, what="static u, eta, tau")
    assert_close(t.tau[1], 1.0, rtol=1e-6, what="tau at high frequency")
    assert_close([t.mu[1], t.mu_u[1]], 0.0, rtol=0, atol=1e-9, what="mu, mu_u at high frequency")


@SETTINGS
@given(DESIGNS, st.floats(0.05, 25.0))
def test_transmissibility_against_the_polynomials(x, r):
    """|A(ir) / Q(ir)| with NumPy's polyval of docs/model.md §4, at one random frequency."""
    e1, e2, e3, e4 = x
    s = 1j * r
    n, p = 1 + e4 * s, e2 + e4 * s
    q = np.polyval(_q_descending(*x), s)
    want = {
        "mu": abs(n / q),
        "u": r**2 * abs(n / q),
        "mu_u": abs((s**2 * p + n) / q),
        "eta": abs(s**2 * p / q),
        "tau": abs(e3 * s**2 * (e1 * s**2 * p + (1 + e1) * n) / q),
    }
    got = jaxsusp.transmissibility(_design(x), jnp.asarray(r))
    for name, ref in want.items():
        assert_close(getattr(got, name), ref, rtol=1e-10, what=name)


# ---------------------------------------------------------------- poles and step response


@SETTINGS
@given(DESIGNS)
def test_poles_stable_sorted_and_the_roots_of_q(x):
    z = np.asarray(jaxsusp.natural_frequencies(_design(x)))
    assert z.shape == (5,) and np.all(z.real < 0)
    mod = np.abs(z)
    assert np.all(np.diff(mod) >= -1e-12 * mod[1:]), z
    ties = np.isclose(mod[:-1], mod[1:], rtol=1e-12, atol=0)
    assert np.all(z.imag[1:][ties] > z.imag[:-1][ties]), z
    want = np.roots(_q_descending(*x))
    want = want[np.lexsort((want.imag, np.abs(want)))]
    assert_close(np.abs(z - want), 0.0, rtol=0, atol=1e-8 * np.max(mod), what="poles")


@SETTINGS
@given(DESIGNS)
def test_step_response_initial_and_final_values(x):
    """t~ = 0+: everything 0 but the tyre deflection (1); t~ -> inf: z_s = z_u = 1, the rest 0."""
    decay = np.min(np.abs(np.roots(_q_descending(*x)).real))
    t = jnp.array([0.0, 40.0 / decay])
    y = jaxsusp.step_response(_design(x), t)
    assert_close([y.z_s[0], y.z_u[0], y.travel[0]], 0.0, rtol=0, atol=1e-8, what="t=0")
    assert_close(y.acceleration[0], 0.0, rtol=0, atol=1e-7, what="acceleration at t=0")
    assert_close(y.holding_force[0], 1.0, rtol=1e-8, what="tyre deflection at t=0+")
    assert_close([y.z_s[1], y.z_u[1]], 1.0, rtol=1e-8, what="final z_s, z_u")
    assert_close([y.travel[1], y.holding_force[1]], 0.0, rtol=0, atol=1e-8, what="final rest")


# ---------------------------------------------------------------- RMS criteria

RANGES = st.tuples(st.floats(0.0, 30.0), st.floats(0.1, 30.0), st.floats(0.05, 0.95))


@SETTINGS
@given(DESIGNS, RANGES)
def test_rms_positive_finite_and_additive(x, rng):
    """U, Phi, gamma > 0 and finite; the squared integrals add over adjacent bands; X² w = ∫ x²."""
    r1, width, split = rng
    r2 = r1 + width
    rm = r1 + split * width
    d = _design(x)
    c = jaxsusp.rms(d, (r1, r2))
    vals = np.array([c.U, c.Phi, c.gamma])
    assert np.all(np.isfinite(vals)) and np.all(vals > 0), vals
    whole = jaxsusp.squared_integrals(d, (r1, r2))
    lo = jaxsusp.squared_integrals(d, (r1, rm))
    hi = jaxsusp.squared_integrals(d, (rm, r2))
    for k in whole._fields:
        w, a, b = (float(getattr(i, k)) for i in (whole, lo, hi))
        assert_close(a + b, w, rtol=1e-9, what=f"{k} additive")
    assert_close(vals**2 * width, list(whole), rtol=1e-11, what="rms vs squared_integrals")


@SETTINGS
@given(DESIGNS)
def test_rms_grow_with_the_band_and_tau_tends_to_one(x):
    """∫ x² over (0, r) grows with r; tau² integrates to ~(r2 - r1) far above the wheel mode."""
    d = _design(x)
    i = [jaxsusp.squared_integrals(d, (0.0, r)) for r in (5.0, 10.0, 20.0)]
    for k in i[0]._fields:
        v = np.array([float(getattr(a, k)) for a in i])
        assert np.all(np.diff(v) > 0), (k, v)
    far = jaxsusp.rms(d, (1e4, 2e4))
    assert_close(far.gamma, 1.0, rtol=1e-3, what="gamma far above resonance")


def _fd_jacobian(x, r_range, h_rel=1e-5):
    """Fourth-order central differences of (U, Phi, gamma) in the four eps, one batched call."""
    x = np.asarray(x, dtype=float)
    steps = np.array([-2.0, -1.0, 1.0, 2.0])
    pts = np.repeat(x[None, :], 16, axis=0)
    h = h_rel * x
    for j in range(4):
        pts[4 * j : 4 * j + 4, j] += steps * h[j]
    c = jaxsusp.rms(Design(*(jnp.asarray(pts[:, k]) for k in range(4))), r_range)
    f = np.stack([np.asarray(c.U), np.asarray(c.Phi), np.asarray(c.gamma)])  # (3, 16)
    f = f.reshape(3, 4, 4)
    return (8 * (f[:, :, 2] - f[:, :, 1]) - (f[:, :, 3] - f[:, :, 0])) / (12 * h[None, :])


@SETTINGS
@given(DESIGNS)
def test_gradient_matches_finite_differences(x):
    def crit(v):
        c = jaxsusp.rms(Design(*v), (0.0, 20.0))
        return jnp.stack([c.U, c.Phi, c.gamma])

    jac = np.asarray(jax.jacfwd(crit)(jnp.asarray(x, dtype=float)))
    fd = _fd_jacobian(x, (0.0, 20.0))
    for k, name in enumerate(("U", "Phi", "gamma")):
        scale = np.max(np.abs(fd[k]))
        assert_close(jac[k], fd[k], rtol=1e-5, atol=1e-6 * scale, what=f"d{name}/d eps")


# ---------------------------------------------------------------- sweeps


@SETTINGS
@given(
    EPS1,
    EPS3,
    st.lists(EPS2, min_size=3, max_size=3),
    st.lists(EPS4, min_size=4, max_size=4),
    st.sampled_from([(0.0, 20.0), (0.5, 12.0)]),
)
def test_sweep_equals_direct_rms(e1, e3, e2s, e4s, r_range):
    res = jaxsusp.sweep(
        {"eps2": np.array(e2s), "eps4": np.array(e4s)},
        {"eps1": e1, "eps3": e3},
        r_range=r_range,
        progress=False,
    )
    assert res.axes == ("eps2", "eps4") and res.U.shape == (3, 4)
    direct = jaxsusp.rms(Design(e1, jnp.array(e2s)[:, None], e3, jnp.array(e4s)[None, :]), r_range)
    for k in ("U", "Phi", "gamma"):
        assert_close(getattr(res, k), getattr(direct, k), rtol=1e-13, what=f"sweep {k}")


# ---------------------------------------------------------------- Lyapunov


def _hurwitz(rng, n):
    """A random stable matrix: eigenvalues with real parts in [-3, -0.1]."""
    v = rng.normal(size=(n, n)) + 3 * np.eye(n)
    lam = -rng.uniform(0.1, 3.0, n) + 1j * 0.0
    return (v @ np.diag(lam.real) @ np.linalg.inv(v)).real


@SETTINGS
@given(st.integers(0, 2**31 - 1))
def test_lyapunov_block_solves_the_full_equation(seed):
    """A P + P A^T + diag(Q11, 0) = 0 for the block-triangular A, checked on the full 13 x 13 system."""
    rng = np.random.default_rng(seed)
    a11, a22 = _hurwitz(rng, 5), _hurwitz(rng, 8)
    a21 = rng.normal(size=(8, 5))
    b = rng.normal(size=5)
    q11 = np.outer(b, b)
    p = np.asarray(lyapunov_block(*(jnp.asarray(m) for m in (a11, a21, a22, q11))))
    a = np.block([[a11, np.zeros((5, 8))], [a21, a22]])
    q = np.zeros((13, 13))
    q[:5, :5] = q11
    resid = a @ p + p @ a.T + q
    assert_close(resid, 0.0, rtol=0, atol=1e-9 * np.max(np.abs(p)), what="Lyapunov residual")
    assert_close(p, p.T, rtol=0, atol=1e-12 * np.max(np.abs(p)), what="symmetry")
    assert np.all(np.linalg.eigvalsh(p) > -1e-9 * np.max(np.abs(p)))


# ---------------------------------------------------------------- the RMS log-ratio integrals


@SETTINGS
@given(
    st.lists(st.floats(1e-3, 5.0), min_size=5, max_size=5),
    st.lists(st.floats(0.0, 30.0), min_size=5, max_size=5),
    st.floats(0.0, 30.0),
    st.floats(1e-3, 30.0),
)
def test_log_ratio_integrals_against_numpy(t, w, r1, width):
    """L_k = ∫ dr / (i r - s_k) (`criteria.log_ratio_integrals`) vs NumPy's complex log.

    The package evaluates it through its own vectorised arctan and log1p; an error of
    1e-10 there moves U, Phi, gamma by ~1e-10, below the quad tests' tolerance, so the
    helper is held to 1e-13 absolute here (NumPy's log of the ratio is good to ~1e-15).
    """
    from jaxsusp.criteria import log_ratio_integrals

    poles = -np.asarray(t) + 1j * np.asarray(w)
    r2 = r1 + width
    want = -1j * np.log((1j * r2 - poles) / (1j * r1 - poles))
    re, im = log_ratio_integrals(jnp.asarray(t), jnp.asarray(w), jnp.asarray(r1), jnp.asarray(r2))
    got = np.asarray(re) + 1j * np.asarray(im)
    assert_close(got.real, want.real, rtol=0, atol=1e-13, what="Re L (the argument)")
    assert_close(got.imag, want.imag, rtol=0, atol=1e-13, what="Im L (the log modulus)")
