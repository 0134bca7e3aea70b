"""The nonlinear quarter car on an ISO 8608 random road, as an SDE (docs/model.md §7, §9).

With waviness w = 2 the road's vertical velocity is white noise of two-sided
intensity ``W = G_v / 2``, ``G_v = (2 pi n0)² Gd(n0) V`` (`road_velocity_psd`),
so the road height is a Brownian motion,

    dz_r = sqrt(W) dB(t),      E[(z_r(t + dt) - z_r(t))²] = W dt,

and the nonlinear car of docs/model.md §7 on it (with the end stops and tyre
lift-off of `Contacts` when given) is an SDE with additive noise. Its state is
the car's (z_s, v_s, z_u, v_u, spring air mass) and the road height z_r; with a
control variate also the linear car of docs/model.md §2-§4 (`road_state_space`)
driven by the same road. `_sde` integrates it with fixed ShARK steps; the ISO
2631-1 Wk filter is applied to the sprung-mass acceleration on the step grid
(exact for an input linear over each step). Every path starts at the static
equilibrium; the averages over the grid times in [burn_in, duration] of each
path are its mean squares, and the spread over independent paths gives the
standard errors.

Control variate: the linear car's per-path mean squares ``y`` have an exactly
known expectation ``mu`` (the transient Lyapunov covariance from rest, averaged
over the same grid times), so ``x - beta (y - mu)``, with beta the regression
coefficient of x on y over the paths, estimates E[x] with the residual spread
instead of the spread of x.
"""

from __future__ import annotations

import math
import warnings
from typing import NamedTuple

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .. import _xarray
from .._status import Status, nan_where_failed
from .._validate import check_interval, check_positive, is_traced
from ..criteria import road_state_space, road_velocity_psd, wk_state_space
from ..model.car import QuarterCar
from ._batch import _broadcast_vmap
from ._sde import _foh, _shark_paths
from .contacts import Contacts, _stop_force, _tyre_force
from .field import _physical, _scales, _vector_field
from .orifice import Orifice, _orifice_valid, secant_resistance, tangent_resistance
from .road_linear import _step_bias, _window_mean

_FIELDS = ("acc_rms", "acc_wk_rms", "travel_rms", "tyre_force_rms")
# Observed per step: squares of the 4 outputs (nonlinear, then linear), time off the
# ground, time on a stop (window counts); peak stop force; steps in an invalid state.
_N_SQ = 4


class RandomRoadResponse(NamedTuple):
    """RMS response of the nonlinear car to an ISO 8608 road, estimated over random paths.

    Each value is the root of the mean over paths of the per-path average over the
    grid times in [burn_in, duration] (with a control variate, the regression
    estimate of that mean); each ``*_se`` is its standard error from the spread over
    the paths (delta method: se(ms) / (2 rms)). Fields have the batch shape of the
    inputs; per-path fields add a last axis of n_paths. A case with a path not ok
    has status FAILED and NaN in every value field.
    """

    acc_rms: jax.Array
    """Sprung-mass vertical acceleration, m/s² (stop forces included)."""
    acc_wk_rms: jax.Array
    """The same, weighted by ISO 2631-1 Wk, m/s²."""
    travel_rms: jax.Array
    """Suspension travel z_s - z_u, m, about the static equilibrium (any mean shift included)."""
    tyre_force_rms: jax.Array
    """Dynamic tyre force, N: k_t (z_r - z_u), held at -(m_s + m_u) g off the ground."""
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
    """diffrax result per path: successful; event_occurred where the path left the
    physical range; singular where its values became non-finite (a step too long for
    the path's stiffest moment, e.g. a hard stop impact: reduce dt)."""
    physical: jax.Array
    """Per path: False if a volume, area or pressure became non-positive."""
    ok: jax.Array
    """Per path: physical with finite values."""
    burn_in: float
    """Start of the averaging window, s (a grid time)."""
    duration: float
    """Length of each path, s (the averages cover [burn_in, duration])."""
    status: jax.Array = None
    """`jaxsusp.Status` code per case: OK, or FAILED (a path not ok, or invalid input)."""
    contact_fraction: jax.Array = None
    """Per path: fraction of the window with the tyre on the road (1 without lift-off)."""
    off_ground_time: jax.Array = None
    """Per path: time off the ground in the window, s."""
    stop_fraction: jax.Array = None
    """Per path: fraction of the window on a bump or rebound stop."""
    peak_stop_force: jax.Array = None
    """Per path: largest stop force in the window, N (0 if no stop was reached)."""
    variance_reduction: jax.Array = None
    """Least over the five fields of the plain Monte-Carlo variance of the mean square's
    estimate over the control-variate one (1 without a control)."""
    control_resistance: jax.Array = None
    """Orifice resistance of the linear control car, Pa/(kg/s) (NaN without a control)."""
    step_bias: jax.Array = None
    """The step's exact relative bias of the RMS values for the linear car at the control
    resistance (the tangent one without a control), the largest over the fields: a
    measure of the step's bias for the nonlinear car (keep it well below the SEs)."""
    dt: float = None
    """The step used, s (duration / steps)."""

    to_xarray = _xarray.to_xarray


