"""jaxsusp.nonlinear: the ISO 6358 flow and linearisations away from the defaults,
conservation checked from pressures alone, and the invalid-input contract
(an eager ValueError naming the parameter; NaN, never a finite value, under jit)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from nonlinear_reference import ref_constants, ref_flow, ref_rhs
from scipy.integrate import solve_ivp
from tolerance import assert_close

import jaxsusp
from jaxsusp import nonlinear as nl

CAR = jaxsusp.QuarterCar()


# The simulation programs of tests/test_nonlinear_simulate.py (host callbacks: not shared on disk).
pytestmark = pytest.mark.xdist_group("tests/test_nonlinear_simulate.py")

# ----------------------------------------------------------------- flow and linearisations


@pytest.mark.parametrize("P_U", [1.3e5, 4.0e5, 9.0e5])
@pytest.mark.parametrize("T_0", [253.15, 293.15, 333.15])
def test_flow_away_from_rest_pressure_every_branch_both_directions(P_U, T_0):
    """P_U != P_0, so T_U != T_0; ratios on the choked, subsonic and laminar branches."""
    k = ref_constants()
    k["T_0"] = T_0
    o = nl.Orifice(7e-9, b=0.25, a=0.995)
    ratios = np.array([0.02, 0.25, 0.4, 0.7, 0.95, 0.995, 0.998, 0.99999])
    branches = {"choked": ratios <= 0.25, "subsonic": (ratios > 0.25) & (ratios <= 0.995)}
    branches["laminar"] = ratios > 0.995
    assert all(b.sum() >= 2 for b in branches.values())
    P_D = P_U * ratios
    fwd = np.asarray(nl.iso6358_flow(P_U, P_D, o, T_0, k["P_0"]))
    back = np.asarray(nl.iso6358_flow(P_D, P_U, o, T_0, k["P_0"]))
    ref = np.array([ref_flow(P_U, p, 7e-9, 0.25, 0.995, k) for p in P_D])
    ref_back = np.array([ref_flow(p, P_U, 7e-9, 0.25, 0.995, k) for p in P_D])
    assert np.all(ref > 0) and np.all(ref_back < 0)
    for name, sel in branches.items():
        # the reference's 1 - x loses digits as x -> 1 (eps / (1 - x) ~ 2e-11)
        rtol = 1e-10 if name == "laminar" else 1e-12
        assert_close(fwd[sel], ref[sel], rtol=rtol, what=f"G spring -> reservoir, {name}")
        assert_close(back[sel], ref_back[sel], rtol=rtol, what=f"G reservoir -> spring, {name}")


def test_flow_upstream_temperature_enters():
    """With P_U = 2 P_0 the flow scales by sqrt(T_0 / T_U) = (P_0/P_U)^((n-1)/(2n))."""
    o = nl.Orifice(5e-9)
    P_0 = float(CAR.P_0)
    hot = nl.iso6358_flow(2 * P_0, 0.1 * P_0, o, 293.15, P_0)
    iso = nl.iso6358_flow(2 * P_0, 0.1 * P_0, o, 293.15, P_0, n=1.0)
    assert_close(hot / iso, 0.5 ** (0.4 / 2.8), rtol=1e-13, what="T_U factor")


@pytest.mark.parametrize("T_0", [253.15, 333.15])
def test_tangent_resistance_at_other_temperatures(T_0):
    """1 / (dG/dΔP at P_1 = P_2 = P_0) by central differences of the reference flow."""
    car = jaxsusp.QuarterCar(T_0=T_0)
    k = ref_constants()
    k["T_0"] = T_0
    o = nl.Orifice(12e-9)
    P_0, d = k["P_0"], 20.0  # inside the laminar branch (|x - 1| < 1e-3)

    def secant(d):  # T_U moves with P_U = P_0 + d: O(d) error, removed by extrapolation
        return ref_flow(P_0 + d, P_0 - d, 12e-9, 0.3, 0.999, k) / (2 * d)

    slope = 2 * secant(d) - secant(2 * d)
    assert_close(nl.tangent_resistance(car, o), 1 / slope, rtol=1e-9, what="tangent R_F")
    phi_a = np.sqrt(1 - (0.699 / 0.7) ** 2)
    want = 0.001 / (12e-9 * 1.185 * np.sqrt(293.15 / T_0) * phi_a)
    assert_close(nl.tangent_resistance(car, o), want, rtol=1e-12, what="closed form")
    R = nl.describing_resistance(car, o, 1e-7, 2.0)
    assert_close(R, want, rtol=1e-6, what="describing R_F, small amplitude")


def _ref_mass(k, z_s, z_u, P_1, P_2):
    """m_1 + m_2 from pressures and volumes, the ideal-gas polytrope, written out here."""
    rho0 = k["P_0"] / (k["R"] * k["T_0"])
    V_1 = k["V_10"] + k["v"] * (z_s - z_u)
    n = k["n"]
    return rho0 * ((P_1 / k["P_0"]) ** (1 / n) * V_1 + (P_2 / k["P_0"]) ** (1 / n) * k["V_20"])


def test_air_mass_conserved_from_pressure_histories():
    """A large step (choked flow at times): the package's P_1, P_2 history against a
    pressure-form solve_ivp reference (which conserves nothing by construction); the
    mass computed here from either history is constant."""
    k = ref_constants()
    C, H, tr, t1 = 80e-9, 0.06, 0.02, 1.0

    def z(t):
        s = min(max(t / tr, 0.0), 1.0)
        return H * s**3 * (10 - 15 * s + 6 * s**2)

    ts = np.linspace(0.0, t1, 41)
    sim = nl.simulate(CAR, nl.Orifice(C), nl.step(H, tr), t1, ts, rtol=1e-11, atol=1e-11)
    ref = solve_ivp(
        ref_rhs,
        (0.0, t1),
        [0, 0, 0, 0, k["P_0"], k["P_0"]],
        method="DOP853",
        t_eval=ts,
        rtol=1e-12,
        atol=[1e-14, 1e-13, 1e-14, 1e-13, 1e-6, 1e-6],
        args=(C, z, k),
    )
    assert ref.success and bool(sim.ok)
    P_1, P_2 = np.asarray(sim.P_1), np.asarray(sim.P_2)
    x = ref_flow(P_1.max(), P_2[np.argmax(P_1)], C, 0.3, 0.999, k)
    assert x != 0 and P_2[np.argmax(P_1)] / P_1.max() < 0.95  # well off the laminar branch
    for i, got in [(4, P_1), (5, P_2)]:
        r = ref.y[i] - k["P_0"]
        assert_close(got - k["P_0"], r, rtol=1e-7, atol=1e-7 * np.abs(r).max(), what=f"P_{i - 3}")
    M_ref = _ref_mass(k, *ref.y[[0, 2, 4, 5]])
    M_pkg = _ref_mass(k, np.asarray(sim.z_s), np.asarray(sim.z_u), P_1, P_2)
    assert_close(M_ref, M_ref[0], rtol=1e-9, what="air mass of the reference history")
    assert_close(M_pkg, M_ref[0], rtol=1e-10, what="air mass of the package's history")


# ----------------------------------------------------------------- orifice construction


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(C=0.0), r"C \(sonic conductance, m³/\(s Pa\)\).*\(0, inf\)"),
        (dict(C=np.nan), r"C \(sonic conductance"),
        (dict(C=5e-9, b=1.0), r"b \(critical pressure ratio, dimensionless\).*\(0, 1\)"),
        (dict(C=5e-9, b=0.3, a=0.2), r"a \(laminar pressure ratio, dimensionless\).*\(b, 1\)"),
        (dict(C=jnp.array([5e-9, -1.0])), r"C \(sonic"),
    ],
)
def test_orifice_message_names_parameter_unit_and_range(kwargs, match):
    with pytest.raises(ValueError, match=match):
        nl.Orifice(**kwargs)


# ----------------------------------------------------------------- invalid inputs: eager


def test_eager_errors_name_the_parameter():
    o = nl.Orifice(5e-9)
    cases = [
        ("P_1", lambda: nl.iso6358_flow(-1.0, 1e5, o)),
        ("P_2", lambda: nl.iso6358_flow(1e5, np.nan, o)),
        ("T_0", lambda: nl.iso6358_flow(1e5, 1e5, o, T_0=0.0)),
        ("n", lambda: nl.iso6358_flow(1e5, 1e5, o, n=0.5)),
        ("R_F", lambda: nl.linear_frequency_response(CAR, 0.0, [1.0])),
        ("frequencies", lambda: nl.linear_frequency_response(CAR, 8e6, [1.0, -1.0])),
        ("amplitude", lambda: nl.describing_resistance(CAR, o, -1e-3, 1.0)),
        ("frequency", lambda: nl.describing_resistance(CAR, o, 1e-3, 0.0)),
        ("tol", lambda: nl.frequency_response(CAR, o, 1e-3, [1.0], tol=0.0)),
        ("tol", lambda: nl.frequency_response(CAR, o, 1e-3, [1.0], tol=np.nan)),
        ("max_periods", lambda: nl.frequency_response(CAR, o, 1e-3, [1.0], max_periods=1)),
        ("max_periods", lambda: nl.frequency_response(CAR, o, 1e-3, [1.0], max_periods=2.5)),
        ("start", lambda: nl.frequency_response(CAR, o, 1e-3, [1.0], start="steady")),
        ("frequencies", lambda: nl.frequency_response(CAR, o, 1e-3, [1.0, 0.0])),
        ("amplitude", lambda: nl.frequency_response(CAR, o, np.inf, [1.0])),
        ("ts", lambda: nl.simulate(CAR, o, nl.step(0.01), 1.0, [0.0, 0.5, 0.2])),
        ("ts", lambda: nl.simulate(CAR, o, nl.step(0.01), 1.0, [0.0, 2.0])),
        ("ts", lambda: nl.simulate(CAR, o, nl.step(0.01), 1.0, [-0.1, 0.5])),
        ("rtol", lambda: nl.simulate(CAR, o, nl.step(0.01), 1.0, rtol=0.0)),
        ("atol", lambda: nl.simulate(CAR, o, nl.step(0.01), 1.0, atol=-1e-9)),
        ("max_steps", lambda: nl.simulate(CAR, o, nl.step(0.01), 1.0, max_steps=0)),
    ]
    for name, call in cases:
        with pytest.raises(ValueError, match=name):
            call()


# ----------------------------------------------------------------- invalid inputs: NaN under jit


def _all_nan(tree):
    leaves = [np.asarray(x) for x in jax.tree_util.tree_leaves(tree)]
    floats = [x for x in leaves if np.issubdtype(x.dtype, np.floating)]
    return bool(floats) and all(np.all(np.isnan(x)) for x in floats)


def _all_finite(tree):
    leaves = [np.asarray(x) for x in jax.tree_util.tree_leaves(tree)]
    return all(np.all(np.isfinite(x)) for x in leaves if np.issubdtype(x.dtype, np.floating))


def test_flow_and_linearisations_nan_under_jit():
    o = nl.Orifice(5e-9)
    flow = jax.jit(lambda P_1, C: nl.iso6358_flow(P_1, 1e5, nl.Orifice(C)))
    assert np.isfinite(flow(3e5, 5e-9))
    assert np.isnan(flow(-3e5, 5e-9)) and np.isnan(flow(3e5, -5e-9))
    lin = jax.jit(lambda R, f: nl.linear_frequency_response(CAR, R, f))
    assert _all_finite(lin(8e6, jnp.array([1.0])))
    assert _all_nan(lin(-8e6, jnp.array([1.0]))) and _all_nan(lin(8e6, jnp.array([-1.0])))
    desc = jax.jit(lambda Z, f: nl.describing_resistance(CAR, o, Z, f))
    assert np.isfinite(desc(1e-3, 1.0))
    assert np.isnan(desc(-1e-3, 1.0)) and np.isnan(desc(1e-3, 0.0))
    tan = jax.jit(lambda b: nl.tangent_resistance(CAR, nl.Orifice(5e-9, b=b)))
    assert np.isfinite(tan(0.3)) and np.isnan(tan(1.5))


def test_simulate_nan_under_jit():
    o = nl.Orifice(5e-9)
    run = jax.jit(lambda ts, r: nl.simulate(CAR, o, nl.step(0.01), 0.2, ts, rtol=r, atol=1e-8))
    good = run(jnp.linspace(0.0, 0.2, 5), 1e-8)
    assert _all_finite(good) and bool(good.ok)
    for ts, r in [(jnp.array([0.0, 0.1, 0.05, 0.15, 0.2]), 1e-8), (jnp.linspace(0, 0.3, 5), 1e-8)]:
        bad = run(ts, r)
        assert np.all(np.isnan(np.asarray(bad.z_s))) and not bool(bad.ok)
    bad = run(jnp.linspace(0.0, 0.2, 5), -1e-8)
    assert np.all(np.isnan(np.asarray(bad.z_s))) and not bool(bad.ok)


def test_frequency_response_nan_under_jit():
    o = nl.Orifice(5e-9)
    kw = dict(rtol=1e-7, atol=1e-7, max_periods=3)

    @jax.jit
    def run(f, tol, max_periods):
        return nl.frequency_response(CAR, o, 1e-3, f, tol=tol, **{**kw, "max_periods": max_periods})

    good = run(jnp.array([1.0, 2.0]), 1e-2, 3)
    assert np.all(np.isfinite(np.asarray(good.z_s)))
    bad = run(jnp.array([1.0, -2.0]), 1e-2, 3)
    assert np.isfinite(bad.z_s[0]) and np.isnan(bad.z_s[1]) and not bool(bad.ok[1])
    for tol, m in [(-1e-2, 3), (1e-2, 1)]:
        bad = run(jnp.array([1.0, 2.0]), tol, m)
        assert np.all(np.isnan(np.asarray(bad.z_s))) and not np.any(np.asarray(bad.ok))
