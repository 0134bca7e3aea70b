"""The result of `design_hardware`: its types (`HardwareDesign`, `NonlinearCheck`) and how a
solution and its SDE check become one, with its status and message.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._status import Status
from ..criteria.road import RoadResponse
from ..model.sizing import orifice_resistance, volume_check
from ._hardware_setup import _LIMITS, _describe, _flat, _hardware_of, _index_labels, _where

C_CATALOGUE = 1e8
"""1 m³/(s Pa) in the catalogue unit dm³/(s bar): 1e3 dm³ / (s 1e-5 bar)."""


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
    """Calls of the design's compiled model program (values and gradients of one chunk of
    (point, load, road case) rows a call, at one width), over the grid, every refinement
    and every round: the Python-level round trips."""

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


# ---------------------------------------------------------------- a solution as a result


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
    r, R_model, f_body, model_status, stops = s.solver.responses(V, C)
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
