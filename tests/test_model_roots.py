"""Roots of Q: the certified Bairstow factorisation against numpy.roots, and its fallback."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from reference import conventional_polys, transfer_polys
from tolerance import assert_close

import jaxsusp
from jaxsusp._jit import LazyJit
from jaxsusp.model import polynomials as P

EDGES = [
    (0.05, 1.02, 0.05, 0.01),
    (0.5, 20.0, 1.0, 100.0),
    (0.05, 20.0, 1.0, 0.01),
    (0.5, 1.02, 0.05, 100.0),
    (0.05, 1.02, 1.0, 0.01),
    (0.5, 20.0, 0.05, 0.01),
    (0.15, 1.05, 0.2, 0.02),
    (0.19, 17.2, 0.19, 7.8),  # overdamped body mode: three real poles
]


def _box(n, seed):
    """Designs spread log-uniformly over the box of docs/model.md §6, edges appended."""
    rng = np.random.default_rng(seed)
    d = np.stack(
        [
            rng.uniform(0.05, 0.5, n),
            np.exp(rng.uniform(np.log(1.02), np.log(20.0), n)),
            np.exp(rng.uniform(np.log(0.05), np.log(1.0), n)),
            np.exp(rng.uniform(np.log(0.01), np.log(100.0), n)),
        ],
        axis=1,
    )
    return np.concatenate([d, np.array(EDGES)])


def _q(designs):
    """Ascending Q coefficients (N, 6), written again from docs/model.md §4."""
    return np.array([transfer_polys(*d)[0].coef for d in designs])


def _match(got, ref):
    """Pair each reference root with the nearest computed one; return both in ref's order."""
    got = np.asarray(got)
    out = np.empty_like(ref)
    for i in range(ref.shape[0]):
        left = list(got[i])
        for k, r in enumerate(ref[i]):
            j = int(np.argmin([abs(g - r) for g in left]))
            out[i, k] = left.pop(j)
    return out


def _numpy_roots(c):
    return np.array([np.roots(ci[::-1]) for ci in c])


@pytest.fixture(scope="module")
def box():
    c = _q(_box(600, seed=3))
    z, ok = P.poly_roots_status(jnp.asarray(c))
    return c, np.asarray(z), np.asarray(ok)


def test_box_against_numpy_roots(box):
    c, z, _ = box
    ref = _numpy_roots(c)
    got = _match(z, ref)
    # Error relative to abs(Re s): the scale that sets a resonance peak (and the RMS).
    err = np.abs(got - ref) / np.abs(ref.real)
    assert err.max() < 1e-9, err.max()


def test_box_mostly_certified(box):
    c, _, ok = box
    assert ok.mean() > 0.99, ok.mean()


def test_real_poles_stay_real(box):
    _, z, ok = box
    # One real pole per design (exactly real, imaginary part 0), except overdamped ones.
    n_real = np.sum(z.imag == 0, axis=1)
    assert np.all(n_real[ok] >= 1)
    assert np.all(np.abs(z.imag[z.imag != 0]) > 1e-12)


@pytest.mark.parametrize("iterations", [0, 1])
def test_unconverged_is_flagged_and_falls_back(iterations):
    """Too few Bairstow steps: every design is flagged and gets the eigenvalue roots."""
    c = _q(_box(20, seed=4))
    z, ok = P.poly_roots_status(jnp.asarray(c), iterations=iterations)
    z_eig, _ = P.poly_roots_status(jnp.asarray(c), method="eig")
    assert not np.any(np.asarray(ok))
    # the same eigenvalue roots; with jax 0.12 the gathered fallback and the direct call
    # are differently compiled programs, which can differ in the last bit
    np.testing.assert_allclose(np.asarray(z), np.asarray(z_eig), rtol=1e-15, atol=0)
    ref = _numpy_roots(c)
    assert_close(np.abs(_match(z, ref) - ref) / np.abs(ref), 0.0, rtol=0, atol=1e-12)