def _intensity(road_class, speed):
    """Two-sided intensity W (m²/s) of the white road velocity, broadcast over class and speed."""
    if isinstance(road_class, str):
        return 0.5 * road_velocity_psd(road_class, speed)
    classes = np.asarray(road_class)
    if classes.dtype.kind not in "US":
        raise ValueError(f"road_class must be a str or an array of str; got {road_class!r}")
    per = np.vectorize(lambda c: float(road_velocity_psd(str(c), 1.0)), otypes=[float])(classes)
    return 0.5 * jnp.asarray(per) * road_velocity_psd("A", speed) / road_velocity_psd("A", 1.0)


def _mv(m, x):
    """m @ x for a small matrix (k, n) and x (..., n), column by column: elementwise
    products and sums that fuse into the step's loop on the CPU (a sum over a product, or a
    tiny `dot`, becomes a separate matrix kernel per step, slower than the rest of the step)."""
    out = m[:, 0] * x[..., 0:1]
    for j in range(1, m.shape[1]):
        out = out + m[:, j] * x[..., j : j + 1]
    return out


def _dot(v, x):
    """v . x over the last axis of x, term by term (see `_mv`)."""
    out = v[0] * x[..., 0]
    for j in range(1, v.shape[0]):
        out = out + v[j] * x[..., j]
    return out


