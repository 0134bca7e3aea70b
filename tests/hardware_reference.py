"""Independent references for hardware design tests: the linear car of Table 1, written out.

Nothing here imports jaxsusp. The car is linearised at any trim (height h and
absolute pressure P) from docs/model.md §2 and §11, its transfer functions are
those of §4, and road RMS values are SciPy `quad` integrals over log-frequency
of an ISO 8608 road (§9, white road velocity, w = 2) from 1e-5 to 1e8 Hz (the tyre
force falls only as 1/f, so the band reaches far). `unlevelled_trim` solves
the static equilibrium of §11 by `scipy.optimize.brentq`.
"""

from __future__ import annotations

import numpy as np
from constants import (  # the paper's Table 1, typed in once
    A_0,
    ALPHA,
    B_STAR,
    H_0,
    K_T,
    M_U,
    P_A,
    R_GAS,
    RHO_ANR,
    T_0,
    V_10,
    V_SLOPE,
    G,
    N,
)
from scipy.integrate import quad
from scipy.optimize import brentq


def area(h):
    """Effective area of the linear laws, m²."""
    return A_0 + ALPHA * (h - H_0)


def volume(h):
    """Spring volume of the linear laws, m³."""
    return V_10 + V_SLOPE * (h - H_0)


def levelled_trim(m_s):
    """(h, P): a levelling valve keeps h_0 and P = P_A + m_s g / A_0."""
    return H_0, P_A + m_s * G / A_0


def unlevelled_trim(m_s, V_20, m_trim):
    """(h, P) of the car trimmed at m_trim (at h_0) under the load m_s, air mass kept.

    Solves (P(h) - P_A) A_e(h) = m_s g with P(h) = P_0 (V_10 + V_20) / (V_1(h) + V_20)
    (isothermal over spring and reservoir) by brentq between zero volume and zero area.
    """
    P_0 = P_A + m_trim * G / A_0

    def pressure(h):
        return P_0 * (V_10 + V_20) / (volume(h) + V_20)

    def residual(h):
        return (pressure(h) - P_A) * area(h) - m_s * G

    lo = H_0 - V_10 / V_SLOPE + 1e-9
    hi = H_0 + A_0 / -ALPHA - 1e-9
    h = brentq(residual, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
    return h, pressure(h)


def phasors(m_s, V_20, C, f, trim):
    """(X_s, X_u): sprung and unsprung displacement per unit road displacement at f (Hz).

    ``trim`` = (h, P), the height and absolute pressure the car is linearised at.
    """
    h, P = trim
    k_v1 = N * P * V_SLOPE * area(h) / volume(h)
    k_v12 = N * P * V_SLOPE * area(h) / (volume(h) + V_20)
    k_a = -ALPHA * (P - P_A)
    C_2 = V_20 / (N * R_GAS * T_0)
    R_F = (1 - B_STAR) / (RHO_ANR * C)
    T = R_F * C_2 * k_v12 / k_v1
    s = 2j * np.pi * f
    K = k_a + k_v12 * (1 + s * R_F * C_2) / (1 + s * T)
    det = (m_s * s**2 + K) * (M_U * s**2 + K + K_T) - K**2
    return K * K_T / det, (m_s * s**2 + K) * K_T / det


def _integral(fn):
    def integrand(u):
        f = np.exp(u)
        return fn(f) * f

    pts = np.log([0.5, 1.0, 2.0, 5.0, 10.0, 20.0])
    return quad(
        integrand, np.log(1e-5), np.log(1e8), points=pts, limit=500, epsrel=1e-12, epsabs=0
    )[0]


def road_rms(m_s, V_20, C, trim, road_class="C", speed=20.0):
    """(acc_rms m/s², travel_rms m, tyre_force_rms N) by quad, on an ISO 8608 road."""
    Gd = 16e-6 * 4.0 ** "ABCDEFGH".index(road_class)
    G_v = (2 * np.pi * 0.1) ** 2 * Gd * speed  # one-sided road-velocity PSD, m²/s² per Hz

    def acc(f):
        X_s, _ = phasors(m_s, V_20, C, f, trim)
        return (2 * np.pi * f) ** 2 * abs(X_s) ** 2 * G_v

    def travel(f):
        X_s, X_u = phasors(m_s, V_20, C, f, trim)
        return abs(X_s - X_u) ** 2 * G_v / (2 * np.pi * f) ** 2

    def tyre(f):
        _, X_u = phasors(m_s, V_20, C, f, trim)
        return K_T**2 * abs(1 - X_u) ** 2 * G_v / (2 * np.pi * f) ** 2

    return tuple(np.sqrt(_integral(fn)) for fn in (acc, travel, tyre))


def log_neighbours(V_20, C, bounds, step):
    """The 8 log-neighbours (V_20, C) of a design, ±step relative, inside ``bounds``.

    ``bounds`` = ((V_20 lo, hi), (C lo, hi)).
    """
    lo, hi = np.log([b[0] for b in bounds]), np.log([b[1] for b in bounds])
    for a in (-1, 0, 1):
        for b in (-1, 0, 1):
            x = np.log([V_20, C]) + step * np.array([a, b])
            if (a, b) != (0, 0) and np.all(x >= lo - 1e-12) and np.all(x <= hi + 1e-12):
                yield np.exp(x)
