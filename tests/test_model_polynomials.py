"""The model's building blocks: polynomials and the root finder's kernels, validity of a design,
limit frequencies, the car's fields and defaults, reachable loads and the spring laws.

Every check is against an independent reference: numpy.roots / numpy.polynomial,
scipy.linalg.eigh, scipy's CubicSpline, closed forms of docs/model.md, or the
documented ranges. The root finder's pieces (the eigenvalue path, the factorisation
alone and its closed forms for degrees 2 and 3, Bairstow's factor, the Weierstrass
certificate, the eigenvalue fallback of each batch tier) are tested on their own through
the public `poly_roots_status` (``method="eig"``, ``method="factor"``), `certify_roots`
and `limit_frequencies` (the starts' undamped limits), because a wrong piece is otherwise
hidden by the fallback that repairs it.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
from constants import M_S, P_A, TABLE1, V_20, G, N
from numpy.polynomial import polynomial as npp
from reference import conventional_polys, transfer_polys
from scipy.interpolate import CubicSpline

import jaxsusp
from jaxsusp import QuarterCar
from jaxsusp.model import polynomials as P
from jaxsusp.model.car import FIELDS
from jaxsusp.model.design import is_valid
from jaxsusp.model.loads import reachable_loads
from jaxsusp.model.spring import AirSpring

RNG = np.random.default_rng(11)


def _match(got, ref):
    """Each reference root paired with the nearest computed one (rows of equal length)."""
    got, out = np.asarray(got), np.empty_like(ref)
    for i in range(ref.shape[0]):
        left = list(got[i])
        for k, r in enumerate(ref[i]):
            out[i, k] = left.pop(int(np.argmin([abs(g - r) for g in left])))
    return out


def _np_roots(c):
    """numpy's roots of ascending rows c, shape (B, n)."""
    return np.array([np.roots(ci[::-1]) for ci in np.asarray(c)])


def _from_roots(roots):
    """Real ascending coefficients of the monic polynomials with these roots (rows)."""
    return np.array([npp.polyfromroots(r).real for r in roots])


def _random_roots(b, n):
    """b sets of n well-separated stable roots, conjugate pairs and one real root if n odd."""
    out = []
    for _ in range(b):
        r = []
        while len(r) < n - 1:
            re, im = -np.exp(RNG.uniform(-1.5, 1.5)), np.exp(RNG.uniform(-1.0, 1.5))
            r += [re + 1j * im, re - 1j * im]
        if len(r) < n:
            r.append(-np.exp(RNG.uniform(-1.5, 1.5)))
        out.append(r)
    return np.array(out)


# ---------------------------------------------------------------- polynomial helpers


def test_polyval_and_polyder_against_numpy():
    c = RNG.normal(size=6)
    x = np.linspace(-2.0, 2.0, 7)
    np.testing.assert_allclose(P.polyval(jnp.asarray(c), jnp.asarray(x)), npp.polyval(x, c))
    np.testing.assert_allclose(P.polyder(jnp.asarray(c)), npp.polyder(c), rtol=1e-15)
    # A batch with the coefficient axis first: (5, 3, 1) at points (3, 7), as the
    # eigenvalue polish and the roots' JVP evaluate it.
    cc = RNG.normal(size=(3, 5))
    np.testing.assert_allclose(
        P.polyval(jnp.asarray(cc.T[:, :, None]), jnp.asarray(np.tile(x, (3, 1)))),
        np.array([npp.polyval(x, ci) for ci in cc]),
        rtol=1e-13,
    )


def test_polynomials_of_both_designs_against_docs_model_4():
    for d, ref in [
        (jaxsusp.Design(0.15, 3.0, 0.2, 1.3), transfer_polys(0.15, 3.0, 0.2, 1.3)),
        (jaxsusp.ConventionalDesign(0.15, 0.2, 0.3), conventional_polys(0.15, 0.2, 0.3)),
    ]:
        q, nums = P.polynomials(d)
        np.testing.assert_allclose(q, ref[0].coef, rtol=1e-15)
        for k, a in ref[1].items():
            np.testing.assert_allclose(np.abs(nums[k]), np.abs(np.trim_zeros(a.coef, "b")))


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_eig_roots_against_numpy(n):
    c = _from_roots(_random_roots(9, n)) * RNG.uniform(0.5, 3.0, (9, 1))
    ref = _np_roots(c)
    z, ok = P.poly_roots_status(jnp.asarray(c), method="eig")
    assert not np.any(ok)  # the eigenvalues are never the certified path
    np.testing.assert_allclose(_match(z, ref), ref, rtol=1e-11, atol=0)