def _road_system(car, orifice, contacts, w, r_c, h, control):
    """The SDE of one case: ``(drift, noise, observe, obs0, ss)`` for `_sde._shark_paths`.

    State: the car's 5 scaled states, the road height / L, and with ``control`` the linear
    car's (e, d, q, v_s, v_u) (SI). ``observe`` runs the Wk filters and sums the squared
    outputs, the time off the ground and on a stop; it keeps the peak stop force and
    counts the steps in an invalid state. ``ss`` is the control's `RoadStateSpace`.
    """
    length = jnp.sqrt(w / car.omega_s)  # typical road-height scale over 1/omega_s, m
    sc = _scales(car, length)
    wk = wk_state_space()
    foh = _foh(wk.a, wk.b, h)
    noise = jnp.zeros(6).at[5].set(jnp.sqrt(w) / sc.L)
    ss = None
    if control:
        ss = road_state_space(car.design(r_c), car)
        a_lin = ss.a[:5, :5]
        c_lin = ss.c[:, :5]
        noise = jnp.concatenate([noise, jnp.sqrt(w) * ss.b[:5]])

    def drift(y):
        z_r = sc.L * y[5]
        d = _vector_field(0.0, y[:5], (car, orifice, lambda _: z_r, sc, 0.0, contacts))[:5]
        parts = [d, jnp.zeros(1)]
        aux = [d[1] * sc.L * sc.w]
        if control:
            parts.append(_mv(a_lin, y[6:11]))
            aux.append(_dot(c_lin[0], y[6:11]))
        valid = _physical(car, sc, y[:5])["valid"]
        return jnp.concatenate(parts), (jnp.stack(aux), valid)

    def observe(obs, y, aux, in_window, counted):
        u, valid = aux
        x_wk, u_prev, sums, peak, bad = obs
        x_wk = _mv(foh[0], x_wk) + u_prev[:, None] * foh[1] + u[:, None] * foh[2]
        a_w = _dot(wk.c, x_wk) + wk.d * u
        travel = sc.L * (y[0] - y[2])
        tyre, off = _tyre_force(car, contacts, car.k_t * (sc.L * (y[5] - y[2])))
        stop = jnp.abs(_stop_force(contacts, travel))
        sq = [u[0] ** 2, a_w[0] ** 2, travel**2, tyre**2]
        if control:
            xl = y[6:11]
            sq += [u[1] ** 2, a_w[1] ** 2, _dot(c_lin[2], xl) ** 2, _dot(c_lin[3], xl) ** 2]
        sq += [off, (stop > 0).astype(y.dtype)]
        sums = sums + in_window * jnp.stack(sq)
        peak = jnp.maximum(peak, in_window * stop)
        bad = bad + counted * (1.0 - valid.astype(y.dtype))
        return x_wk, u, sums, peak, bad

    n_u = 2 if control else 1
    n_sums = 2 * _N_SQ + 2 if control else _N_SQ + 2
    obs0 = (jnp.zeros((n_u, wk.a.shape[0])), jnp.zeros(n_u), jnp.zeros(n_sums), 0.0, 0.0)
    return drift, noise, observe, obs0, ss


def _case(car, orifice, w, contacts, r_c, key, steps, cfg):
    """Per-path statistics of one case (car, orifice, road, control) on ``n_paths`` paths."""
    n_paths, n_steps, chunk, control = cfg
    h, i_b = steps
    good = _orifice_valid(orifice) & (w > 0) & jnp.isfinite(w)
    if control:
        good = good & (r_c > 0) & jnp.isfinite(r_c)
        r_c = jnp.where(good, r_c, 1e6)
    w = jnp.where(good, w, 1e-6)
    static = (car.m_s + car.m_u) * car.g
    drift, noise, observe, obs0, ss = _road_system(car, orifice, contacts, w, r_c, h, control)
    wk = wk_state_space()
    lin = ss if control else road_state_space(car.design(tangent_resistance(car, orifice)), car)
    bias = jnp.max(jnp.abs(_step_bias(lin, h, _foh(wk.a, wk.b, h), wk)))
    y0 = jnp.zeros(noise.shape[0])
    keys = jax.random.split(key, n_paths)
    sums, peak, bad = jax.vmap(
        lambda k: _shark_paths(drift, noise, y0, h, i_b, n_steps, chunk, observe, obs0, k)[2:]
    )(keys)
    m = n_steps - i_b
    sums = sums / m
    physical = bad == 0
    ok = physical & jnp.all(jnp.isfinite(sums), axis=1) & good
    ms = sums[:, :_N_SQ]
    off_frac, stop_frac = sums[:, -2], sums[:, -1]
    if control:
        mu = _window_mean(ss, w, i_b * h, h, m)
        est, var, var_plain = _control_estimate(ms, sums[:, _N_SQ : 2 * _N_SQ], mu)
        reduction = jnp.min(var_plain / var)
    else:
        est = jnp.mean(ms, axis=0)
        var = jnp.var(ms, axis=0, ddof=1) / n_paths
        reduction = jnp.ones(())
    rms = jnp.sqrt(est)
    se = jnp.sqrt(var) / (2.0 * rms)
    vals = [*rms, rms[3] / static, *se, se[3] / static]
    finite = jnp.all(jnp.isfinite(sums), axis=1)
    R = diffrax.RESULTS
    result = jax.vmap(
        lambda p, f: R.where(p, R.where(f, R.successful, R.singular), R.event_occurred)
    )(physical, finite)
    status = jnp.where(jnp.all(ok), int(Status.OK), int(Status.FAILED)).astype(jnp.int32)
    extra = dict(
        contact_fraction=1.0 - off_frac,
        off_ground_time=off_frac * m * h,
        stop_fraction=stop_frac,
        peak_stop_force=peak,
        variance_reduction=reduction,
        step_bias=bias,
        control_resistance=r_c if control else jnp.full((), jnp.nan),
    )
    values = nan_where_failed(status, (vals, extra))
    return values, result, physical, ok, status


