"""simulate_road against an independent Monte-Carlo written here in NumPy and SciPy.

The reference shares no code with jaxsusp (it reads only the car's parameters):

- roads: random-phase harmonic superposition of ISO 8608 ``Gd(n) = Gd(n0) (n / n0)^-2``
  (temporal PSD ``Gd(n0) n0² V f^-2`` at speed V), frequencies jittered inside
  log-spaced bins from F_LO to F_HI; above F_HI the wheel no longer follows the road,
  so the missing tyre-force variance ``k_t² Gd(n0) n0² V / F_HI`` is added;
- the car: docs/model.md §7 in pressure form (states z_s, v_s, z_u, v_u, P_1, P_2), the
  linear area and volume laws and the ISO 6358 orifice, written again from the text;
- fixed-step classical RK4;
- the ISO 2631-1 Wk weighting from its analog sections (ISO 2631-1 Annex A), discretised
  by SciPy's bilinear transform and applied with ``scipy.signal.lfilter``.

Each side's mean squares are per-path averages over [burn_in, duration]; the two
estimates agree within 3 combined standard errors.
"""

import math

import jax
import numpy as np
import pytest
from scipy import signal

import jaxsusp
from jaxsusp.nonlinear import Orifice, simulate_road

CAR = jaxsusp.QuarterCar.paper_table1()
# The car's parameters as plain floats (NumPy arithmetic, no JAX dispatch).
_NAMES = "P_A g n R T_0 rho_ANR T_ANR A_0 alpha v V_10 V_20 m_s m_u k_t".split()
P = type("P", (), {k: float(getattr(CAR, k)) for k in _NAMES})
GD_B = 64e-6  # ISO 8608 class B, Gd(n0) in m³
N0 = 0.1
F_LO, F_HI = 0.05, 100.0
FIELDS = ("acc_rms", "acc_wk_rms", "travel_rms", "tyre_force_rms")


def _road(rng, speed, n_harm, ts):
    """Heights (times,) of a random-phase harmonic road."""
    edges = np.geomspace(F_LO, F_HI, n_harm + 1)
    f = edges[:-1] + rng.random(n_harm) * np.diff(edges)
    gd_t = GD_B * N0**2 * speed / f**2  # one-sided temporal PSD, m²/Hz
    amp = np.sqrt(2.0 * gd_t * np.diff(edges))
    phase = rng.uniform(0.0, 2.0 * np.pi, n_harm)
    arg = 2.0 * np.pi * np.outer(ts, f) + phase
    return np.sin(arg) @ amp


def _phi(x, b, a):
    sub = np.sqrt(np.clip(1.0 - ((x - b) / (1.0 - b)) ** 2, 0.0, None))
    lam = math.sqrt(1.0 - ((a - b) / (1.0 - b)) ** 2) * (1.0 - x) / (1.0 - a)
    return np.where(x <= b, 1.0, np.where(x <= a, sub, lam))


def _stop_force(x, stops):
    """Progressive end stops (bump, rebound, k, length): force on the sprung mass, N, up."""
    if stops is None:
        return 0.0
    bump, rebound, k, length = stops
    e_b = np.maximum(-x - bump, 0.0)
    e_r = np.maximum(x - rebound, 0.0)
    return k * (e_b**2 - e_r**2) / length


