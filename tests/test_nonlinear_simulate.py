"""Tests of jaxsusp.nonlinear against invariants, the linear model and SciPy's solve_ivp."""

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import pytest
from nonlinear_reference import (
    assert_trajectory_matches,
    radau_trajectory,
    ref_constants,
    ref_flow,
    ref_rhs,
)
from tolerance import assert_close

import jaxsusp
from jaxsusp import _jit
from jaxsusp import nonlinear as nl

CAR = jaxsusp.QuarterCar()
# Save times of the time-history checks: one number for all (up to 64 they are padded
# to 64), so the checks of one road kind share one compiled simulation program.
_N_SAVE = 61


# ----------------------------------------------------------------- orifice and inputs


@pytest.mark.parametrize(
    "kwargs",
    [dict(C=0.0), dict(C=-1e-9), dict(C=5e-9, b=0.0), dict(C=5e-9, b=1.0), dict(C=5e-9, a=0.2)]
    + [dict(C=5e-9, a=1.0), dict(C=jnp.array([5e-9, -1.0]))],
)
def test_orifice_rejects_out_of_range(kwargs):
    with pytest.raises(ValueError):
        nl.Orifice(**kwargs)


def test_inputs_rejected():
    o = nl.Orifice(5e-9)
    with pytest.raises(ValueError, match="frequency"):
        nl.harmonic(1e-3, 0.0)
    with pytest.raises(ValueError, match="rise_time"):
        nl.step(0.01, -1.0)
    with pytest.raises(ValueError, match="t1"):
        nl.simulate(CAR, o, nl.step(0.01), 0.0)
    with pytest.raises(ValueError, match="amplitude"):
        nl.frequency_response(CAR, o, 0.0, [1.0])


def test_flow_matches_reference_and_is_odd():
    k = ref_constants()
    o = nl.Orifice(5e-9)
    P_0 = k["P_0"]
    ratios = np.array([0.05, 0.3, 0.5, 0.9, 0.99, 0.999, 0.9995, 1.0])
    P_2 = P_0 * ratios
    G = np.asarray(nl.iso6358_flow(P_0, P_2, o))
    ref = np.array([ref_flow(P_0, p, 5e-9, 0.3, 0.999, k) for p in P_2])
    assert_close(G, ref, rtol=1e-13, atol=1e-20, what="G vs reference")
    back = np.asarray(nl.iso6358_flow(P_2, P_0, o))
    assert_close(back, -G, rtol=0.0, atol=0.0, what="oddness in P_1 - P_2")


@pytest.mark.parametrize("edge", ["b", "a"])
def test_flow_continuous_at_branch_points(edge):
    o = nl.Orifice(5e-9)
    x0 = 0.3 if edge == "b" else 0.999
    P_U = 3.0e5
    d = 1e-10
    lo, hi = nl.iso6358_flow(P_U, P_U * (x0 - d), o), nl.iso6358_flow(P_U, P_U * (x0 + d), o)
    at = nl.iso6358_flow(P_U, P_U * x0, o)
    # slopes are at most ~60 G per unit x, so a jump would show far above 1e-7 G
    assert_close(lo, at, rtol=1e-7, what=f"G just below {edge}")
    assert_close(hi, at, rtol=1e-7, what=f"G just above {edge}")


def test_resistances():
    o = nl.Orifice(jnp.array([5e-9, 80e-9]))
    assert_close(nl.secant_resistance(CAR, o), [8e6, 0.5e6], rtol=1e-12, what="eq. 21")
    phi_a = np.sqrt(1 - (0.699 / 0.7) ** 2)
    expected = 0.001 / (np.array([5e-9, 80e-9]) * 1.185 * phi_a)
    assert_close(nl.tangent_resistance(CAR, o), expected, rtol=1e-12, what="tangent R_F")
    # the describing resistance tends to the tangent one at small amplitude
    R = nl.describing_resistance(CAR, nl.Orifice(5e-9), 1e-7, 2.0)
    assert_close(R, expected[0], rtol=1e-6, what="describing R_F, small amplitude")