def _control_estimate(x, y, mu):
    """Control-variate estimates of E[x_j] (x of shape (paths, 4)) from controls y (paths, p)
    of known means mu (p,), every control in each regression.

    Returns the estimates, their variances (residual spread, ddof p + 1) and the plain
    Monte-Carlo variances of the mean of x.
    """
    n, p = y.shape
    xc, yc = x - x.mean(0), y - y.mean(0)
    # Scaled controls: the normal equations are then well conditioned.
    scale = jnp.sqrt(jnp.mean(yc * yc, 0))
    scale = jnp.where(scale > 0, scale, 1.0)
    ys = yc / scale
    beta = jnp.linalg.solve(ys.T @ ys + 1e-12 * n * jnp.eye(p), ys.T @ xc)  # (p, 4)
    est = x.mean(0) - ((y.mean(0) - mu) / scale) @ beta
    resid = xc - ys @ beta
    var = jnp.sum(resid * resid, 0) / (n - p - 1) / n
    return est, var, jnp.var(x, axis=0, ddof=1) / n


@eqx.filter_jit
def _simulate_road(car, orifice, w, contacts, r_c, key, steps, cfg):
    def one(c, o, ww, ct, r):
        return _case(c, o, ww, ct, r, key, steps, cfg)

    return _broadcast_vmap(one, car, orifice, w, contacts, r_c)


def _as_float(x):
    """x as a float array: NumPy for concrete numbers (no device dispatch per leaf on each
    call), JAX for everything else (arrays already on the device, tracers)."""
    if isinstance(x, (int, float, np.number, np.ndarray)) and not isinstance(x, (bool, np.bool_)):
        return np.asarray(x, dtype=float)
    return jnp.asarray(x, dtype=float)


def _as_arrays(tree):
    """Every number leaf of ``tree`` as an array (filter_jit makes Python and NumPy
    scalars static: a new program for every value)."""

    def f(x):
        if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, float, np.number)):
            return x
        return np.asarray(x, dtype=float)

    return jax.tree_util.tree_map(f, tree)


def _check_integer(name, x, lo):
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, (int, np.integer)) or x < lo:
        raise ValueError(f"{name} must be an integer >= {lo}; got {x!r}")
    return int(x)


def _control_resistance(control, car, orifice):
    """The control car's resistance (Pa/(kg/s)) for ``control``, or None without one."""
    if control is None or control is False:
        return None
    if control is True or (isinstance(control, str) and control == "secant"):
        return secant_resistance(car, orifice)
    if isinstance(control, str):
        if control == "tangent":
            return tangent_resistance(car, orifice)
        raise ValueError(
            f"control must be None, True, 'secant', 'tangent' or a resistance in Pa/(kg/s) "
            f"in (0, inf); got {control!r}"
        )
    if not is_traced(control):
        a = np.asarray(control, dtype=float)
        if not np.all((a > 0) & np.isfinite(a)):
            raise ValueError(
                f"control (a resistance, Pa/(kg/s)) must be in (0, inf); got {control!r}"
            )
    return jnp.asarray(control, dtype=float)


