"""Reservoir and orifice for several loads and road cases, verified on the nonlinear car (SI units;
docs/model.md §7, §9, §11).

`design_hardware` chooses the reservoir volume V_20 (m³) and the ISO 6358
conductance C (m³/(s Pa)) of a car for a set of sprung masses (loads) on one
or several ISO 8608 road cases (class, speed). It minimises the worst case over
loads and cases (or a weighted mean) of one `RoadResponse` field, subject to
RMS travel and tyre-load limits and, optionally, a band for the body mode's
damped natural frequency, in every load and case, in log-scaled bounds.

The responses come from one of two models (``model=``):

- ``"equivalent"`` (default): `jaxsusp.nonlinear.equivalent_road_response`,
  the nonlinear car statistically linearised on that road (its orifice replaced
  by the equivalent resistance R_eq of the response's own statistics);
- ``"tangent"``: the linear car with the orifice resistance R_F of paper eq. 21
  (`orifice_resistance`), exact by a Lyapunov solve (`road_response`).

A coarse grid finds the region (``grid`` points per axis: by default 30 on the
tangent model and 12 on the equivalent one, where each point is a fixed-point solve);
the Newton-KKT core (`jaxsusp.optimise.newton_kkt`: trust-region SQP, which near the
solution is Newton's method on the KKT conditions of the active set its local model
picks) refines the epigraph problem

    min t   s.t.   J_p(x) <= t,   travel_p(x) <= travel_limit_p,   tyre_p(x) <= tyre_load_limit_p,
                   f_lo <= f_body,p(x) <= f_hi,   bounds,          p = (load, case)

from the grid's best feasible point with exact gradients (JAX, forward mode). Its
answer counts when the KKT residual of the whole problem at the returned point is below
1e-11 (rows scaled to order one) with multipliers >= 0, and it is no worse than that
grid point; otherwise the refinement restarts from the point's 8 grid neighbours and
keeps the best certified answer. When no grid point is feasible, the same core first
minimises the worst scaled violation over the bounds: the design is infeasible only
when that minimum is > 0, and then the least-violation design is returned, flagged,
with the binding load, road case and limit named.

With ``verify=True`` (default) every load on every case is then simulated on
the nonlinear SDE (`jaxsusp.nonlinear.simulate_road`). The design is
``verified`` when every limit holds at the SDE estimate plus ``k_se`` standard
errors. When one fails, the limits of the model are tightened by the simulated
excess (limit_p <- model_p * limit / (estimate_p + k_se se_p) where it fails)
and the design is solved again, until the simulation passes, nothing in the
bounds meets the tightened limits, or ``max_rounds`` re-solves are spent; the
message says which. On the equivalent model, nothing meeting the tightened limits is
reported INFEASIBLE; on the tangent model it is STALLED, with the advice to design on
the equivalent model: the tangent model's error on the nonlinear car changes with the
design (its tyre load is 1.0x the car's at C = 1e-7 and 0.7x at 3e-8 on the datasheet
spring of docs/design.md), so a limit tightened by the excess at one design can shut
out designs where the car passes.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from .._jit import LazyJit
from .._status import Status
from ..criteria.road import ROAD_CLASSES, RoadResponse, road_response
from ..model.car import QuarterCar
from ..model.hardware import MAX_VOLUME_RATIO, orifice_resistance, volume_check
from ..model.poles import natural_frequencies
from ._hardware_refine import around, least_violation, refine, refine_restarts


def _nonlinear():
    """`jaxsusp.nonlinear`, loaded on first use (it imports diffrax; `import jaxsusp` does not)."""
    from .. import nonlinear

    return nonlinear


MODELS = ("equivalent", "tangent")
"""The models `design_hardware` designs on (``model=``)."""

C_CATALOGUE = 1e8
"""1 m³/(s Pa) in the catalogue unit dm³/(s bar): 1e3 dm³ / (s 1e-5 bar)."""

_FIELDS = RoadResponse._fields
_LIMITS = ("travel_rms", "tyre_load_ratio")


def _c_text(C) -> str:
    """C in both units, e.g. ``8.96e-08 m³/(s Pa) = 8.96 dm³/(s bar)``."""
    return f"{C:.3g} m³/(s Pa) = {C * C_CATALOGUE:.3g} dm³/(s bar)"


class NonlinearCheck(NamedTuple):
    """The SDE responses of the nonlinear car at the chosen hardware (`design_hardware` verify).

    Every value field is shaped like ``HardwareDesign.responses`` (loads, or loads x
    road cases); each ``*_se`` is its standard error over the paths. NaN where the
    simulation of that load and case was not ok.
    """

    acc_rms: np.ndarray
    """Sprung-mass acceleration, m/s²."""
    acc_wk_rms: np.ndarray
    """The same, ISO 2631-1 Wk weighted, m/s²."""
    travel_rms: np.ndarray
    """Suspension travel, m."""
    tyre_force_rms: np.ndarray
    """Dynamic tyre force, N."""
    tyre_load_ratio: np.ndarray
    """Tyre force over the static wheel load."""
    acc_rms_se: np.ndarray
    """Standard error of acc_rms, m/s²."""
    acc_wk_rms_se: np.ndarray
    """Standard error of acc_wk_rms, m/s²."""
    travel_rms_se: np.ndarray
    """Standard error of travel_rms, m."""
    tyre_force_rms_se: np.ndarray
    """Standard error of tyre_force_rms, N."""
    tyre_load_ratio_se: np.ndarray
    """Standard error of tyre_load_ratio."""
    ok: np.ndarray
    """Every path of that load and case was successful and physical."""
    n_paths: int
    """Paths per load and case."""
    duration: float
    """Length of each path, s (averages over [burn_in, duration])."""
    burn_in: float
    """Start of each path discarded, s."""
    k_se: float
    """Standard errors added to each estimate before it is compared with its limit."""
    variance_reduction: np.ndarray
    """Plain Monte-Carlo variance over the control-variate one (least over the fields)."""
    peak_stop_force: np.ndarray
    """Largest end-stop force over the paths, N (0: no stop reached)."""
    contact_fraction: np.ndarray
    """Least fraction of the window with the tyre on the road, over the paths."""
    dt: float
    """The SDE step used, s."""


class HardwareDesign(NamedTuple):
    """The result of `design_hardware` (SI units).

    The boolean fields are views of ``status`` (`jaxsusp.Status`): ``converged`` is
    ``status == OK``; ``feasible`` is False for ``INFEASIBLE`` (and when the
    simulation showed a limit broken); ``verified`` is True only when the SDE check
    ran and every limit held at estimate + ``k_se`` standard errors.
    """

    V_20: float
    """Reservoir volume, m³ (when infeasible: the least-violation design's)."""
    C: float
    """ISO 6358 sonic conductance, m³/(s Pa) (x `C_CATALOGUE` for dm³/(s bar))."""
    R_F: float
    """Linear orifice resistance of C by eq. 21 (`orifice_resistance`), Pa/(kg/s)."""
    responses: RoadResponse
    """Model road responses at the hardware; fields shaped like ``loads`` (one road case
    given as ``road_class, speed``) or (loads, cases) (``roads=``)."""
    objective: float
    """Worst case over loads and cases (or weighted mean) of the objective field, its unit."""
    active: tuple
    """Constraints active at the optimum, e.g. ``"travel_rms[1]"`` (``[load, case]`` with
    ``roads=``), ``"V_20 upper"``."""
    converged: bool
    """status == OK: the KKT conditions held (and, with verify, the simulation passed)."""
    on_bound: tuple
    """The bounds that are active (subset of ``active``); empty when interior."""
    feasible: bool
    """False when no design in the bounds meets the limits (status INFEASIBLE), or when the
    nonlinear car broke a limit at the returned design."""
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
    max over loads, cases and limits of response / limit - 1 (> 0); else NaN."""
    status: int = int(Status.OK)
    """`jaxsusp.Status` code: OK, MAX_ITERATIONS (not certified: refinement or
    verification rounds ran out), STALLED (the simulation failed, or on the tangent model
    no design met the limits tightened by the simulated excess) or INFEASIBLE."""
    verified: bool = False
    """The SDE check ran and every limit held at estimate + k_se standard errors."""
    nonlinear: NonlinearCheck | None = None
    """The SDE responses with their standard errors (None when verify=False)."""
    model: str = "tangent"
    """The model designed on: ``"equivalent"`` or ``"tangent"``."""
    loads: tuple = ()
    """The sprung masses of the load cases, kg."""
    roads: tuple = ()
    """The road cases, (ISO 8608 class, speed m/s) pairs."""
    R_model: np.ndarray | None = None
    """The orifice resistance of the model in each load and case, Pa/(kg/s): R_F
    (tangent) or the equivalent resistance R_eq; shaped like the responses."""
    body_frequency: np.ndarray | None = None
    """Damped natural frequency of the body mode in the model, Hz (0 if overdamped);
    shaped like the responses."""
    binding: str = ""
    """The binding load, road case and limit, in words (infeasible or failed verification)."""
    rounds: int = 0
    """Re-solves with limits tightened from the simulated excess."""
    evaluations: int = 0
    """Calls of the design's compiled model program (values and gradients at 5 points a
    call), over the grid, every refinement and every round: the Python-level round trips."""

    def __repr__(self) -> str:
        C = "nan" if not np.isfinite(self.C) else _c_text(self.C)
        return (
            f"HardwareDesign(V_20={self.V_20 * 1e3:.4g} L, C={C}, model={self.model!r}, "
            f"status={Status(self.status).name}, feasible={self.feasible}, "
            f"verified={self.verified}, objective={self.objective:.4g}, "
            f"message={self.message!r})"
        )

    def to_xarray(self, coords=None, dims=None, **inputs):
        """The design as an `xarray.Dataset`: responses (and the SDE check) on dimensions
        ``load`` (kg) and, with ``roads=``, ``road`` (``"B 20 m/s"``; with ``road_class``
        and ``speed`` coordinates)."""
        from .._xarray import to_xarray

        return to_xarray(self, coords=coords, dims=dims, **inputs)


# ---------------------------------------------------------------- the model kernel


def _body_frequency(car, R):
    """Damped natural frequency (Hz) of the body mode of the linear car at resistance R.

    The body mode is the complex pole pair with the least modulus below the
    geometric mean of omega_s and the wheel-hop frequency sqrt((k_s + k_t) / m_u);
    when there is none (an overdamped body) the frequency is 0.
    """
    s = natural_frequencies(car.design(R))  # s / omega_s
    r_wheel = jnp.sqrt((car.k_s + car.k_t) / car.m_u) / car.omega_s
    body = (s.imag > 1e-9 * jnp.abs(s)) & (jnp.abs(s) < jnp.sqrt(r_wheel))
    mod = jnp.where(body, jnp.abs(s), jnp.inf)
    i = jnp.argmin(mod)
    return jnp.where(jnp.any(body), s.imag[i], 0.0) * car.omega_s / (2.0 * math.pi)


def _case(car, C, v_eff, model, with_freq, contacts=None):
    """(RoadResponse, R, f_body, status, stops) of one car (at its load and reservoir) on one
    road case: R the model's orifice resistance, status its `Status` code, stops whether the
    model's Gaussian statistics put the stops (or lift-off) within reach.

    The road enters as an equivalent class-A speed v_eff = V Gd(class) / Gd(A): the
    responses depend on the road only through G_v = (2 pi n0)² Gd V, so one compiled
    program serves every mix of classes and speeds.
    """
    if model == "tangent":
        R = orifice_resistance(C, rho_ANR=car.rho_ANR)
        r = road_response(car.design(R), car, "A", v_eff)
        status, stops = jnp.zeros((), jnp.int32), jnp.zeros((), bool)
    else:
        e = _nonlinear().equivalent_road_response(
            car, _nonlinear().Orifice(C), "A", v_eff, contacts=contacts
        )
        r, R, status = RoadResponse(*(getattr(e, k) for k in _FIELDS)), e.R_eq, e.status
        stops = e.stops_within_reach | e.lift_off_within_reach
    f = _body_frequency(car, R) if with_freq else jnp.zeros(())
    return r, R, f, status, stops


def _per_case(car, loads, v_eff, C, *, levelled, model, with_freq, contacts=None):
    """`_case` at every load (K,) and road case (N,): every output shaped (K, N)."""

    def one(m_s, v):
        return _case(car.with_load(m_s, levelled=levelled), C, v, model, with_freq, contacts)

    return jax.vmap(lambda m: jax.vmap(lambda v: one(m, v))(v_eff))(loads)


def _raw_kernel(car, loads, v_eff, log_lo, log_w, contacts, u, *, levelled, model):
    """Every `RoadResponse` field and f_body per (load, case), flat (6 K N,), at u (2,); and
    (R, status, stops) shaped (K, N) as aux."""
    x = log_lo + log_w * u
    V, C = jnp.exp(x[0]), jnp.exp(x[1])
    opts = dict(levelled=levelled, model=model, with_freq=True, contacts=contacts)
    r, R, f, status, stops = _per_case(car.with_reservoir(V), loads, v_eff, C, **opts)
    raw = jnp.concatenate([p.reshape(-1) for p in (*r, f)])
    return raw, (raw, (R, status, stops))


@functools.cache
def _kernel(levelled, model):
    """Jitted Jacobians (5, 6P, 2), values (5, 6P) and aux at 5 points u (5, 2).

    One program per setting: one batch size (u and its 4 neighbours), values and
    gradients together, every field out (the objective and limits are rows of the
    problem's matrix, not part of the program); the grid is evaluated 5 points a call.
    """

    def raw(args, u):
        return _raw_kernel(*args, u, levelled=levelled, model=model)

    both = jax.jacfwd(raw, argnums=1, has_aux=True)
    return LazyJit(jax.vmap(both, in_axes=(None, 0)))


_BATCH = 5


def _grid_values(kernel, args, U):
    """Raw values (n, 6P) at the points U (n, 2), ``_BATCH`` points a call."""
    out = []
    for i in range(0, len(U), _BATCH):
        chunk = U[i : i + _BATCH]
        n = len(chunk)
        if n < _BATCH:
            chunk = np.concatenate([chunk, np.repeat(chunk[-1:], _BATCH - n, axis=0)])
        out.append(np.asarray(kernel(args, jnp.asarray(chunk))[1][0])[:n])
    return np.concatenate(out)


# ---------------------------------------------------------------- the problem


class _Problem(NamedTuple):
    """Functions f = M r + b of the raw responses r (n_f P) and u (2): pieces, then constraints."""

    M: np.ndarray
    b: np.ndarray
    n_pieces: int
    labels: tuple


def _problem(P, weights, scale, travel, tyre, freq, index, objective, pieces_from=None):
    """The epigraph problem over P = K N (load, case) pairs, on raw values r (6P) and u (2).

    ``objective``: index of the objective field in `RoadResponse`; ``travel``, ``tyre``:
    per-pair limits (P,) or None; ``freq``: (f_lo, f_hi) Hz or None; ``index``: the
    label suffix of each pair (``"[k]"`` or ``"[k, j]"``); ``pieces_from``: the offset
    of the pieces in r (default the objective's).
    """
    n_r, rows = 6 * P + 2, []  # rows: (coefficients over r and u, offset, label)
    e = np.eye(n_r)
    off = objective * P if pieces_from is None else pieces_from
    if weights is None:
        rows += [(e[off + p] / scale, 0.0, f"objective{index[p]}") for p in range(P)]
    else:
        w = np.zeros(n_r)
        w[off : off + P] = weights / (np.sum(weights) * scale)
        rows.append((w, 0.0, "objective"))
    for name, limit in ((_LIMITS[0], travel), (_LIMITS[1], tyre)):
        if limit is not None:
            o = _FIELDS.index(name) * P
            rows += [(e[o + p] / limit[p], -1.0, f"{name}{index[p]}") for p in range(P)]
    if freq is not None:
        rows += [(-e[5 * P + p] / freq[0], 1.0, f"body_frequency_min{index[p]}") for p in range(P)]
        rows += [(e[5 * P + p] / freq[1], -1.0, f"body_frequency_max{index[p]}") for p in range(P)]
    for j, name in enumerate(("V_20", "C")):
        rows += [(-e[n_r - 2 + j], 0.0, f"{name} lower"), (e[n_r - 2 + j], -1.0, f"{name} upper")]
    M, b, labels = zip(*rows)
    return _Problem(np.array(M), np.array(b), P if weights is None else 1, labels)


def _evaluate(prob, jac, args, u, hess=True, step=1e-5):
    """Values (n_f,), gradients (n_f, 2) and finite-difference Hessians (n_f, 2, 2) at u."""
    pts = np.array([u, u + [step, 0], u - [step, 0], u + [0, step], u - [0, step]])
    J, (r, _) = jac(args, jnp.asarray(pts))
    J, r = np.asarray(J), np.asarray(r)[0]
    full_r = np.concatenate([r, u])
    full_J = np.concatenate([J, np.broadcast_to(np.eye(2), (len(pts), 2, 2))], axis=1)
    f = prob.M @ full_r + prob.b
    g = np.einsum("fr,prj->pfj", prob.M, full_J)
    H = None
    if hess:
        H = np.stack([(g[1] - g[2]) / (2 * step), (g[3] - g[4]) / (2 * step)], axis=-1)
        H = 0.5 * (H + np.swapaxes(H, 1, 2))
    return f, g[0], H


# ---------------------------------------------------------------- inputs


def _road_cases(road_class, speed, roads):
    """The road cases as a tuple of (class, speed), and whether one was given as a pair."""
    if roads is not None and (road_class is not None or speed is not None):
        raise ValueError(
            "give either road_class and speed (one road case) or roads=[(class, speed), ...], "
            "not both"
        )
    if roads is None:
        if road_class is None or speed is None:
            raise ValueError(
                "give road_class and speed (one road case) or roads=[(class, speed), ...]; "
                f"got road_class={road_class!r}, speed={speed!r}"
            )
        roads, single = [(road_class, speed)], True
    else:
        single = False
        try:
            roads = [tuple(c) for c in roads]
        except TypeError:
            roads = None
        if not roads or any(len(c) != 2 for c in roads):
            raise ValueError(
                "roads must be a non-empty list of (ISO 8608 class 'A'..'H', speed m/s > 0) pairs"
            )
    out = []
    for i, (cls, v) in enumerate(roads):
        where = "road_class" if single else f"roads[{i}] class"
        if cls not in ROAD_CLASSES:
            raise ValueError(f"{where} must be one of {', '.join(ROAD_CLASSES)}; got {cls!r}")
        try:
            v = float(v)
        except (TypeError, ValueError):
            v = float("nan")
        if not (np.isfinite(v) and v > 0):
            where = "speed" if single else f"roads[{i}] speed"
            raise ValueError(f"{where} must be finite and > 0 m/s; got {roads[i][1]!r}")
        out.append((cls, v))
    return tuple(out), single


def _check_weights(name, weights, n, what):
    if weights is None:
        return None
    w = np.asarray(weights, dtype=np.float64)
    if w.shape != (n,) or np.any(~np.isfinite(w) | (w < 0)) or not np.sum(w) > 0:
        raise ValueError(
            f"{name} must be one finite value >= 0 per {what} ({n}; not all 0); got {weights!r}"
        )
    return w


def _check_inputs(car, loads, objective, limits, bounds, model, freq, k_se, verify_opts):
    if not isinstance(car, QuarterCar):
        raise ValueError(f"car must be a QuarterCar; got {type(car).__name__}")
    if objective not in _FIELDS:
        raise ValueError(f"objective must be one of {', '.join(_FIELDS)}; got {objective!r}")
    if model not in MODELS:
        raise ValueError(f"model must be one of {', '.join(map(repr, MODELS))}; got {model!r}")
    if loads.ndim != 1 or loads.size == 0 or not np.all(np.isfinite(loads) & (loads > 0)):
        raise ValueError(f"loads must be sprung masses, kg, finite and > 0; got {loads}")
    for name, lim in limits.items():
        if lim is not None and not (np.isfinite(lim) and lim > 0):
            raise ValueError(f"{name} must be finite and > 0 (or None); got {lim!r}")
    for name, (lo, hi) in bounds.items():
        if not (np.isfinite(lo) and np.isfinite(hi) and 0 < lo < hi):
            raise ValueError(f"{name} must be a pair (lo, hi) with 0 < lo < hi; got {(lo, hi)}")
    if freq is not None:
        try:
            f_lo, f_hi = (float(x) for x in freq)
        except (TypeError, ValueError):
            f_lo = f_hi = float("nan")
        if not (np.isfinite(f_lo) and np.isfinite(f_hi) and 0 < f_lo < f_hi):
            raise ValueError(
                "body_frequency_bounds must be a pair (f_lo, f_hi) in Hz with "
                f"0 < f_lo < f_hi < inf; got {freq!r}"
            )
    if not (isinstance(k_se, (int, float, np.integer, np.floating)) and not isinstance(k_se, bool)
            and np.isfinite(k_se) and k_se >= 0):  # fmt: skip
        raise ValueError(f"k_se must be a finite number >= 0 (standard errors); got {k_se!r}")
    n_paths, duration, burn_in, dt, rounds = verify_opts
    if isinstance(n_paths, bool) or not isinstance(n_paths, (int, np.integer)) or n_paths < 3:
        raise ValueError(f"verify_paths must be an integer >= 3; got {n_paths!r}")
    if not (np.isfinite(duration) and duration > 0):
        raise ValueError(f"verify_duration must be finite and > 0 s; got {duration!r}")
    if not (np.isfinite(burn_in) and 0 < burn_in < duration):
        raise ValueError(f"verify_burn_in must lie in (0, verify_duration) s; got {burn_in!r}")
    if dt is not None and not (np.isfinite(dt) and 0 < dt < burn_in):
        raise ValueError(f"verify_dt must lie in (0, verify_burn_in) s; got {dt!r}")
    if isinstance(rounds, bool) or not isinstance(rounds, (int, np.integer)) or rounds < 0:
        raise ValueError(f"max_rounds must be an integer >= 0; got {rounds!r}")


def _grid_points(n):
    s = np.linspace(0.0, 1.0, n)
    a, b = np.meshgrid(s, s, indexing="ij")
    return np.stack([a.ravel(), b.ravel()], axis=1)


def _least_travel(jac, args, U, R, P, travel_limit, index):
    """Least worst-case travel RMS over the bounds, m, and its unit coordinates."""
    o = _FIELDS.index("travel_rms") * P
    scale = travel_limit or float(np.median(R[:, o : o + P]))
    prob = _problem(P, None, scale, None, None, None, index, 0, pieces_from=o)
    F = (prob.M @ np.concatenate([R, U], axis=1).T).T + prob.b
    i = int(np.argmin(np.max(F[:, :P], axis=1)))
    ev = lambda u, hess=True: _evaluate(prob, jac, args, u, hess)  # noqa: E731
    best = refine(prob, ev, U[i])
    if best is None or best[1] > np.max(F[i, :P]):
        return float(np.max(F[i, :P]) * scale), U[i]
    return best[1] * scale, best[0]


# ---------------------------------------------------------------- the public function


def design_hardware(
    car: QuarterCar,
    loads,
    road_class: str | None = None,
    speed=None,
    *,
    roads=None,
    objective: str = "acc_wk_rms",
    travel_limit=None,
    tyre_load_limit=None,
    V_20_bounds,
    C_bounds,
    weights=None,
    road_weights=None,
    body_frequency_bounds=None,
    model: str = "equivalent",
    verify: bool = True,
    k_se: float = 2.0,
    verify_paths: int = 16,
    verify_duration: float = 30.0,
    verify_burn_in: float = 5.0,
    verify_dt: float | None = None,
    verify_key=0,
    max_rounds: int = 4,
    contacts=None,
    levelled: bool = True,
    grid: int | None = None,
    max_volume_ratio: float = MAX_VOLUME_RATIO,
) -> HardwareDesign:
    """Reservoir volume V_20 and orifice conductance C for every load and road case of a car.

    Minimises the worst case over loads and road cases (or the mean weighted by
    ``weights`` x ``road_weights``) of the `RoadResponse` field ``objective``,
    with ``travel_rms <= travel_limit``, ``tyre_load_ratio <= tyre_load_limit``
    and ``f_lo <= f_body <= f_hi`` (``body_frequency_bounds``) in every load
    and case, V_20 and C in their bounds (log scale), on the model ``model``;
    then (``verify``) simulates every load and case on the nonlinear SDE and
    tightens the design until the limits hold there (see the module doc).

    Parameters
    ----------
    car
        The `QuarterCar` (spring, masses, tyre) trimmed at its own m_s; its V_20 is replaced.
    loads
        Sprung masses of the load cases, kg, shape (K,).
    road_class, speed
        One road case: ISO 8608 class ``"A"`` to ``"H"`` and speed, m/s, > 0.
        Give these or ``roads``, not both.
    roads
        Several road cases: a list of (class, speed) pairs, e.g. ``[("B", 25.0), ("C", 12.0)]``.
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
        (lo, hi) ISO 6358 sonic conductance, m³/(s Pa) (1 m³/(s Pa) = 1e8 dm³/(s bar)).
    weights, road_weights
        None (worst case) or one weight >= 0 per load / per road case: the objective is
        then the mean weighted by their product (a missing one counts as equal weights).
    body_frequency_bounds
        None or (f_lo, f_hi), Hz, 0 < f_lo < f_hi: band of the body mode's damped
        natural frequency, in the model designed on (``"equivalent"``: at each
        case's equivalent resistance).
    model
        ``"equivalent"`` (statistical linearisation of the nonlinear car,
        `jaxsusp.nonlinear.equivalent_road_response`) or ``"tangent"`` (the
        linear car with R_F of eq. 21).
    verify
        Simulate the design on the nonlinear SDE and tighten it until the limits hold.
    k_se
        Standard errors added to each SDE estimate before the comparison, >= 0.
    verify_paths, verify_duration, verify_burn_in, verify_dt
        SDE paths per load and case (>= 3), path length (s), discarded start (s, in
        (0, verify_duration)) and step (s, in (0, verify_burn_in); None: the
        default of `simulate_road`).
    verify_key
        An int seed or a `jax.random` key for the SDE paths.
    max_rounds
        Most re-solves with tightened limits, >= 0.
    contacts
        A `jaxsusp.nonlinear.Contacts` (end stops, tyre lift-off) for the SDE check and
        the equivalent model's within-reach flags; None: no stops, bilateral tyre.
    levelled
        Load cases with a levelling valve (True) or keeping the air mass (False).
    grid
        Points per axis of the coarse grid, >= 3; None: 30 on the tangent model, 12 on
        the equivalent one (each of its points is a fixed-point solve).
    max_volume_ratio
        Warn (`ImplausibleHardwareWarning`) above this V_20 / V_1(h_0).

    Returns
    -------
    HardwareDesign
        V_20, C, R_F, per-load (and case) responses, objective, active constraints,
        status and its views (converged, feasible, verified), the SDE check
        (``nonlinear``), message; the least-violation design when infeasible.

    Raises
    ------
    ValueError
        for an unknown objective, model or road class, both or neither of
        road_class/speed and roads, bad loads, speeds, limits, bounds, weights,
        body_frequency_bounds, k_se or verify options, or (unlevelled) a load the
        spring cannot carry.

    Examples
    --------
    >>> import jaxsusp
    >>> from jaxsusp.optimise import design_hardware
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> d = design_hardware(car, [285.0, 400.0], "C", 20.0, objective="acc_rms",
    ...                     travel_limit=0.014, V_20_bounds=(2e-3, 1.5e-2),
    ...                     C_bounds=(1e-9, 1e-7), grid=10, model="tangent", verify=False)
    >>> d.feasible, d.active, round(d.V_20 * 1e3, 2), round(d.C * 1e9, 2)
    (True, ('travel_rms[0]', 'V_20 upper'), 15.0, 21.29)
    """
    cases, single = _road_cases(road_class, speed, roads)
    if contacts is not None and not isinstance(contacts, _nonlinear().Contacts):
        raise ValueError(f"contacts must be a jaxsusp.nonlinear.Contacts or None; got {contacts!r}")
    loads_in = loads
    loads = np.atleast_1d(np.asarray(loads, dtype=np.float64))
    limits = dict(travel_limit=travel_limit, tyre_load_limit=tyre_load_limit)
    bounds = dict(V_20_bounds=tuple(V_20_bounds), C_bounds=tuple(C_bounds))
    verify_opts = (verify_paths, float(verify_duration), float(verify_burn_in),
                   None if verify_dt is None else float(verify_dt), max_rounds)  # fmt: skip
    freq = body_frequency_bounds
    _check_inputs(car, loads, objective, limits, bounds, model, freq, k_se, verify_opts)
    if grid is None:
        grid = 30 if model == "tangent" else 12
    if int(grid) < 3:
        raise ValueError(f"grid must be an integer >= 3; got {grid!r}")
    K, N = loads.size, len(cases)
    w_load = _check_weights("weights", weights, K, "load")
    w_road = _check_weights("road_weights", road_weights, N, "road case")
    w = None
    if w_load is not None or w_road is not None:
        wl = np.ones(K) if w_load is None else w_load
        wr = np.ones(N) if w_road is None else w_road
        w = np.outer(wl, wr).reshape(-1)
    if not levelled:
        for V in bounds["V_20_bounds"]:
            car.with_reservoir(V).with_load(loads, levelled=False)
    if model == "equivalent" and not hasattr(_nonlinear(), "equivalent_road_response"):
        raise ValueError(
            "model='equivalent' needs jaxsusp.nonlinear.equivalent_road_response, which this "
            "installation lacks; use model='tangent'"
        )
    a_class = ROAD_CLASSES["A"]
    v_eff = np.array([v * ROAD_CLASSES[c] / a_class for c, v in cases])
    freq = None if freq is None else tuple(float(x) for x in freq)
    setup = _Setup(
        car=car, loads=loads, loads_in=loads_in, shape=np.shape(loads_in) + (() if single else (N,)),
        cases=cases, single=single, v_eff=v_eff, objective=objective, model=model,
        levelled=bool(levelled), freq=freq, w=w, limits=limits, bounds=bounds, grid=int(grid),
        max_volume_ratio=max_volume_ratio, contacts=contacts,
    )  # fmt: skip
    solver = _Solver(setup)
    setup.solver = solver
    lim = {k: None if v is None else np.full(K * N, float(v)) for k, v in limits.items()}
    sol = solver.solve(lim)
    if sol.infeasible or not verify:
        return _result(setup, sol, None, 0, "")
    key = jax.random.key(verify_key) if isinstance(verify_key, (int, np.integer)) else verify_key
    sim = dict(n_paths=int(verify_paths), duration=float(verify_duration),
               burn_in=float(verify_burn_in), dt=verify_opts[3], key=key)  # fmt: skip
    history = []
    for rounds in range(int(max_rounds) + 1):
        check = _simulate(setup, sol, sim, float(k_se))
        excess = _excess(setup, check, float(k_se))
        history.append((sol, check, excess))
        if check is None or not np.all(check.ok) or not excess:
            break
        if rounds == int(max_rounds):
            break
        lim = _tighten(setup, sol, check, lim, excess, float(k_se))
        new = solver.solve(lim)
        if new.infeasible:
            return _result(setup, sol, check, rounds, "nothing_passes", excess=excess, tight=new)
        sol = new
    sol, check, excess = history[-1]
    if not np.all(check.ok):
        return _result(setup, sol, check, len(history) - 1, "sde_failed")
    if excess:
        return _result(setup, sol, check, len(history) - 1, "rounds", excess=excess)
    return _result(setup, sol, check, len(history) - 1, "verified")


@dataclasses.dataclass
class _Setup:
    car: QuarterCar
    loads: np.ndarray
    loads_in: object
    shape: tuple
    cases: tuple
    single: bool
    v_eff: np.ndarray
    objective: str
    model: str
    levelled: bool
    freq: tuple | None
    w: np.ndarray | None
    limits: dict
    bounds: dict
    grid: int
    max_volume_ratio: float
    contacts: object = None
    solver: object = None


class _Solution(NamedTuple):
    u: np.ndarray
    active: tuple
    converged: bool
    infeasible: bool
    prob: _Problem
    limits: dict  # the per-pair limits it was solved with
    violation: float = float("nan")
    least_travel: float = float("nan")
    binding: str = ""


class _Solver:
    """One setting's kernels, grid values and problems: solve for given per-pair limits."""

    def __init__(self, setup):
        self.s = s = setup
        bounds = s.bounds
        self.lo = np.log([bounds["V_20_bounds"][0], bounds["C_bounds"][0]])
        self.width = np.log([bounds["V_20_bounds"][1], bounds["C_bounds"][1]]) - self.lo
        self.P = s.loads.size * len(s.cases)
        self.objective = _FIELDS.index(s.objective)
        self.index = _index_labels(s)
        contacts = _nonlinear().Contacts() if s.contacts is None else s.contacts
        self.args = (s.car, jnp.asarray(s.loads), jnp.asarray(s.v_eff), jnp.asarray(self.lo),
                     jnp.asarray(self.width), contacts)  # fmt: skip
        kernel = _kernel(s.levelled, s.model)
        self.calls = 0

        def jac(*args):
            self.calls += 1
            return kernel(*args)

        self.jac = jac
        self.U = _grid_points(s.grid)
        self.R = _grid_values(self.jac, self.args, self.U)
        o = self.objective * self.P
        self.scale = float(np.nanmedian(np.abs(self.R[:, o : o + self.P]))) or 1.0

    def problem(self, lim):
        s = self.s
        return _problem(self.P, s.w, self.scale, lim["travel_limit"], lim["tyre_load_limit"],
                        s.freq, self.index, self.objective)  # fmt: skip

    def solve(self, lim):
        prob = self.problem(lim)
        U, R = self.U, self.R
        F = (prob.M @ np.concatenate([R, U], axis=1).T).T + prob.b
        ev = lambda u, hess=True: _evaluate(prob, self.jac, self.args, u, hess)  # noqa: E731
        ok = np.all(F[:, prob.n_pieces :] <= 0, axis=1) & np.all(np.isfinite(F), axis=1)
        h = 1.0 / (self.s.grid - 1)
        if np.any(ok):
            i = int(np.argmin(np.where(ok, np.max(F[:, : prob.n_pieces], axis=1), np.inf)))
            u0 = U[i]
        else:  # no grid point is feasible: minimise the worst scaled violation of the limits
            violation, u0 = least_violation(prob, ev, F, U, h)
            if violation > 1e-9:
                travel = self.s.limits["travel_limit"]
                least = _least_travel(self.jac, self.args, U, R, self.P, travel, self.index)[0]
                f = ev(u0, hess=False)[0]
                rows = [i for i, n in enumerate(prob.labels)
                        if i >= prob.n_pieces and not n.endswith(("lower", "upper"))]  # fmt: skip
                worst = rows[int(np.argmax(f[rows]))]
                return _Solution(u0, (), False, True, prob, lim, float(violation), float(least),
                                 prob.labels[worst])  # fmt: skip
        t0 = float(np.max(ev(u0, hess=False)[0][: prob.n_pieces]))
        # Newton from the start; if it finds no KKT point at least as good, restart nearby.
        best = refine_restarts(prob, ev, around(u0, h), t0)
        converged = best is not None
        u, active = (best[0], best[2]) if converged else (u0, ())
        return _Solution(u, active, converged, False, prob, lim)

    def responses(self, V, C):
        """Model responses (RoadResponse of (K, N) arrays), R, f_body, status, stops (K, N)."""
        u = (np.log([V, C]) - self.lo) / self.width
        _, (raw, (R, status, stops)) = self.jac(self.args, jnp.asarray(np.tile(u, (_BATCH, 1))))
        K, N = self.s.loads.size, len(self.s.cases)
        parts = np.asarray(raw)[0].reshape(6, K, N)
        R, status, stops = (np.asarray(x)[0] for x in (R, status, stops))
        return RoadResponse(*parts[:5]), R, parts[5], status, stops


def _index_labels(s):
    K, N = s.loads.size, len(s.cases)
    if s.single:
        return [f"[{k}]" for k in range(K)]
    return [f"[{k}, {j}]" for k in range(K) for j in range(N)]


def _where(s, k, j):
    """Load k on road case j in words: ``350 kg on class B at 20 m/s``."""
    cls, v = s.cases[j]
    return f"{s.loads[k]:g} kg on class {cls} at {v:g} m/s"


def _describe(s, label):
    """A constraint label in words: ``tyre_load_ratio at 350 kg on class B at 20 m/s``."""
    if "[" not in label:
        return label
    name, idx = label.split("[")
    parts = [int(x) for x in idx.rstrip("]").split(",")]
    return f"{name} at {_where(s, parts[0], 0 if len(parts) == 1 else parts[1])}"


# ---------------------------------------------------------------- verification


def _simulate(s, sol, sim, k_se):
    """The SDE responses (NonlinearCheck) of every load and case at the solution's hardware.

    One `simulate_road` call for the whole (load, case) batch, with the model's own
    linear car (resistance R_model of each load and case) as the control variate.
    """
    V, C = _hardware_of(s, sol.u)
    K, N = s.loads.size, len(s.cases)
    R_model = _responses(s, V, C)[1]
    car = s.car.with_reservoir(V).with_load(jnp.asarray(s.loads)[:, None], levelled=s.levelled)
    classes = np.array([c for c, _ in s.cases])
    speeds = np.array([v for _, v in s.cases])
    opts = dict(duration=sim["duration"], n_paths=sim["n_paths"], key=sim["key"],
                burn_in=sim["burn_in"], contacts=s.contacts)  # fmt: skip
    if sim["dt"] is not None:
        opts["dt"] = sim["dt"]
    control = np.where(
        np.isfinite(R_model) & (R_model > 0),
        R_model,
        float(orifice_resistance(C, rho_ANR=s.car.rho_ANR)),
    )
    r = _nonlinear().simulate_road(
        car, _nonlinear().Orifice(C), classes, speeds, control=control, **opts
    )
    names = [*_FIELDS, *(f + "_se" for f in _FIELDS)]
    shape = s.shape
    vals = {n: np.broadcast_to(np.asarray(getattr(r, n), float), (K, N)).reshape(shape)
            for n in names}  # fmt: skip
    ok = np.broadcast_to(np.asarray(r.status) == int(Status.OK), (K, N)).reshape(shape)
    vr = np.broadcast_to(np.asarray(r.variance_reduction, float), (K, N)).reshape(shape)
    peak = np.broadcast_to(np.max(np.asarray(r.peak_stop_force), axis=-1), (K, N)).reshape(shape)
    contact = np.broadcast_to(np.min(np.asarray(r.contact_fraction), axis=-1), (K, N))
    return NonlinearCheck(**vals, ok=ok, n_paths=sim["n_paths"], duration=sim["duration"],
                          burn_in=float(r.burn_in), k_se=k_se, variance_reduction=vr,
                          peak_stop_force=peak, contact_fraction=contact.reshape(shape),
                          dt=float(r.dt))  # fmt: skip


def _flat(s, x):
    return np.asarray(x, dtype=float).reshape(s.loads.size * len(s.cases))


def _excess(s, check, k_se):
    """{limit name: flat mask of the pairs where estimate + k_se se exceeds the limit}."""
    out = {}
    for name, field in zip(("travel_limit", "tyre_load_limit"), _LIMITS):
        lim = s.limits[name]
        if lim is None:
            continue
        upper = _flat(s, getattr(check, field)) + k_se * _flat(s, getattr(check, field + "_se"))
        bad = ~(upper <= lim)
        if np.any(bad):
            out[name] = bad
    return out


def _tighten(s, sol, check, lim, excess, k_se):
    """New per-pair model limits: model * limit / (estimate + k_se se) where the SDE fails."""
    V, C = _hardware_of(s, sol.u)
    r = _responses(s, V, C)[0]
    new = dict(lim)
    for name, bad in excess.items():
        field = _LIMITS[0] if name == "travel_limit" else _LIMITS[1]
        on_model = _flat(s, getattr(r, field))
        upper = _flat(s, getattr(check, field)) + k_se * _flat(s, getattr(check, field + "_se"))
        # Half a standard error more than the excess: the next round lands inside the limit
        # rather than on it (the simulated ratio moves a little with the design).
        se = _flat(s, getattr(check, field + "_se"))
        target = on_model * s.limits[name] / (upper + 0.5 * se)
        new[name] = np.where(bad, np.minimum(lim[name], target), lim[name])
    return new


# ---------------------------------------------------------------- the result


def _hardware_of(s, u):
    lo = np.log([s.bounds["V_20_bounds"][0], s.bounds["C_bounds"][0]])
    width = np.log([s.bounds["V_20_bounds"][1], s.bounds["C_bounds"][1]]) - lo
    return tuple(float(x) for x in np.exp(lo + width * np.clip(u, 0.0, 1.0)))


def _responses(s, V, C):
    """`_Solver.responses` of the setting's solver."""
    return s.solver.responses(V, C)


def _bound_text(s, name):
    which, side = name.split()
    lo, hi = s.bounds[f"{which}_bounds"]
    value = lo if side == "lower" else hi
    shown = f"{value * 1e3:.4g} L" if which == "V_20" else _c_text(value)
    return f"{which} {side} bound ({shown}); widen {which}_bounds to go further"


def _result(s, sol, check, rounds, outcome, excess=None, tight=None):
    """The HardwareDesign of a solution (model responses recomputed eagerly) and its check."""
    V, C = _hardware_of(s, sol.u)
    R_F = float(orifice_resistance(C, rho_ANR=s.car.rho_ANR))
    r, R_model, f_body, model_status, stops = _responses(s, V, C)
    resp = RoadResponse(*(x.reshape(s.shape) for x in r))
    J = _flat(s, getattr(r, s.objective))
    obj = float(np.max(J) if s.w is None else np.sum(s.w * J) / np.sum(s.w))
    names = tuple(sol.prob.labels[i] for i in sol.active)
    on_bound = tuple(n for n in names if n.endswith(("lower", "upper")))
    ratio, plausible = volume_check(V, s.car.V_10, s.max_volume_ratio)
    binding, feasible = "", True
    if sol.infeasible:
        status, feasible = Status.INFEASIBLE, False
        binding = _describe(s, sol.binding)
        lim = ", ".join(f"{k} = {v:g}" for k, v in s.limits.items() if v is not None)
        if s.freq is not None:
            lim += f", body frequency in [{s.freq[0]:g}, {s.freq[1]:g}] Hz"
        msg = (
            f"infeasible on the {s.model} model: no V_20 in {s.bounds['V_20_bounds']} m³ and C "
            f"in {s.bounds['C_bounds']} m³/(s Pa) meets {lim} in every load and road case; "
            f"binding: {binding}. Returned: the least-violation design V_20 = {V * 1e3:.4g} L, "
            f"C = {_c_text(C)}; the least worst-case travel_rms reachable is "
            f"{sol.least_travel:.6g} m; the least worst-case violation of the limits "
            f"(response / limit - 1, over loads, cases and limits) is {sol.violation:.4g}"
        )
    else:
        status = Status.OK if sol.converged else Status.MAX_ITERATIONS
        if np.any(model_status != int(Status.OK)):
            status = Status.MAX_ITERATIONS
        msg = (
            "optimum found"
            if sol.converged
            else "refinement did not converge: best feasible start point"
        )
        msg += f" on the {s.model} model"
        if names:
            msg += "; active: " + ", ".join(names)
        msg += f"; V_20 = {V * 1e3:.4g} L, C = {_c_text(C)}"
        for b in on_bound:
            msg += f"; the optimum lies on the {_bound_text(s, b)}"
    N = len(s.cases)
    bad = [_where(s, p // N, p % N) for p, c in enumerate(_flat(s, model_status)) if c]
    if bad:
        msg += "; the equivalent-linear fixed point is not certified for " + "; ".join(bad)
    near = [_where(s, p // N, p % N) for p, c in enumerate(_flat(s, stops)) if c]
    if near:
        msg += "; the model's Gaussian statistics put the stops or lift-off within reach for "
        msg += "; ".join(near)
    if check is not None:
        msg += "; " + _verification_text(s, check, rounds, outcome, excess, tight)
        if outcome == "verified":
            pass
        elif outcome == "sde_failed":
            status = Status.STALLED
        elif outcome == "rounds":
            status, feasible = Status.MAX_ITERATIONS, False
        elif outcome == "nothing_passes":
            # On the tangent model the simulated excess is a poor guide away from the design
            # it was measured at (the nonlinear car's ratio to the linear one changes with C),
            # so its tightened problem being infeasible says nothing about the car.
            status = Status.INFEASIBLE if s.model == "equivalent" else Status.STALLED
            feasible = False
        if outcome in ("rounds", "nothing_passes"):
            binding = _binding_sde(s, check, excess)
    verified = check is not None and outcome == "verified"
    if verified and status == Status.OK and not _se_ok(s, check):
        msg += "; " + _se_text(s, check)
    elif check is not None and not _se_ok(s, check):
        msg += "; " + _se_text(s, check)
    return HardwareDesign(
        V_20=V, C=C, R_F=R_F, responses=resp, objective=obj, active=names,
        converged=bool(status == Status.OK), on_bound=on_bound, feasible=bool(feasible),
        message=msg, least_travel_rms=sol.least_travel, volume_ratio=float(ratio),
        plausible=bool(plausible), least_violation=sol.violation, status=int(status),
        verified=bool(verified), nonlinear=check, model=s.model,
        loads=tuple(float(m) for m in s.loads), roads=s.cases,
        R_model=R_model.reshape(s.shape), body_frequency=f_body.reshape(s.shape),
        binding=binding, rounds=int(rounds), evaluations=int(s.solver.calls),
    )  # fmt: skip


def _binding_sde(s, check, excess):
    """The load, case and limit of the largest simulated excess over its limit, in words."""
    best, text = -np.inf, ""
    index = _index_labels(s)
    for name, bad in excess.items():
        field = _LIMITS[0] if name == "travel_limit" else _LIMITS[1]
        upper = _flat(s, getattr(check, field)) + check.k_se * _flat(
            s, getattr(check, field + "_se")
        )
        ratio = np.where(bad, upper / s.limits[name], -np.inf)
        p = int(np.argmax(ratio))
        if ratio[p] > best:
            best, text = ratio[p], _describe(s, field + index[p]) + " (nonlinear car)"
    return text


def _verification_text(s, check, rounds, outcome, excess, tight):
    k = f"{check.k_se:g}"
    paths = f"{check.n_paths} paths of {check.duration:g} s per load and case"
    if outcome == "verified":
        text = (
            f"verified on the nonlinear car (SDE, {paths}): every limit holds at estimate + {k} SE"
        )
        if rounds:
            text += f" after {rounds} re-solve(s) with limits tightened from the simulated excess"
        return text
    if outcome == "sde_failed":
        N = len(s.cases)
        bad = [_where(s, p // N, p % N) for p, o in enumerate(_flat(s, check.ok)) if not o]
        return (
            "not verified: the SDE failed (paths not ok: a path left the physical range or "
            "the spring's table; give contacts= with end stops inside it) for " + "; ".join(bad)
        )
    what = _binding_sde(s, check, excess)
    if outcome == "rounds":
        return (
            f"not verified: after {rounds} re-solve(s) a limit still fails on the nonlinear car "
            f"at estimate + {k} SE ({paths}): {what}; raise max_rounds"
        )
    text = (
        f"not verified: {what} fails at estimate + {k} SE ({paths}), and nothing in the bounds "
        f"meets the limits tightened by the simulated excess on the {s.model} model (least "
        f"violation {tight.violation:.3g}, binding: {_describe(s, tight.binding)})"
    )
    if s.model == "equivalent":
        return text + ": no design in the bounds passes; the last simulated design is returned"
    return text + (
        "; the tangent model's error on the nonlinear car changes with the design, so this "
        "does not show that no hardware passes: design on model='equivalent'; the last "
        "simulated design is returned"
    )


def _se_ok(s, check, target=0.01):
    for name, field in zip(("travel_limit", "tyre_load_limit"), _LIMITS):
        lim = s.limits[name]
        if lim is not None and not np.all(_flat(s, getattr(check, field + "_se")) <= target * lim):
            return False
    return True


def _se_text(s, check, target=0.01):
    worst = []
    for name, field in zip(("travel_limit", "tyre_load_limit"), _LIMITS):
        lim = s.limits[name]
        if lim is not None:
            rel = np.max(_flat(s, getattr(check, field + "_se"))) / lim
            if not rel <= target:
                worst.append(f"{field} {rel * 100:.2g} %")

    return (
        f"the SDE standard errors exceed {target * 100:g} % of the limit ({', '.join(worst)}): "
        "raise verify_paths or verify_duration for a tighter check"
    )