def _rhs(y, z, C, b=0.3, a=0.999, stops=None):
    c = P
    z_s, v_s, z_u, v_u, p1, p2 = y
    P_0 = c.P_A + c.m_s * c.g / c.A_0
    x = z_s - z_u
    F_stop = _stop_force(x, stops)
    V_1 = c.V_10 + c.v * x
    A = c.A_0 + c.alpha * x
    F_as = (p1 - c.P_A) * A
    p_u, p_d = np.maximum(p1, p2), np.minimum(p1, p2)
    T_U = c.T_0 * (p_u / P_0) ** ((c.n - 1.0) / c.n)
    G = np.sign(p1 - p2) * C * p_u * c.rho_ANR * np.sqrt(c.T_ANR / T_U) * _phi(p_d / p_u, b, a)
    dV = c.v * (v_s - v_u)
    k = (c.n - 1.0) / c.n
    return np.stack(
        [
            v_s,
            (F_as + F_stop) / c.m_s - c.g,
            v_u,
            (-F_as - F_stop - c.m_u * c.g + c.k_t * (z - z_u) + (c.m_s + c.m_u) * c.g) / c.m_u,
            -(c.n * c.R * c.T_0 / V_1) * (p1 / P_0) ** k * G - c.n * p1 / V_1 * dV,
            (c.n * c.R * c.T_0 / c.V_20) * (p2 / P_0) ** k * G,
        ]
    )


def _wk_filter(dt):
    """ISO 2631-1 Wk (Annex A, gain 1) as digital second-order sections, bilinear transform."""
    w = {
        k: 2.0 * np.pi * f
        for k, f in dict(f1=0.4, f2=100.0, f3=12.5, f4=12.5, f5=2.37, f6=3.35).items()
    }
    q = 1.0 / math.sqrt(2.0)
    sections = [
        ([1.0, 0.0, 0.0], [1.0, w["f1"] / q, w["f1"] ** 2]),  # high-pass
        ([0.0, 0.0, w["f2"] ** 2], [1.0, w["f2"] / q, w["f2"] ** 2]),  # low-pass
        ([0.0, w["f4"] ** 2 / w["f3"], w["f4"] ** 2], [1.0, w["f4"] / 0.63, w["f4"] ** 2]),
        ([1.0, w["f5"] / 0.91, w["f5"] ** 2], [1.0, w["f6"] / 0.91, w["f6"] ** 2]),  # step
    ]
    sos = []
    for num, den in sections:
        b, a = signal.bilinear(num, den, fs=1.0 / dt)
        sos.append(np.concatenate([np.pad(b, (3 - len(b), 0)), a]))
    return np.array(sos)


def reference(C, speed, n_paths, duration, burn_in, dt=1e-3, n_harm=300, seed=0, stops=None):
    """Per-path mean squares (paths, 4) of a_s, a_w, travel and tyre force; with ``stops``
    = (bump, rebound, k_stop, length) progressive end stops (then also the per-path
    fraction of the window on a stop, (paths,))."""
    rng = np.random.default_rng(seed)
    n = int(round(duration / dt))
    t_half = dt * np.arange(2 * n + 1) / 2.0  # steps and midpoints
    roads = np.stack([_road(rng, speed, n_harm, t_half) for _ in range(n_paths)])
    P_0 = P.P_A + P.m_s * P.g / P.A_0
    y = np.zeros((6, n_paths))
    y[4:] = P_0
    out = np.empty((4, n_paths, n))
    for i in range(n):
        z0, zm, z1 = roads[:, 2 * i], roads[:, 2 * i + 1], roads[:, 2 * i + 2]
        k1 = _rhs(y, z0, C, stops=stops)
        out[0, :, i] = k1[1]
        out[2, :, i] = y[0] - y[2]
        out[3, :, i] = P.k_t * (z0 - y[2])
        k2 = _rhs(y + 0.5 * dt * k1, zm, C, stops=stops)
        k3 = _rhs(y + 0.5 * dt * k2, zm, C, stops=stops)
        k4 = _rhs(y + dt * k3, z1, C, stops=stops)
        y = y + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    out[1] = signal.sosfilt(_wk_filter(dt), out[0], axis=-1)
    keep = slice(int(round(burn_in / dt)), n)
    ms = np.mean(out[:, :, keep] ** 2, axis=-1).T
    ms[:, 3] += P.k_t**2 * GD_B * N0**2 * speed / F_HI
    if stops is None:
        return ms
    on_stop = np.mean(_stop_force(out[2, :, keep], stops) != 0.0, axis=-1)
    return ms, on_stop


