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

The parts live beside this module, one idea each: the checked inputs and road cases
(`_hardware_setup`), the model program (`_hardware_model`), the problem and its
Newton-KKT solve (`_hardware_solve`), the SDE check and tightening
(`_hardware_verify`) and the result types and messages (`_hardware_result`).
"""

from __future__ import annotations

from collections.abc import Mapping

import jax
import numpy as np

from ..criteria.road import ROAD_CLASSES
from ..model.car import QuarterCar
from ..model.car_mapping import car_from_mapping
from ..model.sizing import MAX_VOLUME_RATIO
from ._hardware_result import C_CATALOGUE as C_CATALOGUE
from ._hardware_result import HardwareDesign as HardwareDesign
from ._hardware_result import NonlinearCheck as NonlinearCheck
from ._hardware_result import _result
from ._hardware_setup import MODELS as MODELS
from ._hardware_setup import _check_inputs, _check_weights, _nonlinear, _road_cases, _Setup
from ._hardware_solve import _Solver
from ._hardware_verify import VERIFY_DT as VERIFY_DT
from ._hardware_verify import _ahead, _excess, _simulate, _tighten

__all__ = [
    "C_CATALOGUE",
    "MODELS",
    "VERIFY_DT",
    "HardwareDesign",
    "NonlinearCheck",
    "design_hardware",
]


def design_hardware(
    car: QuarterCar | Mapping,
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
        Or a car description, as a sweep spec's ``[car]`` table (`jaxsusp.model.parse_car`:
        `QuarterCar` fields, ``spring_table`` or ``datasheet``, a relative file name taken
        from the working directory).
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
        SDE paths per load and case (>= 8, the control variate's least), path length (s),
        discarded start (s, in (0, verify_duration)) and step (s, in (0, verify_burn_in)).
        None: the step the 1 % SE target needs, 1 ms (its bias for the linear control car is
        0.09 % of the RMS values on the datasheet car, 0.94 % at 2 ms; half of
        ``verify_burn_in`` when that is shorter than 2 ms), kept when every case
        is ok, the step's bias is below 0.25 % and every stop impact is resolved (omega h <=
        0.25 at the peak stop force); otherwise run again at 0.5 ms (shorter with stops
        stiffer than 2e5 N/m). ``nonlinear.dt`` is the step used.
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
        for a car that is neither a `QuarterCar` nor a car description `parse_car`
        accepts (naming its key), an unknown objective, model or road class, both or neither of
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
    if isinstance(car, Mapping):
        car = car_from_mapping(car)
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
    ahead = None
    if verify:
        key = (
            jax.random.key(verify_key) if isinstance(verify_key, (int, np.integer)) else verify_key
        )
        sim = dict(n_paths=int(verify_paths), duration=float(verify_duration),
                   burn_in=float(verify_burn_in), dt=verify_opts[3], key=key)  # fmt: skip
        # The SDE program compiles in the background while the model is solved.
        ahead = _ahead(setup, sim)
    try:
        solver = _Solver(setup)
        setup.solver = solver
        lim = {k: None if v is None else np.full(K * N, float(v)) for k, v in limits.items()}
        sol = solver.solve(lim)
    finally:
        if ahead is not None:
            ahead.wait()
    if sol.infeasible or not verify:
        return _result(setup, sol, None, 0, "")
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