@pytest.mark.parametrize("n", [3, 6])
def test_other_degrees_take_the_eigenvalues_and_are_never_certified(n):
    c = _from_roots(_random_roots(8, n)).reshape(2, 4, n + 1)
    z, ok = P.poly_roots_status(jnp.asarray(c))
    assert z.shape == (2, 4, n) and ok.shape == (2, 4) and not np.any(ok)
    ref = _np_roots(c.reshape(8, -1))
    np.testing.assert_allclose(_match(np.asarray(z).reshape(8, n), ref), ref, rtol=1e-11)


def test_quadratic_roots_pairs_and_reals_without_cancellation():
    u = np.array([2.0, -3.0, 1e4, -1e4, 0.5, 3.0])
    v = np.array([5.0, 1.0, 1.0, 1.0, -2.0, 2.0])
    c = np.stack([v, u, np.ones_like(u)], axis=-1)  # s² + u s + v
    z = np.asarray(P.poly_roots_status(jnp.asarray(c), method="factor")[0])
    ref = np.array([np.roots([1.0, a, b]) for a, b in zip(u, v)])
    np.testing.assert_allclose(_match(z, ref), ref, rtol=1e-13)
    assert np.all(z[1:5].imag == 0)  # real roots are exactly real


@pytest.mark.parametrize(
    "e1, e2, e3",
    [(0.13, 2.7, 0.21), (1e-3, 20.0, 1e-2), (0.5, 1.02, 3.0), (1e-4, 1e4, 1e-4)],
)
def test_squared_limits_against_numpy(e1, e2, e3):
    """The undamped limits (the Bairstow starts' quadratic, and `limit_frequencies`):
    eps1 eps2 eps3 T² - (eps2 + eps3 + eps1 eps3) T + 1 = 0, both roots to 1e-13, also
    where the low root cancels in the textbook formula (T_lo T_hi << T_hi²)."""
    lf = jaxsusp.limit_frequencies(e1, e2, e3)
    for k, got in [(1.0, lf.closed), (e2, lf.open)]:
        ref = np.sort(np.roots([e1 * k * e3, -(k + e3 + e1 * e3), 1.0]).real)
        np.testing.assert_allclose(np.asarray(got) ** 2, ref, rtol=1e-13)


def test_cubic_real_root_one_real_root_and_three():
    # One real root x (Cardano): r > 0, r < 0, small r, roots on either side of zero.
    one = [(-0.3, -1.0, 4.0), (-7.0, -0.5, 0.3), (-0.05, -2.0, 9.0), (2.0, -1.0, 1.0)]
    three = [(-1.0, -2.0, -3.0), (-0.1, -5.0, -20.0), (-0.02, -0.5, -0.6)]
    # The factorisation of a cubic returns the real root first (then the pair left).
    for x, b, c in one:  # (s - x)(s² + b s + c), b² < 4 c: the real root is x
        a = np.polynomial.polynomial.polymul([-x, 1.0], [c, b, 1.0])
        got = P.poly_roots_status(jnp.asarray(a), method="factor")[0][0]
        assert float(got.imag) == 0.0
        np.testing.assert_allclose(float(got.real), x, rtol=1e-13)
        pair = np.sort_complex(np.roots([1.0, b, c]))
        z = np.sort_complex(np.asarray(P.poly_roots_status(jnp.asarray(a), method="factor")[0]))
        np.testing.assert_allclose(np.sort_complex(z[z.imag != 0]), pair, rtol=1e-12)
    for roots in three:  # three real roots: Newton from below reaches the lowest
        a = npp.polyfromroots(roots)
        got = P.poly_roots_status(jnp.asarray(a), method="factor")[0][0]
        np.testing.assert_allclose(float(got.real), min(roots), rtol=1e-12)


