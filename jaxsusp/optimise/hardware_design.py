"""Reservoir and orifice for several load cases on a random road, in SI units (docs/model.md §9, §11).

`design_hardware` chooses the reservoir volume V_20 (m³) and the ISO 6358
conductance C (m³/(s Pa)) of a car for a set of sprung masses on an ISO 8608
road. It minimises the worst case over the loads (or a weighted mean) of one
`jaxsusp.criteria.road.RoadResponse` field, subject to RMS travel and tyre-load
limits in every load case, in log-scaled bounds. A coarse grid finds the
region; Newton's method on the KKT conditions of the epigraph problem

    min t   s.t.   J_k(x) <= t,   travel_k(x) <= travel_limit,   tyre_k(x) <= tyre_load_limit,   bounds

refines it with exact gradients (JAX, forward mode) for every small active set
near the grid's best feasible point, and keeps the best KKT point with
non-negative multipliers that is feasible and no worse than that point. When
none is found there (Newton met a root with negative multipliers, say), it
restarts from the point's 8 grid neighbours, feasible or not, and keeps the
best. When no grid point is feasible, the same Newton first minimises the worst
scaled violation max_k(travel_k / travel_limit - 1, tyre_k / tyre_load_limit - 1)
over the bounds: the design is infeasible only when that minimum is > 0, and
otherwise the refinement starts from the feasible point found. It never returns
an infeasible point as optimal, and ``converged`` is True only for a KKT point.
"""

from __future__ import annotations

import functools
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .._jit import LazyJit
from .._status import Status
from ..criteria.road import ROAD_CLASSES, RoadResponse, road_response
from ..model.car import QuarterCar
from ..model.hardware import MAX_VOLUME_RATIO, orifice_resistance, volume_check
from ._hardware_refine import around, least_violation, refine, refine_restarts


class HardwareDesign(NamedTuple):
    """The result of `design_hardware` (SI units; NaN hardware when infeasible)."""

    V_20: float
    """Reservoir volume, m³."""
    C: float
    """ISO 6358 sonic conductance, m³/(s Pa)."""
    R_F: float
    """Linear orifice resistance of C by eq. 21 (`orifice_resistance`), Pa/(kg/s)."""
    responses: RoadResponse
    """Road responses at the chosen hardware, each field shaped like ``loads``."""
    objective: float
    """Worst case over the loads (or weighted mean) of the objective field, in its unit."""
    active: tuple
    """Constraints active at the optimum, e.g. ``"travel_rms[1]"``, ``"V_20 upper"``."""
    converged: bool
    """True when the refinement met the KKT conditions (else the best feasible start point)."""
    on_bound: tuple
    """The bounds that are active (subset of ``active``); empty when interior."""
    feasible: bool
    """False when no design in the bounds meets the limits."""
    message: str
    """What happened, in words."""
    least_travel_rms: float
    """When infeasible: the least worst-case travel RMS (m) reachable in the bounds; else NaN."""
    volume_ratio: float
    """V_20 / V_1(h_0), the reservoir-to-spring volume ratio at the car's trim."""
    plausible: bool
    """volume_ratio <= the stated ``max_volume_ratio``."""
    least_violation: float = float("nan")
    """When infeasible: the least worst-case violation of the limits over the bounds,
    max over loads and limits of response / limit - 1 (> 0, dimensionless); else NaN."""
    status: int = 0
    """`jaxsusp.Status`: OK (a KKT point), MAX_ITERATIONS (no KKT point found: the best
    feasible start point is returned) or INFEASIBLE (NaN hardware)."""
    to_xarray = RoadResponse.to_xarray  # jaxsusp._xarray.to_xarray, by the result type


_FIELDS = RoadResponse._fields


def _raw_kernel(car, loads, speed, log_lo, log_w, u, *, road_class, objective, levelled):
    """(objective, travel_rms, tyre_load_ratio) per load, concatenated, for unit coordinates u (2,)."""
    x = log_lo + log_w * u
    V, C = jnp.exp(x[0]), jnp.exp(x[1])
    R_F = orifice_resistance(C, rho_ANR=car.rho_ANR)
    r = _per_load(car.with_reservoir(V), loads, R_F, road_class, speed, levelled)
    return jnp.concatenate([getattr(r, objective), r.travel_rms, r.tyre_load_ratio])


def _per_load(car, loads, R_F, road_class, speed, levelled):
    """`road_response` of the car's own design at each load (K,): fields shaped (K,)."""

    def one(m_s):
        loaded = car.with_load(m_s, levelled=levelled)
        return road_response(loaded.design(R_F), loaded, road_class, speed)

    return jax.vmap(one)(loads)


