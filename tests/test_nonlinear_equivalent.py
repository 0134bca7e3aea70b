"""The nonlinear car on ISO 8608 roads by equivalent linearisation
(jaxsusp.nonlinear.equivalent_road_response).

References, sharing no code with the package:

- a plain NumPy Monte-Carlo of the nonlinear car of docs/model.md §7, written again
  here (absolute pressures as states, the ISO 6358 orifice written again), driven by
  random-phase harmonic roads with the ISO 8608 PSD and integrated by fixed-step RK4;
  the ISO 2631-1 Wk weighting applied to its acceleration in the frequency domain
  (Wk written again from the standard's formulas, checked against its table);
- the statistical linearisation itself, done again with SciPy: the linear car with
  pressure states (docs/model.md §2) and the continuous Lyapunov equation
  (`scipy.linalg.solve_continuous_lyapunov`), the Gaussian expectation by
  `scipy.integrate.quad`, the fixed point by `scipy.optimize.brentq`.
"""

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from scipy import integrate, linalg, optimize
from tolerance import assert_close

import jaxsusp
from jaxsusp import Status
from jaxsusp.nonlinear import Contacts, Orifice, equivalent_road_response

FIELDS = ("acc_rms", "acc_wk_rms", "travel_rms", "tyre_force_rms", "tyre_load_ratio")

# The paper's Table 1 car, written out (docs/model.md §1).
T1 = dict(
    P_A=1.0e5, g=9.81, n=1.4, R=287.05, T_0=293.15, rho_ANR=1.185, T_ANR=293.15,
    A_0=0.01667, alpha=-0.1138, v=0.01686, V_10=0.00292, V_20=0.012,
    m_s=285.0, m_u=50.0, k_t=80000.0,
)  # fmt: skip
GD0 = {"A": 16e-6, "B": 64e-6, "C": 256e-6, "D": 1024e-6}  # ISO 8608 Gd(n0), m³
N0 = 0.1  # cycles/m
B_CRIT, A_LAM = 0.3, 0.999  # ISO 6358 b and the laminar ratio a (docs/model.md §7 defaults)


def _car(**kw):
    p = {**T1, **kw}
    return jaxsusp.QuarterCar(V_20=p["V_20"], m_s=p["m_s"], m_u=p["m_u"], k_t=p["k_t"]), p


# ------------------------------------------------------------- written-again physics


def iso6358(P1, P2, C, p):
    """Mass flow spring -> reservoir, kg/s (ISO 6358 with the laminar branch)."""
    P0 = p["P_A"] + p["m_s"] * p["g"] / p["A_0"]
    Pu, Pd = np.maximum(P1, P2), np.minimum(P1, P2)
    x = Pd / Pu
    Tu = p["T_0"] * (Pu / P0) ** ((p["n"] - 1) / p["n"])
    k = C * p["rho_ANR"] * np.sqrt(p["T_ANR"] / Tu)
    ell = np.sqrt(1 - ((np.clip(x, B_CRIT, A_LAM) - B_CRIT) / (1 - B_CRIT)) ** 2)
    phi = np.where(x <= B_CRIT, 1.0, ell)
    phi_a = math.sqrt(1 - ((A_LAM - B_CRIT) / (1 - B_CRIT)) ** 2)
    turbulent = np.sign(P1 - P2) * k * Pu * phi
    laminar = k * phi_a / (1 - A_LAM) * (P1 - P2)
    return np.where(x > A_LAM, laminar, turbulent)


def wk_magnitude(f):
    """|Wk| of ISO 2631-1:1997 Annex A (band limits, a-v transition, upward step)."""
    s = 2j * np.pi * np.asarray(f, float)
    w = {k: 2 * np.pi * v for k, v in dict(f1=0.4, f2=100.0, f4=12.5, f5=2.37, f6=3.35).items()}
    hh = s**2 / (s**2 + math.sqrt(2) * w["f1"] * s + w["f1"] ** 2)
    hl = w["f2"] ** 2 / (s**2 + math.sqrt(2) * w["f2"] * s + w["f2"] ** 2)
    ht = (1 + s / w["f4"]) / (1 + s / (0.63 * w["f4"]) + (s / w["f4"]) ** 2)
    hs = (s**2 + s * w["f5"] / 0.91 + w["f5"] ** 2) / (s**2 + s * w["f6"] / 0.91 + w["f6"] ** 2)
    return np.abs(hh * hl * ht * hs)