def test_bairstow_finds_the_wheel_factor_and_deflates_to_the_cubic():
    """A quintic's factorisation, alone: Bairstow's quadratic factor (the last pair, here
    s² + 6 s + 90) from the limit-frequency start, and the cubic it divides out (by the
    synthetic division of each step) factored into its real root and pair."""
    roots = np.array([-0.4 + 1.1j, -0.4 - 1.1j, -3.0 + 9.0j, -3.0 - 9.0j, -2.0])
    c = npp.polyfromroots(roots).real
    z = np.asarray(P.poly_roots_status(jnp.asarray(c), method="factor", iterations=8)[0])
    u, v = -(z[3] + z[4]).real, (z[3] * z[4]).real
    np.testing.assert_allclose([u, v], [6.0, 90.0], rtol=1e-12)
    np.testing.assert_allclose(
        np.sort_complex(z[:3]), np.sort_complex(roots[[0, 1, 4]]), rtol=1e-11
    )
    assert z[0].imag == 0.0  # the cubic's real root first
    # No step: the factor is the start, and the cubic is the quotient of the division by it.
    c = RNG.normal(size=6) + np.array([0, 0, 0, 0, 0, 3.0])
    z = np.asarray(P.poly_roots_status(jnp.asarray(c), method="factor", iterations=0)[0])
    start = np.real(np.poly(z[3:5]))  # s² + u0 s + v0
    quo, rem = np.polydiv(c[::-1], start)
    np.testing.assert_allclose(np.sort_complex(z[:3]), np.sort_complex(np.roots(quo)), rtol=1e-11)


def _box(n, seed):
    rng = np.random.default_rng(seed)
    return np.stack(
        [
            rng.uniform(0.05, 0.5, n),
            np.exp(rng.uniform(np.log(1.02), np.log(20.0), n)),
            np.exp(rng.uniform(np.log(0.05), np.log(1.0), n)),
            np.exp(rng.uniform(np.log(0.01), np.log(100.0), n)),
        ],
        axis=1,
    )


@pytest.mark.parametrize("kind", ["quintic", "quartic"])
def test_factorisation_alone_gives_the_roots(kind):
    """The Bairstow factors before any certificate or fallback (which would hide them)."""
    if kind == "quintic":
        c = np.array([transfer_polys(*d)[0].coef for d in _box(40, 1)])
    else:
        designs = [(0.2, 0.3, 0.15), (1 / 3, 0.27, 0.05), (0.1, 0.9, 0.3), (0.15, 0.2, 0.6)]
        c = np.array([conventional_polys(*d)[0].coef for d in designs])
    z = np.asarray(P.poly_roots_status(jnp.asarray(c), method="factor")[0])  # default steps
    ref = _np_roots(c)
    rel = np.abs(_match(z, ref) - ref) / np.abs(ref.real)
    assert np.median(rel.max(axis=1)) < 1e-9 and np.mean(rel.max(axis=1) < 1e-6) > 0.9


def test_certificate_polishes_close_iterates_and_refuses_far_ones():
    c = np.array([transfer_polys(*d)[0].coef for d in _box(12, 2)])
    ref = _np_roots(c)
    close = ref * (1.0 + 1e-7 * RNG.normal(size=ref.shape))
    z, ok = P.certify_roots(jnp.asarray(c), jnp.asarray(close))  # tol 1e-10, as poly_roots
    assert np.all(ok)  # Weierstrass converges quadratically: two steps from 1e-7 is exact
    np.testing.assert_allclose(_match(z, ref), ref, rtol=1e-12)
    far = ref * (1.0 + 0.2 * RNG.normal(size=ref.shape))
    assert not np.any(P.certify_roots(jnp.asarray(c), jnp.asarray(far))[1])
    nan = close.copy()
    nan[:, 0] = np.nan
    assert not np.any(P.certify_roots(jnp.asarray(c), jnp.asarray(nan))[1])
    # The factorisation's own verdict is this certificate, from its iterates.
    zf, okf = P.poly_roots_status(jnp.asarray(c), method="factor")
    np.testing.assert_array_equal(okf, P.certify_roots(jnp.asarray(c), zf)[1])


def _on_the_axis(n, seed):
    """n quintics with a pair on the imaginary axis, (s² + w²)(s + a)(s² + 2 z v s + v²):
    well-conditioned roots that the certificate (radius <= 1e-10 abs(Re s)) never admits."""
    rng = np.random.default_rng(seed)
    w, a, v = (np.exp(rng.uniform(-1.0, 1.5, n)) for _ in range(3))
    zeta = rng.uniform(0.05, 0.7, n)
    return np.array(
        [npp.polymul(npp.polymul([w_**2, 0.0, 1.0], [a_, 1.0]), [v_**2, 2 * z_ * v_, 1.0])
         for w_, a_, v_, z_ in zip(w, a, v, zeta)]
    )  # fmt: skip


