"""The random-road SDE in SI units and its fixed-step integrator, public (docs/model.md §7, §9).

`simulate_road` integrates the nonlinear car on a Brownian road,
``dy = f(y) dt + g dB``, by fixed ShARK steps and reduces each path to its mean
squares as it goes. Its pieces are here for a caller who wants to run them on
their own: `road_sde`, the SDE of one case (drift and noise in SI units, and the
per-step accumulator of `simulate_road`); `integrate_sde`, the ShARK scan for any
SDE with additive noise, one path per key, observed at every step; and
`brownian_increments`, the increments that scan draws from a key (to hand the same
path to another solver, e.g. diffrax's ShARK through a tabulated Brownian path).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp

from .._validate import check_positive, is_traced
from ..model.car import QuarterCar
from ._sde import _increments, _shark_paths
from .contacts import Contacts
from .field import _scales
from .orifice import Orifice
from .random_road import _intensity, _road_system

ROAD_SDE_STATE = ("z_s", "v_s", "z_u", "v_u", "dm_1", "z_r")
"""The state of `road_sde`, SI: sprung and unsprung displacements from the static
equilibrium (m) and velocities (m/s), the air mass moved from the reservoir into the
spring (kg), and the road height (m)."""

ROAD_SDE_SUMS = ("acc", "acc_wk", "travel", "tyre_force", "off_ground", "on_stop")
"""The entries of `RoadSDE`'s ``sums``: the squares of the sprung-mass acceleration
(m²/s⁴), its Wk-weighted value (m²/s⁴), the travel z_s - z_u (m²) and the dynamic tyre
force (N²), then the step counts off the ground and on a stop, each summed over the
steps in the window."""


def _check_count(name, x, lo):
    if isinstance(x, bool) or not isinstance(x, int) or x < lo:
        raise ValueError(f"{name} must be an integer >= {lo}; got {x!r}")


def integrate_sde(
    drift: Callable,
    noise: jax.Array,
    y0: jax.Array,
    *,
    dt,
    n_steps: int,
    key,
    observe: Callable,
    obs0: Any,
    burn_in_steps: int = 0,
    chunk: int = 1000,
) -> Any:
    """One path of ``dy = f(y) dt + g dB`` by fixed ShARK steps from t = 0, observed.

    The additive-noise stochastic Runge-Kutta method of `diffrax.ShARK` (two drift
    evaluations a step, strong order 1.5 for additive noise) as one `jax.lax.scan`
    over ``n_steps`` steps of ``dt``. Each step draws the increment ``W ~ N(0, dt)``
    of the scalar Brownian motion B and its space-time Lévy area ``H ~ N(0, dt / 12)``
    from ``key`` (block k of ``chunk`` steps from ``jax.random.fold_in(key, k)``; see
    `brownian_increments`). Nothing is saved per step: before step i, at time i dt,
    ``obs = observe(obs, y_i, aux_i, in_window, counted)`` runs, with ``in_window``
    1.0 for ``burn_in_steps <= i < n_steps`` (else 0.0) and ``counted`` 1.0 for
    ``i < n_steps`` (0.0 on the padding steps of the last block). Traceable: under
    `jax.jit` and `jax.vmap` (one path per key).

    Parameters
    ----------
    drift
        ``drift(y) -> (f(y), aux)``: the drift, autonomous, in the units of y per s,
        and any PyTree ``aux`` for the observer (taken at ShARK's first stage,
        ``y + g H``).
    noise
        g, the noise vector, shape of y0 (units of y per sqrt(s)).
    y0
        The state at t = 0, shape (n,).
    dt
        Step, s, > 0.
    n_steps
        Number of steps (static), >= 1.
    key
        A `jax.random` key: fixes the path.
    observe
        ``observe(obs, y, aux, in_window, counted) -> obs``, as above.
    obs0
        The observer's initial PyTree.
    burn_in_steps
        First step of the window (static), in [0, n_steps).
    chunk
        Steps whose increments are drawn at once (static), >= 1; part of the path's
        definition (the same key, dt and chunk give the same path).

    Returns
    -------
    Any
        The observer's PyTree after the last step.

    Raises
    ------
    ValueError
        For dt not in (0, inf) s, n_steps, burn_in_steps or chunk out of range, or a
        noise vector of another shape than y0.

    Examples
    --------
    >>> import jax, jax.numpy as jnp
    >>> drift = lambda y: (-y, None)  # dy = -y dt + 0.1 dB: an Ornstein-Uhlenbeck path
    >>> last = lambda obs, y, aux, w, c: jnp.where(c > 0, y, obs)
    >>> y = integrate_sde(drift, jnp.array([0.1]), jnp.array([1.0]), dt=1e-2, n_steps=100,
    ...                   key=jax.random.key(0), observe=last, obs0=jnp.zeros(1))
    >>> y.shape
    (1,)
    """
    _check_count("n_steps", n_steps, 1)
    _check_count("chunk", chunk, 1)
    _check_count("burn_in_steps", burn_in_steps, 0)
    if burn_in_steps >= n_steps:
        raise ValueError(f"burn_in_steps must be in [0, n_steps = {n_steps}); got {burn_in_steps}")
    if not is_traced(dt):
        check_positive("dt (s)", dt)
    y0 = jnp.asarray(y0)
    noise = jnp.asarray(noise, dtype=y0.dtype)
    if noise.shape != y0.shape or y0.ndim != 1:
        raise ValueError(
            f"noise and y0 must be vectors of one shape; got {noise.shape} and {y0.shape}"
        )
    h = jnp.asarray(dt, dtype=y0.dtype)
    return _shark_paths(drift, noise, y0, h, burn_in_steps, n_steps, chunk, observe, obs0, key)


def brownian_increments(key, dt, n_steps: int, *, chunk: int = 1000) -> tuple[jax.Array, jax.Array]:
    """The increments W and space-time Lévy areas H that `integrate_sde` draws from ``key``.

    Step i of the path has ``W_i = B(t_(i+1)) - B(t_i)`` (variance dt) and
    ``H_i = (1 / dt) integral over the step of (B(t) - B(t_i)) dt - W_i / 2`` (variance
    dt / 12, independent of W_i), the pair diffrax's ``SpaceTimeLevyArea`` holds.

    Parameters
    ----------
    key
        A `jax.random` key, as given to `integrate_sde`.
    dt
        Step, s, > 0.
    n_steps
        Number of steps, >= 1.
    chunk
        As given to `integrate_sde`, >= 1.

    Returns
    -------
    W, H : jax.Array
        shape (n_steps,) each, in sqrt(s).

    Raises
    ------
    ValueError
        For dt not in (0, inf) s, or n_steps or chunk not an integer >= 1.

    Examples
    --------
    >>> import jax
    >>> W, H = brownian_increments(jax.random.key(0), 1e-3, 5)
    >>> W.shape, H.shape
    ((5,), (5,))
    """
    _check_count("n_steps", n_steps, 1)
    _check_count("chunk", chunk, 1)
    if not is_traced(dt):
        check_positive("dt (s)", dt)
    return _increments(key, dt, n_steps, chunk)


class RoadSDE(NamedTuple):
    """The SDE of the nonlinear car on a Brownian road, in SI units (`road_sde`).

    ``dy = drift(y)[0] dt + noise dB``, y in the units of `ROAD_SDE_STATE`.
    """

    drift: Callable
    """``drift(y) -> (dy/dt, aux)``: the car of docs/model.md §7 with the road height
    y[5] (``dz_r/dt`` has no drift); aux holds the sprung-mass acceleration (m/s², stop
    force included) and whether the state is physical, for ``observe``."""
    noise: jax.Array
    """(6,): sqrt(W) m/s^0.5 on the road height, 0 elsewhere."""
    observe: Callable
    """``observe(obs, y, aux, in_window, counted) -> obs``, `simulate_road`'s accumulator
    for `integrate_sde`: obs is ``(wk_state, previous acceleration, sums, peak stop force
    (N), steps in an unphysical state)``, ``sums`` as `ROAD_SDE_SUMS` (the Wk filter runs on the
    step grid, exact for an acceleration linear over each step of ``dt``)."""
    obs0: tuple
    """The accumulator before the first step."""
    intensity: jax.Array
    """W, m²/s: the road velocity's two-sided white-noise intensity."""


