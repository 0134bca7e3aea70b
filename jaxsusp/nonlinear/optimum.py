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
from .._optimality import certify_1d, newton_step_1d
from .._status import Status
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
    """optax steps taken (the first stage)."""
    converged: bool
    """The first-order test holds at C (see `optimum_orifice`): every periodic solve
    converged and either C is interior with positive curvature and estimated distance
    ``log_C_error <= xtol``, or C is on a bound with the gradient pointing out."""
    on_bound: bool
    """C is at a bound of ``C_bounds``."""
    R_F_linear: float
    """Optimal resistance of the linear model for the same criterion and band, Pa/(kg/s)."""
    C_secant: float
    """R_F_linear mapped to a conductance by the paper's eq. 21 (secant), m³/(s Pa)."""
    C_tangent: float
    """R_F_linear mapped by the tangent resistance (small-amplitude limit), m³/(s Pa)."""
    log_C_error: float = float("nan")
    """Estimated distance to the optimum in log C, |dJ/dlog C| / (d²J/dlog C²) at C (so
    C is within a factor exp(log_C_error) of C*): 0 on a bound, inf without positive
    curvature."""
    curvature: float = float("nan")
    """d²J/d(log C)² at C (central difference of the exact gradient; NaN on a bound,
    where the test needs none)."""
    newton_iterations: int = 0
    """Newton steps taken after the optax stage."""
    status: int = 0
    """`jaxsusp.Status` code: OK, MAX_ITERATIONS (the test failed at the caps), STALLED
    or FAILED (non-finite J: NaN values)."""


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
    max_newton: int = 8,
    xtol: float = 1e-3,
    tol: float = 1e-7,
    rtol: float = 1e-9,
) -> OrificeOptimum:
    """The sonic conductance C minimising an RMS of the nonlinear periodic response.

    ``J(C) = sqrt(mean_j q_j²)`` over the band ``frequencies`` at road amplitude
    Z, with q the ride (``r² |Z_s/Z|``), travel or handling ratio of the
    periodic steady state (docs/model.md §6, §7). The gradient g = dJ/d(log C) is
    exact for the discretised period map, by the implicit function theorem at
    the shooting fixed point (see the module docstring). Two stages in
    theta = log C, clipped to ``C_bounds``:

    1. optax's Adam, with a decaying step, from the linear optimum mapped to C
       (geometric mean of its secant and tangent images), until a step moves theta
       by less than 0.03 (or ``max_iterations`` steps);
    2. safeguarded Newton steps (`jaxsusp._optimality.newton_step_1d`, inside the
       bracket of the gradient's sign changes seen) on g, with the curvature
       h = d²J/dtheta² by a central difference of g (step 1e-3), up to ``max_newton``.

    Convergence test, at the C returned: every periodic solve converged, and either
    C is interior, h > 0 and the estimated distance to the optimum
    ``log_C_error = |g| / h <= xtol`` (so C is within a factor exp(xtol) of C*), or
    C is on a bound with g pointing out of it (a KKT point; ``on_bound``). A small
    last step is not enough. When the test fails at the caps the last iterate is
    returned with ``converged=False`` and a `jaxsusp.Status` saying why.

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
        Adam's first step in log C, > 0.
    max_iterations : int
        Cap on the optax steps, >= 0.
    max_newton : int
        Cap on the Newton steps, >= 0.
    xtol : float
        Largest estimated distance to the optimum in log C accepted, > 0.
    tol, rtol : float
        Shooting tolerance and solver rtol = atol of each periodic solve.

    Returns
    -------
    OrificeOptimum
        C, J, the gradient and curvature, ``log_C_error``, status, and the linear
        optimum with its secant and tangent conductances.

    Raises
    ------
    ValueError
        For an unknown criterion, non-positive amplitude, frequencies, xtol or
        learning rate, negative caps, or bounds not 0 < lo < hi.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.nonlinear import optimum_orifice
    >>> opt = optimum_orifice(jaxsusp.QuarterCar(), 1e-3, [1.0, 2.0, 3.0])  # doctest: +SKIP
    >>> bool(opt.converged), opt.log_C_error <= 1e-3  # doctest: +SKIP
    (True, True)
    """
    lo, hi = _check(criterion, C_bounds, amplitude, frequencies)
    check_positive("xtol", xtol)
    check_positive("learning_rate", learning_rate)
    for name, n in (("max_iterations", max_iterations), ("max_newton", max_newton)):
        if isinstance(n, bool) or int(n) != n or n < 0:
            raise ValueError(f"{name} must be an integer >= 0; got {n!r}")
    o = Orifice(1.0, b, a)  # validates b and a
    f = jnp.atleast_1d(jnp.asarray(frequencies, float))
    Z = jnp.asarray(float(amplitude))
    cfg = _cfg(None, rtol, rtol, 20_000)
    cfg.update(tol=float(tol), max_periods=16, start="describing")
    R_lin = _linear_optimum(car, f, criterion)
    C_sec = (1.0 - B_STAR) / (car.rho_ANR * R_lin)
    C_tan = (1.0 - a) / (R_lin * car.rho_ANR * np.sqrt(car.T_ANR / car.T_0) * float(_phi_a(o)))
    bounds = float(np.log(lo)), float(np.log(hi))
    theta = float(np.clip(0.5 * (np.log(C_sec) + np.log(C_tan)), *bounds))

    seen = {}

    def vg(th):
        if th not in seen:
            seen[th] = _value_and_grad(car, b, a, Z, f, th, criterion, cfg)
        return seen[th]

    bracket = list(bounds)  # g < 0 at bracket[0], > 0 at bracket[1] where seen
    theta, k, near = _adam(vg, theta, bounds, bracket, learning_rate, int(max_iterations))
    n_newton = int(max_newton) if near else 0
    theta, J, g, h, ok, n, stalled = _newton(vg, theta, bounds, bracket, xtol, n_newton)
    cert = certify_1d(theta, J, g, h, *bounds, gtol=np.inf, xtol=xtol, stalled=stalled)
    status = int(cert.status)
    if status == Status.OK and not ok:  # a periodic solve at C did not converge
        status = int(Status.MAX_ITERATIONS)
    converged = status == Status.OK
    C, err = float(np.exp(theta)), float(cert.error)
    if status == Status.FAILED:  # no meaningful value: NaN in every value of the nonlinear model
        C = J = g = h = err = float("nan")
    return OrificeOptimum(
        C, float(J), float(g), k, converged, theta in bounds, R_lin,
        float(C_sec), float(C_tan), err, float(h), n, status,
    )  # fmt: skip


