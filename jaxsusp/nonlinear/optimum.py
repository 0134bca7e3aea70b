"""The orifice optimised on the nonlinear model, gradients through the periodic solve.

For a road amplitude Z and a band of frequencies f_j, the criterion is the RMS
over the band of a first-harmonic ratio of the periodic steady state
(docs/model.md §6 and §7):

    J(C) = sqrt( mean_j  q_j(C)² ),   q = r² |Z_s/Z| (ride), |(Z_s - Z_u)/Z| (travel),
                                          |1 - Z_u/Z| (handling),  r = 2 pi f / omega_s.

Its derivative in theta = log C comes from the implicit function theorem on the
shooting fixed point P(y*; theta) = y*: with the monodromy M = dP/dy,
``dy*/dtheta = -(M - I)^{-1} dP/dtheta`` and ``dH/dtheta = dH/dy dy*/dtheta +
dH/dtheta``, all from one forward-mode pass (six tangents) through one period
at y*; the integrator is never differenced. optax's Adam descends in theta
within ``C_bounds``.
"""

from __future__ import annotations

from typing import NamedTuple

import diffrax
import jax
import jax.numpy as jnp
import numpy as np
import optax

from .._jit import lazy_filter_jit
from .._validate import check_positive
from ..model.car import QuarterCar
from ..model.hardware import B_STAR
from . import _shooting
from .field import _cfg, _in_phase, _runtime, _scales, _vector_field
from .linearised import _linear_phasors
from .orifice import Orifice, _phi_a
from .profiles import Harmonic

_CRITERIA = ("ride", "travel", "handling")


class OrificeOptimum(NamedTuple):
    """Result of `optimum_orifice`."""

    C: float
    """Optimal sonic conductance, m³/(s Pa)."""
    value: float
    """Criterion J at C (dimensionless RMS of the band)."""
    gradient: float
    """dJ/d(log C) at C."""
    iterations: int
    """optax steps taken."""
    converged: bool
    """The last step changed log C by less than ``xtol`` and every periodic solve converged
    (or C sits on a bound with the gradient pointing out)."""
    on_bound: bool
    """C is at a bound of ``C_bounds``."""
    R_F_linear: float
    """Optimal resistance of the linear model for the same criterion and band, Pa/(kg/s)."""
    C_secant: float
    """R_F_linear mapped to a conductance by the paper's eq. 21 (secant), m³/(s Pa)."""
    C_tangent: float
    """R_F_linear mapped by the tangent resistance (small-amplitude limit), m³/(s Pa)."""


def _weights(car, f, criterion):
    r = 2 * jnp.pi * f / car.omega_s
    return r**2 if criterion == "ride" else jnp.ones_like(f)


def _ratio(H, criterion, derivative=False):
    """The complex ratio whose modulus the criterion takes, from (Re, Im) of Z_s/Z, Z_u/Z.

    With ``derivative`` H holds derivatives, and the constant of 1 - Z_u/Z drops out.
    """
    X, Xu = H[..., 0] + 1j * H[..., 1], H[..., 2] + 1j * H[..., 3]
    one = 0.0 if derivative else 1.0
    return {"ride": X, "travel": X - Xu, "handling": one - Xu}[criterion]


def _aug_field(t, Y, args):
    """The scaled field with its variational equations in (y0, theta) alongside."""
    car, b, a, road, sc, omega, theta = args
    y, S = Y[:9], Y[9:].reshape(9, 6)

    def f(y, th):
        return _vector_field(t, y, (car, Orifice(jnp.exp(th), b, a), road, sc, omega))

    def column(s, dth):
        return jax.jvp(f, (y, theta), (s, dth))

    dy, dS = jax.vmap(column, in_axes=(1, 0), out_axes=(None, 1))(S, jnp.eye(6)[5])
    return jnp.concatenate([dy, dS.reshape(-1)])


_aug_phase_field = _in_phase(_aug_field)  # the period map over the phase [0, 1]


