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

and R is iterated to the self-consistent ``R = R_eq(R)`` (Newton steps in log R)
through the exact Lyapunov solve of the linear car (`road_state_covariance`). The
fixed point is differentiated by the implicit function theorem
(`jax.lax.custom_root`), not through the iterations.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .. import _xarray_base
from .._jit import lazy_jit
from .._status import Status, nan_where_failed, status_code
from .._validate import check_interval, check_positive
from ..criteria.road import road_response, road_state_covariance, road_velocity_psd
from ..model.car import QuarterCar
from ._batch import _broadcast_vmap
from .contacts import Contacts
from .orifice import Orifice, _flow, _orifice_valid, tangent_resistance

# Gaussian expectations over dp = sigma u: Gauss-Legendre in t = sqrt(|u|) on each
# half-line (u = +-t², du = 2 t dt) smooths the |u|^(3/2) cusp of the turbulent flow
# at dp = 0; the Gaussian tail beyond |u| = 8.5 weighs < 1e-16.
_N_DP = 32
_T_MAX = math.sqrt(8.5)
_t, _w = np.polynomial.legendre.leggauss(_N_DP)
_T = 0.5 * _T_MAX * (_t + 1.0)
_U = np.concatenate([_T**2, -(_T**2)])
_W_U = np.tile(0.5 * _T_MAX * _w * 2.0 * _T * np.exp(-0.5 * _T**4) / math.sqrt(2 * math.pi), 2)
# The mean pressure given dp: Gauss-Hermite (probabilists') over its conditional spread.
_xi, _wxi = np.polynomial.hermite_e.hermegauss(5)
_XI, _W_XI = _xi, _wxi / math.sqrt(2 * math.pi)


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
    """Equivalent linear resistance of the orifice, Pa/(kg/s)."""
    dp_rms: jax.Array
    """RMS pressure difference P_1 - P_2 across the orifice at R_eq, Pa."""
    residual: jax.Array
    """|R_eq(R) - R| / R at the returned R = R_eq: the fixed-point test's value."""
    iterations: jax.Array
    """Newton steps taken."""
    status: jax.Array
    """`jaxsusp.Status` code: OK (converged), MAX_ITERATIONS, STALLED or FAILED (all NaN)."""
    stops_within_reach: jax.Array
    """``k_sigma`` times travel_rms reaches the nearer stop of ``contacts`` (the Gaussian
    statistics put the stops within reach: the result does not hold there)."""
    lift_off_within_reach: jax.Array
    """``k_sigma`` times tyre_load_ratio reaches 1 (the wheel would leave the road)."""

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
    "residual": ("1", "|R_eq(R) - R| / R at the returned R"),
    "iterations": ("1", "Newton steps of the fixed point"),
    "status": ("1", "jaxsusp.Status code (0 OK: converged)"),
    "stops_within_reach": ("1", "k_sigma travel_rms reaches a stop"),
    "lift_off_within_reach": ("1", "k_sigma tyre_load_ratio reaches 1"),
}
_to_xarray = _xarray_base._plain("EquivalentRoadResponse", _SPEC)


def _pressure_rows(car):
    """Rows (on the states e, d) of p_1 = P_1 - P_0 and p_2 = P_2 - P_0 in the linear car, Pa/m."""
    k_d = car.k_v1 - car.k_v12  # = k_s - k_sv, the Zener branch
    C_1 = car.V_10 / (car.n * car.R * car.T_0)
    row_1 = jnp.stack([-car.k_v1, k_d]) / car.A_0
    row_2 = jnp.stack([jnp.zeros_like(k_d), -C_1 * k_d / car.C_2]) / car.A_0
    return row_1, row_2


def _gaussian_resistance(car, orifice, cov):
    """E[dp²] / E[G dp] for (p_1, p_2) Gaussian with covariance ``cov`` (2 x 2, Pa²)."""
    var_dp = cov[0, 0] + cov[1, 1] - 2.0 * cov[0, 1]
    var_dp = jnp.maximum(var_dp, (1e-9 * car.P_0) ** 2)
    sigma = jnp.sqrt(var_dp)
    # Mean pressure pm = (p_1 + p_2) / 2 given dp: mean beta dp, spread s_c.
    cov_m = 0.5 * (cov[0, 0] - cov[1, 1])
    var_m = 0.25 * (cov[0, 0] + cov[1, 1] + 2.0 * cov[0, 1])
    beta = cov_m / var_dp
    s_c = jnp.sqrt(jnp.maximum(var_m - cov_m * beta, 0.0))
    dp = sigma * jnp.asarray(_U)[:, None]
    pm = beta * dp + s_c * jnp.asarray(_XI)[None, :]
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
    w = jnp.asarray(_W_U)[:, None] * jnp.asarray(_W_XI)[None, :]
    return jnp.sum(w * dp**2) / jnp.sum(w * G * dp), sigma