def test_linear_model_matches_dimensionless_transmissibility():
    f = np.array([0.1, 0.5, 1.0, 2.2, 5.0, 8.0, 20.0])
    for R_F in (8e6, 0.5e6):
        lin = nl.linear_frequency_response(CAR, R_F, f)
        t = jaxsusp.transmissibility(CAR.design(R_F), 2 * np.pi * f / float(CAR.omega_s))
        assert_close(lin.z_s, t.mu, rtol=1e-12, what="|Zs/Z|")
        assert_close(lin.z_u, t.mu_u, rtol=1e-12, what="|Zu/Z|")
        assert_close(lin.travel, t.eta, rtol=1e-12, what="travel")
        assert_close(lin.tyre_force, t.tau, rtol=1e-12, what="tyre force")


# ----------------------------------------------------------------- physics checks


def test_rest_stays_at_rest():
    sim = nl.simulate(CAR, nl.Orifice(5e-9), nl.harmonic(0.0, 1.0), 10.0, n_save=_N_SAVE)
    assert bool(sim.ok)
    for name in ("z_s", "z_u"):
        assert_close(getattr(sim, name), 0.0, rtol=0.0, atol=1e-9, what=name + " (m)")
    for name in ("v_s", "v_u", "acceleration", "tyre_force"):
        assert_close(getattr(sim, name), 0.0, rtol=0.0, atol=1e-9, what=name)
    for name in ("P_1", "P_2"):
        assert_close(getattr(sim, name) / CAR.P_0, 1.0, rtol=0.0, atol=1e-9, what=name + "/P_0")


def test_air_mass_conserved_and_failures_flagged():
    # one batch: a normal step, a big one, and one violent enough to collapse the spring area
    heights = jnp.array([0.01, 0.08, 1.0])
    sim = nl.simulate(CAR, nl.Orifice(80e-9), nl.step(heights, 0.02), 2.0, n_save=_N_SAVE)
    assert sim.ok.tolist() == [True, True, False]
    assert sim.physical.tolist() == [True, True, False]
    assert bool((sim.result == diffrax.RESULTS.event_occurred)[2])
    M = np.asarray(sim.air_mass[:2])
    assert_close(M, M[:, :1], rtol=1e-9, what="air mass m_1 + m_2")
    assert np.abs(np.asarray(sim.z_s[1])).max() > 0.05  # the big one really moved


def test_max_steps_failure_is_reported_not_raised():
    sim = nl.simulate(CAR, nl.Orifice(5e-9), nl.harmonic(2e-3, 2.0), 2.0, n_save=5, max_steps=10)
    assert not bool(sim.ok)
    assert bool(sim.result == diffrax.RESULTS.max_steps_reached)


@pytest.mark.parametrize("case", ["harmonic", "step"])
def test_trajectory_matches_solve_ivp(case):
    k = ref_constants()
    if case == "harmonic":
        C, road, t1 = 5e-9, nl.harmonic(2e-3, 1.5), 2.0

        def z(t):
            return 2e-3 * np.sin(2 * np.pi * 1.5 * t)
    else:
        C, road, t1 = 80e-9, nl.step(0.02, 0.05), 1.5

        def z(t):
            s = min(max(t / 0.05, 0.0), 1.0)
            return 0.02 * s**3 * (10 - 15 * s + 6 * s**2)

    ts = np.linspace(0.0, t1, _N_SAVE)
    sim = nl.simulate(CAR, nl.Orifice(C), road, t1, ts, rtol=1e-11, atol=1e-11)
    assert bool(sim.ok)
    ref = radau_trajectory(ref_rhs, t1, ts, k["P_0"], (C, z, k))
    assert_trajectory_matches(sim, ref, k["P_0"], rtol=1e-6)


def test_frequency_response_small_amplitude_is_linear():
    """10 µm: nonlinear = linear with the tangent resistance to 0.5 %; 2 mm: it is not."""
    f = np.array([0.5, 1.0, 1.5, 2.2, 3.0, 4.0, 6.0, 8.0])
    o = nl.Orifice(5e-9)
    Z = jnp.array([1e-5, 2e-3])[:, None]
    fr = nl.frequency_response(CAR, o, Z, f, rtol=1e-9, atol=1e-9, max_periods=300)
    assert bool(jnp.all(fr.ok)), (fr.converged, fr.periods)
    lin = nl.linear_frequency_response(CAR, nl.tangent_resistance(CAR, o), f)
    for name in ("z_s", "z_u", "travel", "tyre_force"):
        assert_close(getattr(fr, name)[0], getattr(lin, name), rtol=5e-3, what=name + " 10 µm")
    assert_close(fr.phase_z_s[0], lin.phase_z_s, rtol=0.0, atol=5e-3, what="phase z_s (rad)")
    # at 2 mm the tangent linearisation is far off near resonance (>10 %), the
    # describing-function linearisation is close (<3 %)
    assert np.max(np.abs(fr.z_s[1] / lin.z_s - 1)) > 0.1
    R_df = nl.describing_resistance(CAR, o, 2e-3, f)
    df = nl.linear_frequency_response(CAR, R_df, f)
    assert_close(fr.z_s[1], df.z_s, rtol=3e-2, what="2 mm vs describing-function linear")


