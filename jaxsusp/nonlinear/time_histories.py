"""Time histories of the nonlinear quarter car (docs/model.md §7), integrated with diffrax."""

from __future__ import annotations

from typing import NamedTuple

import diffrax
import jax
import jax.numpy as jnp
import numpy as np

from .._deprecate import deprecated_function
from .._jit import batch_width, lazy_filter_jit, pad_batch, pad_repeating
from .._status import nan_where_failed, status_code
from .._validate import as_array, check_positive, is_traced
from ..model.car import QuarterCar
from ._batch import _broadcast_vmap
from .contacts import Contacts, _stop_force
from .field import (
    _air_mass,
    _cfg,
    _cfg_valid,
    _nan_unless,
    _physical,
    _runtime,
    _scales,
    _solve,
)
from .orifice import Orifice, _orifice_valid
from .profiles import _as_road, step


class Simulation(NamedTuple):
    """Time histories of `simulate`, each of shape batch + (len(ts),), SI units."""

    ts: jax.Array
    """Save times, s."""
    z: jax.Array
    """Road height, m."""
    z_s: jax.Array
    """Sprung-mass position from static equilibrium, m."""
    v_s: jax.Array
    """Sprung-mass velocity, m/s."""
    z_u: jax.Array
    """Unsprung-mass position from static equilibrium, m."""
    v_u: jax.Array
    """Unsprung-mass velocity, m/s."""
    P_1: jax.Array
    """Spring pressure, Pa (absolute)."""
    P_2: jax.Array
    """Reservoir pressure, Pa (absolute)."""
    acceleration: jax.Array
    """Sprung-mass acceleration (F_as - m_s g + F_stop) / m_s, m/s² (F_stop: the end stops'
    force with ``contacts``, else 0)."""
    tyre_force: jax.Array
    """Dynamic tyre (holding) force k_t (z - z_u), N; the total adds (m_s + m_u) g (with a
    unilateral tyre the wheel is off the ground where this is below -(m_s + m_u) g)."""
    air_mass: jax.Array
    """m_1 + m_2 with m_i = (P_0 / (R T_0)) (P_i / P_0)^(1/n) V_i, kg."""
    result: diffrax.RESULTS
    """diffrax result per case (``== diffrax.RESULTS.successful`` when it finished)."""
    physical: jax.Array
    """False if a volume, area or pressure became non-positive (the case stopped there)."""
    ok: jax.Array
    """Successful and physical."""
    off_ground: jax.Array = None
    """Fraction of [0, t] the wheel spent off the road (0 without a unilateral tyre)."""


def _simulate_one(car, orifice, road, t1, ts, cfg):
    good = _orifice_valid(orifice) & _times_valid(ts, t1) & _cfg_valid(cfg)
    # invalid (traced) times run on harmless ones, then read NaN
    t1 = jnp.where(good, t1, 1.0)
    ts = jnp.where(good, ts, jnp.linspace(0.0, 1.0, ts.shape[0]))
    sc = _scales(car, road.scale())
    contacts = cfg.get("contacts")
    n0 = 6 if contacts is not None and contacts.unilateral_tyre else 5
    sol = _solve(
        car, orifice, road, sc, 0.0, jnp.zeros(n0), 0.0, t1, diffrax.SaveAt(ts=ts), None, cfg
    )
    ys = sol.ys
    q = jax.vmap(lambda y: _physical(car, sc, y))(ys)
    z_s, z_u = sc.L * ys[:, 0], sc.L * ys[:, 2]
    P_1, P_2 = car.P_0 + q["p_1"], car.P_0 + q["p_2"]
    z = jax.vmap(road)(ts)
    physical = sol.result != diffrax.RESULTS.event_occurred
    out = Simulation(
        ts=ts,
        z=z,
        z_s=z_s,
        v_s=sc.L * sc.w * ys[:, 1],
        z_u=z_u,
        v_u=sc.L * sc.w * ys[:, 3],
        P_1=P_1,
        P_2=P_2,
        acceleration=(q["force"] + _stop_force(contacts, z_s - z_u)) / car.m_s,
        tyre_force=car.k_t * (z - z_u),
        air_mass=_air_mass(car, z_s, z_u, P_1, P_2),
        result=sol.result,
        physical=physical,
        ok=(sol.result == diffrax.RESULTS.successful) & physical & good,
        off_ground=ys[:, 5] / jnp.where(ts > 0, ts, 1.0) if n0 == 6 else jnp.zeros_like(ts),
    )
    return _nan_unless(good, out)


