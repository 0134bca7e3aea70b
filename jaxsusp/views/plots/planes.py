"""Design planes: U (or gamma) against Phi, eps4 against eps2, and the optimum's locus.

The criteria are the dimensionless RMS values of docs/model.md §6 (U: sprung-mass
acceleration, Phi: wheel travel, gamma: holding force); lines of minima, Pareto
fronts and the ride-and-handling crossing are the studies of docs/model.md §6 and §10.
Every function returns a `matplotlib.figure.Figure` that displays itself in a notebook.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import matplotlib as mpl
import numpy as np

from ._base import CRITERION_FIELD, CRITERION_LABEL, PHI_LABEL, as_array, legend, new_figure


def _load(sweep):
    if isinstance(sweep, str | bytes) or hasattr(sweep, "__fspath__"):
        from ...sweeps import load_sweep

        return load_sweep(sweep)
    return sweep


def _curves_of_constant_eps2(ax, phi, y, eps2, max_curves):
    rows = np.unique(np.linspace(0, len(eps2) - 1, min(max_curves, len(eps2))).round().astype(int))
    cmap = mpl.colormaps["viridis"]
    for j, i in enumerate(rows):
        color = cmap(j / max(1, len(rows) - 1))
        ax.plot(phi[i], y[i], color=color, lw=0.8, label=rf"$\varepsilon_2$={eps2[i]:.3g}")


def _zoom(ax, phi, y):
    finite = np.isfinite(phi) & np.isfinite(y)
    if finite.any():
        ax.set_xlim(np.nanmin(phi[finite]) * 0.95, np.nanpercentile(phi[finite], 90))
        ax.set_ylim(np.nanmin(y[finite]) * 0.95, np.nanpercentile(y[finite], 90))


def criterion_vs_phi(
    sweep,
    *,
    criterion: str = "ride",
    line=None,
    front=None,
    points: Mapping[str, tuple[float, float]] | None = None,
    max_curves: int = 12,
    title: str | None = None,
):
    """U (or gamma) against Phi: one curve per eps2 over eps4, with the line of minima and the
    Pareto front (paper Figs. 3, 4a, 6, 9).

    Parameters
    ----------
    sweep : SweepResult or path
        A sweep (or the path of its ``.npz``) with axes ``["eps2", "eps4"]``.
    criterion : {"ride", "handling"}
        Plot U (ride) or gamma (handling), both dimensionless (–).
    line : MinimaLine, optional
        Drawn as a black line (fields ``Phi`` and ``U`` / ``gamma``).
    front : ParetoFront, optional
        Drawn as a red dashed line (fields ``Phi`` and ``U`` / ``gamma``).
    points : mapping of str to (float, float), optional
        Label -> (Phi, criterion) markers, e.g. the paper's points 1-3.
    max_curves : int
        At most this many curves of constant eps2.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If the sweep's axes are not ``["eps2", "eps4"]``.

    Examples
    --------
    >>> import numpy as np, jaxsusp
    >>> grid = jaxsusp.sweep(
    ...     {"eps2": np.geomspace(1.05, 20.0, 3), "eps4": np.geomspace(0.02, 20.0, 7)},
    ...     {"eps1": 0.15, "eps3": 0.2}, progress=False)
    >>> len(criterion_vs_phi(grid, points={"1": (3.0, 2.0)}).axes[0].lines)
    4
    """
    res = _load(sweep)
    axes = list(res.axes)
    if axes != ["eps2", "eps4"]:
        raise ValueError(f"criterion_vs_phi needs a sweep with axes ['eps2', 'eps4']; got {axes}")
    field = CRITERION_FIELD[criterion]
    y, phi = as_array(getattr(res, field)), as_array(res.Phi)
    fig, (ax,) = new_figure(title=title)
    _curves_of_constant_eps2(ax, phi, y, as_array(res.coords["eps2"]), max_curves)
    if line is not None:
        ax.plot(
            as_array(line.Phi), as_array(getattr(line, field)), "k-", lw=2, label="line of minima"
        )
    if front is not None:
        ax.plot(
            as_array(front.Phi), as_array(getattr(front, field)), "r--", lw=2, label="Pareto front"
        )
    for label, (p, c) in (points or {}).items():
        ax.plot([p], [c], "s", ms=7, label=label)
        ax.annotate(label, (p, c), textcoords="offset points", xytext=(5, 5), fontsize=8)
    ax.set_xlabel(PHI_LABEL)
    ax.set_ylabel(CRITERION_LABEL[criterion])
    _zoom(ax, phi, y)
    ax.grid(True, alpha=0.3)
    legend(ax, fontsize=6, ncol=2)
    return fig


def eps2_eps4_line(
    lines: Mapping[str, object],
    *,
    title=None,
    points: Mapping[str, tuple[float, float]] | None = None,
):
    """eps4 against eps2 along lines of minima (paper Fig. 4b), on log axes.

    Parameters
    ----------
    lines : mapping of str to MinimaLine
        Label -> line of minima (fields ``eps2``, ``eps4``, optionally ``converged``);
        points that did not converge are drawn as grey crosses.
    title : str, optional
        Figure title.
    points : mapping of str to (float, float), optional
        Label -> (eps2, eps4) markers.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np, jaxsusp
    >>> line = jaxsusp.minima_line(0.15, 0.2, np.geomspace(1.05, 20.0, 32), "ride")
    >>> eps2_eps4_line({"ride": line}).axes[0].get_xscale()
    'log'
    """
    fig, (ax,) = new_figure(title=title)
    for label, ln in lines.items():
        e2, e4 = as_array(ln.eps2), as_array(ln.eps4)
        ok = as_array(getattr(ln, "converged", np.ones_like(e2))).astype(bool)
        ax.plot(e2[ok], e4[ok], "-", label=label)
        if (~ok).any():
            ax.plot(e2[~ok], e4[~ok], "x", color="grey", label=f"{label}: not converged / on bound")
    for label, (a, b) in (points or {}).items():
        ax.plot([a], [b], "o", ms=8, label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$\varepsilon_2 = k_s/k_{sv}$ (–)")
    ax.set_ylabel(r"$\varepsilon_4 = \omega_s T \varepsilon_2$ (–)")
    ax.grid(True, which="both", alpha=0.3)
    legend(ax, fontsize=8)
    return fig


def parameter_effect(
    lines: Mapping[str, object], *, criterion="ride", parameter=r"\varepsilon_3", title=None
):
    """Lines of minima in the (Phi, criterion) plane for several values of eps1 or eps3 (Figs. 5, 10).

    Parameters
    ----------
    lines : mapping of str to MinimaLine
        Label (the parameter's value) -> line of minima with ``Phi`` and ``U`` / ``gamma``.
    criterion : {"ride", "handling"}
        Plot U or gamma (–).
    parameter : str
        TeX symbol of the varied parameter, for the legend.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np, jaxsusp
    >>> line = jaxsusp.minima_line(0.15, 0.2, np.geomspace(1.05, 20.0, 32), "ride")
    >>> parameter_effect({"0.2": line}).axes[0].get_legend().get_texts()[0].get_text()[-5:]
    '= 0.2'
    """
    fig, (ax,) = new_figure(title=title)
    field = CRITERION_FIELD[criterion]
    for label, ln in lines.items():
        ax.plot(as_array(ln.Phi), as_array(getattr(ln, field)), label=f"${parameter}$ = {label}")
    ax.set_xlabel(PHI_LABEL)
    ax.set_ylabel(CRITERION_LABEL[criterion])
    ax.grid(True, alpha=0.3)
    legend(ax, fontsize=8)
    return fig


def ride_handling_crossing(ride_line, handling_line, optimum=None, *, points=None, title=None):
    """Ride and handling lines of minima in the (eps2, eps4) plane and their crossing (Fig. 12a).

    Parameters
    ----------
    ride_line, handling_line : MinimaLine
        Lines of minima of U and of gamma (fields ``eps2``, ``eps4``).
    optimum : RideHandlingOptimum, optional
        Marked when its ``found`` is true (fields ``eps2``, ``eps4``, ``found``).
    points : mapping of str to (float, float), optional
        More (eps2, eps4) markers.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np, jaxsusp
    >>> e2 = np.geomspace(1.05, 20.0, 32)
    >>> ride = jaxsusp.minima_line(0.15, 0.2, e2, "ride")
    >>> hand = jaxsusp.minima_line(0.15, 0.2, e2, "handling")
    >>> len(ride_handling_crossing(ride, hand).axes)
    1
    """
    pts = dict(points or {})
    if optimum is not None and bool(np.all(getattr(optimum, "found", True))):
        pts.setdefault("ride-and-handling optimum", (float(optimum.eps2), float(optimum.eps4)))
    return eps2_eps4_line(
        {"ride (min U)": ride_line, r"handling (min $\gamma$)": handling_line},
        points=pts,
        title=title,
    )


def optimum_locus(eps3_values: Sequence[float], locus, *, title=None):
    """The ride-and-handling optimum as eps3 varies (Fig. 12b): eps2 and eps4 against eps3.

    Parameters
    ----------
    eps3_values : array_like, shape (K,)
        The values of eps3 = k_s / k_t (–).
    locus : RideHandlingOptimum
        Fields ``eps2``, ``eps4`` of shape (K,), NaN where the lines do not cross.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels: eps2 and eps4 against eps3.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> locus = SimpleNamespace(eps2=[2.0, 3.0], eps4=[1.0, 1.5])
    >>> len(optimum_locus([0.1, 0.2], locus).axes)
    2
    """
    fig, axes = new_figure(ncols=2, title=title)
    e3 = as_array(eps3_values)
    for ax, name, sym in zip(axes, ("eps2", "eps4"), (r"\varepsilon_2", r"\varepsilon_4")):
        ax.plot(e3, as_array(getattr(locus, name)), "o-")
        ax.set_xlabel(r"$\varepsilon_3 = k_s/k_t$ (–)")
        ax.set_ylabel(f"optimal ${sym}$ (–)")
        ax.grid(True, alpha=0.3)
    return fig
