"""The figure of a `HardwareDesign` checked on the nonlinear car: linear, equivalent-linear
and simulated responses side by side (docs/design.md)."""

from __future__ import annotations

import numpy as np

from ..criteria.road import road_response
from ..model.sizing import orifice_resistance
from ..nonlinear import Orifice, equivalent_road_response
from .plots._base import DisplayFigure

_QUANTITIES = (
    ("acc_wk_rms", "Wk-weighted acceleration (m/s²)", 1.0, None),
    ("travel_rms", "travel (mm)", 1e3, "travel_limit"),
    ("tyre_load_ratio", "tyre load ratio (–)", 1.0, "tyre_load_limit"),
)


def _responses(car, design):
    """(tangent, equivalent): dicts of (loads, cases) arrays at the design's hardware, for
    the linear car at R_F of eq. 21 and the equivalent-linear car."""
    loads, roads = design.loads, design.roads
    car = car.with_reservoir(design.V_20)
    R_F = float(orifice_resistance(design.C, rho_ANR=car.rho_ANR))
    names = [q for q, *_ in _QUANTITIES]
    tan = {q: np.zeros((len(loads), len(roads))) for q in names}
    eq = {q: np.zeros((len(loads), len(roads))) for q in names}
    for k, m in enumerate(loads):
        c = car.with_load(m)
        for j, (cls, v) in enumerate(roads):
            r = road_response(c.design(R_F), c, cls, v)
            e = equivalent_road_response(c, Orifice(design.C), cls, v)
            for q in names:
                tan[q][k, j] = float(getattr(r, q))
                eq[q][k, j] = float(getattr(e, q))
    return tan, eq


def plot_design_check(design, car, *, travel_limit=None, tyre_load_limit=None, figsize=None):
    """Bars of the linear (tangent R_F), equivalent-linear and nonlinear (SDE, with
    ``k_se`` standard-error whiskers) responses of every load and road case at the
    design's hardware, one panel per quantity, with the limits as lines.

    Parameters
    ----------
    design : HardwareDesign
        A `design_hardware` result with its SDE check (``verify=True``).
    car : QuarterCar
        The car it was designed for (its V_20 is replaced by the design's).
    travel_limit, tyre_load_limit : float, optional
        The limits to draw, m and dimensionless.
    figsize : tuple, optional
        Figure size, inches.

    Returns
    -------
    DisplayFigure
        The figure (three axes).

    Raises
    ------
    ValueError
        when the design has no SDE check (``nonlinear`` is None) or no hardware.
    """
    if design.nonlinear is None:
        raise ValueError("design has no SDE check: call design_hardware with verify=True")
    if not (np.isfinite(design.V_20) and np.isfinite(design.C)):
        raise ValueError("design has no hardware (V_20 or C is NaN)")
    tan, eq = _responses(car, design)
    nl = design.nonlinear
    loads, roads = design.loads, design.roads
    limits = dict(travel_limit=travel_limit, tyre_load_limit=tyre_load_limit)
    labels = [f"{m:g} kg\n{c} {v:g} m/s" for m in loads for c, v in roads]
    x = np.arange(len(labels))
    fig = DisplayFigure(figsize=figsize or (10.0, 3.4))
    axes = fig.subplots(1, len(_QUANTITIES))
    width = 0.27
    for ax, (q, title, scale, limit) in zip(axes, _QUANTITIES):
        sim = np.asarray(getattr(nl, q)).reshape(-1) * scale
        se = np.asarray(getattr(nl, q + "_se")).reshape(-1) * scale
        ax.bar(x - width, tan[q].reshape(-1) * scale, width, label="linear (tangent R_F)")
        ax.bar(x, eq[q].reshape(-1) * scale, width, label="equivalent-linear")
        ax.bar(x + width, sim, width, yerr=nl.k_se * se, capsize=3,
               label=f"nonlinear SDE (± {nl.k_se:g} SE)")  # fmt: skip
        if limit is not None and limits[limit] is not None:
            ax.axhline(limits[limit] * scale, color="k", ls="--", lw=1, label="limit")
        ax.set_xticks(x, labels, fontsize=7)
        ax.set_title(title, fontsize=9)
    axes[0].legend(fontsize=7, loc="lower left")
    fig.suptitle(
        f"V_20 = {design.V_20 * 1e3:.3g} L, C = {design.C * 1e8:.3g} dm³/(s bar) "
        f"({design.model} model; verified: {design.verified})",
        fontsize=9,
    )
    fig.tight_layout()
    return fig
