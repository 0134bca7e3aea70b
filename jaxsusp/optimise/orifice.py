"""The orifice optimised on the nonlinear model, gradients through the periodic solve.

The criterion J(C) is `jaxsusp.nonlinear.band_criterion`: the RMS over a band of
a first-harmonic ratio of the periodic steady state at road amplitude Z
(docs/model.md §6, §7), with its exact derivative in theta = log C by the implicit
function theorem at the shooting fixed points. The start is the linear model's
optimum on the same band, found by the package's one 1-D safeguarded secant
(`jaxsusp.optimise._secant`) and certified by `jaxsusp._optimality.certify_1d`;
optax's Adam then descends in theta within ``C_bounds``, and safeguarded Newton
steps on the exact gradient finish.
"""

from __future__ import annotations

from typing import NamedTuple

import jax.numpy as jnp
import numpy as np
import optax

from .._jit import lazy_filter_jit
from .._optimality import certify_1d, newton_step_1d
from .._status import Status
from .._validate import check_positive
from ..model.car import QuarterCar
from ..model.transfer import transmissibility
from ._secant import _secant_1d

_CRITERIA = ("ride", "travel", "handling")
_LINEAR_FIELD = {"ride": "mu", "travel": "eta", "handling": "tau"}
_R_BOUNDS = (1e4, 1e10)
"""Bounds of the linear model's R_F, Pa/(kg/s), for the start."""
_LINEAR_GRID = 97
"""Points of the log grid of the linear start (then secant steps on the exact f')."""


def _nonlinear():
    """`jaxsusp.nonlinear`, loaded on first use (it imports diffrax; `import jaxsusp` does not)."""
    from .. import nonlinear

    return nonlinear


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


def _linear_criterion(car, t, r, criterion):
    """J of the linear model (docs/model.md §4) at R_F = exp(t) over r = omega / omega_s."""
    tr = transmissibility(car.design(jnp.exp(t)), r)
    w = r**2 if criterion == "ride" else jnp.ones_like(r)
    return jnp.sqrt(jnp.mean((w * getattr(tr, _LINEAR_FIELD[criterion])) ** 2))


@lazy_filter_jit()
def _linear_kernel(car, r, criterion):
    lo, hi = (float(np.log(x)) for x in _R_BOUNDS)

    def fun(t, i):
        return _linear_criterion(car, t, r, criterion), jnp.zeros(())

    t0 = jnp.full(1, 0.5 * (lo + hi))
    t, f, g, h, _, status, _, _ = _secant_1d(fun, lo, hi, _LINEAR_GRID, t0, jnp.zeros(1))
    return t[0], f[0], g[0], h[0], status[0]


def _linear_optimum(car, f, criterion):
    """The linear model's optimal R_F, Pa/(kg/s), and its `jaxsusp.Status` code.

    A log grid over ``_R_BOUNDS``, then Illinois secant steps on the exact dJ/dlog R_F,
    certified by `certify_1d` (|f'| <= GRAD_TOL f, f'' > 0, or a KKT point on a bound).
    """
    r = 2 * jnp.pi * jnp.asarray(f, float) / car.omega_s
    t, _, _, _, status = _linear_kernel(car, r, criterion)
    return float(np.exp(float(t))), int(status)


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
    periodic steady state (docs/model.md §6, §7): `jaxsusp.nonlinear.band_criterion`,
    whose gradient g = dJ/d(log C) is exact for the discretised period map (the
    implicit function theorem at the shooting fixed point). Three stages in
    theta = log C, clipped to ``C_bounds``:

    0. the start: the linear model's optimal R_F on the same band and criterion
       (a log grid, then the safeguarded secant of the lines of minima on the exact
       derivative, certified to ``|dJ/dlog R_F| <= 1e-8 J``), mapped to C as the
       geometric mean of its secant and tangent images;
    1. optax's Adam, with a decaying step, until a step moves theta by less than
       0.03 (or ``max_iterations`` steps);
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
        Bounds of C, m³/(s Pa), 0 < lo < hi. Default (1e-9, 300e-9): a nearly
        closed to a wide-open orifice of the paper's car.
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
    >>> from jaxsusp.optimise import optimum_orifice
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
    nl = _nonlinear()
    unit = nl.Orifice(1.0, b, a)  # validates b and a; R_F of C is R_F(1) / C for both maps
    f = np.atleast_1d(np.asarray(frequencies, float))
    R_lin, _ = _linear_optimum(car, f, criterion)
    C_sec = float(nl.secant_resistance(car, unit)) / R_lin
    C_tan = float(nl.tangent_resistance(car, unit)) / R_lin
    bounds = float(np.log(lo)), float(np.log(hi))
    theta = float(np.clip(0.5 * (np.log(C_sec) + np.log(C_tan)), *bounds))

    seen = {}

    def vg(th):
        if th not in seen:
            o = nl.Orifice(float(np.exp(th)), b, a)
            j = nl.band_criterion(car, o, amplitude, f, criterion, tol=tol, rtol=rtol)
            seen[th] = j.value, j.gradient, bool(j.converged)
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
    if theta in bounds:  # exactly the bound given, not exp(log(bound))
        C = lo if theta == bounds[0] else hi
    if status == Status.FAILED:  # no meaningful value: NaN in every value of the nonlinear model
        C = J = g = h = err = float("nan")
    return OrificeOptimum(
        C, float(J), float(g), k, converged, theta in bounds, R_lin,
        C_sec, C_tan, err, float(h), n, status,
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