def _sensitivity_one(car, b, a, Z, f, y, theta, cfg):
    """Harmonics H (4,) at the fixed point and dH/dtheta by the implicit function theorem.

    The period map's Jacobian in (y0, theta) comes from the variational equations
    integrated with the states under the same error control: the ISO 6358 flow
    is not C¹ where the laminar branch meets the subsonic one, and tangents
    carried through steps chosen for the states alone lose about 1e-4 there.
    """
    omega = 2.0 * jnp.pi * f
    sc = _scales(car, jnp.abs(Z))
    S0 = jnp.eye(9, 6).at[5, 5].set(0.0)  # d(state, quadratures)/d(y0, theta) at t = 0
    Y0 = jnp.concatenate([y, jnp.zeros(4), S0.reshape(-1)])
    sol = diffrax.diffeqsolve(
        diffrax.ODETerm(_aug_phase_field), cfg["solver"], 0.0, 1.0, 1.0 / 64, Y0,
        args=(car, b, a, Harmonic(Z, f), sc, omega, theta, 1.0 / f),
        saveat=diffrax.SaveAt(t1=True),
        stepsize_controller=diffrax.PIDController(rtol=cfg["rtol"], atol=cfg["atol"]),
        max_steps=cfg["max_steps"], throw=False,
    )  # fmt: skip
    Y = sol.ys[-1]
    out = Y[:9] * jnp.concatenate([jnp.ones(5), jnp.full(4, sc.L / (jnp.pi * Z))])
    J = (
        Y[9:].reshape(9, 6)
        * jnp.concatenate([jnp.ones(5), jnp.full(4, sc.L / (jnp.pi * Z))])[:, None]
    )
    rhs = jnp.stack([y - out[:5], -J[:5, 5]], axis=1)
    corr, dy = jnp.linalg.solve(J[:5, :5] - jnp.eye(5), rhs).T  # Newton correction, dy*/dθ
    return out[5:] + J[5:, :5] @ corr, J[5:, :5] @ dy + J[5:, 5]


@lazy_filter_jit()
def _sensitivity(car, b, a, Z, f, y, theta, cfg):
    return jax.vmap(lambda ff, yy: _sensitivity_one(car, b, a, Z, ff, yy, theta, cfg))(f, y)


def _value_and_grad(car, b, a, Z, f, theta, criterion, cfg):
    """J(theta), dJ/dtheta and whether every periodic solve converged."""
    C = float(np.exp(theta))
    c = _shooting._shoot(car, Orifice(C, b, a), Z, f, cfg, False)
    H, dH = _sensitivity(car, b, a, Z, f, c.y, jnp.asarray(theta), _runtime(cfg))
    q, dq = _ratio(H, criterion), _ratio(dH, criterion, derivative=True)
    w = _weights(car, f, criterion)
    m = jnp.abs(q)
    J = jnp.sqrt(jnp.mean((w * m) ** 2))
    dJ = jnp.mean(w**2 * jnp.real(jnp.conj(q) * dq)) / J
    return float(J), float(dJ), bool(np.all(np.asarray(c.conv)))


def _linear_criterion(car, R, f, criterion):
    X_s, X_u, _, _ = _linear_phasors(car, R[:, None], 2 * jnp.pi * f[None, :])
    q = {"ride": X_s, "travel": X_s - X_u, "handling": 1.0 - X_u}[criterion]
    w = _weights(car, f, criterion)
    return jnp.sqrt(jnp.mean((w * jnp.abs(q)) ** 2, axis=-1))


def _linear_optimum(car, f, criterion, R_bounds=(1e4, 1e10)):
    """The linear model's optimal R_F, Pa/(kg/s): a log grid, then golden-section refinement."""
    logR = np.linspace(np.log(R_bounds[0]), np.log(R_bounds[1]), 801)
    Jg = np.asarray(_linear_criterion(car, jnp.exp(jnp.asarray(logR)), f, criterion))
    i = int(np.clip(np.argmin(Jg), 1, logR.size - 2))
    lo, hi = logR[i - 1], logR[i + 1]
    g = (np.sqrt(5) - 1) / 2

    def J(x):
        return float(_linear_criterion(car, jnp.exp(jnp.asarray([x])), f, criterion)[0])

    for _ in range(60):
        x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
        if J(x1) < J(x2):
            hi = x2
        else:
            lo = x1
    return float(np.exp(0.5 * (lo + hi)))


def _check(criterion, C_bounds, amplitude, frequencies):
    if criterion not in _CRITERIA:
        raise ValueError(f"criterion must be one of {_CRITERIA}; got {criterion!r}")
    check_positive("amplitude (m)", amplitude)
    check_positive("frequencies (Hz)", frequencies)
    lo, hi = (float(x) for x in C_bounds)
    if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
        raise ValueError(f"C_bounds (m³/(s Pa)) must be a pair 0 < lo < hi < inf; got {C_bounds!r}")
    return lo, hi