def test_written_again_wk_matches_the_iso_table():
    # ISO 2631-1:1997 Table 3 (Wk x 1000): 1 Hz 482, 6.3 Hz 1054, 16 Hz 768.
    got = wk_magnitude([1.0, 6.3, 16.0])
    assert_close(got, [0.482, 1.054, 0.768], rtol=4e-3, what="|Wk|")


def monte_carlo(
    p, C, road_class, speed, *, n_paths, period=16.0, burn_in=3.0, dt=2e-3, f_max=50.0, seed=0
):
    """RMS fields of the nonlinear car over n_paths random-phase harmonic roads.

    Road: z = sum_k a_k cos(2 pi f_k t + phase_k), f_k = k / period up to f_max,
    a_k = sqrt(2 G_z(f_k) / period), G_z(f) = Gd(f / V) / V; built by an inverse FFT on
    the half-step grid. RK4 from rest on the road's start height, averages over one
    road period after ``burn_in`` (the response is then periodic, so Wk applies exactly
    in the frequency domain). Returns the RMS values and their standard errors per
    field (travel about the static equilibrium), and the mean travel with its error.
    """
    rng = np.random.default_rng(seed)
    h = dt / 2
    n = int(round(period / h))
    k = np.arange(n)
    f = k / period
    keep = (k >= 1) & (f <= f_max)
    g_z = np.where(keep, GD0[road_class] * (N0 * speed / np.where(keep, f, 1.0)) ** 2 / speed, 0)
    amp = np.sqrt(2 * g_z / period)
    phase = rng.uniform(0, 2 * np.pi, (n_paths, n))
    z_road = np.real(n * np.fft.ifft(amp * np.exp(1j * phase), axis=1))  # (paths, n)
    # The tail above f_max is missing from the road: its tyre-force variance (the wheel
    # hardly follows there) is k_t² G_v / (4 pi² f_max), added back below.
    g_v = (2 * np.pi * N0) ** 2 * GD0[road_class] * speed
    tail = p["k_t"] ** 2 * g_v / (4 * np.pi**2 * f_max)

    P0 = p["P_A"] + p["m_s"] * p["g"] / p["A_0"]
    n_, R_, T0 = p["n"], p["R"], p["T_0"]
    m_s, m_u, k_t = p["m_s"], p["m_u"], p["k_t"]

    def field(y, z):
        z_s, v_s, z_u, v_u, P1, P2 = y
        x = z_s - z_u
        V1 = p["V_10"] + p["v"] * x
        A = p["A_0"] + p["alpha"] * x
        F = (P1 - p["P_A"]) * A
        G = iso6358(P1, P2, C, p)
        a_s = (F - m_s * p["g"]) / m_s
        a_u = (-F - m_u * p["g"] + k_t * (z - z_u) + (m_s + m_u) * p["g"]) / m_u
        dP1 = -(n_ * R_ * T0 / V1) * (P1 / P0) ** ((n_ - 1) / n_) * G
        dP1 = dP1 - (n_ * P1 / V1) * p["v"] * (v_s - v_u)
        dP2 = (n_ * R_ * T0 / p["V_20"]) * (P2 / P0) ** ((n_ - 1) / n_) * G
        return np.stack([v_s, a_s, v_u, a_u, dP1, dP2]), a_s

    z0 = z_road[:, 0]
    y = np.stack([z0, 0 * z0, z0, 0 * z0, P0 + 0 * z0, P0 + 0 * z0])
    n_burn, n_avg = int(round(burn_in / dt)), int(round(period / dt))
    acc = np.empty((n_avg, n_paths))
    sq = np.zeros((2, n_paths))
    x_sum = np.zeros(n_paths)
    for i in range(n_burn + n_avg):
        j = (2 * i) % n
        za, zb, zc = z_road[:, j], z_road[:, (j + 1) % n], z_road[:, (j + 2) % n]
        k1, a1 = field(y, za)
        if i >= n_burn:
            acc[i - n_burn] = a1
            sq += np.stack([(y[0] - y[2]) ** 2, (za - y[2]) ** 2])
            x_sum += y[0] - y[2]
        k2, _ = field(y + 0.5 * dt * k1, zb)
        k3, _ = field(y + 0.5 * dt * k2, zb)
        k4, _ = field(y + dt * k3, zc)
        y = y + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    assert np.all(np.isfinite(y))
    spec = np.abs(np.fft.rfft(acc, axis=0)) ** 2
    weight = np.ones(spec.shape[0])
    weight[1 : (n_avg + 1) // 2] = 2.0  # one-sided: both halves but DC (and Nyquist)
    f_acc = np.fft.rfftfreq(n_avg, dt)
    ms_acc = (weight[:, None] * spec).sum(0) / n_avg**2
    ms_wk = (weight[:, None] * wk_magnitude(f_acc)[:, None] ** 2 * spec).sum(0) / n_avg**2
    ms = np.stack([ms_acc, ms_wk, sq[0] / n_avg, k_t**2 * sq[1] / n_avg + tail])
    mean = ms.mean(1)
    se = ms.std(1, ddof=1) / math.sqrt(n_paths) / (2 * np.sqrt(mean))
    rms = np.sqrt(mean)
    load = (m_s + m_u) * p["g"]
    x_mean = x_sum / n_avg
    mean_travel = (x_mean.mean(), x_mean.std(ddof=1) / math.sqrt(n_paths))
    return np.r_[rms, rms[3] / load], np.r_[se, se[3] / load], mean_travel


def _check_against_mc(case, n_paths, seed, burn_in=3.0):
    p_kw, C, cls, speed = case
    car, p = _car(**p_kw)
    r = equivalent_road_response(car, Orifice(C), cls, speed)
    assert bool(r.converged) and int(r.status) == Status.OK
    mc, se, (mean, se_mean) = monte_carlo(
        p, C, cls, speed, n_paths=n_paths, seed=seed, burn_in=burn_in
    )
    for i, f in enumerate(FIELDS):
        got = float(getattr(r, f))
        assert 0 < se[i] < 0.03 * mc[i], (f, mc[i], se[i])
        assert abs(got - mc[i]) <= 0.05 * mc[i] + 2 * se[i], (f, got, mc[i], se[i])
    # The mean travel (rectification), a second-order effect: within 15 % + 2 SE.
    got = float(r.mean_travel)
    assert mean > 0 and abs(got - mean) <= 0.15 * mean + 2 * se_mean, (got, mean, se_mean)


def test_within_five_percent_of_an_independent_monte_carlo():
    """Class B at 20 m/s, C = 3e-8 (the issue's case): the orifice far in its turbulent range."""
    _check_against_mc(({}, 3e-8, "B", 20.0), n_paths=8, seed=1)


@pytest.mark.slow
@pytest.mark.parametrize(
    "case",
    [
        pytest.param(({}, 1e-8, "C", 10.0), id="C10-1e-8"),
        pytest.param(({"V_20": 0.004}, 1e-7, "A", 30.0), id="A30-1e-7-4L"),
        pytest.param(({"V_20": 0.030, "m_s": 400.0}, 3e-9, "B", 10.0), id="B10-3e-9-30L-400kg"),
        pytest.param(({}, 3e-8, "D", 5.0), id="D5-3e-8"),
    ],
)
def test_within_five_percent_of_the_monte_carlo_wider(case):
    # 15 s from rest: the small orifice (C = 3e-9) leaves a lightly damped body mode
    # that is still far from stationary after 3 s (the response then reads 11 % low).
    _check_against_mc(case, n_paths=32, seed=2, burn_in=15.0)


# ------------------------------------------------------------- the linearisation again


def linear_covariance(p, R, road_class, speed):
    """Covariance of (y_s, y_u, v_s, v_u, p_1), y = z - z_road, of the linear car with
    pressure states (docs/model.md §2) on the white road velocity; p_2 from the air mass."""
    P0 = p["P_A"] + p["m_s"] * p["g"] / p["A_0"]
    C1 = p["V_10"] / (p["n"] * p["R"] * p["T_0"])
    C2 = p["V_20"] / (p["n"] * p["R"] * p["T_0"])
    rho_v = P0 / (p["R"] * p["T_0"]) * p["v"]  # d(m_1)/d(extension) at fixed pressure
    k_a = -p["alpha"] * (P0 - p["P_A"])
    # p_2 = -(C1 p_1 + rho_v (y_s - y_u)) / C2 keeps the air mass; G = (p_1 - p_2) / R
    # with dp = p_1 (1 + C1/C2) + rho_v x / C2, x = y_s - y_u.
    g_p = (1 + C1 / C2) / R
    g_x = rho_v / C2 / R
    m_s, m_u, k_t, A0 = p["m_s"], p["m_u"], p["k_t"], p["A_0"]
    A = np.zeros((5, 5))
    A[0, 2] = A[1, 3] = 1.0
    A[2] = [-k_a / m_s, k_a / m_s, 0, 0, A0 / m_s]  # F = A_0 p_1 - k_a x
    A[3] = [k_a / m_u, -(k_a + k_t) / m_u, 0, 0, -A0 / m_u]
    A[4] = [-g_x / C1, g_x / C1, -rho_v / C1, rho_v / C1, -g_p / C1]  # C1 p_1' = -G - rho_v x'
    B = np.array([-1.0, -1.0, 0, 0, 0])
    W = 0.5 * (2 * np.pi * N0) ** 2 * GD0[road_class] * speed
    # Scaled states (metres throughout) keep the Lyapunov solve well conditioned.
    D = np.diag([1.0, 1.0, 0.1, 0.1, A0 / (100.0 * m_s)])
    Ds = linalg.solve_continuous_lyapunov(D @ A @ np.linalg.inv(D), -W * np.outer(D @ B, D @ B))
    P = np.linalg.inv(D) @ Ds @ np.linalg.inv(D)
    p_2 = np.array([-rho_v / C2, rho_v / C2, 0, 0, -C1 / C2])
    dp = np.array([rho_v / C2, -rho_v / C2, 0, 0, 1 + C1 / C2])  # p_1 - p_2, exactly
    pm = 0.5 * (np.array([0, 0, 0, 0, 1.0]) + p_2)
    return P, (dp @ P @ dp, pm @ P @ dp, pm @ P @ pm), A


def gaussian_resistance(p, C, var_dp, c_m, v_m):
    """E[dp²] / E[G dp] for dp, pm = (p_1 + p_2) / 2 jointly Gaussian with var_dp,
    cov(pm, dp) = c_m, var(pm) = v_m: quad over dp, Gauss-Hermite over pm given dp."""
    P0 = p["P_A"] + p["m_s"] * p["g"] / p["A_0"]
    s = math.sqrt(var_dp)
    sc = math.sqrt(max(v_m - c_m**2 / var_dp, 0.0))
    xi, wxi = np.polynomial.hermite_e.hermegauss(10)
    wxi = wxi / math.sqrt(2 * math.pi)

    def integrand(u):
        dp = s * u
        pm = c_m / var_dp * dp + sc * xi
        G = iso6358(P0 + pm + dp / 2, P0 + pm - dp / 2, C, p)
        return np.sum(wxi * G) * dp * math.exp(-u * u / 2) / math.sqrt(2 * math.pi)

    lam = min((1 - A_LAM) * P0 / s, 6.0)  # about where the laminar branch ends
    edges = [-12.0, -lam, 0.0, lam, 12.0]
    e_gdp = sum(
        integrate.quad(integrand, a, b, epsabs=0, epsrel=1e-10, limit=400)[0]
        for a, b in zip(edges[:-1], edges[1:])
    )
    return var_dp / e_gdp, s


def at_mean(p, mean_travel):
    """Table 1's linear laws moved to the mean ride height (the rest pressure follows)."""
    return dict(p, A_0=p["A_0"] + p["alpha"] * mean_travel, V_10=p["V_10"] + p["v"] * mean_travel)


def scipy_equivalent(p, C, road_class, speed):
    def gap(log_R):
        _, moments, _ = linear_covariance(p, math.exp(log_R), road_class, speed)
        R_new, _ = gaussian_resistance(p, C, *moments)
        return math.log(R_new) - log_R

    log_R = optimize.brentq(gap, math.log(1e5), math.log(1e9), xtol=1e-13, rtol=1e-13)
    R = math.exp(log_R)
    P, moments, A = linear_covariance(p, R, road_class, speed)
    acc_row = A[2]
    _, s = gaussian_resistance(p, C, *moments)
    out = dict(
        acc_rms=math.sqrt(acc_row @ P @ acc_row),
        travel_rms=math.sqrt(P[0, 0] - 2 * P[0, 1] + P[1, 1]),
        tyre_force_rms=p["k_t"] * math.sqrt(P[1, 1]),
    )
    out["tyre_load_ratio"] = out["tyre_force_rms"] / ((p["m_s"] + p["m_u"]) * p["g"])
    out["acc_wk_rms"] = weighted_rms(A, acc_row, p, road_class, speed)
    return R, s, out


def weighted_rms(A, row, p, road_class, speed):
    """RMS of the output ``row @ x`` weighted by |Wk| (`wk_magnitude`), in the frequency
    domain: the one-sided PSD |row (j w - A)^-1 B|² G_v on a fine logarithmic grid."""
    f = np.geomspace(1e-3, 1e4, 200_001)
    B = np.array([-1.0, -1.0, 0, 0, 0])
    s = 2j * np.pi * f
    h = np.einsum("i,fij,j->f", row, np.linalg.inv(s[:, None, None] * np.eye(5) - A), B)
    g_v = (2 * np.pi * N0) ** 2 * GD0[road_class] * speed
    psd = np.abs(h) ** 2 * wk_magnitude(f) ** 2 * g_v
    return math.sqrt(integrate.trapezoid(psd * f, np.log(f)))


@pytest.mark.parametrize(
    "kw, C, cls, speed",
    [
        pytest.param({}, 3e-8, "B", 20.0, id="B20-3e-8"),
        pytest.param({"V_20": 0.004, "m_s": 400.0}, 3e-9, "C", 7.0, id="C7-3e-9-4L-400kg"),
        pytest.param({"V_20": 0.030}, 1e-7, "A", 2.0, id="A2-1e-7-30L-nearly-laminar"),
    ],
)
def test_fixed_point_matches_scipy(kw, C, cls, speed):
    car, p = _car(**kw)
    r = equivalent_road_response(car, Orifice(C), cls, speed)
    # The responses are those of the car linearised at its mean ride height (the mean
    # travel has its own test, `test_mean_travel_matches_scipy`).
    R, s, ref = scipy_equivalent(at_mean(p, float(r.mean_travel)), C, cls, speed)
    assert bool(r.converged)
    assert_close(r.R_eq, R, rtol=2e-5, what="R_eq")
    assert_close(r.dp_rms, s, rtol=2e-5, what="dp_rms")
    # The linear car's travel is the fluctuation; travel_rms adds the mean shift.
    std = math.sqrt(float(r.travel_rms) ** 2 - float(r.mean_travel) ** 2)
    for f, v in ref.items():
        got = std if f == "travel_rms" else getattr(r, f)
        assert_close(got, v, rtol=2e-5, what=f)
    assert float(r.residual) < 1e-8


N_XI = 8  # 8, 12, 20 and 30 nodes give the same mean travel to 1e-7


def scipy_mean_shift(p, C, road_class, speed, R):
    """(mean travel m, mean spring air-mass change kg) solving E[F_as] = m_s g and
    E[G] = 0 over the Gaussian fluctuations of the linear car at resistance R, with the
    nonlinear spring (Table 1's linear area and volume laws, polytropic air) and
    orifice: written again with `scipy.integrate.quad` and `scipy.optimize.root`.

    The fluctuations are the travel e and the spring's air-mass change dm = C_1 p_1 +
    rho_0 v e (its linear law) of `linear_covariance`. Given dm, e is Gaussian; its
    integral is a quad split where P_1 = P_2 (the flow's cusp), and dm's an N_XI-node
    Gauss-Hermite rule (the inner integral is smooth in dm)."""
    P, _, _ = linear_covariance(p, R, road_class, speed)
    P0 = p["P_A"] + p["m_s"] * p["g"] / p["A_0"]
    rho0 = P0 / (p["R"] * p["T_0"])
    C1 = p["V_10"] / (p["n"] * p["R"] * p["T_0"])
    a_e = np.array([1.0, -1.0, 0, 0, 0])
    a_m = np.array([rho0 * p["v"], -rho0 * p["v"], 0, 0, C1])
    v_e, c_em, v_m = a_e @ P @ a_e, a_e @ P @ a_m, a_m @ P @ a_m
    s_m = math.sqrt(v_m)
    s_e = math.sqrt(v_e - c_em**2 / v_m)  # e given dm: mean c_em / v_m dm, spread s_e
    m10, m20 = rho0 * p["V_10"], rho0 * p["V_20"]
    xi, w_xi = np.polynomial.hermite_e.hermegauss(N_XI)
    w_xi = w_xi / math.sqrt(2 * math.pi)
    F_s, G_s = p["m_s"] * p["g"], C * rho0 * P0 * 1e-3  # the weight; the flow at 1e-3 P_0

    def pressures(x, m):
        V1 = p["V_10"] + p["v"] * x
        P2 = P0 * ((m20 - m) / (rho0 * p["V_20"])) ** p["n"]
        if V1 <= 0:  # beyond the physical range (weight < 1e-20 here): left out
            return math.inf, P2
        return P0 * ((m10 + m) / (rho0 * V1)) ** p["n"], P2

    def dens(e, e_c):
        return math.exp(-0.5 * ((e - e_c) / s_e) ** 2) / (s_e * math.sqrt(2 * math.pi))

    def force(e, x0, m, e_c, _):
        P1, _ = pressures(x0 + e, m)
        if not np.isfinite(P1):
            return 0.0
        A = p["A_0"] + p["alpha"] * (x0 + e)
        return ((P1 - p["P_A"]) * A - p["m_s"] * p["g"]) * dens(e, e_c)

    def flow(e, x0, m, e_c, P2):
        P1, _ = pressures(x0 + e, m)
        if not np.isfinite(P1):
            return 0.0
        return float(iso6358(P1, P2, C, p)) * dens(e, e_c)

    def equations(mu):
        mu_x, mu_m = mu[0] * 1e-3, mu[1] * 1e-5  # scaled: mm and 10 mg
        out = np.zeros(2)
        for z, wz in zip(xi, w_xi):
            m = mu_m + s_m * z
            e_c = c_em / v_m * s_m * z
            P2 = pressures(0.0, m)[1]
            # P_1 = P_2 where V_1 = (m_10 + m) / rho_0 (P_2 / P_0)^(-1/n).
            V_star = (m10 + m) / rho0 * (P2 / P0) ** (-1 / p["n"])
            e_star = (V_star - p["V_10"]) / p["v"] - mu_x
            lo, hi = e_c - 12 * s_e, e_c + 12 * s_e
            # Absolute tolerances: both means are small differences of large terms.
            kw = dict(args=(mu_x, m, e_c, P2), epsrel=0, limit=200)
            kw["points"] = [e_star] if lo < e_star < hi else None
            out[0] += wz * integrate.quad(force, lo, hi, epsabs=1e-8 * F_s, **kw)[0]
            out[1] += wz * integrate.quad(flow, lo, hi, epsabs=1e-8 * G_s, **kw)[0]
        return out / np.array([F_s, G_s])

    sol = optimize.root(equations, [0.0, 0.0], method="hybr", options=dict(xtol=1e-10))
    assert sol.success, sol.message
    return sol.x[0] * 1e-3, sol.x[1] * 1e-5


@pytest.mark.parametrize(
    "kw, C, cls, speed",
    [
        # A point of benchmarks/equivalent_road.py's grid where the mean equations had a
        # spurious root (mean travel 469 mm, status OK; 2.7 mm at C = 7.64e-8): nodes
        # beyond the physical range counted as rest states, which made both equations
        # vanish for any mean far enough out.
        pytest.param({"V_20": 0.00725}, 7.63581646529336e-08, "D", 10.0, id="D10-7.6e-8-7.25L"),
        pytest.param({}, 1e-8, "C", 10.0, id="C10-1e-8", marks=pytest.mark.slow),
    ],
)
def test_mean_travel_matches_scipy(kw, C, cls, speed):
    car, p = _car(**kw)
    r = equivalent_road_response(car, Orifice(C), cls, speed)
    assert bool(r.converged)
    R, _, _ = scipy_equivalent(p, C, cls, speed)
    mean_x, _ = scipy_mean_shift(p, C, cls, speed, R)
    assert 1e-3 < mean_x < 1e-2  # the car rides 1-10 mm high: a mean worth resolving
    assert_close(r.mean_travel, mean_x, rtol=2e-5, what="mean_travel")


# ------------------------------------------------------------- certificate and status

CAR = jaxsusp.QuarterCar.paper_table1()


@pytest.mark.parametrize("max_iterations", [1, 2])
def test_starved_iteration_is_not_converged(max_iterations):
    r = equivalent_road_response(CAR, Orifice(3e-8), "C", 20.0, max_iterations=max_iterations)
    assert not bool(r.converged)
    assert int(r.status) == Status.MAX_ITERATIONS
    assert int(r.iterations) == max_iterations
    assert float(r.residual) > 1e-8
    # The last iterate is returned (a finite number, not NaN), and it is not the fixed point.
    full = equivalent_road_response(CAR, Orifice(3e-8), "C", 20.0)
    assert np.isfinite(float(r.R_eq)) and abs(float(r.R_eq) / float(full.R_eq) - 1) > 1e-6


def test_converged_never_holds_with_a_residual_above_tol():
    C = np.geomspace(3e-9, 1e-7, 5)[:, None]
    speed = np.array([5.0, 12.0, 40.0])
    seen = {}
    for tol, cap in ((1e-8, 30), (1e-3, 1), (1e-12, 2), (0.05, 3)):
        r = equivalent_road_response(CAR, Orifice(C), "C", speed, tol=tol, max_iterations=cap)
        conv = np.asarray(r.converged)
        res = np.asarray(r.residual)
        assert conv.shape == (5, 3)
        assert np.all(res[conv] < tol), (tol, cap)
        assert np.all(np.isfinite(res)) and np.all(res[~conv] >= tol), (tol, cap)
        assert np.all(np.asarray(r.status)[~conv] == Status.MAX_ITERATIONS)
        seen[tol, cap] = conv
    assert np.all(seen[1e-8, 30])
    assert not np.all(seen[1e-3, 1]) and not np.any(seen[1e-12, 2])
    # A mixed batch: log R is solved first, then the means, on one budget of steps.
    assert np.any(seen[0.05, 3]) and not np.all(seen[0.05, 3])


# ------------------------------------------------------------- flags


def test_stops_and_lift_off_within_reach():
    rough = equivalent_road_response(CAR, Orifice(1e-8), "C", 15.0)
    assert 0.01 < float(rough.travel_rms) < 0.05  # about 2.5 cm: its stops are near
    near = Contacts(bump_travel=0.07, rebound_travel=0.075)
    r = equivalent_road_response(CAR, Orifice(1e-8), "C", 15.0, contacts=near)
    std = math.sqrt(float(r.travel_rms) ** 2 - float(r.mean_travel) ** 2)
    assert float(r.mean_travel) > 0  # the car rides high: the rebound stop is the nearer
    reach = 3 * std - float(r.mean_travel) >= 0.07 or float(r.mean_travel) + 3 * std >= 0.075
    assert bool(r.stops_within_reach) == reach
    assert bool(r.stops_within_reach)
    far = equivalent_road_response(CAR, Orifice(1e-8), "A", 5.0, contacts=near)
    assert not bool(far.stops_within_reach)
    assert not bool(rough.stops_within_reach)  # no stops given
    assert bool(rough.lift_off_within_reach) == (3 * float(rough.tyre_load_ratio) >= 1)
    one_sigma = equivalent_road_response(CAR, Orifice(1e-8), "C", 15.0, contacts=near, k_sigma=1)
    assert not bool(one_sigma.stops_within_reach)  # 1 std of about 2.4 cm reaches neither


@pytest.mark.slow
def test_table_ends_of_a_tabulated_spring_count_as_stops():
    h = np.linspace(0.12, 0.21, 10)
    spring = jaxsusp.AirSpring.from_table(
        h, 0.0167 - 0.11 * (h - 0.165), 0.0029 + 0.0169 * (h - 0.165)
    )
    car = jaxsusp.QuarterCar(spring=spring)
    calm = equivalent_road_response(car, Orifice(3e-8), "A", 5.0)
    rough = equivalent_road_response(car, Orifice(1e-8), "C", 15.0)  # 3 std > 45 mm
    assert not bool(calm.stops_within_reach) and bool(rough.stops_within_reach)


def test_reach_rate_is_rices_formula():
    """reach_rate against Rice's formula on the written-again linear car at the SciPy
    fixed point: the travel's std and its rate's std from `linear_covariance`."""
    car, p = _car()
    near = Contacts(bump_travel=0.07, rebound_travel=0.075)
    r = equivalent_road_response(car, Orifice(1e-8), "C", 15.0, contacts=near)
    p_mean = at_mean(p, float(r.mean_travel))
    R, _, _ = scipy_equivalent(p_mean, 1e-8, "C", 15.0)
    P, _, _ = linear_covariance(p_mean, R, "C", 15.0)
    s_x = math.sqrt(P[0, 0] - 2 * P[0, 1] + P[1, 1])
    s_v = math.sqrt(P[2, 2] - 2 * P[2, 3] + P[3, 3])
    mu = float(r.mean_travel)
    gauss = lambda a: math.exp(-0.5 * (a / s_x) ** 2)  # noqa: E731
    ref = s_v / (2 * math.pi * s_x) * (gauss(0.07 + mu) + gauss(0.075 - mu))
    assert 1e-3 < ref < 10
    assert_close(r.reach_rate, ref, rtol=1e-4, what="reach_rate")
    # Without stops, the linear laws' own ends: no volume at V_10 / v of compression, no
    # effective area at A_0 / |alpha| of extension (173 and 146 mm): rarely reached.
    free = equivalent_road_response(car, Orifice(1e-8), "C", 15.0)
    ref = (
        s_v
        / (2 * math.pi * s_x)
        * (gauss(p["V_10"] / p["v"] + mu) + gauss(p["A_0"] / -p["alpha"] - mu))
    )
    assert 0 < ref < 1e-5
    assert_close(free.reach_rate, ref, rtol=1e-4, what="reach_rate without stops")


# ------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "args, kw, match",
    [
        (("Z", 20.0), {}, "road_class"),
        (("b", 20.0), {}, None),  # lower case is accepted
        (("B", 0.0), {}, "speed"),
        (("B", -3.0), {}, "speed"),
        (("B", float("nan")), {}, "speed"),
        (("B", 20.0), dict(tol=0.0), "tol"),
        (("B", 20.0), dict(tol=0.5), "tol"),
        (("B", 20.0), dict(max_iterations=0), "max_iterations"),
        (("B", 20.0), dict(max_iterations=2.0), "max_iterations"),
        (("B", 20.0), dict(k_sigma=-1.0), "k_sigma"),
    ],
)
def test_bad_input_names_the_parameter(args, kw, match):
    if match is None:
        assert bool(equivalent_road_response(CAR, Orifice(3e-8), *args, **kw).converged)
        return
    with pytest.raises(ValueError, match=match):
        equivalent_road_response(CAR, Orifice(3e-8), *args, **kw)