@pytest.mark.parametrize(
    "b, n_bad",
    [(40, 0), (40, 3), (40, 40), (700, 5), (700, 600), (20000, 600), (20000, 700)],
)
def test_fallback_replaces_exactly_the_uncertified_rows(b, n_bad):
    """Every tier of the eigenvalue fallback (none, a gather of FALLBACK_SLOTS or B / 32
    rows, the whole batch): the certified rows keep the factorisation's roots bit for bit
    (those of the same batch with no uncertified row), the others get the eigenvalue roots
    (numpy.roots as the reference)."""
    rng = np.random.default_rng(b + n_bad)
    good = np.array([transfer_polys(*d)[0].coef for d in _box(50, 4)])[rng.integers(0, 50, b)]
    bad = np.ones(b, dtype=bool)
    bad[rng.choice(b, n_bad, replace=False)] = False
    bad = ~bad
    c = good.copy()
    c[bad] = _on_the_axis(50, 5)[rng.integers(0, 50, n_bad)]
    z_good, ok_good = (np.asarray(x) for x in P.poly_roots_status(jnp.asarray(good)))
    assert np.all(ok_good)
    z, ok = (np.asarray(x) for x in P.poly_roots_status(jnp.asarray(c)))
    np.testing.assert_array_equal(ok, ~bad)
    np.testing.assert_array_equal(z[~bad], z_good[~bad])
    if n_bad:
        ref = _np_roots(c[bad])
        np.testing.assert_allclose(_match(z[bad], ref), ref, rtol=1e-10)
        # the eigenvalue path's roots of those rows, bit for bit
        eig = np.asarray(P.poly_roots_status(jnp.asarray(c[bad]), method="eig")[0])
        np.testing.assert_array_equal(z[bad], eig)


def test_poly_roots_status_under_vmap_of_a_batch_and_its_jvp():
    c = np.array([transfer_polys(*d)[0].coef for d in _box(6, 3)])
    z, ok = jax.vmap(P.poly_roots_status)(jnp.asarray(c.reshape(2, 3, 6)))
    assert z.shape == (2, 3, 5) and ok.shape == (2, 3)
    ref = _np_roots(c)
    np.testing.assert_allclose(_match(np.asarray(z).reshape(6, 5), ref), ref, rtol=1e-9)
    # The implicit JVP: d s_k / d c_0 = -1 / Q'(s_k), by numpy's roots of a shifted c.
    dz = jax.jvp(P.poly_roots, (jnp.asarray(c[0]),), (jnp.eye(6)[0],))[1]
    h = 1e-7
    fd = (
        _np_roots((c[0] + h * np.eye(6)[0])[None]) - _np_roots((c[0] - h * np.eye(6)[0])[None])
    ) / (2 * h)
    zz = np.asarray(P.poly_roots(jnp.asarray(c[0])))
    order = [int(np.argmin(np.abs(zz - r))) for r in ref[0]]
    np.testing.assert_allclose(np.asarray(dz)[order], fd[0], rtol=1e-5)


@pytest.mark.parametrize(
    "design, valid",
    [
        ((0.1, 1.0, 0.2, 1.0), False),  # eps2 = 1 is the boundary, not a design
        ((0.1, 1.0 + 1e-9, 0.2, 1.0), True),
        ((0.0, 3.0, 0.2, 1.0), False),
        ((0.1, 3.0, 0.0, 1.0), False),
        ((0.1, 3.0, 0.2, 0.0), False),
        ((0.1, 3.0, 0.2, np.inf), False),
        ((1e-300, 3.0, 1e-300, 1e-300), True),
    ],
)
def test_is_valid_is_the_documented_open_box(design, valid):
    assert bool(is_valid(jaxsusp.Design(*design))) is valid
    e1, _, e3, e4 = design
    conv_ok = valid or design[1] == 1.0
    assert bool(is_valid(jaxsusp.ConventionalDesign(e1, e3, e4))) is conv_ok


# ---------------------------------------------------------------- limit frequencies


def test_limit_frequencies_are_the_undamped_two_mass_eigenfrequencies():
    """Open orifice: suspension stiffness k_s / eps2; closed: k_s (docs/model.md §5)."""
    e1, e2, e3 = 0.13, 2.7, 0.21
    lf = jaxsusp.limit_frequencies(e1, e2, e3)
    for k, got in [(1.0, lf.closed), (1.0 / e2, lf.open)]:
        K = np.array([[k, -k], [-k, k + 1.0 / e3]])
        w = np.sqrt(scipy.linalg.eigh(K, np.diag([1.0, e1]), eigvals_only=True))
        np.testing.assert_allclose(got, w, rtol=1e-13)


# ---------------------------------------------------------------- the car's fields


