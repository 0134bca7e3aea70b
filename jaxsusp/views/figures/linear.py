"""Figs. 1-2: the linear model of the Table 1 car, and the nonlinear model against it.

See docs/model.md §1 (the car), §2 and §4 (the linearised spring and its
transmissibility) and §7 (the nonlinear model).
"""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np

from ... import nonlinear
from ...model import transmissibility
from .. import plots
from ..plots._base import new_figure, plain_log_axis, sci
from ._studies import Studies

RF_VALUES = (0.25e6, 0.5e6, 1e6, 2e6, 4e6, 8e6, 16e6)
"""Orifice resistances R_F of Fig. 1, Pa/(kg/s)."""


def fig01(s: Studies):
    """Linear |Zs/Z| against f in Hz for seven orifice resistances R_F."""
    car = s.car
    f_hz = np.geomspace(0.2, 20.0, 400)
    r = 2 * np.pi * f_hz / float(car.omega_s)
    curves = {f"$R_F$ = {sci(v)}": transmissibility(car.design(v), r).mu for v in RF_VALUES}
    eps = ", ".join(f"$\\varepsilon_{i}$ = {float(getattr(car, f'eps{i}')):.3g}" for i in (1, 2, 3))
    fig = plots.magnitude_curves(
        f_hz,
        curves,
        xlabel="frequency $f$ (Hz)",
        ylabel=r"$|Z_s/Z|$ (–)",
        logx=True,
        title=f"Fig. 1: linear sprung-mass transmissibility, Table 1 car ({eps}); $R_F$ in Pa/(kg/s)",
    )
    plain_log_axis(fig.axes[0].xaxis)
    return fig


def _linear_models(car, orifice):
    """The secant (eq. 21) and tangent linearisations of ``orifice``: label -> R_F in Pa/(kg/s)."""
    out = {}
    for kind, fn in (
        ("secant", nonlinear.secant_resistance),
        ("tangent", nonlinear.tangent_resistance),
    ):
        rf = float(fn(car, orifice))
        out[f"linear, {kind}: $R_F$ = {sci(rf, unit='Pa/(kg/s)')}"] = rf
    return out


def _peaks(f, y):
    """Frequencies of the interior local maxima of ``y(f)``, refined by a parabola through 3 points."""
    y = np.asarray(y, dtype=float)
    k = np.flatnonzero((y[1:-1] > y[:-2]) & (y[1:-1] >= y[2:])) + 1
    out = []
    for i in k:
        y0, y1, y2 = y[i - 1 : i + 2]
        den = y0 - 2 * y1 + y2
        shift = 0.5 * (y0 - y2) / den if den != 0 else 0.0
        out.append(f[i] + shift * (f[i + 1] - f[i - 1]) / 2)
    return np.array(out)


FIG02_CONDUCTANCES = (5e-9, 80e-9)
"""Sonic conductances C of Fig. 2's panels (a) and (b), m³/(s Pa)."""
FIG02_BAND = (0.5, 8.0)
"""Frequency band of Fig. 2's nonlinear samples, Hz."""


def fig02_frequencies(car, quick=False):
    """The frequencies (Hz) at which Fig. 2 samples the nonlinear model.

    A uniform grid over `FIG02_BAND`, plus each resonance (local maximum of
    ``|Z_s/Z|``) of every linear model drawn (secant and tangent resistances of both
    conductances) and a point 3 % either side of it, so the comparison is made where
    it matters most.

    Returns
    -------
    f_nl : ndarray, shape (G,)
        Sorted frequencies, Hz; points closer than 1 % are merged.
    resonances : ndarray
        The linear models' resonance frequencies, Hz.

    Examples
    --------
    >>> import jaxsusp
    >>> f, peaks = fig02_frequencies(jaxsusp.QuarterCar.paper_table1(), quick=True)
    >>> bool(all(abs(f - p).min() < 0.01 * p for p in peaks))
    True
    """
    f_dense = np.geomspace(0.3, FIG02_BAND[1], 4000)
    peaks = []
    for C in FIG02_CONDUCTANCES:
        for rf in _linear_models(car, nonlinear.Orifice(C)).values():
            y = nonlinear.linear_frequency_response(car, rf, f_dense).z_s
            peaks.extend(_peaks(f_dense, y))
    peaks = np.array(sorted(p for p in peaks if FIG02_BAND[0] <= p <= FIG02_BAND[1]))
    grid = np.linspace(*FIG02_BAND, 10 if quick else 16)
    f = np.sort(np.concatenate([grid, peaks, peaks * 0.97, peaks * 1.03]))
    keep = [f[0]]
    for x in f[1:]:
        if x > keep[-1] * 1.01:
            keep.append(x)
    return np.array(keep), peaks


def fig02(s: Studies):
    """Nonlinear first harmonics (Z = 2 mm) over the secant and tangent linear models."""
    car, conductances, amplitude = s.car, FIG02_CONDUCTANCES, 2e-3
    f_nl, _ = fig02_frequencies(car, s.quick)
    f_lin = np.linspace(0.3, FIG02_BAND[1], 400)
    fig, axes = new_figure(
        ncols=2,
        title="Fig. 2: nonlinear model (markers, Z = 2 mm) against the linear model "
        "with eq. 21's secant and the tangent resistance (lines), Table 1 car",
    )
    orifices = nonlinear.Orifice(jnp.array(conductances)[:, None])
    res = nonlinear.frequency_response(
        car, orifices, amplitude, f_nl[None, :], max_periods=60 if s.quick else 150
    )
    z = np.where(np.asarray(res.ok), np.asarray(res.z_s), np.nan)
    for k, (C, ax) in enumerate(zip(conductances, axes)):
        models = _linear_models(car, nonlinear.Orifice(C))
        lin = {
            label: nonlinear.linear_frequency_response(car, rf, f_lin).z_s
            for label, rf in models.items()
        }
        plots.linear_vs_nonlinear(f_lin, lin, f_nl, {"nonlinear (ISO 6358 orifice)": z[k]}, ax=ax)
        ax.set_title(f"$C$ = {sci(C, unit='m³/(s Pa)')}", loc="right", fontsize=10)
    return fig