def _times_valid(ts, t1):
    """True when 0 <= ts[0], ts non-decreasing, ts[-1] <= t1 and t1 > 0 (jit-side check)."""
    return (
        (t1 > 0)
        & jnp.all(jnp.diff(ts) >= 0)
        & (ts[0] >= 0)
        & (ts[-1] <= t1)
        & jnp.all(jnp.isfinite(ts))
    )


@lazy_filter_jit()
def _simulate(car, orifice, road, t1, ts, cfg):
    return _broadcast_vmap(
        lambda c, o, r, t: _simulate_one(c, o, r, t, ts, cfg), car, orifice, road, t1
    )


def _check_times(t1, ts, n_save):
    check_positive("t1 (s)", t1)
    if ts is None:
        if is_traced(t1) or np.ndim(t1) > 0:
            raise ValueError("give ts explicitly when t1 is an array or traced")
        return np.linspace(0.0, float(t1), int(n_save))
    ts = as_array(ts, float)
    if not is_traced(ts, t1):
        a = np.asarray(ts)
        if (
            a.ndim != 1
            or a.size == 0
            or not np.all(np.isfinite(a))
            or np.any(np.diff(a) < 0)
            or a[0] < 0
            or a[-1] > np.min(t1)
        ):
            raise ValueError(
                f"ts (s) must be a non-empty non-decreasing 1-D array within [0, t1]; got {a}"
            )
    return ts


def simulate(
    car: QuarterCar,
    orifice: Orifice,
    road,
    t1,
    ts=None,
    *,
    n_save: int = 501,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    max_steps: int = 100_000,
    solver=None,
    contacts: Contacts | None = None,
) -> Simulation:
    """Integrate the nonlinear quarter car from static equilibrium at t = 0 to t1.

    The model is docs/model.md §7. Solver: `diffrax.Dopri8` (pass ``solver=``
    for another) with a PIDController on the scaled states (positions / L with L
    the road amplitude or step height, 1 mm for a `RoadFunction`), ``throw=False``.

    Parameters
    ----------
    car : QuarterCar
        The car.
    orifice : Orifice
        The orifice; array fields batch.
    road : Harmonic, Step, RoadFunction or callable
        ``harmonic(...)``, ``step(...)``, a `RoadFunction` or a function ``z(t)``
        (m of s); array fields batch (they broadcast with the orifice's).
    t1 : float
        Final time, s (> 0).
    ts : array, optional
        Save times, s, non-decreasing within [0, t1] (default
        ``linspace(0, t1, n_save)``).
    n_save : int
        Number of default save times.
    rtol, atol : float
        Tolerances on the scaled states (> 0).
    max_steps : int
        Solver step cap (>= 1).
    solver : diffrax solver, optional
        Default `diffrax.Dopri8()`.
    contacts : Contacts, optional
        A unilateral tyre and end stops (default: bilateral tyre, no stops).

    Returns
    -------
    Simulation
        Every history has shape batch + (len(ts),); ``result``, ``physical`` and
        ``ok`` have the batch shape. A failed case is flagged and (after its
        failure time) its values are inf; the others are unaffected. Under
        `jax.jit`, invalid ``ts``, tolerances or orifice give NaN histories.

    Raises
    ------
    ValueError
        For t1 <= 0, ts outside [0, t1] or not sorted, non-positive tolerances.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.nonlinear import Orifice, simulate, step
    >>> sim = simulate(jaxsusp.QuarterCar(), Orifice(5e-9), step(0.01), 1.0, n_save=41)
    >>> bool(sim.ok)
    True
    """
    road = _as_road(road)
    ts = _check_times(t1, ts, n_save)
    cfg = _cfg(solver, rtol, atol, max_steps)
    if contacts is not None:
        if not isinstance(contacts, Contacts):
            raise TypeError(f"contacts must be a Contacts; got {contacts!r}")
        cfg["contacts"] = contacts
    if is_traced(car, orifice, road, t1, ts):
        return _simulate(car, orifice, road, jnp.asarray(t1, float), ts, _runtime(cfg))
    return _padded_simulate(car, orifice, road, t1, ts, _runtime(cfg))