def test_bad_types_raise():
    with pytest.raises(TypeError, match="orifice"):
        equivalent_road_response(CAR, 3e-8, "B", 20.0)
    with pytest.raises(TypeError, match="contacts"):
        equivalent_road_response(CAR, Orifice(3e-8), "B", 20.0, contacts=0.05)


# ------------------------------------------------------------- batching and gradients


@pytest.mark.slow
def test_vmap_jit_and_broadcast_agree_with_single_cases():
    """Designs, loads and speeds batched by jit(vmap) and by broadcasting give each case's
    own answer; an invalid orifice (C < 0, only possible traced) fails alone, as NaN."""
    Cs = jnp.array([5e-9, 3e-8, -1e-8])
    loads = jnp.array([285.0, 420.0, 300.0])
    speeds = jnp.array([8.0, 25.0, 10.0])

    def one(C, m_s, V):
        return equivalent_road_response(CAR.with_load(m_s), Orifice(C), "B", V)

    batched = jax.jit(jax.vmap(one))(Cs, loads, speeds)
    broadcast = equivalent_road_response(CAR.with_load(loads[:2]), Orifice(Cs[:2]), "B", speeds[:2])
    for i in range(2):
        single = one(float(Cs[i]), float(loads[i]), float(speeds[i]))
        for f in (*FIELDS, "R_eq", "dp_rms"):
            assert_close(getattr(batched, f)[i], getattr(single, f), rtol=1e-10, what=f)
            assert_close(getattr(broadcast, f)[i], getattr(single, f), rtol=1e-10, what=f)
        assert int(batched.status[i]) == Status.OK
    assert int(batched.status[2]) == Status.FAILED and not bool(batched.converged[2])
    for f in (*FIELDS, "R_eq", "dp_rms", "residual"):
        assert np.isnan(float(getattr(batched, f)[2])), f