@functools.cache
def _kernels(road_class, objective, levelled):
    """Jitted (values over a batch of u; Jacobians and values at 5 points) for one static setting."""

    def raw(args, u):
        return _raw_kernel(*args, u, road_class=road_class, objective=objective, levelled=levelled)

    values = LazyJit(jax.vmap(raw, in_axes=(None, 0)))
    # One batch size (u and its 4 neighbours) and one program for values and gradients.
    both = jax.jacfwd(lambda args, u: (raw(args, u),) * 2, argnums=1, has_aux=True)
    return values, LazyJit(jax.vmap(both, in_axes=(None, 0)))


class _Problem(NamedTuple):
    """Functions f = M r + b of the raw responses r (3K) and u (2): pieces first, then constraints."""

    M: np.ndarray
    b: np.ndarray
    n_pieces: int
    labels: tuple


def _problem(K, weights, scale, travel_limit, tyre_load_limit, pieces_from=0):
    n_r, rows = 3 * K + 2, []  # rows: (coefficients over r and u, offset, label)
    e = np.eye(n_r)
    if weights is None:
        rows += [(e[pieces_from + k] / scale, 0.0, f"objective[{k}]") for k in range(K)]
    else:
        w = np.zeros(n_r)
        w[:K] = weights / (np.sum(weights) * scale)
        rows.append((w, 0.0, "objective"))
    for off, limit, name in (
        (K, travel_limit, "travel_rms"),
        (2 * K, tyre_load_limit, "tyre_load_ratio"),
    ):
        if limit is not None:
            rows += [(e[off + k] / limit, -1.0, f"{name}[{k}]") for k in range(K)]
    for j, name in enumerate(("V_20", "C")):
        rows += [(-e[3 * K + j], 0.0, f"{name} lower"), (e[3 * K + j], -1.0, f"{name} upper")]
    M, b, labels = zip(*rows)
    return _Problem(np.array(M), np.array(b), K if weights is None else 1, labels)


def _evaluate(prob, jac, args, u, hess=True, step=1e-5):
    """Values (n_f,), gradients (n_f, 2) and finite-difference Hessians (n_f, 2, 2) at u."""
    pts = np.array([u, u + [step, 0], u - [step, 0], u + [0, step], u - [0, step]])
    J, r = (np.asarray(x) for x in jac(args, jnp.asarray(pts)))
    r = r[0]
    full_r = np.concatenate([r, u])
    full_J = np.concatenate([J, np.broadcast_to(np.eye(2), (len(pts), 2, 2))], axis=1)
    f = prob.M @ full_r + prob.b
    g = np.einsum("fr,prj->pfj", prob.M, full_J)
    H = None
    if hess:
        H = np.stack([(g[1] - g[2]) / (2 * step), (g[3] - g[4]) / (2 * step)], axis=-1)
        H = 0.5 * (H + np.swapaxes(H, 1, 2))
    return f, g[0], H


def _check_inputs(car, loads, road_class, speed, objective, limits, bounds, weights):
    if not isinstance(car, QuarterCar):
        raise ValueError(f"car must be a QuarterCar; got {type(car).__name__}")
    if objective not in _FIELDS:
        raise ValueError(f"objective must be one of {', '.join(_FIELDS)}; got {objective!r}")
    if road_class not in ROAD_CLASSES:
        raise ValueError(f"road_class must be one of {', '.join(ROAD_CLASSES)}; got {road_class!r}")
    if not (np.isfinite(speed) and speed > 0):
        raise ValueError(f"speed must be finite and > 0 m/s; got {speed!r}")
    if loads.ndim != 1 or loads.size == 0 or not np.all(np.isfinite(loads) & (loads > 0)):
        raise ValueError(f"loads must be sprung masses, kg, finite and > 0; got {loads}")
    for name, lim in limits.items():
        if lim is not None and not (np.isfinite(lim) and lim > 0):
            raise ValueError(f"{name} must be finite and > 0 (or None); got {lim!r}")
    for name, (lo, hi) in bounds.items():
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
            raise ValueError(f"{name} must be a pair (lo, hi) with 0 < lo < hi; got {(lo, hi)}")
    if weights is not None:
        w = np.asarray(weights, dtype=np.float64)
        if w.shape != loads.shape or np.any(~np.isfinite(w) | (w < 0)) or not np.sum(w) > 0:
            raise ValueError(
                f"weights must be one finite value >= 0 per load (not all 0); got {weights!r}"
            )


def _grid_points(n):
    s = np.linspace(0.0, 1.0, n)
    a, b = np.meshgrid(s, s, indexing="ij")
    return np.stack([a.ravel(), b.ravel()], axis=1)


