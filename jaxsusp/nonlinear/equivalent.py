"""The nonlinear car on an ISO 8608 road by statistical (equivalent) linearisation.

docs/nonlinear.md ("Equivalent linearisation") writes the method down. In short:
the linear car of docs/model.md §9 with an orifice resistance R has Gaussian
stationary states; across the orifice its pressure difference is

    dp = P_1 - P_2 = -(k_v1 / A_0) (e - d)

(e the suspension extension, d the Zener damper's extension), and the spring's
pressure change is ``p_1 = -(k_v1 e - (k_s - k_sv) d) / A_0``. The ISO 6358 flow
G(P_1, P_2) of docs/model.md §7 is replaced by the linear law ``G = dp / R_eq``
that minimises the mean-square error under those Gaussian statistics,

    1 / R_eq = E[G dp] / E[dp²],

and R is iterated to the self-consistent ``R = R_eq(R)`` (secant steps in log R)
through the exact Lyapunov solve of the linear car (`road_state_covariance`). The
mean travel (the nonlinear spring and orifice rectify) then solves ``E[F_as] = m_s g``
and ``E[G] = 0`` over the Gaussian fluctuations, and the responses are those of the
car linearised at that mean ride height, with R = R_eq(R) solved again there. The
fixed points are differentiated by the implicit function theorem (a
`jax.custom_jvp`), not through the iterations.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
from jax.custom_derivatives import SymbolicZero

from .. import _xarray_base
from .._jit import lazy_jit, pad_batch
from .._status import Status, nan_where_failed, status_code
from .._validate import check_interval, check_positive, is_traced
from ..criteria import (
    RoadResponse,
    road_state_space,
    road_velocity_psd,
    wk_state_space,
)
from ..criteria.lyapunov import lyapunov
from ..model.car import QuarterCar
from ._batch import _broadcast_vmap
from .contacts import Contacts
from .orifice import Orifice, _flow, _orifice_valid, tangent_resistance

# Gaussian expectations over dp = sigma u (u >= 0 on each sign): Gauss-Legendre in
# t = sqrt(u) (u = t², du = 2 t dt), which removes the square-root branch point of the
# subsonic flow at dp = 0, on two panels split where the laminar branch ends (a kink),
# for each node of the mean pressure given dp (Gauss-Hermite, probabilists'). The
# Gaussian tail beyond |u| = 8.5 weighs < 1e-16.
_N_DP = 16
_T_MAX = math.sqrt(8.5)
_X, _W_X = np.polynomial.legendre.leggauss(_N_DP)
_XI, _W_XI = np.polynomial.hermite_e.hermegauss(3)
_W_XI = _W_XI / math.sqrt(2 * math.pi)
_SIGNS = np.array([1.0, -1.0])
_G_V_A = float(road_velocity_psd("A", 1.0))  # class A's road velocity PSD per m/s


class EquivalentRoadResponse(NamedTuple):
    """Stationary RMS response of the nonlinear car on an ISO 8608 road by equivalent
    linearisation (`equivalent_road_response`); every field has the batch shape.

    The five response fields are those of `jaxsusp.criteria.RoadResponse` (SI), for the
    linear car with the equivalent resistance ``R_eq``. ``converged`` is a view of
    ``status``: True only where the returned ``R_eq`` passed the fixed-point test
    ``residual < tol`` evaluated at that ``R_eq``.
    """

    acc_rms: jax.Array
    """Sprung-mass vertical acceleration, m/s²."""
    acc_wk_rms: jax.Array
    """The same, weighted by ISO 2631-1 Wk, m/s²."""
    travel_rms: jax.Array
    """Suspension travel z_s - z_u, m."""
    tyre_force_rms: jax.Array
    """Dynamic tyre force k_t (z_r - z_u), N."""
    tyre_load_ratio: jax.Array
    """tyre_force_rms over the static wheel load (m_s + m_u) g."""
    R_eq: jax.Array
    """Equivalent linear resistance of the orifice, Pa/(kg/s), for the car linearised at
    its mean ride height (the responses' car)."""
    dp_rms: jax.Array
    """RMS pressure difference P_1 - P_2 across the orifice at R_eq, Pa."""
    mean_travel: jax.Array
    """Mean travel z_s - z_u from static equilibrium (rectification by the nonlinear spring
    and orifice), m; included in travel_rms."""
    residual: jax.Array
    """The fixed-point test's value at the returned point: the largest of |R_eq(R) - R| / R
    (at rest and at the mean ride height) and the mean equations' residual (mean force
    over k_sv std(travel), mean flow over dp_rms / R_eq)."""
    iterations: jax.Array
    """Steps taken by the three solves together."""
    status: jax.Array
    """`jaxsusp.Status` code: OK (converged), MAX_ITERATIONS, STALLED or FAILED (all NaN)."""
    stops_within_reach: jax.Array
    """The mean travel plus or minus ``k_sigma`` standard deviations reaches a stop of
    ``contacts``, an end of a tabulated spring's table, or where the spring's laws
    continued straight from h_0 leave no volume or no area (the Gaussian statistics put
    the stops within reach: the result does not hold there)."""
    lift_off_within_reach: jax.Array
    """``k_sigma`` times tyre_load_ratio reaches 1 (the wheel would leave the road)."""
    reach_rate: jax.Array
    """Expected number of times a second that the Gaussian travel reaches the nearer of a
    stop of ``contacts``, an end of a tabulated spring's table and an end of the laws
    (as ``stops_within_reach``) on each side (Rice's formula, both sides summed), 1/s. ``stops_within_reach`` asks where the travel is at an
    instant; this asks how often a drive gets there: over T seconds about
    ``reach_rate * T`` times, and at least once with probability about
    ``1 - exp(-reach_rate * T)`` (docs/nonlinear.md, "Stops")."""

    @property
    def converged(self):
        """True where the fixed-point test held at the returned R_eq (``status == OK``)."""
        return Status.is_ok(self.status)

    def to_xarray(self, coords=None, dims=None, **inputs):
        """As `jaxsusp._xarray.to_xarray`: every field a variable with units."""
        return _to_xarray(self, coords, dims, **inputs)


_SPEC = {
    "acc_rms": ("m/s^2", "RMS sprung-mass vertical acceleration"),
    "acc_wk_rms": ("m/s^2", "RMS sprung-mass acceleration weighted by ISO 2631-1 Wk"),
    "travel_rms": ("m", "RMS suspension travel z_s - z_u"),
    "tyre_force_rms": ("N", "RMS dynamic tyre force k_t (z_r - z_u)"),
    "tyre_load_ratio": ("1", "RMS tyre force over the static wheel load (m_s + m_u) g"),
    "R_eq": ("Pa/(kg/s)", "equivalent linear resistance of the orifice"),
    "dp_rms": ("Pa", "RMS pressure difference across the orifice"),
    "mean_travel": ("m", "mean travel from static equilibrium (included in travel_rms)"),
    "residual": ("1", "max of |R_eq(R) - R| / R and the scaled mean-equation residual"),
    "iterations": ("1", "steps of the fixed-point solves"),
    "status": ("1", "jaxsusp.Status code (0 OK: converged)"),
    "stops_within_reach": ("1", "mean +- k_sigma std of the travel reaches a stop"),
    "lift_off_within_reach": ("1", "k_sigma tyre_load_ratio reaches 1"),
    "reach_rate": ("1/s", "expected rate at which the travel reaches a stop or table end"),
}
_to_xarray = _xarray_base._plain("EquivalentRoadResponse", _SPEC)


def _pressure_rows(car):
    """Rows (on the states e, d) of dp = P_1 - P_2 and of the mean pressure change
    (p_1 + p_2) / 2 in the linear car, Pa/m (docs/nonlinear.md)."""
    k_d = car.k_v1 - car.k_v12  # = k_s - k_sv, the Zener branch
    C_1 = car.V_10 / (car.n * car.R * car.T_0)
    row_1 = jnp.stack([-car.k_v1, k_d]) / car.A_0  # p_1
    row_2 = jnp.stack([jnp.zeros_like(k_d), -C_1 * k_d / car.C_2]) / car.A_0  # p_2
    # p_1 - p_2 = -(k_v1 / A_0)(e - d) exactly: k_d (1 + C_1 / C_2) = k_v1.
    row_dp = jnp.stack([-car.k_v1, car.k_v1]) / car.A_0
    return row_dp, 0.5 * (row_1 + row_2)


def _orifice_moments(car, orifice, var_dp, cov_m, var_m):
    """(E[dp²] / E[G dp], sigma) of the ISO 6358 flow for dp = P_1 - P_2 and the mean
    pressure change pm = (P_1 + P_2) / 2 - P_0 jointly Gaussian about the rest state:
    var(dp) = var_dp = sigma², cov(pm, dp) = cov_m, var(pm) = var_m, in Pa²."""
    var_dp = jnp.maximum(var_dp, (1e-9 * car.P_0) ** 2)
    sigma = jnp.sqrt(var_dp)
    beta = cov_m / var_dp  # pm given dp: mean beta dp, spread s_c
    s_c = jnp.sqrt(jnp.maximum(var_m - cov_m * beta, 0.0))
    sgn = jnp.asarray(_SIGNS)[:, None, None]
    xi = jnp.asarray(_XI)[None, :, None]
    # Where the laminar branch ends, |dp| = (1 - a) P_U with P_U = P_0 + pm + |dp| / 2.
    one_a = 1.0 - orifice.a
    dp_lam = one_a * (car.P_0 + s_c * xi) / (1.0 - one_a * (0.5 + beta * sgn))
    t_l = jnp.sqrt(jnp.clip(dp_lam / sigma, 0.0, _T_MAX**2))
    x, w_x = jnp.asarray(_X), jnp.asarray(_W_X)
    t = jnp.concatenate([0.5 * t_l * (x + 1.0), t_l + 0.5 * (_T_MAX - t_l) * (x + 1.0)], axis=-1)
    dt = jnp.concatenate([0.5 * t_l * w_x + 0.0 * x, 0.5 * (_T_MAX - t_l) * w_x + 0.0 * x], axis=-1)
    u = t**2
    w = dt * 2.0 * t * jnp.exp(-0.5 * u**2) / math.sqrt(2 * math.pi)
    w = w * jnp.asarray(_W_XI)[None, :, None]
    dp = sgn * sigma * u
    pm = beta * dp + s_c * xi
    G = _flow(
        car.P_0 + pm + 0.5 * dp,
        car.P_0 + pm - 0.5 * dp,
        orifice,
        car.T_0,
        car.P_0,
        car.n,
        car.rho_ANR,
        car.T_ANR,
    )
    return jnp.sum(w * dp**2) / jnp.sum(w * G * dp), sigma


def _covariances(car, speed_a, R):
    """Covariance P (5, 5) of the car's states `jaxsusp.criteria.STATES` (SI) with orifice
    resistance R on the class-A road at speed_a, the moments (var dp, cov(pm, dp),
    var pm) of its orifice pressures (Pa²), and its `RoadStateSpace`.

    P solves the Lyapunov equation of docs/model.md §9 for the car's block, as
    `road_state_covariance` does, by the symmetric solve (15 unknowns), in time units
    of 1/omega_s so that the matrix entries are O(1..100)."""
    ss = road_state_space(car.design(R), car)
    omega = car.omega_s
    w = 0.5 * _G_V_A * speed_a  # two-sided intensity of the white road velocity
    P = lyapunov(ss.a[:5, :5] / omega, jnp.outer(ss.b[:5], ss.b[:5]) * (w / omega))
    row_dp, row_m = _pressure_rows(car)
    Q = P[:2, :2]
    return P, (row_dp @ Q @ row_dp, row_m @ Q @ row_dp, row_m @ Q @ row_m), ss


def _at_mean(car, mean_travel):
    """The car linearised at its mean ride height h_0 + mean_travel (levelled there: the
    rest pressure holds m_s g on the area at that height). A mean beyond half-way to an
    end of the spring's laws (`_law_ends`, a table's ends) is held there: such a result is
    far outside the model (and flagged), but stays finite."""
    lo, hi = car.spring.height_range()
    bump, rebound = _law_ends(car)
    bump = jnp.minimum(bump, car.h_0 - lo)
    rebound = jnp.minimum(rebound, hi - car.h_0)
    return eqx.tree_at(
        lambda c: c.h_0, car, car.h_0 + jnp.clip(mean_travel, -0.5 * bump, 0.5 * rebound)
    )


def _log_r(car, orifice, speed_a, u):
    """log R_eq(R) - log R at R = e^u for the linear car ``car``, and its covariance."""
    P, moments, _ = _covariances(car, speed_a, jnp.exp(u))
    return jnp.log(_orifice_moments(car, orifice, *moments)[0]) - u, P


def _residuals(car, orifice, speed_a, x):
    """The equations at x = (log R at rest, mean travel, mean air-mass change, log R at
    the mean ride height) (4,): log R_eq(R) - log R on the car linearised at rest, the
    scaled mean equations at its fluctuations, and log R_eq(R) - log R on the car
    linearised at the mean ride height."""
    r_0, P = _log_r(car, orifice, speed_a, x[0])
    mean = _mean_equations(car, orifice, P[:2, :2], jnp.exp(x[0]))(x[1:3])
    r_1, _ = _log_r(_at_mean(car, x[1]), orifice, speed_a, x[3])
    return jnp.concatenate([r_0[None], mean, r_1[None]])


def _passes(f, tol):
    """The fixed-point test on the residuals f of `_residuals`."""
    return jnp.all(jnp.abs(jnp.expm1(f[jnp.array([0, 3])])) < tol) & (
        jnp.max(jnp.abs(f[1:3])) < tol
    )


def _solve_log_r(car, orifice, speed_a, u0, n0, tol, max_iterations):
    """Secant steps on r(u) = log R_eq(e^u) - u for the linear car ``car`` from u0 (one
    Lyapunov solve and one orifice expectation a pass): the first a plain contracting
    step u + r (R = R_eq(R)), and a plain step wherever the secant slope is doubtful
    (r' = s - 1 with s = dlog R_eq/dlog R < 1 on physical cases), each at most 2. Stops
    when the test holds at u, on a non-finite or vanishing step, or when the step count,
    starting at n0, reaches max_iterations. Returns (u, r, P, steps, stalled)."""

    def body(s):
        u, r, u_prev, r_prev, P, n, _, _, fresh = s
        ok = ~fresh & (jnp.abs(jnp.expm1(r)) < tol)
        du_u = u - u_prev
        dr = (r - r_prev) / jnp.where(du_u != 0, du_u, 1.0)
        secant = (du_u != 0) & (dr < -0.1)
        du = jnp.clip(jnp.where(secant, -r / jnp.where(secant, dr, -1.0), r), -2.0, 2.0)
        u_new = u + du
        go = ~fresh & ~ok & (n < max_iterations) & jnp.isfinite(r) & jnp.isfinite(u_new)
        go = go & (u_new != u)
        r_new, P_new = _log_r(car, orifice, speed_a, jnp.where(go, u_new, u))
        keep = lambda a, b: jnp.where(go, a, b)  # noqa: E731
        take = lambda a, b: jnp.where(go | fresh, a, b)  # noqa: E731
        stalled = ~fresh & ~ok & (n < max_iterations) & ~go
        return keep(u_new, u), take(r_new, r), keep(u, u_prev), \
            keep(r, jnp.where(fresh, r_new, r_prev)), take(P_new, P), n + go, ~go & ~fresh, \
            stalled, jnp.zeros_like(fresh)  # fmt: skip

    # The first pass evaluates r(u0) (the loop's one copy of the Lyapunov solve).
    false = jnp.zeros((), bool)
    r0, P0 = jnp.zeros_like(u0), jnp.zeros((5, 5), u0.dtype)
    s0 = (u0, r0, u0, r0, P0, n0, false, false, ~false)
    s = jax.lax.while_loop(lambda s: ~s[6], body, s0)
    return s[0], s[1], s[4], s[5], s[7]


def _solve_means(car, orifice, P, u, y0, h, n, tol, max_iterations):
    """The mean equations at the covariance P (5, 5) of the car linearised at rest with
    log R = u, from y0 (the means in units of their difference steps h). Returns
    (y, f(y), steps, stalled), the step count starting at n.

    Newton steps with a forward-difference Jacobian taken at y0, Broyden updates after
    it (up to `_BROYDEN_PASSES`), then, for a case they leave unsolved (strongly
    nonlinear: a travel far out of the spring's range), Newton steps from the best point
    seen, the first with Broyden's Jacobian and each after with a fresh difference
    Jacobian. One loop of one mean-equation evaluation a pass does it all: a pass is a
    step (or, first, the start itself) or one difference column (``col`` 1, 2), so the
    program holds one copy of the equations. In a batch where every case is solved by
    Broyden's passes, no Newton pass is taken.
    """
    mean = _mean_equations(car, orifice, P[:2, :2], jnp.exp(u))
    zero, false = jnp.zeros((), jnp.int32), jnp.zeros((), bool)
    eye = jnp.eye(2)
    INIT, BROYDEN, NEWTON = 0, 1, 2

    def body(s):
        y, m, J, n, k, mode, col, _, stalled, best = s
        ok = jnp.max(jnp.abs(m)) < tol
        det = J[0, 0] * J[1, 1] - J[0, 1] * J[1, 0]
        dy = -jnp.stack([J[1, 1] * m[0] - J[1, 0] * m[1], J[0, 0] * m[1] - J[0, 1] * m[0]])
        y_new = y + dy / det
        stepping = (col == 0) & (mode != INIT)
        go = stepping & ~ok & (n < max_iterations) & jnp.all(jnp.isfinite(m))
        go = go & jnp.all(jnp.isfinite(y_new)) & jnp.any(y_new != y)
        y_new = jnp.where(go, y_new, y)
        z = jnp.where(col == 0, y_new, y + eye[jnp.maximum(col - 1, 0)])
        f = mean(h * z)
        # A difference column, or the start's value.
        column = J.at[jnp.maximum(col - 1, 0)].set(f - m)
        J_col = jnp.where(col > 0, column, J)
        m_col = jnp.where((col == 0) & (mode == INIT), f, m)
        # A Broyden step: J <- J + dy (df - J dy)^T / |dy|².
        d = y_new - y
        jdy = J[0] * d[0] + J[1] * d[1]
        J_b = J + jnp.outer(d, f - m - jdy) / jnp.maximum(d @ d, 1e-300)
        broyden = stepping & (mode == BROYDEN)
        keep = lambda a, b: jnp.where(go, a, b)  # noqa: E731
        m_b = keep(f, m)
        better = broyden & (jnp.max(jnp.abs(m_b)) < jnp.max(jnp.abs(best[1])))
        best = jax.tree_util.tree_map(lambda a, b: jnp.where(better, a, b), (y_new, m_b, J_b), best)
        start = (col == 2) & (mode == INIT)  # J0 complete: best starts there
        best = jax.tree_util.tree_map(lambda a, b: jnp.where(start, a, b), (y, m, J_col), best)
        # Broyden stops: on to Newton from the best point seen (done there if solved).
        switch = broyden & ~(go & (k < _BROYDEN_PASSES))
        done_at_best = (jnp.max(jnp.abs(best[1])) < tol) | (n + go >= max_iterations)
        newton = stepping & (mode == NEWTON)
        # After a Newton step the next two passes take a fresh Jacobian, unless no step
        # would follow (solved or out of steps).
        m_n = keep(f, m)
        more = go & ~(jnp.max(jnp.abs(m_n)) < tol) & (n + 1 < max_iterations)
        y_out = jnp.where(switch, best[0], y_new)
        m_out = jnp.where(switch, best[1], jnp.where(broyden, m_b, jnp.where(newton, m_n, m_col)))
        J_out = jnp.where(switch, best[2], jnp.where(broyden, keep(J_b, J), J_col))
        mode_out = jnp.where(start, BROYDEN, jnp.where(switch, NEWTON, mode))
        col_out = jnp.where(
            (mode == INIT) | (col > 0), (col + 1) % 3, jnp.where(newton & more, 1, 0)
        )
        done = jnp.where(switch, done_at_best, newton & ~more)
        stalled = jnp.where(
            switch, false, jnp.where(newton, ~ok & (n < max_iterations) & ~go, stalled)
        )
        return (y_out, m_out, J_out, n + go, k + broyden, mode_out, col_out, done, stalled,
                best)  # fmt: skip

    m0, J0 = jnp.zeros(2), jnp.zeros((2, 2))
    s0 = (y0, m0, J0, n, zero, zero + INIT, zero, false, false, (y0, m0, J0))
    y, m, _, n, _, _, _, _, stalled, _ = jax.lax.while_loop(lambda s: ~s[7], body, s0)
    return y, m, n, stalled


def _solve(params, x0, tol, max_iterations):
    """Solve the four equations of `_residuals` from x0; returns x and aux (the
    residuals at x, steps taken, stalled).

    The equations are triangular, so they are solved in turn. log R at rest does not
    depend on the means: `_solve_log_r` (secant steps). Then the means, at the covariance
    of that log R (`_solve_means`, Newton-Broyden). Then log R on the car linearised at
    the mean ride height, from log R at rest. Each loop stops when its test holds at its
    current point (so the returned point is the tested one), on a non-finite or vanishing
    step, or when the three together have taken ``max_iterations`` steps. The steps only
    steer: the test is on the residuals themselves, and gradients come from the implicit
    function theorem (`_fixed_point`).

    The two log R solves are one loop of two stages, the car linearised at rest (a mean
    of 0: the car itself) and then at the mean ride height, the means solved in the
    first only (a `jax.lax.cond` on the stage, which `jax.vmap` keeps a branch): one copy
    of each solve in the program, where there were two of the log R solve (XLA's compile
    time grows with the copies; the solve alone, vmapped over 16 cases, compiled in 22.6
    CPU s with two and 16.1 with one on jax 0.12.1).
    """
    car, orifice, speed_a = params
    h = _difference_steps(car)[1:3]
    zero = jnp.zeros((), jnp.int32)
    false = jnp.zeros((), bool)

    def stage(k, s):
        u_rest, r_rest, y, m, _, _, n, stalled = s
        first = k == 0
        lin = _at_mean(car, jnp.where(first, 0.0, h[0] * y[0]))
        u, r, P, n, stalled_r = _solve_log_r(
            lin, orifice, speed_a, jnp.where(first, x0[0], u_rest), n, tol, max_iterations
        )
        y, m, n, stalled_m = jax.lax.cond(
            first,
            lambda: _solve_means(car, orifice, P, u, y, h, n, tol, max_iterations),
            lambda: (y, m, n, false),
        )
        u_rest, r_rest = jnp.where(first, u, u_rest), jnp.where(first, r, r_rest)
        return u_rest, r_rest, y, m, u, r, n, stalled | stalled_r | stalled_m

    f0 = jnp.zeros_like(x0[0])
    s = (x0[0], f0, x0[1:3] / h, jnp.zeros(2), x0[3], f0, zero, false)
    u, r, y, m, u_1, r_1, n, stalled = jax.lax.fori_loop(0, 2, stage, s)
    x = jnp.concatenate([u[None], h * y, u_1[None]])
    f = jnp.concatenate([r[None], m, r_1[None]])
    return x, (f, n.astype(f.dtype), stalled.astype(f.dtype))


_BROYDEN_PASSES = 8


def _difference_steps(car):
    """Forward-difference steps of (log R, mean travel m, mean air mass kg, log R): 1e-6
    of log R, 1e-6 of the static deflection m_s g / k_sv and 1e-7 of the spring's air mass."""
    rho0 = car.P_0 / (car.R * car.T_0)
    one = 1e-6 + 0.0 * rho0
    return jnp.stack([one, 1e-6 * car.m_s * car.g / car.k_sv, 1e-7 * rho0 * car.V_10, one])


_FD_ELEMENTS = 8
"""Most tangent elements of the parameters whose F_p columns `_fixed_point_jvp` takes by
central differences (in the batch of F_x's); with more it takes F_p p' by forward mode."""


def _param_steps(p):
    """Central-difference steps of parameter values p: 1e-5 relative (1e-5 at 0)."""
    return 1e-5 * jnp.where(p != 0, jnp.abs(p), 1.0)


@jax.custom_jvp
def _fixed_point(params, x0, tol, max_iterations):
    """x = (log R_eq at rest, mean travel, mean air mass, log R_eq at the mean ride
    height) solving `_residuals` = 0 for params = (car, orifice, speed_a), and aux (f at
    x, steps taken, stalled)."""
    return _solve(params, x0, tol, max_iterations)


def _fixed_point_jvp(primals, tangents):
    """The implicit function theorem at the returned point, F(x(p), p) = 0:
    x' = -F_x^-1 F_p p'.

    F_x (4 x 4) is taken by central differences (steps 10 times `_difference_steps`,
    relative error about 1e-10 here). So is F_p, column by column, for the parameters'
    elements that carry a tangent, when they are at most `_FD_ELEMENTS` (steps
    `_param_steps`; a design's V_20 and C, a load, a speed): both come from one batched
    evaluation of the residuals, values only, which compiles as one copy of them (a
    forward-mode F_p p' would add a copy of the residuals and one of their tangents).
    F_p p' is then a matrix of primal values times p': linear in p', so reverse mode
    transposes it. With more tangent elements (a gradient in every field of a tabulated
    spring, say), F_p p' is a forward-mode derivative instead."""
    params, x0, tol, max_iterations = primals
    out = _fixed_point(params, x0, tol, max_iterations)
    x = out[0]
    zero = lambda t: isinstance(t, SymbolicZero)  # noqa: E731
    p_leaves, treedef = jax.tree_util.tree_flatten(params)
    t_leaves = treedef.flatten_up_to(tangents[0])
    live = [i for i, t in enumerate(t_leaves) if not zero(t)]
    n_t = sum(int(np.size(p_leaves[i])) for i in live)
    h_x = 10.0 * _difference_steps(params[0])
    if n_t > _FD_ELEMENTS:
        J = _central_jacobian(lambda y: _residuals(*params, y), x, h_x)
        t_in = [jnp.zeros(t.aval.shape, t.aval.dtype) if zero(t) else t for t in t_leaves]
        _, F_dot = jax.jvp(lambda p: _residuals(*p, x), (params,), (treedef.unflatten(t_in),))
    else:
        p_live = [jnp.asarray(p_leaves[i], float) for i in live]
        flat = jnp.concatenate([p.reshape(-1) for p in p_live]) if live else jnp.zeros(0)
        h_p = _param_steps(flat)

        def F(y, d):
            leaves, k = list(p_leaves), 0
            for i, p in zip(live, p_live):
                leaves[i] = p + d[k : k + p.size].reshape(p.shape)
                k += p.size
            return _residuals(*treedef.unflatten(leaves), y)

        # F_x and F_p from one batch: x +- 10 h e_i at p, then p +- h_p e_j at x.
        H_x, H_p = jnp.diag(h_x), jnp.diag(h_p)
        ys = jnp.concatenate([x + H_x, x - H_x, jnp.broadcast_to(x, (2 * n_t, 4))])
        ds = jnp.concatenate([jnp.zeros((8, n_t)), H_p, -H_p])
        vals = jax.vmap(F)(ys, ds)
        J = (vals[:4] - vals[4:8]).T / (2.0 * h_x)
        F_p = (vals[8 : 8 + n_t] - vals[8 + n_t :]).T / (2.0 * h_p)
        t_flat = [t_leaves[i].reshape(-1) for i in live]
        F_dot = F_p @ jnp.concatenate(t_flat) if live else jnp.zeros(4)
    x_dot = -jnp.linalg.solve(J, F_dot)
    aux_dot = jax.tree_util.tree_map(jnp.zeros_like, out[1])
    return out, (x_dot, aux_dot)


_fixed_point.defjvp(_fixed_point_jvp, symbolic_zeros=True)


def _central_jacobian(f, x, h):
    """Jacobian of f at x by central differences of steps h (one batched evaluation)."""
    H = jnp.diag(h)
    vals = jax.vmap(f)(jnp.concatenate([x + H, x - H]))
    n = x.shape[0]
    return (vals[:n] - vals[n:]).T / (2.0 * h)


# The ISO 2631-1 Wk filter x_f' = A_f x_f + b_f a_s, y = c_f x_f + d_f a_s, diagonalised
# once (its poles are distinct and fixed, in rad/s: eigenvector condition about 10).
# For the car's states x_c' = A x_c + b w (white w), the variance of y needs only the car's
# covariance P: with A_f = V D V^-1, beta = V^-1 b_f, gamma = V^T c_f and g = P c_acc, the
# blocks of the full Lyapunov solution (docs/model.md §9) are P21 = V Y with the rows
# y_i = -beta_i ((A + d_i I)^-1 g)^T and P22 = V Z V^T with Z_ij = -(beta_i eta_j +
# eta_i beta_j) / (d_i + d_j), eta = Y c_acc. Then
#   var y = d_f² c_acc P c_acc + 2 d_f c_f P21 c_acc + c_f P22 c_f
#         = d_f² c_acc P c_acc + Re sum_j omega_j c_acc (A + d_j I)^-1 g,
# omega_j = -2 beta_j gamma_j (d_f - M_j), M_j = sum_i beta_i gamma_i / (d_i + d_j):
# eight complex 5 x 5 solves instead of the 40- and 64-unknown Kronecker systems.
def _wk_constants():
    a, b, c, d = (np.asarray(x, dtype=float) for x in wk_state_space())
    poles, V = np.linalg.eig(a)
    beta = np.linalg.solve(V, b)
    gamma = V.T @ c
    kappa = beta * gamma
    M = (kappa[:, None] / (poles[:, None] + poles[None, :])).sum(axis=0)
    return poles, -2.0 * kappa * (d - M), float(d)


_WK_POLES, _WK_OMEGA, _WK_D = _wk_constants()


def _linear_response(car, R, P, ss):
    """`road_response` of ``car.design(R)`` from the car's covariance P (5, 5) at R and
    its `RoadStateSpace` ss."""
    design = car.design(R)
    A, c_acc = ss.a[:5, :5], ss.c[0, :5]
    g = P @ c_acc
    var_acc = c_acc @ g
    shifted = A.astype(complex)[None] + jnp.asarray(_WK_POLES)[:, None, None] * jnp.eye(5)
    sol = jnp.linalg.solve(shifted, jnp.broadcast_to(g.astype(complex), (8, 5))[..., None])
    var_wk = _WK_D**2 * var_acc + jnp.real(jnp.sum(jnp.asarray(_WK_OMEGA) * (sol[..., 0] @ c_acc)))
    tyre = jnp.abs(ss.c[3, 2]) * jnp.sqrt(P[2, 2])
    m_u = design.eps1 * car.m_s
    return RoadResponse(
        acc_rms=jnp.sqrt(var_acc),
        acc_wk_rms=jnp.sqrt(var_wk),
        travel_rms=jnp.sqrt(P[0, 0]),
        tyre_force_rms=tyre,
        tyre_load_ratio=tyre / ((car.m_s + m_u) * car.g),
    )


# The mean shift: expectations over the Gaussian (e, d) in the coordinates z_1 along
# e - d (so along the orifice's dp) and z_2 across it (Gauss-Hermite, smooth). Along z_1
# the flow has a square-root cusp where the nonlinear dp vanishes (at z_1*, found by
# Newton steps): Gauss-Legendre in t on z_1 = z_1* +- t² on each side. 16 x 5 nodes
# (per side) move the mean travel by < 1e-4 and travel_rms by < 1e-6 relative from
# 48 x 11 on benchmarks/equivalent_road.py's grid (tests: against scipy.integrate.quad).
_N_MEAN = 16
_X_M, _W_M = np.polynomial.legendre.leggauss(_N_MEAN)
_Z2, _W_Z2 = np.polynomial.hermite_e.hermegauss(5)
_W_Z2 = _W_Z2 / math.sqrt(2 * math.pi)


def _mean_equations(car, orifice, P, R_eq):
    """f(mu) for the means mu = (mean travel, m; mean air-mass change of the spring, kg):
    E[F_as] = m_s g and E[G] = 0 over the Gaussian fluctuations of (e, d), with the
    nonlinear spring (its area and volume laws, polytropic air) and orifice; scaled."""
    C_1 = car.V_10 / (car.n * car.R * car.T_0)
    c_m = C_1 * (car.k_v1 - car.k_v12) / car.A_0  # spring air mass per unit d, kg/m
    q = jnp.array([1.0, -1.0])
    s = jnp.sqrt(q @ P @ q)
    m_1 = P @ q / s  # (e, d) = m_1 z_1 + m_2 z_2 with z_1 = (e - d) / s
    res = P - jnp.outer(m_1, m_1)  # rank one, orthogonal to q
    a, b, c = jnp.maximum(res[0, 0], 0.0), res[0, 1], jnp.maximum(res[1, 1], 0.0)
    big = a >= c
    m_2 = jnp.where(big, jnp.stack([a, b]), jnp.stack([b, c])) / jnp.sqrt(
        jnp.maximum(jnp.where(big, a, c), 1e-300)
    )
    rho0 = car.P_0 / (car.R * car.T_0)
    m10, m20 = rho0 * car.V_10, rho0 * car.V_20
    lo, hi = car.spring.height_range()
    scale_F = car.k_sv * jnp.sqrt(P[0, 0])
    scale_G = car.k_v1 * s / car.A_0 / R_eq
    z2 = jnp.asarray(_Z2)[:, None]

    def state(mu, z1):
        e = mu[0] + m_1[0] * z1 + m_2[0] * z2
        d = m_1[1] * z1 + m_2[1] * z2
        h = jnp.clip(car.h_0 + e, lo, hi)
        # Far in the tails a large travel can leave the physical range (no volume, area
        # or air left). Such nodes are held at its edge (5 % of the rest volume, area or
        # air mass), where the spring still pushes back: holding them at rest instead
        # made every equation vanish for a mean far outside, a spurious root.
        dm = jnp.clip(mu[1] + c_m * d, -0.95 * m10, 0.95 * m20)
        V_1 = jnp.maximum(car.volume(h), 0.05 * car.V_10)
        A = jnp.maximum(car.area(h), 0.05 * car.A_0)
        P_1 = car.P_0 * ((m10 + dm) / (rho0 * V_1)) ** car.n
        P_2 = car.P_0 * ((m20 - dm) / (rho0 * car.V_20)) ** car.n
        return P_1, P_2, A

    def f(mu):
        def cusp(_, z1):  # dp(z_1*) = 0; dp falls with z_1 at about k_v1 s / A_0
            P_1, P_2, _ = state(mu, z1)
            return z1 + (P_1 - P_2) / (car.k_v1 * s / car.A_0)

        z1 = jax.lax.fori_loop(0, 4, cusp, jnp.zeros_like(z2))
        t_max = jnp.sqrt(8.5 + jnp.abs(z1))
        t = 0.5 * t_max * (jnp.asarray(_X_M) + 1.0)
        sides = jnp.asarray(_SIGNS)[:, None, None]
        zz = z1[None] + sides * t**2  # (2, 5, N)
        w = 0.5 * t_max * jnp.asarray(_W_M) * 2.0 * t
        w = w * jnp.exp(-0.5 * zz**2) / math.sqrt(2 * math.pi) * jnp.asarray(_W_Z2)[:, None]
        P_1, P_2, A = state(mu, zz)
        F = (P_1 - car.P_A) * A - car.m_s * car.g
        G = _flow(P_1, P_2, orifice, car.T_0, car.P_0, car.n, car.rho_ANR, car.T_ANR)
        return jnp.stack([jnp.sum(w * F) / scale_F, jnp.sum(w * G) / scale_G])

    return f


def _law_ends(car):
    """Compression and extension from h_0 (m, > 0; inf where none) at which the spring's
    laws, continued straight from h_0, leave no volume (V_1 = 0) or no effective area
    (A_e = 0): the physical range of the linear laws (a table's ends come first)."""
    v = car.spring.volume_slope(car.h_0)
    alpha = car.spring.area_slope(car.h_0)
    bump = jnp.where(v > 0, car.V_10 / jnp.where(v > 0, v, 1.0), jnp.inf)
    rebound = jnp.where(alpha < 0, car.A_0 / jnp.where(alpha < 0, -alpha, 1.0), jnp.inf)
    return bump, rebound


def _one(car, orifice, speed_a, contacts, k_sigma, tol, max_iterations):
    """`equivalent_road_response` of one case (scalar leaves); speed_a is the class-A speed."""
    good = _orifice_valid(orifice) & (speed_a > 0) & jnp.isfinite(speed_a)
    speed_a = jnp.where(good, speed_a, 1.0)
    orifice = jax.tree_util.tree_map(
        lambda x, y: jnp.where(good, x, y), orifice, Orifice(1e-8, 0.3, 0.999)
    )
    u0 = jnp.log(tangent_resistance(car, orifice))
    x0 = jnp.stack([u0, 0.0 * u0, 0.0 * u0, u0])
    # R = R_eq(R) on the car linearised at rest, the mean equations at its fluctuations,
    # then R = R_eq(R) on the car linearised at the mean ride height; gradients by the
    # implicit function theorem on the four equations.
    x, (f, iterations, stalled) = _fixed_point(
        (car, orifice, speed_a), x0, jnp.asarray(tol), jnp.asarray(max_iterations)
    )
    iterations, stalled = iterations.astype(jnp.int32), stalled > 0
    # The responses: the car linearised at its mean ride height, at its own R_eq.
    R_eq, mu, lin = jnp.exp(x[3]), x[1:3], _at_mean(car, x[1])
    P, moments, ss = _covariances(lin, speed_a, R_eq)
    sigma = jnp.sqrt(moments[0])
    resp = _linear_response(lin, R_eq, P, ss)
    std = resp.travel_rms
    resp = resp._replace(travel_rms=jnp.sqrt(std**2 + mu[0] ** 2))
    residual = jnp.maximum(
        jnp.max(jnp.abs(jnp.expm1(f[jnp.array([0, 3])]))), jnp.max(jnp.abs(f[1:3]))
    )
    finite = jnp.isfinite(residual) & jnp.all(jnp.stack([jnp.isfinite(v) for v in resp]))
    ok = _passes(f, tol)
    status = status_code(ok, failed=~(good & finite), stalled=stalled & ~ok)
    # The stops of ``contacts``, the ends of a tabulated spring's table (the model has no
    # spring beyond them) and where linear laws leave no volume or area, against the
    # Gaussian travel: mean +- k_sigma std.
    lo, hi = car.spring.height_range()
    bump, rebound = _law_ends(car)
    bump = jnp.minimum(jnp.minimum(contacts.bump_travel, car.h_0 - lo), bump)
    rebound = jnp.minimum(jnp.minimum(contacts.rebound_travel, hi - car.h_0), rebound)
    reach = (k_sigma * std - mu[0] >= bump) | (mu[0] + k_sigma * std >= rebound)
    # Rice's formula: the Gaussian travel (std, its rate e' = v_s - v_u of std std_v)
    # reaches the level a on average std_v / (2 pi std) exp(-a² / (2 std²)) times a second.
    std_v = jnp.sqrt(jnp.maximum(P[3, 3] + P[4, 4] - 2.0 * P[3, 4], 0.0))
    rate = std_v / (2.0 * math.pi * std)
    reach_rate = rate * (
        jnp.exp(-0.5 * ((bump + mu[0]) / std) ** 2) + jnp.exp(-0.5 * ((rebound - mu[0]) / std) ** 2)
    )
    out = EquivalentRoadResponse(
        *resp,
        R_eq=R_eq,
        dp_rms=sigma,
        mean_travel=mu[0],
        residual=residual,
        iterations=iterations,
        status=status,
        stops_within_reach=reach,
        lift_off_within_reach=k_sigma * resp.tyre_load_ratio >= 1.0,
        reach_rate=reach_rate,
    )
    return nan_where_failed(status, out)


@lazy_jit()
def _equivalent(car, orifice, speed_a, contacts, k_sigma, tol, max_iterations):
    def one(car, orifice, speed_a, contacts):
        return _one(car, orifice, speed_a, contacts, k_sigma, tol, max_iterations)

    return _broadcast_vmap(one, car, orifice, speed_a, contacts)


def equivalent_road_response(
    car: QuarterCar,
    orifice: Orifice,
    road_class: str,
    speed,
    *,
    contacts: Contacts | None = None,
    k_sigma: float = 3.0,
    tol: float = 1e-8,
    max_iterations: int = 30,
) -> EquivalentRoadResponse:
    """Stationary RMS response of the nonlinear car on an ISO 8608 road, equivalent-linear.

    Statistical linearisation of the ISO 6358 orifice (docs/nonlinear.md,
    "Equivalent linearisation"): the linear car of docs/model.md §9 with resistance
    R has Gaussian states, its orifice pressure difference
    ``dp = -(k_v1 / A_0)(e - d)`` and spring pressure change
    ``p_1 = -(k_v1 e - (k_s - k_sv) d) / A_0``; the flow G(P_0 + p_1, P_0 + p_2) of
    docs/model.md §7 is replaced by the least-squares linear law ``dp / R_eq``,
    ``R_eq(R) = E[dp²] / E[G dp]`` (Gaussian quadrature over dp and the mean
    pressure), and R is iterated to ``R = R_eq(R)`` by secant steps in log R from the
    tangent resistance, through the exact Lyapunov solve (`road_state_covariance`).
    The mean travel of the nonlinear spring and orifice (``E[F_as] = m_s g``,
    ``E[G] = 0`` over those Gaussian fluctuations, Newton-Broyden steps) follows. The
    responses are then `road_response` of the car linearised at its mean ride height
    ``h_0 + mean_travel``, with its own R_eq (solved again there), and the mean added to
    ``travel_rms`` as ``sqrt(std² + mean²)``, about the static equilibrium as the SDE
    reports it.

    The fixed-point test is ``|R_eq(R) - R| / R < tol`` for both R, and the mean
    equations' scaled residual ``< tol``, evaluated at the returned point
    (``residual`` is the largest); only then is ``converged`` True (``status`` OK).
    ``max_iterations`` caps the steps of the three solves together; at the cap the
    last iterate is returned with ``status`` MAX_ITERATIONS. Gradients (`jax.grad`,
    `jax.jvp`) with respect to the car, the orifice and the speed come from the
    implicit function theorem at the returned point (a `jax.custom_jvp`).

    Parameters
    ----------
    car : QuarterCar
        The car; array fields (say ``m_s`` of levelled loads, ``V_20``) broadcast.
    orifice : Orifice
        The orifice; array fields broadcast.
    road_class : str
        ISO 8608 class, ``"A"`` to ``"H"``.
    speed : float or array
        V, m/s, > 0; broadcasts with the car and orifice.
    contacts : Contacts, optional
        The bump and rebound stops to check the travel against (as `simulate`);
        default none. The ends of a tabulated spring's table count as stops too.
    k_sigma : float
        How many standard deviations count as "within reach", > 0 (default 3).
    tol : float
        Relative tolerance of the fixed-point test, in (0, 0.1) (default 1e-8).
    max_iterations : int
        Cap on the steps of the three solves together, >= 1 (default 30).

    Returns
    -------
    EquivalentRoadResponse
        fields of the broadcast batch shape; NaN where ``status`` is FAILED (an
        invalid orifice or speed under jit, or a non-finite result).

    Raises
    ------
    ValueError
        for an unknown road class (the message lists A..H), a speed not in (0, inf),
        k_sigma not > 0, tol not in (0, 0.1) or max_iterations not an integer >= 1.

    Works under `jax.jit`, `jax.vmap` and `jax.grad`.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.nonlinear import Orifice, equivalent_road_response
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> r = equivalent_road_response(car, Orifice(3e-8), "B", 20.0)
    >>> bool(r.converged), round(float(r.travel_rms) * 1e3, 2), round(float(r.R_eq) / 1e6, 2)
    (True, 6.82, 4.05)
    """
    g_v = road_velocity_psd(road_class, speed)  # checks the class and the speed
    check_positive("k_sigma", k_sigma)
    check_interval("tol", tol, 0.0, 0.1)
    if (
        isinstance(max_iterations, (bool, np.bool_))
        or not isinstance(max_iterations, (int, np.integer))
        or max_iterations < 1
    ):
        raise ValueError(f"max_iterations must be an integer >= 1; got {max_iterations!r}")
    if not isinstance(orifice, Orifice):
        raise TypeError(f"orifice must be an Orifice; got {orifice!r}")
    if contacts is None:
        contacts = Contacts()
    elif not isinstance(contacts, Contacts):
        raise TypeError(f"contacts must be a Contacts or None; got {contacts!r}")
    # Every variance depends on the road only through V Gd(n0) (docs/model.md §9): the
    # same road on class A is met at speed V Gd(n0) / Gd_A(n0), a traced number, so one
    # compiled program serves every class.
    speed_a = g_v / road_velocity_psd("A", 1.0)
    args = (car, orifice, speed_a, contacts)
    settings = (
        jnp.asarray(k_sigma, float),
        jnp.asarray(tol, float),
        jnp.asarray(max_iterations, jnp.int32),
    )
    leaves, treedef = jax.tree_util.tree_flatten(args)
    if is_traced(leaves) or all(np.size(x) == 1 for x in leaves):
        return _equivalent(*args, *settings)
    # A concrete batch: flat columns padded to a compiled width, so batches of other
    # shapes reuse one program.
    flat, restore = pad_batch(leaves)
    return restore(_equivalent(*jax.tree_util.tree_unflatten(treedef, flat), *settings))