def road_sde(
    car: QuarterCar,
    orifice: Orifice,
    road_class: str,
    speed,
    *,
    dt: float,
    contacts: Contacts | None = None,
) -> RoadSDE:
    """The SDE that `simulate_road` integrates for one case, in SI units.

    The road height is the Brownian motion ``dz_r = sqrt(W) dB``, ``W = G_v / 2 =
    (2 pi n0)² Gd(n0) V / 2`` (docs/model.md §9), and the car is the nonlinear model of
    docs/model.md §7 on it, with the end stops and tyre lift-off of ``contacts``. The
    state is `ROAD_SDE_STATE`; it is 0 at the static equilibrium on a flat road, where every
    path of `simulate_road` starts. ``observe`` is `simulate_road`'s per-step
    accumulator (its Wk filter is discretised for steps of ``dt``): with
    `integrate_sde`, ``sums / (n_steps - burn_in_steps)`` are one path's window mean
    squares. `simulate_road` runs the same drift and accumulator on scaled states.

    Parameters
    ----------
    car : QuarterCar
        One car (scalar fields).
    orifice : Orifice
        One orifice.
    road_class : str
        ISO 8608 class, ``"A"`` to ``"H"``.
    speed : float
        V, m/s, > 0.
    dt : float
        The step the accumulator's Wk filter is discretised for, s, > 0.
    contacts : Contacts, optional
        Unilateral tyre and end stops, as in `simulate_road`.

    Returns
    -------
    RoadSDE
        ``drift``, ``noise``, ``observe``, ``obs0``, ``intensity``.

    Raises
    ------
    ValueError
        For an unknown class, or speed or dt not in (0, inf).
    TypeError
        For an orifice that is not an `Orifice` or contacts that are not `Contacts`.

    Examples
    --------
    >>> import jax.numpy as jnp, jaxsusp
    >>> from jaxsusp.nonlinear import Orifice
    >>> sde = road_sde(jaxsusp.QuarterCar.paper_table1(), Orifice(5e-9), "A", 1.0, dt=1e-3)
    >>> dy, _ = sde.drift(jnp.zeros(6))  # at the static equilibrium: at rest
    >>> float(jnp.max(jnp.abs(dy))) < 1e-9, sde.noise.shape
    (True, (6,))
    """
    if not isinstance(orifice, Orifice):
        raise TypeError(f"orifice must be an Orifice; got {orifice!r}")
    if contacts is not None and not isinstance(contacts, Contacts):
        raise TypeError(f"contacts must be a Contacts; got {contacts!r}")
    if not isinstance(road_class, str):
        raise ValueError(f"road_class must be a str, 'A' to 'H'; got {road_class!r}")
    check_positive("speed (m/s)", speed)
    check_positive("dt (s)", dt)
    contacts = Contacts() if contacts is None else contacts
    contacts = jax.tree_util.tree_map(lambda v: jnp.asarray(v, float), contacts)
    w = jnp.asarray(_intensity(road_class, speed), dtype=float)
    drift, noise, observe, obs0, _ = _road_system(car, orifice, contacts, w, None, dt, False)
    # The scaled states of `simulate_road` are SI over these: displacements over L,
    # velocities over L omega_s, the air mass over its scale; the road height over L.
    sc = _scales(car, jnp.sqrt(w / car.omega_s))
    scale = jnp.stack([sc.L, sc.L * sc.w, sc.L, sc.L * sc.w, sc.mc, sc.L])

    def drift_si(y):
        dy, aux = drift(y / scale)
        return scale * dy, aux

    def observe_si(obs, y, aux, in_window, counted):
        return observe(obs, y / scale, aux, in_window, counted)

    return RoadSDE(drift_si, scale * noise, observe_si, obs0, w)