def _padded_simulate(car, orifice, road, t1, ts, cfg):
    """`_simulate` of concrete inputs, padded to compiled widths.

    The cases go as one flat batch of a `batch_width` width, and the save times are
    padded by repeating the last one to a width of `BATCH_WIDTHS` (saving at more
    times does not change the steps). A new batch shape or number of save times then
    reuses a program already compiled; each case keeps the bits it has in any batch
    of four or more.
    """
    leaves, treedef = jax.tree_util.tree_flatten((car, orifice, road, t1))
    flat, restore = pad_batch(leaves)
    n = ts.shape[0]
    padded = pad_repeating(ts, batch_width(n), at=-1)
    out = _simulate(*jax.tree_util.tree_unflatten(treedef, flat), padded, cfg)
    return restore(out, steps=n)


class SimulatedStep(NamedTuple):
    """Step-response histories of `simulate_step`, shape batch + (len(ts),)."""

    ts: jax.Array
    """Save times, s."""
    z_s: jax.Array
    """Sprung-mass position, m."""
    acceleration: jax.Array
    """Sprung-mass acceleration, m/s²."""
    holding_force: jax.Array
    """Dynamic tyre force k_t (z - z_u), N."""
    result: diffrax.RESULTS
    """diffrax result per case."""
    ok: jax.Array
    """Successful and physical, per case."""
    status: jax.Array = None
    """`jaxsusp.Status` per case: OK, or FAILED (a solver error or an unphysical state:
    every history but ts is NaN)."""


def simulate_step(
    car: QuarterCar, orifice: Orifice, height, t1, ts=None, *, rise_time=0.0, **kwargs
) -> SimulatedStep:
    """Response of the nonlinear car to a road step of ``height`` (smoothed over
    ``rise_time``), batched; the linear model's step response is `jaxsusp.step_response`.

    Parameters
    ----------
    car : QuarterCar
        The car.
    orifice : Orifice
        The orifice; its fields, ``height`` and ``rise_time`` broadcast together.
    height : float or array
        Step height, m.
    t1 : float
        Final time, s.
    ts : array, optional
        Save times, s.
    rise_time : float or array
        Ramp duration, s (>= 0).
    **kwargs
        Passed to `simulate`.

    Returns
    -------
    SimulatedStep
        A case that is not ok has status FAILED and NaN histories.

    Examples
    --------
    >>> import jaxsusp, jax.numpy as jnp
    >>> from jaxsusp.nonlinear import Orifice, simulate_step
    >>> r = simulate_step(jaxsusp.QuarterCar(), Orifice(jnp.array([5e-9, 80e-9])), 0.01, 1.0,
    ...                   ts=jnp.linspace(0, 1, 41))
    >>> r.z_s.shape
    (2, 41)
    """
    sim = simulate(car, orifice, step(height, rise_time), t1, ts, **kwargs)
    status = status_code(sim.ok, failed=~jnp.asarray(sim.ok))
    z_s, acc, hold = nan_where_failed(status, (sim.z_s, sim.acceleration, sim.tyre_force))
    return SimulatedStep(sim.ts, z_s, acc, hold, sim.result, sim.ok, status)


step_response = deprecated_function(
    simulate_step, "jaxsusp.nonlinear.step_response", "jaxsusp.nonlinear.simulate_step"
)