@pytest.mark.parametrize("name", [k for k in FIELDS if k not in ("n", "alpha")])
def test_car_fields_accept_small_positive_values_and_refuse_zero(name):
    """The documented ranges of QuarterCar: (0, inf) for every positive quantity."""
    kw = {name: 1e-6} if name != "h_0" else {name: 1e-3}
    QuarterCar(**kw)
    # h_0 is checked first by the linear laws (AirSpring.h_0), with the same range.
    with pytest.raises(ValueError, match=rf"\.{name} .*\(0, inf\)"):
        QuarterCar(**{name: 0.0})


def test_polytropic_index_is_the_closed_interval_one_to_two():
    for n in (1.0, 1.4, 1.999):
        assert QuarterCar(n=n).n == n
    for n in (0.999, 2.0, 2.5):
        with pytest.raises(ValueError, match=r"QuarterCar\.n .*\[1, 2\)"):
            QuarterCar(n=n)
    assert float(QuarterCar(alpha=0.05).alpha) == 0.05  # alpha may have either sign


def test_car_defaults_are_table1_and_repr_shows_scalars_and_shapes():
    car = QuarterCar()
    assert {k: float(getattr(car, k)) for k in TABLE1} == TABLE1
    assert "m_s=285," in repr(car) and "P_A=100000," in repr(car)
    assert "spring=" not in repr(car)  # the linear laws are shown as fields
    batch = QuarterCar(m_s=jnp.array([250.0, 300.0]))
    assert "m_s=array(shape=(2,))" in repr(batch) and "m_u=50," in repr(batch)
    # Derived quantities from docs/model.md §2 by hand.
    P_0 = P_A + M_S * G / float(car.A_0)
    np.testing.assert_allclose(car.P_0, P_0, rtol=1e-15)
    k_v12 = N * P_0 * float(car.v * car.A_0) / float(car.V_10 + V_20)
    np.testing.assert_allclose(car.k_v12, k_v12, rtol=1e-14)


# ---------------------------------------------------------------- loads and springs

H = np.linspace(0.10, 0.23, 14)
A_TAB = 0.018 - 0.09 * (H - 0.165) + 0.4 * (H - 0.165) ** 2
V_TAB = 0.0029 + 0.0169 * (H - 0.165) + 0.01 * (H - 0.165) ** 2


def _force(area, volume, h_0, m_s, V_20, h, P_A=1.0e5, g=9.81):
    """(P(h) - P_A) A_e(h) with the air mass of the car trimmed at h_0 (docs/model.md §11)."""
    P_0 = P_A + m_s * g / area(h_0)
    return (P_0 * (volume(h_0) + V_20) / (volume(h) + V_20) - P_A) * area(h)


@pytest.mark.parametrize("alpha", [-0.1138, 0.0])
def test_reachable_loads_of_the_linear_laws_in_closed_form(alpha):
    """From zero volume (h = h_0 - V_10 / v) up to zero area or zero gauge pressure."""
    car = QuarterCar(alpha=alpha)
    A_0, V_10, v = float(car.A_0), float(car.V_10), float(car.v)
    h_min = 0.165 - V_10 / v

    def area(h):
        return A_0 + alpha * (h - 0.165)

    def volume(h):
        return V_10 + v * (h - 0.165)

    lo, hi = reachable_loads(car)
    np.testing.assert_allclose(hi, _force(area, volume, 0.165, 285.0, 0.012, h_min) / 9.81)
    assert float(lo) == 0.0
    with pytest.raises(ValueError, match="out of reach"):
        car.with_load(float(hi) * 1.001, levelled=False)
    h = car.with_load(float(hi) * 0.999, levelled=False).h_0
    assert h_min < float(h) < 0.165


def test_reachable_loads_of_a_table_and_its_open_ends():
    spring = AirSpring.from_table(H, A_TAB, V_TAB)
    car = QuarterCar(spring=spring, V_20=0.008)
    area, volume = CubicSpline(H, A_TAB), CubicSpline(H, V_TAB)
    lo, hi = reachable_loads(car)
    np.testing.assert_allclose(lo, _force(area, volume, 0.165, 285.0, 0.008, H[-1]) / 9.81)
    np.testing.assert_allclose(hi, _force(area, volume, 0.165, 285.0, 0.008, H[0]) / 9.81)
    assert 0.0 < float(lo) < 285.0 < float(hi)
    for m in (float(lo), float(hi)):  # the range (lo, hi) is open
        with pytest.raises(ValueError, match="out of reach"):
            car.with_load(m, levelled=False)
    h = jax.jit(lambda m: car.with_load(m, levelled=False).h_0)(jnp.array([0.5 * lo, 2 * hi]))
    assert np.all(np.isnan(np.asarray(h)))