def _agree(r, ms, n_sigma=3.0):
    n = ms.shape[0]
    for j, f in enumerate(FIELDS):
        ref_ms, ref_se = ms[:, j].mean(), ms[:, j].std(ddof=1) / math.sqrt(n)
        val, se = float(getattr(r, f)), float(getattr(r, f + "_se"))
        sde_ms, sde_se = val**2, 2.0 * val * se
        z = (sde_ms - ref_ms) / math.hypot(sde_se, ref_se)
        assert abs(z) < n_sigma, (f, math.sqrt(ref_ms), val, z)


def test_the_wk_reference_is_iso_2631():
    # ISO 2631-1 Table 3, Wk (x 1000): 418 at 0.5 Hz, 482 at 1 Hz, 1039 at 5 Hz, 768 at 16 Hz
    f = np.array([0.5, 1.0, 5.0, 16.0])
    _, hw = signal.sosfreqz(_wk_filter(1e-3), worN=2.0 * np.pi * f * 1e-3)
    np.testing.assert_allclose(np.abs(hw), [0.418, 0.482, 1.039, 0.768], rtol=0.02)


def test_nonlinear_regime_agrees_with_the_numpy_monte_carlo():
    # class B at 20 m/s, C = 3e-8: the turbulent orifice (a_w about 1.6x the tangent model)
    C, speed, dur, burn = 3e-8, 20.0, 8.0, 2.0
    ms = reference(C, speed, n_paths=8, duration=dur, burn_in=burn)
    r = simulate_road(
        CAR, Orifice(C), "B", speed, duration=dur, n_paths=16, burn_in=burn, key=jax.random.key(3)
    )
    assert int(r.status) == jaxsusp.Status.OK
    _agree(r, ms)


@pytest.mark.slow
def test_nonlinear_regime_agrees_with_many_paths():
    C, speed, dur, burn = 3e-8, 20.0, 22.0, 2.0
    ms = reference(C, speed, n_paths=32, duration=dur, burn_in=burn, seed=1)
    r = simulate_road(
        CAR, Orifice(C), "B", speed, duration=dur, n_paths=64, burn_in=burn, key=jax.random.key(4)
    )
    _agree(r, ms)
    for f in FIELDS:  # tight enough to mean something
        assert float(getattr(r, f + "_se")) < 0.02 * float(getattr(r, f))


@pytest.mark.slow
def test_the_verification_step_with_end_stops_agrees_with_the_numpy_monte_carlo():
    # design_hardware's verification step (1 ms, VERIFY_DT) with the control variate, on
    # stops 10 mm either side of a travel of about 7 mm RMS: a few % of the time on a stop.
    from jaxsusp.optimise.hardware_design import VERIFY_DT

    C, speed, dur, burn = 3e-8, 20.0, 22.0, 2.0
    stops = (0.010, 0.010, 2.0e5, 0.01)
    ms, on_stop = reference(C, speed, n_paths=32, duration=dur, burn_in=burn, seed=2, stops=stops)
    contacts = jaxsusp.nonlinear.Contacts(bump_travel=0.010, rebound_travel=0.010)
    r = simulate_road(CAR, Orifice(C), "B", speed, duration=dur, n_paths=32, burn_in=burn,
                      key=jax.random.key(5), dt=VERIFY_DT, contacts=contacts, control=True)  # fmt: skip
    assert int(r.status) == jaxsusp.Status.OK
    assert 0.01 < float(np.mean(r.stop_fraction)) < 0.2 and 0.01 < float(np.mean(on_stop)) < 0.2
    assert float(np.mean(r.stop_fraction)) == pytest.approx(float(np.mean(on_stop)), rel=0.3)
    assert float(r.step_bias) < 0.0025  # the verification keeps this step (BIAS_FRACTION)
    _agree(r, ms)
