"""The verification of a design on the nonlinear SDE and the tightening of its limits
(private; `design_hardware`'s ``verify=True``, docs/model.md §7, §9).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from .._status import Status
from ..model.hardware import orifice_resistance
from ._hardware_result import NonlinearCheck
from ._hardware_setup import _FIELDS, _LIMITS, _flat, _hardware_of, _nonlinear


def _simulate(s, sol, sim, k_se):
    """The SDE responses (NonlinearCheck) of every load and case at the solution's hardware.

    One `simulate_road` call for the whole (load, case) batch, with the model's own
    linear car (resistance R_model of each load and case) as the control variate.
    """
    V, C = _hardware_of(s, sol.u)
    K, N = s.loads.size, len(s.cases)
    R_model = s.solver.responses(V, C)[1]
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