def _map(car, orifice, speed_a, log_R):
    """log R_eq(R) at R = exp(log_R), and the RMS dp there (the fixed-point map)."""
    R = jnp.exp(log_R)
    P = road_state_covariance(car.design(R), car, "A", speed_a)[:2, :2]
    row_1, row_2 = _pressure_rows(car)
    rows = jnp.stack([row_1, row_2])
    R_new, sigma = _gaussian_resistance(car, orifice, rows @ P @ rows.T)
    return jnp.log(R_new), sigma


def _one(car, orifice, speed_a, contacts, k_sigma, tol, max_iterations):
    """`equivalent_road_response` of one case (scalar leaves); speed_a is the class-A speed."""
    good = _orifice_valid(orifice) & (speed_a > 0) & jnp.isfinite(speed_a)
    speed_a = jnp.where(good, speed_a, 1.0)
    orifice = jax.tree_util.tree_map(
        lambda x, y: jnp.where(good, x, y), orifice, Orifice(1e-8, 0.3, 0.999)
    )
    u0 = jnp.log(tangent_resistance(car, orifice))

    def residual_fn(u):
        return _map(car, orifice, speed_a, u)[0] - u

    def solve(f, u):
        def evaluate(u):
            return jax.jvp(f, (u,), (jnp.ones_like(u),))

        def test(r):
            return jnp.abs(jnp.expm1(r)) < tol

        def cond(s):
            u, r, _, i, stalled = s
            return ~test(r) & (i < max_iterations) & jnp.isfinite(r) & ~stalled

        def body(s):
            u, r, dr, i, _ = s
            # Newton on r(u) = log R_eq(e^u) - u; r' = s - 1 with s = dlog R_eq/dlog R < 1
            # on physical cases; a plain (contracting) step where that slope is doubtful.
            newton = dr < -0.1
            step = jnp.where(newton, -r / jnp.where(newton, dr, -1.0), r)
            step = jnp.clip(step, -2.0, 2.0)
            u_new = u + step
            r_new, dr_new = evaluate(u_new)
            return u_new, r_new, dr_new, i + 1, u_new == u

        r0, dr0 = evaluate(u)
        u, r, _, i, stalled = jax.lax.while_loop(
            cond, body, (u, r0, dr0, jnp.zeros((), jnp.int32), jnp.zeros((), bool))
        )
        return u, (r, i, stalled)

    u, (r, iterations, stalled) = jax.lax.custom_root(
        residual_fn, u0, solve, lambda g, y: y / g(1.0), has_aux=True
    )
    R_eq = jnp.exp(u)
    sigma = _map(car, orifice, speed_a, u)[1]
    resp = road_response(car.design(R_eq), car, "A", speed_a)
    residual = jnp.abs(jnp.expm1(r))
    finite = jnp.isfinite(residual) & jnp.all(jnp.stack([jnp.isfinite(x) for x in resp]))
    status = status_code(
        residual < tol, failed=~(good & finite), stalled=stalled, max_iterations=None
    )
    clearance = jnp.minimum(contacts.bump_travel, contacts.rebound_travel)
    out = EquivalentRoadResponse(
        *resp,
        R_eq=R_eq,
        dp_rms=sigma,
        residual=residual,
        iterations=iterations,
        status=status,
        stops_within_reach=k_sigma * resp.travel_rms >= clearance,
        lift_off_within_reach=k_sigma * resp.tyre_load_ratio >= 1.0,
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
    pressure), and R is iterated to ``R = R_eq(R)`` by Newton steps in log R from the
    tangent resistance, through the exact Lyapunov solve (`road_state_covariance`).
    The responses are then `road_response` of ``car.design(R_eq)``.

    The fixed-point test is ``|R_eq(R) - R| / R < tol`` evaluated at the returned R;
    only then is ``converged`` True (``status`` OK). At the iteration cap the last
    iterate is returned with ``status`` MAX_ITERATIONS. Gradients (`jax.grad`,
    `jax.jvp`) with respect to the car, the orifice and the speed come from the
    implicit function theorem on the fixed point (`jax.lax.custom_root`).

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
        default none (``stops_within_reach`` is then False).
    k_sigma : float
        How many standard deviations count as "within reach", > 0 (default 3).
    tol : float
        Relative tolerance of the fixed-point test, in (0, 0.1) (default 1e-8).
    max_iterations : int
        Cap on the Newton steps, >= 1 (default 30).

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
    (True, 6.8, 4.05)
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
    return _equivalent(
        car,
        orifice,
        speed_a,
        contacts,
        jnp.asarray(k_sigma, float),
        jnp.asarray(tol, float),
        jnp.asarray(max_iterations, jnp.int32),
    )
