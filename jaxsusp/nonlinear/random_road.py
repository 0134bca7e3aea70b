"""The nonlinear quarter car on an ISO 8608 random road, as an SDE (docs/model.md §7, §9).

With waviness w = 2 the road's vertical velocity is white noise of two-sided
intensity ``W = G_v / 2``, ``G_v = (2 pi n0)² Gd(n0) V`` (`road_velocity_psd`),
so the road height is a Brownian motion,

    dz_r = sqrt(W) dB(t),      E[(z_r(t + dt) - z_r(t))²] = W dt,

and the nonlinear car of docs/model.md §7 on it is an SDE with additive noise.
Its state is the car's (z_s, v_s, z_u, v_u, spring air mass), the road height
z_r, the 8 states of the ISO 2631-1 Wk filter driven by the sprung-mass
acceleration, and 4 running integrals of the squared outputs. Every path
starts at the static equilibrium; the time averages over [burn_in, duration]
of each path are its mean squares, and the spread over independent paths
gives the standard errors.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import _xarray
from .._validate import check_interval, check_positive
from ..criteria.road import road_velocity_psd
from ..criteria.wk import WK as _WK
from ..model.car import QuarterCar
from ._sde import _grid, _solve_paths
from .field import _physical, _scales, _vector_field
from .orifice import Orifice, _orifice_valid

_N_CAR = 5  # z_s, v_s, z_u, v_u (scaled), spring air mass (scaled)
_I_ROAD = _N_CAR  # road height / L
_N_WK = _WK[0].shape[0]
_N_SQ = 4  # integrals of a_s², a_w², travel², tyre force²
_I_SQ = _I_ROAD + 1 + _N_WK
_N = _I_SQ + _N_SQ + 1  # last: time spent in a non-physical state, s


class RandomRoadResponse(NamedTuple):
    """RMS response of the nonlinear car to an ISO 8608 road, estimated over random paths.

    Each value is the root of the mean over paths of the per-path time average
    over [burn_in, duration]; each ``*_se`` is its standard error from the
    spread over the paths (delta method: se(ms) / (2 rms)). NaN unless every
    path is ``ok``.
    """

    acc_rms: jax.Array
    """Sprung-mass vertical acceleration, m/s²."""
    acc_wk_rms: jax.Array
    """The same, weighted by ISO 2631-1 Wk, m/s²."""
    travel_rms: jax.Array
    """Suspension travel z_s - z_u, m, about the static equilibrium (any mean shift included)."""
    tyre_force_rms: jax.Array
    """Dynamic tyre force k_t (z_r - z_u), N."""
    tyre_load_ratio: jax.Array
    """tyre_force_rms over the static wheel load (m_s + m_u) g."""
    acc_rms_se: jax.Array
    """Standard error of acc_rms, m/s²."""
    acc_wk_rms_se: jax.Array
    """Standard error of acc_wk_rms, m/s²."""
    travel_rms_se: jax.Array
    """Standard error of travel_rms, m."""
    tyre_force_rms_se: jax.Array
    """Standard error of tyre_force_rms, N."""
    tyre_load_ratio_se: jax.Array
    """Standard error of tyre_load_ratio."""
    result: jax.Array
    """diffrax result per path, shape (n_paths,)."""
    physical: jax.Array
    """Per path: False if a volume, area or pressure became non-positive (the path stopped)."""
    ok: jax.Array
    """Per path: successful and physical."""
    burn_in: float
    """Time discarded at the start of each path, s."""
    duration: float
    """Length of each path, s (the averages cover [burn_in, duration])."""

    to_xarray = _xarray.to_xarray


def _road_intensity(road_class, speed):
    """Two-sided intensity W (m²/s) of the white road velocity: E[w(t) w(t + tau)] = W delta(tau)."""
    return 0.5 * road_velocity_psd(road_class, speed)


def _drift(t, y, args):
    """Drift of the full SDE state (car, road height, Wk filter, integrals of squares)."""
    car, orifice, sc = args
    a_f, b_f, c_f, d_f = (jnp.asarray(x) for x in _WK)
    z_r = sc.L * y[_I_ROAD]
    car_y = y[:_N_CAR]
    d_car = _vector_field(t, car_y, (car, orifice, lambda _: z_r, sc, 0.0))
    a_s = d_car[1] * sc.L * sc.w
    x_f = y[_I_ROAD + 1 : _I_ROAD + 1 + _N_WK]
    d_f_states = a_f @ x_f + b_f * a_s
    a_w = c_f @ x_f + d_f * a_s
    travel = sc.L * (y[0] - y[2])
    tyre = car.k_t * (z_r - sc.L * y[2])
    # No diffrax Event (it costs more to compile than the rest): time spent in an
    # invalid state (where `_physical`'s guards keep the field finite) is integrated.
    bad = 1.0 - _physical(car, sc, car_y)["valid"].astype(y.dtype)
    out = jnp.stack([a_s**2, a_w**2, travel**2, tyre**2, bad])
    return jnp.concatenate([d_car, jnp.zeros(1), d_f_states, out])


def _paths(car, orifice, w, key, n_paths, grid, burn_in):
    """Per-path mean squares over [burn_in, grid[-1]], shape (n_paths, 4), and the flags."""
    length = jnp.sqrt(w / car.omega_s)  # typical road-height scale over 1/omega_s, m
    sc = _scales(car, length)
    noise = jnp.zeros(_N).at[_I_ROAD].set(jnp.sqrt(w) / sc.L)
    save = jnp.stack([grid[0] + burn_in, grid[-1]])
    sol = _solve_paths(_drift, noise, jnp.zeros(_N), (car, orifice, sc), grid, save, key, n_paths)
    sq = sol.ys[:, :, _I_SQ : _I_SQ + _N_SQ]
    mean_sq = (sq[:, 1] - sq[:, 0]) / (grid[-1] - grid[0] - burn_in)
    physical = sol.ys[:, 1, -1] == 0
    finite = jnp.all(jnp.isfinite(sol.ys[:, 1]), axis=1)
    ok = (sol.result == diffrax.RESULTS.successful) & physical & finite
    return mean_sq, sol.result, physical, ok


@eqx.filter_jit
def _random_road(car, orifice, w, key, n_paths, duration, burn_in, dt):
    grid = _grid(duration, burn_in, dt)
    good = _orifice_valid(orifice) & (w > 0) & jnp.isfinite(w)
    w_run = jnp.where(good, w, 1e-6)
    mean_sq, result, physical, ok = _paths(car, orifice, w_run, key, n_paths, grid, burn_in)
    ok = ok & good
    ms = jnp.mean(mean_sq, axis=0)
    se_ms = jnp.std(mean_sq, axis=0, ddof=1) / math.sqrt(n_paths)
    rms = jnp.sqrt(ms)
    se = se_ms / (2.0 * rms)
    load = (car.m_s + car.m_u) * car.g
    vals = [*rms, rms[3] / load, *se, se[3] / load]
    vals = [jnp.where(jnp.all(ok), v, jnp.nan) for v in vals]
    return RandomRoadResponse(*vals, result, physical, ok, burn_in, duration)


def _check_integer(name, x, lo):
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, np.integer)) or x < lo:
        raise ValueError(f"{name} must be an integer >= {lo}; got {x!r}")
    return int(x)


def random_road_response(
    car: QuarterCar,
    orifice: Orifice,
    road_class: str,
    speed,
    *,
    duration: float,
    n_paths: int,
    key,
    burn_in: float = 5.0,
    dt: float = 1e-3,
) -> RandomRoadResponse:
    """RMS response of the nonlinear car on an ISO 8608 road at speed V, by simulating the SDE.

    The road height is the Brownian motion ``dz_r = sqrt(W) dB`` with
    ``W = G_v / 2 = (2 pi n0)² Gd(n0) V / 2`` (m²/s, docs/model.md §9), the
    convention of `jaxsusp.road.random_road_response`; the car is the
    nonlinear model of docs/model.md §7 (air spring through the car's area
    and volume laws, ISO 6358 orifice), with the ISO 2631-1 Wk filter states
    driven by its sprung-mass acceleration. Each of ``n_paths`` paths
    (`diffrax.VirtualBrownianTree` from its own key, split from ``key``) is
    integrated from the static equilibrium with `diffrax.ShARK` at fixed
    steps of at most ``dt``; the time averages over [burn_in, duration] of the
    squared outputs give per-path mean squares.

    Parameters
    ----------
    car : QuarterCar
        The car (scalar fields).
    orifice : Orifice
        The orifice (scalar fields).
    road_class : str
        ISO 8608 class, ``"A"`` to ``"H"``.
    speed : float
        V, m/s, > 0.
    duration : float
        Length of each path, s, > burn_in.
    n_paths : int
        Number of independent paths, >= 2.
    key : jax.random key
        Fixes the paths: the same key gives the same result, bit for bit.
    burn_in : float
        Start of each path discarded, s, in (0, duration). Default 5 s.
    dt : float
        Largest step, s, in (0, burn_in). Default 1 ms: the step's bias in the
        RMS values is ~0.2 % against 0.5 ms (class B at 10 m/s). ShARK is
        explicit: the Wk filter's 100 Hz band limit (poles of modulus 628 1/s)
        makes steps of a few ms unstable.

    Returns
    -------
    RandomRoadResponse
        RMS values and their standard errors (NaN unless every path is ok);
        ``result``, ``physical`` and ``ok`` per path.

    Raises
    ------
    ValueError
        For an unknown class, speed not in (0, inf) m/s, n_paths not an integer
        >= 2, burn_in not in (0, duration) s, or dt not in (0, burn_in) s.

    Examples
    --------
    >>> import jax, jaxsusp
    >>> from jaxsusp.nonlinear import Orifice, random_road_response
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> r = random_road_response(car, Orifice(5e-9), "A", 1.0, duration=8.0, n_paths=16,
    ...                          key=jax.random.key(0), burn_in=2.0)
    >>> bool(r.ok.all()), round(float(r.acc_wk_rms), 2)
    (True, 0.14)
    """
    n_paths = _check_integer("n_paths", n_paths, 2)
    check_positive("speed (m/s)", speed)
    if np.ndim(speed) != 0:
        raise ValueError(f"speed (m/s) must be a scalar; got shape {np.shape(speed)}")
    check_positive("duration (s)", duration)
    duration = float(duration)
    check_interval("burn_in (s)", burn_in, 0.0, duration, unit="s")
    burn_in = float(burn_in)
    check_interval("dt (s)", dt, 0.0, burn_in, unit="s")
    if not isinstance(orifice, Orifice):
        raise TypeError(f"orifice must be an Orifice; got {orifice!r}")
    w = _road_intensity(road_class, speed)
    return _random_road(car, orifice, w, key, n_paths, duration, burn_in, float(dt))