def _least_travel(values, jac, args, U, R, K, travel_limit):
    """Least worst-case travel RMS over the bounds, m, and its unit coordinates."""
    scale = travel_limit or float(np.median(R[:, K : 2 * K]))
    prob = _problem(K, None, scale, None, None, pieces_from=K)
    F = (prob.M @ np.concatenate([R, U], axis=1).T).T + prob.b
    i = int(np.argmin(np.max(F[:, :K], axis=1)))
    ev = lambda u, hess=True: _evaluate(prob, jac, args, u, hess)  # noqa: E731
    best = refine(prob, ev, U[i], F[i])
    if best is None or best[1] > np.max(F[i, :K]):
        return float(np.max(F[i, :K]) * scale), U[i]
    return best[1] * scale, best[0]


def design_hardware(
    car: QuarterCar,
    loads,
    road_class: str,
    speed,
    *,
    objective: str = "acc_wk_rms",
    travel_limit=None,
    tyre_load_limit=None,
    V_20_bounds,
    C_bounds,
    weights=None,
    levelled: bool = True,
    grid: int = 30,
    max_volume_ratio: float = MAX_VOLUME_RATIO,
) -> HardwareDesign:
    """Reservoir volume V_20 and orifice conductance C for every load case of a car on a road.

    Minimises the worst case over the loads (or the ``weights``-weighted mean)
    of the `RoadResponse` field ``objective`` of `road_response`, with
    ``travel_rms <= travel_limit`` and ``tyre_load_ratio <= tyre_load_limit`` in
    every load case, V_20 and C in their bounds (searched in log scale). A
    ``grid`` x ``grid`` search finds the region; Newton on the KKT conditions,
    with exact JAX gradients, refines it (see the module doc).

    Parameters
    ----------
    car
        The `QuarterCar` (spring, masses, tyre) trimmed at its own m_s; its V_20 is replaced.
    loads
        Sprung masses of the load cases, kg, shape (K,).
    road_class
        ISO 8608 class ``"A"`` to ``"H"``.
    speed
        Speed, m/s, > 0.
    objective
        A `RoadResponse` field: ``"acc_wk_rms"`` (m/s², ISO 2631 Wk), ``"acc_rms"``
        (m/s²), ``"travel_rms"`` (m), ``"tyre_force_rms"`` (N), ``"tyre_load_ratio"``.
    travel_limit
        Largest RMS suspension travel, m, or None.
    tyre_load_limit
        Largest RMS tyre force over the static wheel load, or None.
    V_20_bounds
        (lo, hi) reservoir volume, m³.
    C_bounds
        (lo, hi) ISO 6358 sonic conductance, m³/(s Pa).
    weights
        None (worst case) or one weight >= 0 per load (weighted mean).
    levelled
        Load cases with a levelling valve (True) or keeping the air mass (False).
    grid
        Points per axis of the coarse grid, >= 3.
    max_volume_ratio
        Warn (`ImplausibleHardwareWarning`) above this V_20 / V_1(h_0).

    Returns
    -------
    HardwareDesign
        V_20, C, R_F, per-load responses, objective, active constraints,
        converged, on_bound, feasible, message, volume_ratio; NaN hardware and
        the least travel reachable when no design is feasible.

    Raises
    ------
    ValueError
        for an unknown objective or road class, bad loads, limits, bounds or
        weights, or (unlevelled) a load the spring cannot carry.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.optimise.hardware_design import design_hardware
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> d = design_hardware(car, [285.0, 400.0], "C", 20.0, objective="acc_rms",
    ...                     travel_limit=0.014, V_20_bounds=(2e-3, 1.5e-2),
    ...                     C_bounds=(1e-9, 1e-7), grid=10)
    >>> d.feasible, d.active, round(d.V_20 * 1e3, 2), round(d.C * 1e9, 2)
    (True, ('travel_rms[0]', 'V_20 upper'), 15.0, 21.29)
    """
    loads_in = loads
    loads = np.atleast_1d(np.asarray(loads, dtype=np.float64))
    limits = dict(travel_limit=travel_limit, tyre_load_limit=tyre_load_limit)
    bounds = dict(V_20_bounds=tuple(V_20_bounds), C_bounds=tuple(C_bounds))
    _check_inputs(car, loads, road_class, speed, objective, limits, bounds, weights)
    if int(grid) < 3:
        raise ValueError(f"grid must be an integer >= 3; got {grid!r}")
    if not levelled:
        for V in bounds["V_20_bounds"]:
            car.with_reservoir(V).with_load(loads, levelled=False)
    lo = np.log([bounds["V_20_bounds"][0], bounds["C_bounds"][0]])
    width = np.log([bounds["V_20_bounds"][1], bounds["C_bounds"][1]]) - lo
    args = (car, jnp.asarray(loads), jnp.asarray(float(speed)), jnp.asarray(lo), jnp.asarray(width))
    values, jac = _kernels(road_class, objective, bool(levelled))
    U = _grid_points(int(grid))
    R = np.asarray(values(args, jnp.asarray(U)))
    K = loads.size
    scale = float(np.nanmedian(np.abs(R[:, :K]))) or 1.0
    w = None if weights is None else np.asarray(weights, dtype=np.float64)
    prob = _problem(K, w, scale, travel_limit, tyre_load_limit)
    F = (prob.M @ np.concatenate([R, U], axis=1).T).T + prob.b
    ev = lambda u, hess=True: _evaluate(prob, jac, args, u, hess)  # noqa: E731
    ok = np.all(F[:, prob.n_pieces :] <= 0, axis=1) & np.all(np.isfinite(F), axis=1)
    h = 1.0 / (int(grid) - 1)
    if np.any(ok):
        i = int(np.argmin(np.where(ok, np.max(F[:, : prob.n_pieces], axis=1), np.inf)))
        u0 = U[i]
    else:  # no grid point is feasible: minimise the worst scaled violation of the limits
        violation, u0 = least_violation(prob, ev, F, U, h)
        if violation > 1e-9:
            least = _least_travel(values, jac, args, U, R, K, travel_limit)[0]
            return _infeasible(car, loads_in, least, violation, limits, bounds)
    t0 = float(np.max(ev(u0, hess=False)[0][: prob.n_pieces]))
    # Newton from the start; if it finds no KKT point at least as good, restart from its neighbours.
    best = refine_restarts(prob, ev, around(u0, h), t0)
    converged = best is not None
    u, active = (best[0], best[2]) if converged else (u0, ())
    setup = dict(car=car, loads_in=loads_in, levelled=levelled, road_class=road_class, speed=speed)
    setup.update(objective=objective, w=w, lo=lo, width=width, max_volume_ratio=max_volume_ratio)
    return _result(setup, prob, u, active, converged, np.nan)


