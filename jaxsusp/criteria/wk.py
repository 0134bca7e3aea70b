"""The ISO 2631-1 Wk frequency weighting as one 8-state realisation (docs/model.md §9)."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from .._validate import check_interval

WK_PARAMETERS = {
    "f1": 0.4,  # band-limiting high-pass, Hz (Q1 = 1/sqrt 2)
    "f2": 100.0,  # band-limiting low-pass, Hz (Q2 = 1/sqrt 2)
    "f3": 12.5,  # a-v transition, Hz
    "f4": 12.5,
    "Q4": 0.63,
    "f5": 2.37,  # upward step, Hz
    "Q5": 0.91,
    "f6": 3.35,
    "Q6": 0.91,
}
"""ISO 2631-1:1997 (Annex A, Table A.2) / ISO 8041 parameters of the Wk weighting (gain K = 1)."""


def _section(omega, q, c0, c1, c2):
    """(c2 p² + c1 p + c0) / (p² + p/q + 1), p = s / omega, as (A, B, C, D).

    States scaled so both are O(input): x1' = omega x2, x2' = omega (u - x1 - x2/q).
    """
    a = omega * np.array([[0.0, 1.0], [-1.0, -1.0 / q]])
    b = omega * np.array([0.0, 1.0])
    c = np.array([c0 - c2, c1 - c2 / q])
    return a, b, c, c2


def _series(first, second):
    a1, b1, c1, d1 = first
    a2, b2, c2, d2 = second
    n1, n2 = a1.shape[0], a2.shape[0]
    a = np.block([[a1, np.zeros((n1, n2))], [np.outer(b2, c1), a2]])
    b = np.concatenate([b1, b2 * d1])
    c = np.concatenate([d2 * c1, c2])
    return a, b, c, d2 * d1


def _wk_state_space():
    """ISO 2631-1 Wk as one 8-state realisation (A, B, C, D) in SI time (rad/s), NumPy."""
    p = WK_PARAMETERS
    w = {k: 2.0 * math.pi * p[k] for k in ("f1", "f2", "f3", "f4", "f5", "f6")}
    q_b = 1.0 / math.sqrt(2.0)
    r5 = w["f5"] / w["f6"]
    sections = [
        _section(w["f1"], q_b, 0.0, 0.0, 1.0),  # high-pass p²/(p² + sqrt2 p + 1)
        _section(w["f2"], q_b, 1.0, 0.0, 0.0),  # low-pass
        _section(w["f4"], p["Q4"], 1.0, w["f4"] / w["f3"], 0.0),  # a-v transition
        _section(w["f6"], p["Q6"], r5**2, r5 / p["Q5"], 1.0),  # upward step, gain 1 at high f
    ]
    sys = sections[0]
    for s in sections[1:]:
        sys = _series(sys, s)
    return sys


WK = _wk_state_space()
"""The ISO 2631-1 Wk weighting of `wk_weighting` as one 8-state realisation ``(A, B, C, D)``
in SI time (rad/s), NumPy arrays of shapes (8, 8), (8,), (8,) and a scalar: the filter
that `road_response` and the nonlinear random-road simulation run alongside the car."""


def wk_weighting(f):
    """Magnitude |Wk(i 2 pi f)| of the ISO 2631-1 Wk weighting, as realised here (dimensionless).

    Evaluated from the very state-space realisation used in `road_response`,
    ``C (i omega I - A)^-1 B + D``, so it checks what the variances use.

    Parameters
    ----------
    f
        frequency, Hz, >= 0 (any shape).

    Returns
    -------
    out
        |Wk|, dimensionless, shaped like f.

    Raises
    ------
    ValueError
        outside jit, for f negative or not finite; under jit such an f gives NaN.

    Examples
    --------
    >>> from jaxsusp import criteria
    >>> round(float(criteria.wk_weighting(6.3)), 3)
    1.054
    """
    check_interval("f (frequency, Hz)", f, 0.0, closed_lo=True, unit="Hz")
    a, b, c, d = (jnp.asarray(x) for x in WK)
    f = jnp.asarray(f, dtype=float)
    ok = jnp.isfinite(f) & (f >= 0)

    def one(fi):
        m = 2j * jnp.pi * fi * jnp.eye(a.shape[0]) - a
        return jnp.abs(c @ jnp.linalg.solve(m, b.astype(m.dtype)) + d)

    out = jax.vmap(one)(jnp.where(ok, f, 0.0).reshape(-1)).reshape(f.shape)
    return jnp.where(ok, out, jnp.nan)