def _default_dt(contacts):
    """2 ms, or shorter with end stops (see `simulate_road`'s ``dt``)."""
    if contacts is None:
        return 2e-3
    finite = np.isfinite(np.asarray(contacts.bump_travel, float)) | np.isfinite(
        np.asarray(contacts.rebound_travel, float)
    )
    if not np.any(finite):
        return 2e-3
    k = float(np.max(np.asarray(contacts.k_stop, float)))
    return min(2e-3, 5e-4 * math.sqrt(2e5 / k))


_CHUNK = 1000
# The regression on 4 controls keeps n_paths - 5 degrees of freedom for the residual spread.
_MIN_PATHS_CONTROL = 8  # steps per block of Gaussian increments drawn at once


def simulate_road(
    car: QuarterCar,
    orifice: Orifice,
    road_class,
    speed,
    *,
    duration: float,
    n_paths: int,
    key,
    burn_in: float = 5.0,
    dt: float | None = None,
    contacts: Contacts | None = None,
    control=None,
) -> RandomRoadResponse:
    """RMS response of the nonlinear car on an ISO 8608 road at speed V, by simulating the SDE.

    The road height is the Brownian motion ``dz_r = sqrt(W) dB`` with
    ``W = G_v / 2 = (2 pi n0)² Gd(n0) V / 2`` (m²/s, docs/model.md §9), the
    convention of `jaxsusp.criteria.road_response`; the car is the nonlinear model
    of docs/model.md §7 (air spring through the car's area and volume laws, ISO
    6358 orifice, and the end stops and tyre lift-off of ``contacts``). Each of
    ``n_paths`` paths (Gaussian increments and space-time Lévy areas of B drawn
    from its own key, split from ``key``; every case of a batch uses the same
    paths) is integrated from the static equilibrium with the ShARK scheme
    (`diffrax.ShARK`'s tableau) at fixed steps of at most ``dt``. The ISO 2631-1
    Wk filter runs on the step grid, exact for an acceleration linear over each
    step. The averages over the grid times in [burn_in, duration] of the squared
    outputs give per-path mean squares.

    With ``control``, the linear car of docs/model.md §2-§4 with orifice resistance
    R_c (`road_state_space` of ``car.design(R_c)``) runs on the same road in the
    same solve. Its per-path mean squares have an exactly known expectation, so
    they serve as control variates: each field's estimate is
    ``mean(x) - beta . (mean(y) - E[y])`` with ``y`` the linear car's four mean
    squares and ``beta`` regressed over the paths, its variance the residual
    spread (ddof 5); ``variance_reduction`` reports the gain. The estimates stay
    unbiased whatever R_c is (to O(1/n_paths) from the estimated beta): a better
    R_c (the equivalent-linear one) only reduces the standard errors.

    Parameters
    ----------
    car : QuarterCar
        The car; array fields batch (broadcast with the orifice's, speed and class).
    orifice : Orifice
        The orifice; array fields batch.
    road_class : str or array of str
        ISO 8608 class, ``"A"`` to ``"H"``.
    speed : float or array
        V, m/s, > 0.
    duration : float
        Length of each path, s, > burn_in.
    n_paths : int
        Number of independent paths, >= 2 (>= 8 with a control).
    key : jax.random key
        Fixes the paths: the same key and dt give the same result, bit for bit.
    burn_in : float
        Start of each path discarded, s, in (0, duration). Default 5 s.
    dt : float, optional
        Largest step, s, in (0, burn_in). Default 2 ms without end stops (the step's
        bias of the RMS values is below the standard errors of
        benchmarks/nonlinear_random_road.py's check), and
        ``min(2 ms, 0.5 ms sqrt(2e5 N/m / k_stop))`` with stops: the stops' stiffness
        grows with their compression, and an explicit step that is too long for a
        hard impact makes the path non-finite (flagged, and FAILED).
    contacts : Contacts, optional
        A unilateral tyre and end stops, as in `simulate` (default: bilateral tyre,
        no stops).
    control : None, True, "secant", "tangent" or float/array
        The linear control car's orifice resistance: True or "secant" for
        `secant_resistance`, "tangent" for `tangent_resistance`, or R_c in
        Pa/(kg/s) (broadcast with the batch). Default None: plain Monte-Carlo.

    Returns
    -------
    RandomRoadResponse
        RMS values and their standard errors, ``status`` (FAILED, with NaN values,
        unless every path is ok), per-path ``result``, ``physical``, ``ok``,
        ``contact_fraction``, ``off_ground_time``, ``stop_fraction`` and
        ``peak_stop_force``.

    Raises
    ------
    ValueError
        For an unknown class, speed not in (0, inf) m/s, n_paths not an integer
        >= 2 (>= 8 with a control), burn_in not in (0, duration) s, dt not in (0, burn_in) s, or a
        control resistance not in (0, inf) Pa/(kg/s).
    TypeError
        For an orifice that is not an `Orifice` or contacts that are not `Contacts`.

    Examples
    --------
    >>> import jax, jaxsusp
    >>> from jaxsusp.nonlinear import Orifice, simulate_road
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> r = simulate_road(car, Orifice(5e-9), "A", 1.0, duration=8.0, n_paths=16,
    ...                   key=jax.random.key(0), burn_in=2.0)
    >>> int(r.status), round(float(r.acc_wk_rms), 2)
    (0, 0.14)
    """
    if not isinstance(orifice, Orifice):
        raise TypeError(f"orifice must be an Orifice; got {orifice!r}")
    if contacts is not None and not isinstance(contacts, Contacts):
        raise TypeError(f"contacts must be a Contacts; got {contacts!r}")
    r_c = _control_resistance(control, car, orifice)
    n_paths = _check_integer("n_paths", n_paths, 2 if r_c is None else _MIN_PATHS_CONTROL)
    check_positive("speed (m/s)", speed)
    check_positive("duration (s)", duration)
    duration = float(duration)
    check_interval("burn_in (s)", burn_in, 0.0, duration, unit="s")
    if dt is None:
        dt = _default_dt(contacts)
    check_interval("dt (s)", dt, 0.0, float(burn_in), unit="s")
    contacts = Contacts() if contacts is None else contacts
    contacts = jax.tree_util.tree_map(_as_float, contacts)
    w = _intensity(road_class, speed)
    n_steps = max(2, math.ceil(duration / float(dt)))
    h = duration / n_steps
    i_b = min(n_steps - 1, math.ceil(float(burn_in) / h - 1e-9))
    chunk = min(_CHUNK, n_steps)
    cfg = (n_paths, n_steps, chunk, r_c is not None)  # static: sizes and the control
    steps = (np.asarray(h), np.asarray(i_b))
    # Numbers as arrays: runtime inputs of the one compiled program, whatever their values.
    car, orifice = _as_arrays(car), _as_arrays(orifice)
    r_c = _as_float(np.nan if r_c is None else r_c)
    vals, result, physical, ok, status = _simulate_road(
        car, orifice, w, contacts, r_c, key, steps, cfg
    )
    rms, extra = vals
    return RandomRoadResponse(*rms, result, physical, ok, i_b * h, duration, status, **extra, dt=h)


def random_road_response(car, orifice, road_class, speed, **kwargs) -> RandomRoadResponse:
    """Deprecated: the old name of `simulate_road` (removed in the next release).

    Same arguments and result as `simulate_road`; emits a `DeprecationWarning`
    (checked in ``tests/test_package_deprecations.py``).
    """
    warnings.warn(
        "jaxsusp.nonlinear.random_road_response is deprecated: use "
        "jaxsusp.nonlinear.simulate_road (same arguments)",
        DeprecationWarning,
        stacklevel=2,
    )
    return simulate_road(car, orifice, road_class, speed, **kwargs)
