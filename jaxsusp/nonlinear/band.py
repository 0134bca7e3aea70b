"""A band criterion of the periodic steady state and its exact derivative in log C.

For a road amplitude Z and a band of frequencies f_j, the criterion is the RMS
over the band of a first-harmonic ratio of the periodic steady state
(docs/model.md §6 and §7):

    J(C) = sqrt( mean_j  q_j(C)² ),   q = r² |Z_s/Z| (ride), |(Z_s - Z_u)/Z| (travel),
                                          |1 - Z_u/Z| (handling),  r = 2 pi f / omega_s.

Its derivative in theta = log C comes from the implicit function theorem on the
shooting fixed point P(y*; theta) = y*: with the monodromy M = dP/dy,
``dy*/dtheta = -(M - I)^{-1} dP/dtheta`` and ``dH/dtheta = dH/dy dy*/dtheta +
dH/dtheta``, all from one forward-mode pass (six tangents) through one period
at y*; the integrator is never differenced. `jaxsusp.optimise.optimum_orifice`
minimises J over C with it.
"""

from __future__ import annotations

from typing import NamedTuple

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

from .._jit import lazy_filter_jit
from .._status import Status
from .._validate import check_positive
from ..model.car import QuarterCar
from . import _shooting
from .field import _cfg, _in_phase, _runtime, _scales, _vector_field
from .orifice import Orifice
from .profiles import Harmonic

_CRITERIA = ("ride", "travel", "handling")


class BandCriterion(NamedTuple):
    """Result of `band_criterion` (scalars)."""

    value: float
    """J at C (dimensionless RMS over the band)."""
    gradient: float
    """dJ/d(log C) at C (implicit function theorem at the shooting fixed points)."""
    status: int
    """`jaxsusp.Status` code: OK (every periodic solve converged), MAX_ITERATIONS (some
    shooting hit its period cap: J and the gradient are those of the last iterates) or
    FAILED (non-finite J or gradient, e.g. an unphysical state: NaN values)."""

    @property
    def converged(self) -> bool:
        """Every periodic solve of the band converged (a view of ``status``)."""
        return self.status == Status.OK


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


def band_criterion(
    car: QuarterCar,
    orifice: Orifice,
    amplitude,
    frequencies,
    criterion: str = "ride",
    *,
    tol: float = 1e-7,
    rtol: float = 1e-9,
) -> BandCriterion:
    """J(C), an RMS over a band of the periodic steady state, and dJ/d(log C).

    ``J = sqrt(mean_j (w_j |q_j|)²)`` over the band ``frequencies`` at road amplitude
    Z, with q the ride (``r² |Z_s/Z|``, r = 2 pi f / omega_s), travel (``|(Z_s -
    Z_u)/Z|``) or handling (``|1 - Z_u/Z|``) first-harmonic ratio of the periodic
    steady state found by shooting (docs/model.md §6, §7). The gradient is exact
    for the discretised period map, by the implicit function theorem at each
    fixed point (see the module docstring); the integrator is never differenced.

    Parameters
    ----------
    car : QuarterCar
        The car.
    orifice : Orifice
        One orifice (scalar fields); C in m³/(s Pa).
    amplitude : float
        Road amplitude Z, m, > 0.
    frequencies : array, shape (F,)
        The band, Hz, > 0 (uniform weights).
    criterion : {"ride", "travel", "handling"}
        Which ratio.
    tol, rtol : float
        Shooting tolerance (scaled states) and solver rtol = atol of each periodic solve.

    Returns
    -------
    BandCriterion
        value, gradient and status (``converged``).

    Raises
    ------
    ValueError
        For an unknown criterion, a non-positive amplitude or frequency, or an
        invalid orifice.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.nonlinear import Orifice, band_criterion
    >>> j = band_criterion(jaxsusp.QuarterCar(), Orifice(20e-9), 1e-3, [1.0, 2.0])  # doctest: +SKIP
    >>> bool(j.converged), j.gradient < 0  # doctest: +SKIP
    (True, True)
    """
    if criterion not in _CRITERIA:
        raise ValueError(f"criterion must be one of {_CRITERIA}; got {criterion!r}")
    check_positive("amplitude (m)", amplitude)
    check_positive("frequencies (Hz)", frequencies)
    check_positive("tol", tol)
    check_positive("rtol", rtol)
    C = np.asarray(orifice.C, float)
    if C.ndim != 0:
        raise ValueError(f"orifice must be one orifice (scalar C); got C of shape {C.shape}")
    f = jnp.atleast_1d(jnp.asarray(frequencies, float))
    cfg = _cfg(None, rtol, rtol, 20_000)
    cfg.update(tol=float(tol), max_periods=16, start="describing")
    theta = float(np.log(float(C)))
    J, g, ok = _value_and_grad(
        car, float(orifice.b), float(orifice.a), jnp.asarray(float(amplitude)), f, theta,
        criterion, cfg,
    )  # fmt: skip
    if not (np.isfinite(J) and np.isfinite(g)):
        return BandCriterion(float("nan"), float("nan"), int(Status.FAILED))
    return BandCriterion(J, g, int(Status.OK if ok else Status.MAX_ITERATIONS))