def _result(setup, prob, u, active, converged, least):
    """The HardwareDesign at unit coordinates u, with responses recomputed eagerly per load."""
    car, loads_in, w = setup["car"], setup["loads_in"], setup["w"]
    lo, width = setup["lo"], setup["width"]
    V, C = (float(x) for x in np.exp(lo + width * np.clip(u, 0.0, 1.0)))
    R_F = float(orifice_resistance(C, rho_ANR=car.rho_ANR))
    loads = np.atleast_1d(np.asarray(loads_in, dtype=np.float64))
    road = (setup["road_class"], setup["speed"], setup["levelled"])
    r = _per_load(car.with_reservoir(V), jnp.asarray(loads), R_F, *road)
    shape = np.shape(loads_in)
    resp = RoadResponse(*(np.asarray(x).reshape(shape) for x in r))
    J = np.asarray(getattr(r, setup["objective"]))
    obj = float(np.max(J) if w is None else np.sum(w * J) / np.sum(w))
    names = tuple(prob.labels[i] for i in active)
    ratio, plausible = volume_check(V, car.V_10, setup["max_volume_ratio"])
    msg = "optimum found" if converged else "refinement did not converge: best feasible start point"
    if names:
        msg += "; active: " + ", ".join(names)
    return HardwareDesign(
        V_20=V, C=C, R_F=R_F, responses=resp, objective=obj, active=names,
        converged=bool(converged), on_bound=tuple(n for n in names if n.endswith(("lower", "upper"))),
        feasible=True, message=msg, least_travel_rms=least,
        volume_ratio=float(ratio), plausible=bool(plausible),
        status=int(Status.OK if converged else Status.MAX_ITERATIONS),
    )  # fmt: skip


def _infeasible(car, loads_in, least, violation, limits, bounds):
    nan = float("nan")
    shape = np.shape(loads_in)
    resp = RoadResponse(*(np.full(shape, np.nan) for _ in _FIELDS))
    lim = ", ".join(f"{k} = {v:g}" for k, v in limits.items() if v is not None)
    msg = (
        f"infeasible: no V_20 in {bounds['V_20_bounds']} m³ and C in {bounds['C_bounds']} "
        f"m³/(s Pa) meets {lim} in every load case; the least worst-case travel_rms "
        f"reachable is {least:.6g} m; the least worst-case violation of the limits "
        f"(response / limit - 1, over loads and limits) is {violation:.4g}"
    )
    return HardwareDesign(
        V_20=nan, C=nan, R_F=nan, responses=resp, objective=nan, active=(), converged=False,
        on_bound=(), feasible=False, message=msg, least_travel_rms=float(least),
        volume_ratio=nan, plausible=False, least_violation=float(violation),
        status=int(Status.INFEASIBLE),
    )  # fmt: skip