def optimum_orifice(
    car: QuarterCar,
    amplitude,
    frequencies,
    criterion: str = "ride",
    C_bounds=(1e-9, 300e-9),
    *,
    b: float = 0.3,
    a: float = 0.999,
    learning_rate: float = 0.1,
    max_iterations: int = 80,
    xtol: float = 1e-3,
    tol: float = 1e-7,
    rtol: float = 1e-9,
) -> OrificeOptimum:
    """The sonic conductance C minimising an RMS of the nonlinear periodic response.

    ``J(C) = sqrt(mean_j q_j²)`` over the band ``frequencies`` at road amplitude
    Z, with q the ride (``r² |Z_s/Z|``), travel or handling ratio of the
    periodic steady state (docs/model.md §6, §7). The gradient dJ/d(log C) is
    exact for the discretised period map, by the implicit function theorem at
    the shooting fixed point (see the module docstring); optax's Adam, with a
    decaying step, descends in log C from the linear optimum mapped to C
    (geometric mean of its secant and tangent images), clipped to ``C_bounds``.

    Parameters
    ----------
    car : QuarterCar
        The car.
    amplitude : float
        Road amplitude Z, m, > 0.
    frequencies : array
        The band, Hz, > 0 (uniform weights: a uniform grid approximates the
        band integral of docs/model.md §6).
    criterion : {"ride", "travel", "handling"}
        Which ratio.
    C_bounds : (float, float)
        Bounds of C, m³/(s Pa), 0 < lo < hi.
    b, a : float
        Critical and laminar pressure ratios of the orifice.
    learning_rate : float
        Adam's first step in log C.
    max_iterations : int
        Cap on the optax steps.
    xtol : float
        Stop when a step changes log C by less than this.
    tol, rtol : float
        Shooting tolerance and solver rtol = atol of each periodic solve.

    Returns
    -------
    OrificeOptimum
        C, J, the gradient, status, and the linear optimum with its secant and
        tangent conductances.

    Raises
    ------
    ValueError
        For an unknown criterion, non-positive amplitude or frequencies, or
        bounds not 0 < lo < hi.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.nonlinear import optimum_orifice
    >>> opt = optimum_orifice(jaxsusp.QuarterCar(), 1e-3, [1.0, 2.0, 3.0])  # doctest: +SKIP
    >>> 1e-9 < opt.C < 300e-9  # doctest: +SKIP
    True
    """
    lo, hi = _check(criterion, C_bounds, amplitude, frequencies)
    o = Orifice(1.0, b, a)  # validates b and a
    f = jnp.atleast_1d(jnp.asarray(frequencies, float))
    Z = jnp.asarray(float(amplitude))
    cfg = _cfg(None, rtol, rtol, 20_000)
    cfg.update(tol=float(tol), max_periods=16, start="describing")
    R_lin = _linear_optimum(car, f, criterion)
    C_sec = (1.0 - B_STAR) / (car.rho_ANR * R_lin)
    C_tan = (1.0 - a) / (R_lin * car.rho_ANR * np.sqrt(car.T_ANR / car.T_0) * float(_phi_a(o)))
    bounds = np.log(lo), np.log(hi)
    theta = float(np.clip(0.5 * (np.log(C_sec) + np.log(C_tan)), *bounds))
    sched = optax.exponential_decay(learning_rate, transition_steps=1, decay_rate=0.95)
    opt = optax.adam(sched, b1=0.5)
    state = opt.init(jnp.asarray(theta))
    converged, k = False, 0
    while not converged and k < max_iterations:
        J, g, ok = _value_and_grad(car, b, a, Z, f, theta, criterion, cfg)
        upd, state = opt.update(jnp.asarray(g), state)
        new = float(np.clip(theta + float(upd), *bounds))
        converged, theta, k = ok and abs(new - theta) < xtol, new, k + 1
    J, g, ok = _value_and_grad(car, b, a, Z, f, theta, criterion, cfg)
    on_bound = theta in bounds
    return OrificeOptimum(
        float(np.exp(theta)), J, g, k, converged and ok, on_bound, R_lin, float(C_sec), float(C_tan)
    )