def test_tables_of_four_rows_and_one_pressure_are_enough():
    h = H[::4]
    assert h.size == 4
    s = AirSpring.from_table(h, A_TAB[::4], V_TAB[::4])
    np.testing.assert_allclose(s.area(h[1]), A_TAB[4], rtol=1e-14)
    with pytest.raises(ValueError, match="at least 4 points"):
        AirSpring.from_table(h[:3], A_TAB[:3], V_TAB[:3])
    d = AirSpring.from_datasheet(h, [3e5], 3e5 * A_TAB[::4][None], V_TAB[::4])
    np.testing.assert_allclose(d.area(h[2]), A_TAB[8], rtol=1e-13)


def test_spring_laws_and_slopes_against_scipy_and_the_leaves():
    lin = AirSpring.linear(0.165, 0.01667, -0.1138, 0.00292, 0.01686)
    for h in (0.12, 0.2):
        np.testing.assert_allclose(lin.area(h), 0.01667 - 0.1138 * (h - 0.165), rtol=1e-14)
        np.testing.assert_allclose(lin.volume(h), 0.00292 + 0.01686 * (h - 0.165), rtol=1e-14)
    np.testing.assert_allclose([lin.area_slope(0.2), lin.volume_slope(0.1)], [-0.1138, 0.01686])
    assert len(jax.tree_util.tree_leaves(lin)) == 5  # the five numbers are leaves
    tab = AirSpring.from_table(H, A_TAB, V_TAB)
    assert jax.tree_util.tree_leaves(tab) == []  # the table is static (documented)
    ref_a, ref_v = CubicSpline(H, A_TAB), CubicSpline(H, V_TAB)
    x = np.array([0.1, 0.1234, 0.2, 0.23])
    np.testing.assert_allclose(tab.area(x), ref_a(x), rtol=1e-13)
    np.testing.assert_allclose(tab.volume_slope(x), ref_v(x, 1), rtol=1e-12)
    np.testing.assert_allclose(jax.jit(tab.area_slope)(x), ref_a(x, 1), rtol=1e-12)
    assert repr(lin).startswith("LinearAirSpring(") and "h_0=0.165" in repr(lin)


def test_physical_designs_name_the_orifice_argument_given():
    from jaxsusp.model.sizing import physical_designs

    car = QuarterCar()
    with pytest.raises(ValueError, match=r"^C ") as exc:
        physical_designs(car, C=[-1e-9])
    assert "R_F" not in str(exc.value)
    with pytest.raises(ValueError, match=r"^R_F "):
        physical_designs(car, R_F=[0.0])
    with pytest.raises(ValueError, match="exactly one of C or R_F"):
        physical_designs(car, C=[1e-8], R_F=[1e6])


@pytest.mark.parametrize("alpha", [0.03, 0.05])
def test_rising_area_keeps_the_stable_branch_of_the_force(alpha):
    """alpha > 0: F(h) rises from zero volume to a peak, then falls; the reachable loads go
    up to the peak (scipy's minimize_scalar) and the height is the falling-branch root
    (brentq above the peak), where dF/dh < 0 makes the equilibrium stable."""
    from scipy.optimize import brentq, minimize_scalar

    car = QuarterCar(alpha=alpha)
    A_0, V_10, v = float(car.A_0), float(car.V_10), float(car.v)

    def force(h):
        return _force(
            lambda x: A_0 + alpha * (x - 0.165),
            lambda x: V_10 + v * (x - 0.165),
            0.165,
            285.0,
            0.012,
            h,
        )

    h_min = 0.165 - V_10 / v
    peak = minimize_scalar(
        lambda h: -force(h), bounds=(h_min, 3.0), method="bounded", options={"xatol": 1e-12}
    )
    assert peak.x > h_min + 1e-3 and force(h_min) < -peak.fun  # F really rises first
    lo, hi = reachable_loads(car)
    np.testing.assert_allclose(hi, -peak.fun / 9.81, rtol=1e-9)
    for m in (0.5 * float(hi), 0.99 * float(hi), 0.5 * (force(h_min) / 9.81 + float(hi))):
        ref = brentq(lambda h, m=m: force(h) - m * 9.81, peak.x, 10.0, xtol=1e-14)
        np.testing.assert_allclose(car.with_load(m, levelled=False).h_0, ref, rtol=1e-10)
