"""The linear car on `simulate_road`'s step grid, exactly (docs/model.md §2-§4, §9).

Two references that `simulate_road` computes for the linear car of resistance R_F
(`jaxsusp.criteria.road_state_space` of ``car.design(R_F)``) on the Brownian road
``dz_r = sqrt(W) dB``: the bias of its RMS values from the fixed ShARK step (what its
``step_bias`` field reports), and the exact expectation of the average over a window of
grid times of each squared output, from rest (the known mean of its control variate).
Both are closed forms, with no sampling: a Stein and a Lyapunov equation.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from .._jit import lazy_jit
from .._validate import check_positive
from ..criteria import road_state_space, road_velocity_psd, wk_state_space
from ..model.car import QuarterCar
from ._sde import _expm, _foh

# Doublings of the Stein sums: X_k holds the first 2^k terms, so 64 reach 2^64 steps, past
# any stable mode's decay (the remainder F^(2^k) underflows to zero).
_DOUBLINGS = 64


def _stein(f, q):
    """The solution of ``x = f x f' + q`` for a stable f (spectral radius < 1), (n, n).

    ``x = sum_k f^k q f'^k``, summed by doubling: ``x <- x + F x F'``, ``F <- F²``
    (Smith's method), with matrix products only. A Kronecker-sum solve of the same
    equation is an n² x n² LU, which on the CPU goes to the threaded LAPACK and costs
    more than the whole simulation for n = 13.
    """

    def double(_, c):
        x, fk = c
        return x + fk @ x @ fk.T, fk @ fk

    return jax.lax.fori_loop(0, _DOUBLINGS, double, (q, f))[0]


def _lyapunov(a, q):
    """The solution of ``a p + p a' + q = 0`` for a Hurwitz a, (n, n).

    ``p = int_0^inf e^{a t} q e^{a' t} dt`` is the Stein sum over steps of tau =
    1 / ||a||_inf of ``Phi = e^{a tau}`` and ``Q_tau = int_0^tau e^{a t} q e^{a' t} dt``,
    both from one exponential (Van Loan: ``exp([[-a, q], [0, a']] tau)`` has
    ``e^{a' tau}`` and ``e^{-a tau} Q_tau`` in its second block column).
    """
    n = a.shape[0]
    tau = 1.0 / jnp.max(jnp.sum(jnp.abs(a), axis=1))
    m = jnp.block([[-a, q], [jnp.zeros_like(a), a.T]])
    e = _expm(m * tau)
    phi = e[n:, n:].T
    p = _stein(phi, phi @ e[:n, n:])
    return 0.5 * (p + p.T)


def _window_mean(ss, w, t_b, h, m):
    """E of the average over the m grid times t_b + k h of each output's square, linear car
    from rest: the rows of ``ss.c`` on ``P(t) = P_inf - e^{At} P_inf e^{A't}``.

    The sum over the window is ``sum_{k<m} Phi^k E_0 Phi'^k = S`` with ``Phi = e^{A h}``,
    ``E_0 = e^{A t_b} P_inf e^{A' t_b}``: the Stein equation ``S = Phi S Phi' + E_0 -
    Phi^m E_0 Phi'^m``.
    """
    a, b, c = ss
    p_inf = _lyapunov(a, w * jnp.outer(b, b))
    e_b = _expm(a * t_b)
    e0 = e_b @ p_inf @ e_b.T
    phi = _expm(a * h)
    phi_m = _expm(a * (m * h))
    s = _stein(phi, e0 - phi_m @ e0 @ phi_m.T)
    p_mean = p_inf - s / m
    return jnp.einsum("ij,jk,ik->i", c, p_mean, c)


def _step_bias(ss, h, foh, wk):
    """Relative bias of the four RMS outputs of the linear car ``ss`` from the step h, exact.

    ShARK on the linear SDE ``dx = A x dt + g dB`` is the recurrence
    ``x' = M x + nu``, ``M = I + h A + (h A)² / 2``,
    ``nu = (g + h A g / 2) W + (h A g + h² A² g / 2) H``; with the Wk filter's step
    (``foh``) on the sampled acceleration, a linear recurrence whose stationary covariance
    solves a Stein equation. Returns ``rms_discrete / rms_exact - 1`` (4,), unit noise.
    """
    a, b, c = ss
    A, g = a[:5, :5], b[:5]
    n = wk.a.shape[0]
    c_acc = c[0, :5]
    M = jnp.eye(5) + h * A + 0.5 * h * h * A @ A
    va = g + 0.5 * h * A @ g
    vb = h * A @ g + 0.5 * h * h * A @ (A @ g)
    q = h * jnp.outer(va, va) + (h / 12.0) * jnp.outer(vb, vb)
    g1c = jnp.outer(foh[2], c_acc)
    F = jnp.block([[M, jnp.zeros((5, n))], [jnp.outer(foh[1], c_acc) + g1c @ M, foh[0]]])
    B = jnp.concatenate([jnp.eye(5), g1c])
    P = _stein(F, B @ q @ B.T)
    pad = jnp.zeros(n)
    rows = jnp.stack(
        [
            jnp.concatenate([c_acc, pad]),
            jnp.concatenate([wk.d * c_acc, wk.c]),
            jnp.concatenate([c[2, :5], pad]),
            jnp.concatenate([c[3, :5], pad]),
        ]
    )
    disc = jnp.einsum("ij,jk,ik->i", rows, P, rows)
    cont = jnp.einsum("ij,jk,ik->i", c, _lyapunov(a, jnp.outer(b, b)), c)
    return jnp.sqrt(disc / cont) - 1.0


@lazy_jit()
def _bias(car, resistance, dt):
    wk = wk_state_space()

    def one(r, h):
        return _step_bias(road_state_space(car.design(r), car), h, _foh(wk.a, wk.b, h), wk)

    return jnp.vectorize(one, signature="(),()->(k)")(resistance, dt)


def road_step_bias(car: QuarterCar, resistance, dt) -> jax.Array:
    """Relative bias of `simulate_road`'s four RMS values from its step, for the linear car.

    ShARK on the linear car's SDE ``dx = A x dt + g dB`` (docs/model.md §2-§4, §9) is the
    recurrence ``x' = M x + nu`` with ``M = I + h A + (h A)² / 2`` and
    ``nu = (g + h A g / 2) W + (h A g + h² A² g / 2) H`` (W, H the step's Brownian
    increment and space-time Lévy area); with the Wk filter's exact step on the sampled
    acceleration it is a linear recurrence whose stationary covariance solves a Stein
    equation. The result is ``rms_step / rms_exact - 1`` for the sprung-mass acceleration,
    its Wk-weighted value, the travel and the dynamic tyre force, against the exact
    (continuous-time Lyapunov) values. It does not depend on the road's intensity.
    `simulate_road` reports the largest magnitude over the fields, at its control
    resistance (the tangent one without a control), as ``step_bias``.

    Parameters
    ----------
    car : QuarterCar
        One car (scalar fields).
    resistance : float or array
        Orifice resistance R_F of the linear car, Pa/(kg/s), > 0.
    dt : float or array
        The step h, s, > 0; broadcasts with ``resistance``.

    Returns
    -------
    jax.Array
        Shape ``broadcast(resistance, dt).shape + (4,)``: acceleration, Wk-weighted
        acceleration, travel, tyre force (dimensionless).

    Raises
    ------
    ValueError
        For a resistance or step not in (0, inf).

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.nonlinear import road_step_bias
    >>> b = road_step_bias(jaxsusp.QuarterCar.paper_table1(), 4e6, 2e-3)
    >>> b.shape, bool(abs(b).max() < 1.5e-3)
    ((4,), True)
    """
    check_positive("resistance (Pa/(kg/s))", resistance)
    check_positive("dt (s)", dt)
    return _bias(car, jnp.asarray(resistance, float), jnp.asarray(dt, float))


@lazy_jit()
def _window(car, resistance, w, start, dt, n_times):
    def one(r, ww, t_b, h):
        return _window_mean(road_state_space(car.design(r), car), ww, t_b, h, n_times)

    return jnp.vectorize(one, signature="(),(),(),()->(k)")(resistance, w, start, dt)


def road_window_mean_square(
    car: QuarterCar, resistance, road_class: str, speed, *, start, dt, n_times: int
) -> jax.Array:
    """Expected average of the linear car's squared outputs over a window of grid times, from rest.

    The linear car of resistance R_F starts at rest at t = 0 on the road
    ``dz_r = sqrt(W) dB``, ``W = (2 pi n0)² Gd(n0) V / 2`` (docs/model.md §9); its state
    covariance is then ``P(t) = P_inf - e^{A t} P_inf e^{A' t}``, with ``P_inf`` the
    stationary (Lyapunov) one. The result is, for each output y of
    `jaxsusp.criteria.road_state_space` (acceleration, Wk-weighted acceleration, travel,
    tyre force), ``(1/n) sum_k E[y(t_k)²]`` over the ``n = n_times`` grid times
    ``t_k = start + k dt``, summed in closed form (a Stein equation). With ``start`` the
    burn-in on the step grid, ``dt`` the step and ``n_times`` the steps after it, it is
    the exact mean of the per-path mean squares of `simulate_road`'s control car.

    Parameters
    ----------
    car : QuarterCar
        One car (scalar fields).
    resistance : float or array
        Orifice resistance R_F, Pa/(kg/s), > 0.
    road_class : str
        ISO 8608 class, ``"A"`` to ``"H"``.
    speed : float or array
        V, m/s, > 0.
    start : float or array
        First grid time, s, >= 0.
    dt : float or array
        Spacing of the grid times, s, > 0 (all array arguments broadcast).
    n_times : int
        Number of grid times, >= 1.

    Returns
    -------
    jax.Array
        Shape ``broadcast shape + (4,)``: mean squares in (m/s²)², (m/s²)², m² and N².

    Raises
    ------
    ValueError
        For an unknown road class, a resistance, speed or dt not in (0, inf), a negative
        start or n_times not an integer >= 1.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.nonlinear import road_window_mean_square
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> ms = road_window_mean_square(car, 1e6, "B", 20.0, start=2.0, dt=2e-3, n_times=500)
    >>> ms.shape
    (4,)
    """
    check_positive("resistance (Pa/(kg/s))", resistance)
    check_positive("dt (s)", dt)
    start = jnp.asarray(start, float)
    if not bool(jnp.all(start >= 0)):
        raise ValueError(f"start (s) must be >= 0; got {start!r}")
    if isinstance(n_times, bool) or int(n_times) != n_times or n_times < 1:
        raise ValueError(f"n_times must be an integer >= 1; got {n_times!r}")
    w = 0.5 * road_velocity_psd(road_class, speed)
    as_f = lambda x: jnp.asarray(x, float)  # noqa: E731
    return _window(car, as_f(resistance), as_f(w), start, as_f(dt), as_f(int(n_times)))