_HANDOVER = 0.03
"""Adam hands over to Newton once a step moves log C by less than this."""
_H_STEP = 1e-3
"""Step in log C of the central difference of the exact gradient (the curvature)."""
_MAX_STEP = 0.25
"""Largest Newton step in log C."""


def _adam(vg, theta, bounds, bracket, learning_rate, max_iterations):
    """The optax stage: (theta, steps, near) with near once a step fell below _HANDOVER."""
    sched = optax.exponential_decay(learning_rate, transition_steps=1, decay_rate=0.95)
    opt = optax.adam(sched, b1=0.5)
    state = opt.init(jnp.asarray(theta))
    for k in range(max_iterations):
        _, g, ok = vg(theta)
        if not np.isfinite(g):  # the periodic solves failed here: no descent direction
            return theta, k, False
        _see(bracket, theta, g)
        upd, state = opt.update(jnp.asarray(g), state)
        new = float(np.clip(theta + float(upd), *bounds))
        step, theta = abs(new - theta), new
        if ok and step < _HANDOVER:
            return theta, k + 1, True
    return theta, max_iterations, max_iterations == 0


def _see(bracket, theta, g):
    """Shrink the bracket [a, b] of the minimiser (g < 0 at a, > 0 at b) with g at theta."""
    if np.isfinite(g):
        if g < 0 and theta > bracket[0]:
            bracket[0] = theta
        elif g > 0 and theta < bracket[1]:
            bracket[1] = theta


def _newton(vg, theta, bounds, bracket, xtol, max_newton):
    """The Newton stage: (theta, J, g, h, solves ok, steps, stalled), J, g, h at theta."""
    for n in range(max_newton + 1):
        J, g, ok = vg(theta)
        _see(bracket, theta, g)
        h = np.nan
        if not (np.isfinite(J) and np.isfinite(g)):
            return theta, J, g, h, ok, n, False
        if not (theta <= bounds[0] and g >= 0) and not (theta >= bounds[1] and g <= 0):
            gp, gm = vg(theta + _H_STEP)[1], vg(theta - _H_STEP)[1]
            h = (gp - gm) / (2 * _H_STEP)
        cert = certify_1d(theta, J, g, h, *bounds, gtol=np.inf, xtol=xtol)
        if (ok and bool(cert.converged)) or n == max_newton or not np.isfinite(J):
            return theta, J, g, h, ok, n, False
        new = float(
            newton_step_1d(theta, g, h, *bounds, max_step=_MAX_STEP, a=bracket[0], b=bracket[1])
        )
        if new == theta:
            return theta, J, g, h, ok, n, True
        theta = new
    raise AssertionError("unreachable")
