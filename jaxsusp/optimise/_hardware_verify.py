"""The verification of a design on the nonlinear SDE and the tightening of its limits
(private; `design_hardware`'s ``verify=True``, docs/model.md §7, §9).
"""

from __future__ import annotations

import math
import threading

import jax
import jax.numpy as jnp
import numpy as np

from .._status import Status
from ..model.sizing import orifice_resistance
from ._hardware_result import NonlinearCheck
from ._hardware_setup import _FIELDS, _LIMITS, _flat, _hardware_of, _nonlinear

VERIFY_DT = 1e-3
"""The SDE step of the verification, s, when ``verify_dt`` is None: the step the SE target
needs. The SEs are to be at most 1 % of the limits, and the step's exact bias of the RMS
values for the linear control car (`RandomRoadResponse.step_bias`) is, on the datasheet car
of benchmarks/design_hardware.py, 0.007 % at 0.5 ms, 0.09 % at 1 ms and 0.94 % at 2 ms
(the bias grows as about h^3.5). The run is kept only when it holds `_step_resolves`;
otherwise the verification runs again at `_fallback_dt`."""

BIAS_FRACTION = 0.25
"""Largest step bias (`RandomRoadResponse.step_bias`, relative) kept, as a fraction of the
1 % SE target: 0.25 % of the RMS values."""

IMPACT_STEP = 0.25
"""Largest omega h kept at the stiffest moment of a path: omega the wheel's frequency
sqrt((k_t + k_peak) / m_u) against the tyre and a stop at its peak force F, whose
progressive law k_stop e² / L has the slope k_peak = 2 sqrt(k_stop F / L). The explicit
two-stage scheme's error over an impact of half a period is about pi (omega h)² / 6
of the impact's own contribution, 3 % at 0.25."""


def _step_resolves(r, car, contacts, h):
    """Whether a `simulate_road` result at step h is kept: every case OK, the step's bias
    below `BIAS_FRACTION` of the 1 % SE target and every stop impact resolved
    (`IMPACT_STEP`)."""
    if not np.all(np.asarray(r.status) == int(Status.OK)):
        return False
    if not np.all(np.asarray(r.step_bias, float) <= BIAS_FRACTION * 0.01):
        return False
    if contacts is None:
        return True
    peak = np.max(np.asarray(r.peak_stop_force, float), axis=-1)
    k_stop, length = float(np.max(contacts.k_stop)), float(np.min(contacts.stop_length))
    k_peak = 2.0 * np.sqrt(k_stop * np.maximum(peak, 0.0) / length)
    omega = np.sqrt((float(car.k_t) + k_peak) / float(car.m_u))
    return bool(np.all(omega * h <= IMPACT_STEP))


def _fallback_dt(contacts):
    """The step of a verification that `VERIFY_DT` did not resolve, s: half of it, and no
    longer than `simulate_road`'s default with end stops, 0.5 ms sqrt(2e5 N/m / k_stop)."""
    dt = 0.5 * VERIFY_DT
    if contacts is None:
        return dt
    return min(dt, 5e-4 * math.sqrt(2e5 / float(np.max(contacts.k_stop))))


_AHEAD_SEEN = set()
"""The verification programs `_ahead` has started in this process (their shapes and
settings): a later call finds them compiled."""


class _Ahead:
    """A `simulate_road` call run in a background thread; `wait` joins it."""

    def __init__(self, call):
        self._thread = threading.Thread(target=self._run, args=(call,), daemon=True)
        self._thread.start()

    @staticmethod
    def _run(call):
        try:
            jax.block_until_ready(call())
        except Exception:  # noqa: BLE001 - only a head start: the real call raises
            pass

    def wait(self):
        self._thread.join()


def _first_dt(sim):
    """The step of the verification's first run, s."""
    return sim["dt"] if sim["dt"] is not None else min(VERIFY_DT, 0.5 * sim["burn_in"])


def _ahead(s, sim):
    """Start the verification's SDE program compiling while the model is solved, or None.

    The program depends on the loads, road cases, paths, duration, step and stops, not on
    the hardware, so it can be built before the design is known: `simulate_road` runs in
    a background thread at a provisional design (the bounds' geometric middle), the
    first time a process meets these settings. XLA compiles without Python's lock, so on
    a machine with a free core the SDE program's compile (about a third of a fresh
    process's compile time on the benchmark) overlaps the model program's. The thread
    is joined before the verification (`_Ahead.wait`), so nothing outlives the call; its
    result is discarded (the cost: one extra SDE run, in parallel)."""
    K, N = s.loads.size, len(s.cases)
    c = s.contacts
    key = (K, N, s.levelled, sim["n_paths"], sim["duration"], sim["burn_in"], _first_dt(sim),
           None if c is None else tuple(np.asarray(x).tobytes() for x in jax.tree_util.tree_leaves(c)),
           jax.tree_util.tree_structure(s.car))  # fmt: skip
    try:
        if key in _AHEAD_SEEN:
            return None
    except TypeError:  # settings that do not hash: no head start
        return None
    _AHEAD_SEEN.add(key)
    V, C = (math.sqrt(lo * hi) for lo, hi in (s.bounds["V_20_bounds"], s.bounds["C_bounds"]))

    def call():  # in the thread: whatever it raises is dropped (the real call raises)
        car = s.car.with_reservoir(V).with_load(jnp.asarray(s.loads)[:, None], levelled=s.levelled)
        control = np.full((K, N), float(orifice_resistance(C, rho_ANR=s.car.rho_ANR)))
        return _nonlinear().simulate_road(
            car, _nonlinear().Orifice(C), np.array([c for c, _ in s.cases]),
            np.array([v for _, v in s.cases]), control=control, duration=sim["duration"],
            n_paths=sim["n_paths"], key=sim["key"], burn_in=sim["burn_in"],
            contacts=s.contacts, dt=_first_dt(sim),
        )  # fmt: skip

    return _Ahead(call)


def _simulate(s, sol, sim, k_se):
    """The SDE responses (NonlinearCheck) of every load and case at the solution's hardware.

    One `simulate_road` call for the whole (load, case) batch, with the model's own
    linear car (resistance R_model of each load and case) as the control variate; at
    ``verify_dt``, or at `VERIFY_DT` when that run holds `_step_resolves` (else at
    `_fallback_dt`).
    """
    V, C = _hardware_of(s, sol.u)
    K, N = s.loads.size, len(s.cases)
    R_model = s.solver.responses(V, C)[1]
    car = s.car.with_reservoir(V).with_load(jnp.asarray(s.loads)[:, None], levelled=s.levelled)
    classes = np.array([c for c, _ in s.cases])
    speeds = np.array([v for _, v in s.cases])
    opts = dict(duration=sim["duration"], n_paths=sim["n_paths"], key=sim["key"],
                burn_in=sim["burn_in"], contacts=s.contacts)  # fmt: skip
    control = np.where(
        np.isfinite(R_model) & (R_model > 0),
        R_model,
        float(orifice_resistance(C, rho_ANR=s.car.rho_ANR)),
    )

    def run(**dt):
        return _nonlinear().simulate_road(
            car, _nonlinear().Orifice(C), classes, speeds, control=control, **opts, **dt
        )

    if sim["dt"] is not None:
        r = run(dt=sim["dt"])
    else:
        r = run(dt=_first_dt(sim))
        if not _step_resolves(r, s.car, s.contacts, float(r.dt)):
            r = run(dt=min(_fallback_dt(s.contacts), 0.5 * sim["burn_in"]))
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
    r = s.solver.responses(V, C)[0]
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