def test_double_root_is_flagged():
    """(s + 1)² (s² + s + 1)(s + 3): no certificate for a double root; eig roots returned."""
    c = np.polynomial.polynomial.polyfromroots(
        [-1, -1, -3, -0.5 + 0.75**0.5 * 1j, -0.5 - 0.75**0.5 * 1j]
    )
    z, ok = jaxsusp.model.polynomials.poly_roots_status(jnp.asarray(c.real))
    assert not bool(ok)
    assert_close(np.sort(np.abs(np.asarray(z) + 1.0))[:2], 0.0, rtol=0, atol=1e-6)


@pytest.mark.slow
def test_fallback_in_large_batch():
    """A batch over FALLBACK_SLOTS: a few bad rows (compacted) and all bad (whole batch)."""
    good = _q(_box(P.FALLBACK_SLOTS + 100, seed=5))
    bad = np.tile(np.polynomial.polynomial.polyfromroots([-1, -1, -2, -3, -4]), (7, 1))
    c = np.concatenate([good[:300], bad, good[300:]])
    f = P.poly_roots_status
    z, ok = f(jnp.asarray(c))
    ok = np.asarray(ok)
    assert not np.any(ok[300:307]) and ok.mean() > 0.98
    ref = _numpy_roots(c)
    rel = np.abs(_match(z, ref) - ref) / np.abs(ref)
    assert rel[ok].max() < 1e-12 and rel[~ok].max() < 1e-6
    z0, ok0 = f(jnp.asarray(c), iterations=0)
    assert not np.any(np.asarray(ok0))
    assert np.abs(_match(z0, ref) - ref)[ok].max() / np.abs(ref).max() < 1e-12


@pytest.mark.parametrize("design", [(0.2, 0.3, 0.15), (1 / 3, 0.27, 0.05), (0.1, 0.9, 1.2)])
def test_conventional_quartic(design):
    c = conventional_polys(*design)[0].coef
    z, ok = P.poly_roots_status(jnp.asarray(c))
    assert bool(ok)
    ref = np.roots(c[::-1])[None]
    assert_close(np.abs(_match(z[None], ref) - ref), 0.0, rtol=0, atol=1e-12 * np.abs(ref).max())


def test_vmap_nesting_and_shapes():
    c = jnp.asarray(_q(_box(12, seed=6)).reshape(4, 5, 6))
    flat = P.poly_roots(c.reshape(-1, 6)).reshape(4, 5, 5)
    nested = jax.vmap(jax.vmap(P.poly_roots))(c)
    np.testing.assert_array_equal(np.asarray(nested), np.asarray(flat))
    assert P.poly_roots(c[0, 0]).shape == (5,)


def test_jvp_is_the_implicit_one():
    """d s / d eps4 from the roots against the eigenvalue path and central differences."""

    def roots(e4, method):
        return P.traced_poly_roots(P.polynomials(jaxsusp.Design(0.15, 3.0, 0.2, e4))[0], method)

    ds = jax.jacfwd(lambda e4: roots(e4, "iterate").real)(1.3)
    ds_eig = jax.jacfwd(lambda e4: roots(e4, "eig").real)(1.3)
    h = 1e-6
    fd = (np.asarray(roots(1.3 + h, "iterate")) - np.asarray(roots(1.3 - h, "iterate"))) / (2 * h)
    order = np.argsort(np.asarray(roots(1.3, "eig")).imag)
    assert_close(np.sort(np.asarray(ds)), np.sort(fd.real), rtol=1e-6, atol=1e-9)
    assert_close(np.sort(np.asarray(ds)), np.sort(np.asarray(ds_eig)[order]), rtol=1e-9, atol=1e-12)


@pytest.mark.slow
def test_second_derivatives_match_eig_path():
    """The optimisers' Newton steps need exact Hessians of the criteria through the roots."""
    from jaxsusp.criteria import traced_squared_integrals

    def u2(x, roots):
        d = jaxsusp.Design(x[0], x[1], x[2], x[3])
        return traced_squared_integrals(d, 0.0, 20.0, roots=roots).u2

    x = jnp.array([0.15, 3.0, 0.2, 1.3])
    # One program, not op by op, compiled as the optimisers' kernels are.
    hessian = LazyJit(jax.hessian(u2), static_argnames="roots")
    h_new, h_eig = hessian(x, "iterate"), hessian(x, "eig")
    assert_close(h_new, h_eig, rtol=1e-8, atol=1e-10 * float(jnp.max(jnp.abs(h_eig))))
