"""Exact RMS criteria against scipy.integrate.quad, closed forms and docs/model.md §6 values."""

import sys

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from reference import conventional_polys, rms_ref, transfer_polys
from tolerance import assert_close

import jaxsusp
from jaxsusp import ConventionalDesign, Design
from jaxsusp._jit import lazy_jit

REFERENCE_TRIPLES = [
    ((0.15, 5.18, 0.2, 1.8), (2.38462164, 2.65229249, 2.73774419)),
    ((0.15, 3.0, 0.2, 0.75), (2.27331500, 2.69486554, 2.76382594)),
    ((0.2, 3.0, 0.15, 1.0), (2.99764214, 3.32869672, 3.35782519)),
    ((0.15, 1.05, 0.2, 0.02), (19.94824871, 20.93284725, 18.76966858)),
]


def _random_designs(n, seed):
    rng = np.random.default_rng(seed)
    return np.stack(
        [
            rng.uniform(0.05, 0.5, n),
            np.exp(rng.uniform(np.log(1.02), np.log(20.0), n)),
            np.exp(rng.uniform(np.log(0.05), np.log(1.0), n)),
            np.exp(rng.uniform(np.log(0.01), np.log(50.0), n)),
        ],
        axis=1,
    )


# Corners and edges of the required box, plus random interior designs.
EDGE_DESIGNS = [
    (0.05, 1.02, 0.05, 0.01),
    (0.5, 20.0, 1.0, 50.0),
    (0.05, 20.0, 1.0, 0.01),
    (0.5, 1.02, 0.05, 50.0),
    (0.05, 1.02, 1.0, 0.01),
    (0.5, 20.0, 0.05, 0.01),
    (0.15, 1.05, 0.2, 0.02),
]
DESIGNS = EDGE_DESIGNS + [tuple(d) for d in _random_designs(13, seed=1)]
RANGES = [(0.0, 20.0), (0.0, 50.0), (0.3, 7.5), (12.0, 13.0), (49.0, 50.0)]


@pytest.mark.parametrize("design, expected", REFERENCE_TRIPLES)
def test_reference_triples(design, expected):
    got = jaxsusp.rms(Design(*design))
    assert_close(
        [got.U, got.Phi, got.gamma], expected, rtol=0, atol=5e-9, what="docs/model.md §6 triple"
    )


@pytest.mark.parametrize("design", DESIGNS)
@pytest.mark.parametrize("r_range", RANGES)
def test_rms_against_quad(design, r_range):
    got = jaxsusp.rms(Design(*design), r_range)
    ref = rms_ref(transfer_polys(*design), *r_range)
    assert_close([got.U, got.Phi, got.gamma], ref, rtol=1e-9, what=f"rms {design} {r_range}")


@pytest.mark.parametrize("design", [(0.2, 0.3, 0.15), (1 / 3, 0.27, 0.05), (0.1, 0.9, 1.2)])
@pytest.mark.parametrize("r_range", [(0.0, 20.0), (2.0, 9.0)])
def test_conventional_against_quad(design, r_range):
    got = jaxsusp.rms(ConventionalDesign(*design), r_range)
    ref = rms_ref(conventional_polys(*design), *r_range)
    assert_close([got.U, got.Phi, got.gamma], ref, rtol=1e-9, what="conventional rms")


@pytest.mark.parametrize(
    "alpha, epsilon, xi", [(0.3, 3.0, 0.15), (0.5, 5.0, 0.4), (0.2, 8.0, 0.05)]
)
def test_conventional_closed_forms(alpha, epsilon, xi):
    """Jazar's closed forms over r in [0, inf), docs/model.md §8."""
    eps1 = 1.0 / epsilon
    eps3 = alpha**2 / eps1
    got = jaxsusp.squared_integrals(ConventionalDesign(eps1, eps3, xi), (0.0, float("inf")))
    u2 = np.pi * (alpha**2 + 4 * xi**2) / (4 * alpha**4 * epsilon * xi)
    eta2 = np.pi / (4 * alpha**2 * epsilon * xi)
    assert_close([got.u2, got.eta2], [u2, eta2], rtol=1e-11, what="closed forms")
    assert np.isinf(got.tau2)


def test_closed_form_example_values():
    got = jaxsusp.squared_integrals(ConventionalDesign(1 / 3, 0.27, 0.15), (0.0, float("inf")))
    assert_close([got.u2, got.eta2], [38.785094488763, 19.392547244381], rtol=1e-12)


def test_infinite_range_is_limit_of_finite():
    d = Design(0.15, 3.0, 0.2, 1.0)
    inf = jaxsusp.squared_integrals(d, (0.0, float("inf")))
    far = jaxsusp.squared_integrals(d, (0.0, 1e7))
    assert_close([far.u2, far.eta2], [inf.u2, inf.eta2], rtol=1e-6)


def _ref_criteria(x, r_range):
    return np.array(rms_ref(transfer_polys(*x), *r_range))