def test_step_response_batched_over_orifices():
    o = nl.Orifice(jnp.array([5e-9, 80e-9]))
    ts = np.linspace(0.0, 3.0, _N_SAVE)
    r = nl.simulate_step(CAR, o, 0.01, 3.0, ts)
    assert r.z_s.shape == (2, _N_SAVE) and bool(jnp.all(r.ok))
    # both overshoot the new road height, as an underdamped 2-DOF system must
    assert bool(jnp.all(r.z_s.max(axis=1) > 0.01))
    assert_close(r.holding_force[:, 0], CAR.k_t * 0.01, rtol=1e-12, what="tyre force at t=0")


@pytest.mark.slow
def test_kvaerno5_agrees_with_default_solver():
    o = nl.Orifice(5e-9)
    ts = np.linspace(0.0, 2.0, 21)
    a = nl.simulate(CAR, o, nl.harmonic(2e-3, 1.5), 2.0, ts)
    b = nl.simulate(CAR, o, nl.harmonic(2e-3, 1.5), 2.0, ts, solver=diffrax.Kvaerno5())
    assert_close(b.z_s, a.z_s, rtol=1e-7, atol=1e-12, what="Kvaerno5 vs Dopri8")


def test_chunks_cover_every_case_once_in_bucket_sizes():
    for m in (1, 3, 4, 5, 17, 40, 64, 65, 130, 256):
        order = np.arange(m)[::-1]
        chunks = _jit.chunks(order)
        widths = {w for w in _jit.BATCH_WIDTHS if _jit.PERIODIC_LEAST <= w <= _jit.CHUNK}
        assert all(len(idx) in widths and 1 <= k <= len(idx) for idx, k in chunks)
        real = np.concatenate([idx[:k] for idx, k in chunks])
        assert real.tolist() == order.tolist()
        assert all(set(idx[k:]) <= set(idx[:k]) for idx, k in chunks)  # padding repeats a case


@pytest.mark.slow
def test_frequency_response_independent_of_batching():
    """Dropping converged cases and chunking: each case's result as if it were solved alone.

    Cases converge after different numbers of periods, so the batch is regrouped between calls.
    Against the case-by-case runs the result is bit for bit. Against one compiled
    while loop over the whole batch (the path used under jit) the periods agree and
    the amplitudes agree to the integration error: a differently compiled program
    takes different step-size decisions in the last bits.
    """
    o = nl.Orifice(jnp.array([5e-9, 80e-9])[:, None])
    f = jnp.array([1.0, 1.5, 2.2])
    kw = dict(method="integrate", tol=1e-4, rtol=1e-9, atol=1e-9, max_periods=300)
    fr = nl.frequency_response(CAR, o, 2e-3, f, **kw)
    assert fr.z_s.shape == (2, 3) and bool(jnp.all(fr.ok))
    assert len(set(np.asarray(fr.periods).ravel().tolist())) > 3
    for i in range(2):
        for j in range(3):
            one = nl.frequency_response(CAR, nl.Orifice(o.C[i, 0]), 2e-3, f[j], **kw)
            for name in fr._fields:
                got = getattr(fr, name)
                got, want = (
                    (np.asarray(got == one.result), True)
                    if name == "result"
                    else (got, getattr(one, name))
                )
                assert_close(got[i, j], want, rtol=0.0, atol=0.0, what=f"{name} [{i}, {j}]")
    # traced inputs take the one-loop path
    ref = jax.jit(lambda C, f: nl.frequency_response(CAR, nl.Orifice(C), 2e-3, f, **kw))(o.C, f)
    assert bool(jnp.all(ref.ok))
    assert np.asarray(ref.periods).tolist() == np.asarray(fr.periods).tolist()
    for name in ("z_s", "z_u", "travel", "tyre_force"):
        assert_close(getattr(fr, name), getattr(ref, name), rtol=1e-6, what=name + " vs one loop")
