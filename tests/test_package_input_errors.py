"""The invalid-input contract at every public entry point of model, criteria and comfort.

Outside jit an out-of-range argument raises ValueError naming the parameter; under
`jax.jit` (where no exception can be raised) the same argument gives NaN, never a
finite, plausible number, and a valid neighbour in the same batch stays finite.
Also the documented order of `natural_frequencies` and the closed-orifice limit
of `Design` (eps4 must be finite: eps4 -> inf is a limit, not a design).
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from tolerance import assert_close

import jaxsusp
from jaxsusp import ConventionalDesign, Design, criteria, optimise

CAR = jaxsusp.QuarterCar.paper_table1()
GOOD = (0.15, 3.0, 0.2, 1.0)
R = jnp.array([0.5, 2.0])


def _nan_then_finite(x, what=""):
    """Batch element 0 was invalid (NaN), element 1 valid (finite)."""
    x = np.asarray(x)
    assert np.all(np.isnan(x[0])), f"{what}: invalid input gave {x[0]!r}, not NaN"
    assert np.all(np.isfinite(x[1])), f"{what}: valid neighbour gave {x[1]!r}"


def _design_with(i, value):
    f = list(GOOD)
    f[i] = value
    return Design(*f)


BAD_FIELDS = [
    (0, "eps1", -0.1),
    (0, "eps1", 0.0),
    (1, "eps2", 1.0),
    (1, "eps2", 0.5),
    (2, "eps3", 0.0),
    (3, "eps4", -1.0),
    (3, "eps4", float("nan")),
    (3, "eps4", float("inf")),
]


def _batched(i, bad):
    """A Design whose field i is [bad, good], the others [good, good]: one shape for all cases."""
    return Design(*(jnp.array([bad if k == i else g, g]) for k, g in enumerate(GOOD)))


# One jitted wrapper per public function, shared by every case (one compile per shape).
JIT = {
    f: jax.jit(f)
    for f in (
        jaxsusp.transmissibility,
        jaxsusp.natural_frequencies,
        jaxsusp.step_response,
        jaxsusp.rms,
        jaxsusp.squared_integrals,
        jaxsusp.limit_frequencies,
    )
}
RANGE_JIT = {
    f: jax.jit(lambda r1, r2, f=f: f(Design(*GOOD), (r1, r2)))
    for f in (jaxsusp.rms, jaxsusp.squared_integrals)
}
ROAD_JIT = jax.jit(lambda d, v: criteria.road_response(d, CAR, "C", v))
PSD_JIT = jax.jit(lambda n: criteria.road_psd("C", n))
VELOCITY_PSD_JIT = jax.jit(lambda v: criteria.road_velocity_psd("C", v))
RANDOM_ROAD_JIT = jax.jit(lambda r_f, v: criteria.random_road_response(CAR, r_f, "C", v))
WK_JIT = jax.jit(criteria.wk_weighting)
U_JIT = jax.jit(lambda d: jaxsusp.rms(d).U)


# ------------------------------------------------------------ model: design-valued functions


@pytest.mark.parametrize("i, name, bad", BAD_FIELDS)
def test_transmissibility_design(i, name, bad):
    with pytest.raises(ValueError, match=name):
        jaxsusp.transmissibility(_design_with(i, bad), R)
    out = JIT[jaxsusp.transmissibility](_batched(i, bad), R)
    for field, x in out._asdict().items():
        _nan_then_finite(x, f"transmissibility.{field}")


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf")])
def test_transmissibility_frequency(bad):
    with pytest.raises(ValueError, match="r must be"):
        jaxsusp.transmissibility(Design(*GOOD), jnp.array([bad, 1.0]))
    out = JIT[jaxsusp.transmissibility](Design(*GOOD), jnp.array([bad, 1.0]))
    for field, x in out._asdict().items():
        _nan_then_finite(x, f"transmissibility.{field} at r={bad}")


@pytest.mark.parametrize("i, name, bad", BAD_FIELDS)
def test_natural_frequencies(i, name, bad):
    with pytest.raises(ValueError, match=name):
        jaxsusp.natural_frequencies(_design_with(i, bad))
    z = JIT[jaxsusp.natural_frequencies](_batched(i, bad))
    _nan_then_finite(np.abs(np.asarray(z)), "natural_frequencies")


@pytest.mark.parametrize(
    "name, bad", [("xi", -0.1), ("xi", 0.0), ("eps1", 0.0), ("eps3", float("inf"))]
)
def test_conventional_design_fields(name, bad):
    f = {"eps1": 0.2, "eps3": 0.3, "xi": 0.15, name: bad}
    with pytest.raises(ValueError, match=name):
        jaxsusp.natural_frequencies(ConventionalDesign(**f))
    with pytest.raises(ValueError, match=name):
        jaxsusp.rms(ConventionalDesign(**f))
    good = {"eps1": 0.2, "eps3": 0.3, "xi": 0.15}
    batch = ConventionalDesign(
        **{k: jnp.array([bad if k == name else g, g]) for k, g in good.items()}
    )
    _nan_then_finite(U_JIT(batch), "conventional rms")


@pytest.mark.parametrize("i, name, bad", BAD_FIELDS)
def test_step_response_design(i, name, bad):
    t = jnp.array([0.0, 3.0])
    with pytest.raises(ValueError, match=name):
        jaxsusp.step_response(_design_with(i, bad), t)
    out = JIT[jaxsusp.step_response](_batched(i, bad), t)
    for field, x in out._asdict().items():
        _nan_then_finite(x, f"step_response.{field}")


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf")])
def test_step_response_time(bad):
    with pytest.raises(ValueError, match="t must be"):
        jaxsusp.step_response(Design(*GOOD), jnp.array([bad, 1.0]))
    out = JIT[jaxsusp.step_response](Design(*GOOD), jnp.array([bad, 1.0]))
    for field, x in out._asdict().items():
        _nan_then_finite(x, f"step_response.{field} at t={bad}")


# ------------------------------------------------------------ model: limit frequencies


@pytest.mark.parametrize(
    "args, name",
    [
        ((-0.1, 3.0, 0.2), "eps1"),
        ((0.15, 0.5, 0.2), "eps2"),
        ((0.15, 1.0, 0.2), "eps2"),
        ((0.15, 3.0, 0.0), "eps3"),
        ((0.15, float("nan"), 0.2), "eps2"),
        ((float("inf"), 3.0, 0.2), "eps1"),
    ],
)
def test_limit_frequencies(args, name):
    with pytest.raises(ValueError, match=name):
        jaxsusp.limit_frequencies(*args)
    # The audit's case: eps2 = 0.5 under jit gave finite, plausible numbers.
    i = ("eps1", "eps2", "eps3").index(name)
    good = (0.15, 3.0, 0.2)
    batch = list(good)
    batch[i] = jnp.array([args[i], good[i]])
    lf = JIT[jaxsusp.limit_frequencies](*batch)
    _nan_then_finite(lf.closed, "limit_frequencies.closed")
    _nan_then_finite(lf.open, "limit_frequencies.open")


def test_limit_frequencies_eps2_half_under_jit_is_nan():
    lf = JIT[jaxsusp.limit_frequencies](0.15, 0.5, 0.2)
    assert np.all(np.isnan(lf.closed)) and np.all(np.isnan(lf.open))


# ------------------------------------------------------------ criteria: exact RMS


@pytest.mark.parametrize("i, name, bad", BAD_FIELDS)
@pytest.mark.parametrize("fn", [jaxsusp.rms, jaxsusp.squared_integrals])
def test_rms_and_squared_integrals_design(fn, i, name, bad):
    with pytest.raises(ValueError, match=name):
        fn(_design_with(i, bad))
    out = JIT[fn](_batched(i, bad))
    for field, x in out._asdict().items():
        _nan_then_finite(x, f"{fn.__name__}.{field}")


@pytest.mark.parametrize(
    "r_range", [(5.0, 1.0), (-1.0, 20.0), (3.0, 3.0), (0.0, float("nan")), (float("nan"), 2.0)]
)
@pytest.mark.parametrize("fn", [jaxsusp.rms, jaxsusp.squared_integrals])
def test_rms_and_squared_integrals_range(fn, r_range):
    with pytest.raises(ValueError, match="r_range"):
        fn(Design(*GOOD), r_range)
    f = RANGE_JIT[fn]
    bad = f(*r_range)
    good = f(0.0, 20.0)
    for field in bad._fields:
        _nan_then_finite([getattr(bad, field), getattr(good, field)], f"{fn.__name__}.{field}")


def test_rms_refuses_an_infinite_band():
    with pytest.raises(ValueError, match="r_range"):
        jaxsusp.rms(Design(*GOOD), (0.0, float("inf")))


# ------------------------------------------------------------ the closed-orifice limit of Design


def test_closed_orifice_is_a_limit_not_a_design():
    """eps4 = inf is refused (ValueError naming eps4; NaN under jit), as the Design doc says.

    The closed orifice is undamped: its poles lie on the imaginary axis, so every
    RMS over a band containing a resonance is infinite. It is reached as a limit
    (test_properties checks the transmissibilities tend to the closed system).
    """
    assert "inf = closed orifice" not in Design.__doc__
    assert "finite" in Design.__doc__
    for fn in (jaxsusp.rms, jaxsusp.natural_frequencies):
        with pytest.raises(ValueError, match=r"eps4.*\(0, inf\)"):
            fn(Design(0.15, 3.0, 0.2, math.inf))
    with pytest.raises(ValueError, match="eps4"):
        jaxsusp.transmissibility(Design(0.15, 3.0, 0.2, math.inf), R)
    assert np.isnan(U_JIT(Design(0.15, 3.0, 0.2, math.inf)))
    # Large but finite eps4 is a design: finite RMS that grow without bound as eps4 -> inf.
    u = jaxsusp.rms(Design(0.15, 3.0, 0.2, jnp.array([1e2, 1e4]))).U
    assert np.all(np.isfinite(u)) and u[1] > 10 * u[0]


# ------------------------------------------------------------ natural frequencies: the order


@pytest.mark.parametrize(
    "design", [GOOD, (0.15, 5.18, 0.2, 1.8), (0.15, 1.05, 0.2, 0.02), (0.5, 20.0, 1.0, 50.0)]
)
def test_natural_frequencies_documented_order(design):
    """Sorted by modulus, then imaginary part: each conjugate pair as (-i, +i), slow modes first."""
    z = np.asarray(jaxsusp.natural_frequencies(Design(*design)))
    mod = np.abs(z)
    assert np.all(np.diff(mod) >= -1e-12 * mod[1:]), z
    ties = np.isclose(mod[:-1], mod[1:], rtol=1e-12, atol=0)
    assert np.all(z.imag[1:][ties] > z.imag[:-1][ties]), z
    # The paper's car: one real (relaxation) pole, two pairs; the body pair before the wheel pair.
    ref = np.roots(_q_descending(*design))
    want = ref[np.lexsort((ref.imag, np.abs(ref)))]
    assert_close(z.real, want.real, rtol=1e-9, atol=1e-12, what="Re in order")
    assert_close(z.imag, want.imag, rtol=1e-9, atol=1e-12, what="Im in order")


def test_natural_frequencies_order_of_a_batch():
    z = np.asarray(jaxsusp.natural_frequencies(Design(0.15, jnp.array([1.5, 3.0, 9.0]), 0.2, 1.0)))
    assert z.shape == (3, 5)
    for row in z:
        assert np.all(np.diff(np.abs(row)) >= -1e-12 * np.abs(row[1:]))


def _q_descending(e1, e2, e3, e4):
    """Q of docs/model.md §4, descending powers (independent of the package)."""
    return [e1 * e3 * e4, e1 * e3 * e2, (1 + e1) * e3 * e4 + e4, (1 + e1) * e3 + e2, e4, 1.0]


# ------------------------------------------------------------ criteria: roads and Wk


@pytest.mark.parametrize("bad", [0.0, -0.1, float("nan"), float("inf")])
def test_road_psd(bad):
    with pytest.raises(ValueError, match=r"\bn\b"):
        criteria.road_psd("C", bad)
    _nan_then_finite(PSD_JIT(jnp.array([bad, 0.1])), "road_psd")


def test_road_class_is_checked_everywhere():
    for call in (
        lambda: criteria.road_psd("Z", 0.1),
        lambda: criteria.road_velocity_psd("Z", 20.0),
        lambda: criteria.road_response(CAR.design(1e6), CAR, "Z", 20.0),
        lambda: criteria.road_criterion("travel", CAR, "Z", 20.0),
        lambda: optimise.comfort_optimum(CAR, "Z", [20.0]),
    ):
        with pytest.raises(ValueError, match="road_class"):
            call()


@pytest.mark.parametrize("bad", [0.0, -5.0, float("nan"), float("inf")])
def test_road_velocity_psd(bad):
    with pytest.raises(ValueError, match="speed"):
        criteria.road_velocity_psd("C", bad)
    out = VELOCITY_PSD_JIT(jnp.array([bad, 20.0]))
    _nan_then_finite(out, "road_velocity_psd")


@pytest.mark.parametrize("bad", [0.0, -5.0, float("nan")])
def test_road_response_speed(bad):
    d = Design(*GOOD)
    with pytest.raises(ValueError, match="speed"):
        criteria.road_response(d, CAR, "C", bad)
    out = ROAD_JIT(_batched(0, GOOD[0]), jnp.array([bad, 20.0]))
    for field, x in out._asdict().items():
        _nan_then_finite(x, f"road_response.{field}")


@pytest.mark.parametrize("i, name, bad", BAD_FIELDS)
def test_road_response_design(i, name, bad):
    with pytest.raises(ValueError, match=name):
        criteria.road_response(_design_with(i, bad), CAR, "C", 20.0)
    out = ROAD_JIT(_batched(i, bad), jnp.array([20.0, 20.0]))
    for field, x in out._asdict().items():
        _nan_then_finite(x, f"road_response.{field}")


def test_road_response_needs_a_design():
    with pytest.raises(TypeError, match="Design"):
        criteria.road_response(ConventionalDesign(0.2, 0.3, 0.15), CAR, "C", 20.0)


# The deprecated random_road_response (car, R_F, ...) keeps its contract for one release.
@pytest.mark.filterwarnings("ignore::DeprecationWarning")
@pytest.mark.parametrize("bad", [0.0, -1e6, float("nan"), float("inf")])
def test_random_road_response_orifice(bad):
    for call in (
        lambda: criteria.road_response(CAR.design(2e6), CAR, "Z", 20.0),
        lambda: criteria.random_road_response(CAR, 1e6, "Z", 20.0),
    ):
        with pytest.raises(ValueError, match="road_class"):
            call()
    with pytest.raises(ValueError, match="R_F"):
        criteria.random_road_response(CAR, bad, "C", 20.0)
    out = RANDOM_ROAD_JIT(jnp.array([bad, 2e6]), jnp.array([20.0, 20.0]))
    for field, x in out._asdict().items():
        _nan_then_finite(x, f"random_road_response.{field}")


@pytest.mark.filterwarnings("ignore::DeprecationWarning")
def test_random_road_response_speed():
    with pytest.raises(ValueError, match="speed"):
        criteria.random_road_response(CAR, 2e6, "C", -1.0)
    out = RANDOM_ROAD_JIT(jnp.array([2e6, 2e6]), jnp.array([-1.0, 20.0]))
    _nan_then_finite(out.acc_wk_rms, "random_road_response.acc_wk_rms")


def test_road_criterion():
    with pytest.raises(ValueError, match="name"):
        criteria.road_criterion("comfort", CAR, "C", 20.0)
    with pytest.raises(ValueError, match="speed"):
        criteria.road_criterion("travel", CAR, "C", 0.0)
    with pytest.raises(ValueError, match="speed"):
        criteria.road_criterion("travel", CAR, "C", [10.0, 20.0])
    f = jax.jit(criteria.road_criterion("tyre_load", CAR, "C", 20.0))
    _nan_then_finite(f(_batched(1, 0.5)), "road_criterion design")
    g = jax.jit(lambda v: criteria.road_criterion("travel", CAR, "C", v)(CAR.design(2e6)))
    assert np.isnan(g(-1.0)) and np.isfinite(g(20.0))


@pytest.mark.parametrize("bad", [-1.0, float("nan"), float("inf")])
def test_wk_weighting(bad):
    with pytest.raises(ValueError, match=r"\bf\b"):
        criteria.wk_weighting(bad)
    _nan_then_finite(WK_JIT(jnp.array([bad, 6.3])), "wk_weighting")


def test_wk_weighting_at_zero_is_zero():
    assert float(criteria.wk_weighting(0.0)) == 0.0  # the band-limiting high-pass


# ------------------------------------------------------------ studies: comfort optimum


def test_comfort_optimum_arguments():
    with pytest.raises(ValueError, match="speed"):
        optimise.comfort_optimum(CAR, "C", [20.0, -1.0])
    with pytest.raises(ValueError, match="name"):
        optimise.comfort_optimum(CAR, "C", [20.0], criterion="comfort")
    for rng in [(1.0, 0.1), (0.0, 1.0), (1e-2, math.inf), (-1.0, 1.0)]:
        with pytest.raises(ValueError, match="eps4_range"):
            optimise.comfort_optimum(CAR, "C", [20.0], eps4_range=rng)
    with pytest.raises(ValueError, match="n_grid"):
        optimise.comfort_optimum(CAR, "C", [20.0], n_grid=2)
    with pytest.raises(ValueError, match="n_newton"):
        optimise.comfort_optimum(CAR, "C", [20.0], n_newton=-1)


def test_comfort_optimum_under_jit_is_nan_for_a_bad_speed():
    f = jax.jit(lambda v: optimise.comfort_optimum(CAR, "C", v, n_grid=9, n_newton=1))
    o = f(jnp.array([-1.0, 20.0]))
    for field in ("eps4", "R_F", "value"):
        _nan_then_finite(getattr(o, field), f"comfort_optimum.{field}")
    assert not bool(o.interior[0])


# ------------------------------------------------------------ model: hardware sizing


def test_hardware_arguments():
    with pytest.raises(ValueError, match="eps2"):
        jaxsusp.size_hardware(CAR, 0.9, 1.0)
    with pytest.raises(ValueError, match="eps2"):
        jaxsusp.size_hardware(CAR, 1e3, 1.0)
    with pytest.raises(ValueError, match="eps4"):
        jaxsusp.size_hardware(CAR, 2.0, 0.0)
    with pytest.raises(ValueError, match="eps4"):
        jaxsusp.size_hardware(CAR, 2.0, float("nan"))


@pytest.mark.parametrize(
    "fn, name", [(jaxsusp.orifice_resistance, "C"), (jaxsusp.conductance, "R_F")]
)
def test_orifice_resistance_and_conductance_arguments(fn, name):
    for bad in (0.0, -1.0, float("nan"), float("inf")):
        with pytest.raises(ValueError, match=rf"\b{name}\b"):
            fn(bad)
    for b in (0.0, 1.0, 1.5):
        with pytest.raises(ValueError, match="b_star"):
            fn(1e-8, b_star=b)


def test_orifice_resistance_round_trip_and_example():
    assert round(float(jaxsusp.orifice_resistance(5e-9))) == 8000000
    assert_close(jaxsusp.conductance(jaxsusp.orifice_resistance(5e-9)), 5e-9, rtol=1e-15)


def test_orifice_conversions_under_jit_are_nan():
    x = jnp.array([-1.0, 5e-9])
    _nan_then_finite(jax.jit(jaxsusp.orifice_resistance)(x), "orifice_resistance")
    _nan_then_finite(jax.jit(jaxsusp.conductance)(jnp.array([-1.0, 8e6])), "conductance")


@pytest.mark.xfail(
    reason="size_hardware() is an eager NumPy sizing function (it raises ValueError, never traces)",
    strict=True,
)
def test_hardware_under_jit_is_nan():
    hw = jax.jit(lambda e4: jaxsusp.size_hardware(CAR, 2.0, e4))(jnp.array([-1.0, 1.0]))
    _nan_then_finite(hw.R_F, "hardware.R_F")