@pytest.mark.parametrize(
    "design",
    [(0.15, 5.18, 0.2, 1.8), (0.2, 3.0, 0.15, 1.0), (0.4, 12.0, 0.8, 20.0), (0.07, 1.3, 0.1, 0.05)],
)
def test_grad_against_finite_differences(design):
    r_range = (0.0, 20.0)

    def crit(x):
        c = jaxsusp.rms(Design(*x), r_range)
        return jnp.stack([c.U, c.Phi, c.gamma])

    x0 = jnp.array(design)
    jac = np.asarray(jax.jacrev(crit)(x0))  # (3 criteria, 4 eps)
    fd = np.zeros((3, 4))
    for j in range(4):
        h = 1e-4 * design[j]
        xp, xm = np.array(design), np.array(design)
        xp[j] += h
        xm[j] -= h
        fd[:, j] = (_ref_criteria(xp, r_range) - _ref_criteria(xm, r_range)) / (2 * h)
    for k in range(3):
        scale = np.max(np.abs(fd[k]))
        assert_close(jac[k], fd[k], rtol=1e-6, atol=1e-7 * scale, what=f"gradient of criterion {k}")


def test_jit_vmap_grad_consistent():
    rng = _random_designs(6, seed=7)
    batch = Design(*(jnp.array(rng[:, i]) for i in range(4)))
    direct = jaxsusp.rms(batch)
    one = jax.vmap(lambda d: jaxsusp.rms(d).U)(batch)
    jitted = jax.jit(lambda d: jaxsusp.rms(d).U)(batch)
    singles = [float(jaxsusp.rms(Design(*rng[i])).U) for i in range(6)]
    assert_close(one, singles, rtol=1e-13)
    assert_close(jitted, singles, rtol=1e-13)
    assert_close(direct.U, singles, rtol=1e-13)
    g = jax.vmap(jax.grad(lambda e4: jaxsusp.rms(Design(0.15, 3.0, 0.2, e4)).U))(
        jnp.array([0.5, 1.0])
    )
    assert np.all(np.isfinite(g))


def test_broadcasting_grid_shape():
    e2 = jnp.geomspace(1.05, 20.0, 7)[:, None]
    e4 = jnp.geomspace(0.02, 20.0, 5)[None, :]
    out = jaxsusp.rms(Design(0.15, e2, 0.2, e4))
    assert out.U.shape == (7, 5)
    assert_close(out.Phi[3, 2], jaxsusp.rms(Design(0.15, e2[3, 0], 0.2, e4[0, 2])).Phi, rtol=1e-13)


def test_no_retrace_for_same_shapes():
    @eqx.debug.assert_max_traces(max_traces=1)
    def f(e4):
        return jaxsusp.rms(Design(0.15, 3.0, 0.2, e4)).U

    f = jax.jit(f)
    for e4 in (0.3, 0.5, 2.0, 9.0):
        f(jnp.asarray(e4))


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(eps1=0.15, eps2=1.0, eps3=0.2, eps4=1.0), "eps2"),
        (dict(eps1=0.15, eps2=0.5, eps3=0.2, eps4=1.0), "eps2"),
        (dict(eps1=-0.1, eps2=3.0, eps3=0.2, eps4=1.0), "eps1"),
        (dict(eps1=0.15, eps2=3.0, eps3=0.0, eps4=1.0), "eps3"),
        (dict(eps1=0.15, eps2=3.0, eps3=0.2, eps4=float("nan")), "eps4"),
        (dict(eps1=0.15, eps2=3.0, eps3=0.2, eps4=float("inf")), "eps4"),
    ],
)
def test_bad_design_raises_outside_jit(kwargs, name):
    with pytest.raises(ValueError, match=name):
        jaxsusp.rms(Design(**kwargs))


def test_bad_batch_element_raises():
    with pytest.raises(ValueError, match="eps2"):
        jaxsusp.rms(Design(0.15, jnp.array([3.0, 0.9]), 0.2, 1.0))


@pytest.mark.parametrize("r_range", [(5.0, 1.0), (-1.0, 20.0), (3.0, 3.0), (0.0, float("inf"))])
def test_bad_range_raises(r_range):
    with pytest.raises(ValueError, match="r_range"):
        jaxsusp.rms(Design(0.15, 3.0, 0.2, 1.0), r_range)


def test_conventional_bad_xi_raises():
    with pytest.raises(ValueError, match="xi"):
        jaxsusp.rms(ConventionalDesign(0.15, 0.2, -0.1))


def test_invalid_inside_jit_is_nan():
    f = jax.jit(lambda e2, r2: jaxsusp.rms(Design(0.15, e2, 0.2, 1.0), (0.0, r2)))
    for e2, r2 in [(0.9, 20.0), (1.0, 20.0), (3.0, -1.0), (jnp.nan, 20.0)]:
        out = f(e2, r2)
        assert np.all(np.isnan([out.U, out.Phi, out.gamma])), (e2, r2)
    good = f(3.0, 20.0)
    assert np.all(np.isfinite([good.U, good.Phi, good.gamma]))
    # One bad design in a batch does not hide or spoil the others.
    batch = np.asarray(
        jax.jit(lambda e2: jaxsusp.rms(Design(0.15, e2, 0.2, 1.0)).U)(jnp.array([3.0, 0.5, 5.0]))
    )
    assert np.isnan(batch[1]) and np.all(np.isfinite(batch[[0, 2]]))
    # Gradients at valid points stay finite next to invalid ones.
    g = jax.grad(lambda e2: jnp.nansum(jaxsusp.rms(Design(0.15, e2, 0.2, 1.0)).U))(
        jnp.array([3.0, 0.5])
    )
    assert np.isfinite(g[0])