def _gradient_case(theta):
    log_C, V_20, m_s, V = theta
    car = CAR.with_reservoir(V_20).with_load(m_s)
    r = equivalent_road_response(car, Orifice(jnp.exp(log_C)), "B", V)
    return jnp.stack([r.acc_wk_rms, r.travel_rms, jnp.log(r.R_eq), r.mean_travel])


THETA = jnp.array([math.log(2e-8), 0.015, 320.0, 18.0])


@pytest.mark.slow
def test_gradient_matches_central_difference():
    """d/d(log C, V_20, m_s, V) of a_w, travel, R_eq and the mean travel, by the implicit
    function theorem on both fixed points, against central differences."""
    jac = jax.jacfwd(_gradient_case)(THETA)
    steps = np.array([1e-4, 1e-6, 1e-2, 1e-3])
    for j, h in enumerate(steps):  # eager calls: the compiled single-case program
        e = np.zeros(4)
        e[j] = h
        fd = (np.asarray(_gradient_case(THETA + e)) - np.asarray(_gradient_case(THETA - e))) / (
            2 * h
        )
        assert_close(jac[:, j], fd, rtol=1e-5, atol=1e-8, what=f"d/dtheta[{j}]")


@pytest.mark.slow
def test_reverse_mode_matches_forward_mode():
    jac = jax.jacfwd(_gradient_case)(THETA)
    assert_close(jax.jacrev(_gradient_case)(THETA), jac, rtol=1e-8, atol=1e-14, what="reverse")


def test_to_xarray_has_units():
    pytest.importorskip("xarray")
    r = equivalent_road_response(CAR, Orifice(jnp.array([1e-8, 3e-8])), "B", 20.0)
    ds = r.to_xarray(coords={"C": ([1e-8, 3e-8], "m^3/(s Pa)")})
    assert ds.R_eq.attrs["units"] == "Pa/(kg/s)" and ds.R_eq.dims == ("C",)
    assert ds.status.values.tolist() == [0, 0]