def _batch(rows):
    rows = np.asarray(rows)
    return Design(*(jnp.asarray(rows[:, i]) for i in range(4)))


# Batches of _WIDE_BATCH designs or more take the wide layout (certified roots, real pairs).
_WIDE_ROWS = np.concatenate(
    [np.array(DESIGNS), _random_designs(jaxsusp.model.polynomials.WIDE_BATCH, seed=11)]
)
_wide_integrals = lazy_jit()(
    sys.modules["jaxsusp.criteria.integrals"]._integrals_wide
)  # rms' options


@pytest.mark.parametrize("r_range", RANGES)
def test_wide_batch_against_quad(r_range):
    """The quad designs inside a wide batch, against quad; every row against the compact
    layout with eigenvalue roots (1e-10: the narrow high range loses a few digits to
    cancellation in both). That `rms` takes the wide layout here is the slow test below."""
    rms_mod = sys.modules["jaxsusp.criteria.integrals"]
    batch = _batch(_WIDE_ROWS)
    r1, r2 = (jnp.asarray(float(r)) for r in r_range)
    got = jaxsusp.rms(batch, r_range)
    for i, d in enumerate(DESIGNS):
        ref = rms_ref(transfer_polys(*d), *r_range)
        assert_close([got.U[i], got.Phi[i], got.gamma[i]], ref, rtol=1e-9, what=f"wide {d}")
    compact = rms_mod._rms(batch, r1, r2, roots="eig")
    for a, b in zip(got, compact):
        assert_close(a, b, rtol=1e-10, what="wide against compact layout")


@pytest.mark.slow
@pytest.mark.parametrize("r_range", RANGES)
def test_wide_batch_is_the_wide_layout(r_range):
    """`rms` on a wide batch is the wide layout, bit for bit (slow: the layout's own
    program compiles again, about 6 CPU s)."""
    batch = _batch(_WIDE_ROWS)
    r1, r2 = (jnp.asarray(float(r)) for r in r_range)
    wide = _wide_integrals(batch, r1, r2)
    got = jaxsusp.rms(batch, r_range)
    width = r_range[1] - r_range[0]
    for a, b in zip(got, wide):
        np.testing.assert_array_equal(np.asarray(a), np.sqrt(np.asarray(b) / width))


@pytest.mark.slow
def test_wide_batch_gradients_against_differences():
    """Derivatives through the wide layout (implicit root JVP, real pairs), along a random
    direction for every design at once, against central differences of its values
    (`jax.grad` is the transpose of the same linear map)."""
    x = jnp.asarray(_WIDE_ROWS)
    v = jnp.asarray(np.random.default_rng(12).uniform(-1.0, 1.0, x.shape)) * x

    def crit(x):
        c = jaxsusp.rms(Design(x[:, 0], x[:, 1], x[:, 2], x[:, 3]))
        return c.U + 2.0 * c.Phi + 3.0 * c.gamma

    _, dv = jax.jvp(crit, (x,), (v,))
    h = 1e-5
    fd = (np.asarray(crit(x + h * v)) - np.asarray(crit(x - h * v))) / (2 * h)
    assert_close(dv, fd, rtol=1e-6, atol=1e-9, what="wide directional derivative")


@pytest.mark.slow
def test_wide_batch_conventional_and_invalid_designs():
    """The wide layout on a batch of conventional designs (degree-4 Q, the tau
    numerator as long as Q) against the compact layout and the closed forms' quad
    reference, and an invalid design inside a wide batch gives NaN, never a number."""
    rms_mod = sys.modules["jaxsusp.criteria.integrals"]
    n = jaxsusp.model.polynomials.WIDE_BATCH
    xi = jnp.geomspace(0.02, 2.0, n)
    d = ConventionalDesign(jnp.full(n, 0.2), jnp.full(n, 0.3), xi)
    got = jaxsusp.rms(d, (0.0, 20.0))
    compact = rms_mod._rms(d, 0.0, 20.0, roots="eig")
    for a, b in zip(got, compact):
        assert_close(a, b, rtol=1e-10, what="conventional wide against compact")
    k = n // 3
    ref = rms_ref(conventional_polys(0.2, 0.3, float(xi[k])), 0.0, 20.0)
    assert_close([got.U[k], got.Phi[k], got.gamma[k]], ref, rtol=1e-9, what="conventional wide")
    e2 = jnp.full(n, 3.0).at[7].set(0.5)  # eps2 <= 1 at row 7
    bad = jax.jit(lambda e2: jaxsusp.rms(Design(0.15, e2, 0.2, jnp.full(n, 1.0))))(e2)
    assert all(bool(jnp.isnan(x[7])) for x in bad)
    assert all(bool(jnp.all(jnp.isfinite(jnp.delete(x, 7)))) for x in bad)
