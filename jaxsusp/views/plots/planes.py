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

from ..._deprecate import deprecated_function
from ._base import (
    CRITERION_FIELD,
    CRITERION_LABEL,
    PHI_LABEL,
    as_array,
    legend,
    new_figure,
    plain_log_axis,
)

POINT_STYLE = (
    dict(marker="o", ms=11, mfc="none", mew=2.0, color="tab:blue"),
    dict(marker="s", ms=6, color="tab:orange"),
    dict(marker="^", ms=7, color="tab:green"),
    dict(marker="D", ms=6, color="tab:purple"),
)
"""Marker styles of labelled points: the first hollow and larger, so a point drawn on it stays visible."""
LABEL_OFFSETS = ((34, 12), (-16, 34), (32, -22), (-32, -24))
"""Offsets (points) of the labels of labelled points from their markers, joined by leader lines."""


def _load(sweep):
    if isinstance(sweep, str | bytes) or hasattr(sweep, "__fspath__"):
        from ...sweeps import load_sweep

        return load_sweep(sweep)
    return sweep


def _curves_of_constant_eps2(ax, phi, y, eps2, max_curves):
    """Curves of constant eps2 coloured on a log scale of eps2, with a colourbar for the family."""
    rows = np.unique(np.linspace(0, len(eps2) - 1, min(max_curves, len(eps2))).round().astype(int))
    cmap = mpl.colormaps["viridis"]
    lo, hi = float(np.min(eps2)), float(np.max(eps2))
    norm = mpl.colors.LogNorm(lo, hi) if 0 < lo < hi else mpl.colors.Normalize(lo, hi + (hi == lo))
    for i in rows:
        ax.plot(phi[i], y[i], color=cmap(norm(eps2[i])), lw=0.9)
    sm = mpl.cm.ScalarMappable(norm=norm, cmap=cmap)
    bar = ax.figure.colorbar(sm, ax=ax, pad=0.01, fraction=0.05)
    bar.set_label(r"$\varepsilon_2 = k_s/k_{sv}$ (–), curves over $\varepsilon_4$")
    if isinstance(norm, mpl.colors.LogNorm):
        plain_log_axis(bar.ax.yaxis)
    return bar


def _limits(ax, phi, y, extra):
    """Axis limits that show the family up to its 90th percentile and every extra curve whole."""
    xs, ys = [np.ravel(phi)], [np.ravel(y)]
    finite = np.isfinite(xs[0]) & np.isfinite(ys[0])
    if not finite.any():
        return
    x_hi, y_hi = np.nanpercentile(xs[0][finite], 90), np.nanpercentile(ys[0][finite], 90)
    x_lo, y_lo = np.nanmin(xs[0][finite]), np.nanmin(ys[0][finite])
    for ex, ey in extra:
        ex, ey = np.ravel(ex), np.ravel(ey)
        ok = np.isfinite(ex) & np.isfinite(ey)
        if ok.any():
            x_lo, x_hi = min(x_lo, ex[ok].min()), max(x_hi, ex[ok].max())
            y_lo, y_hi = min(y_lo, ey[ok].min()), max(y_hi, ey[ok].max())
    dx, dy = 0.04 * (x_hi - x_lo), 0.05 * (y_hi - y_lo)
    ax.set_xlim(x_lo - dx, x_hi + dx)
    ax.set_ylim(y_lo - dy, y_hi + dy)


def mark_points(ax, points):
    """Labelled markers, each label offset from its marker with a leader line, so none overprints.

    Labels of points close together are pushed apart: each takes the next offset of
    `LABEL_OFFSETS`, so two points a marker's width apart get labels on opposite sides.
    """
    for k, (label, (a, b)) in enumerate(points.items()):
        style = POINT_STYLE[k % len(POINT_STYLE)]
        ax.plot([a], [b], ls="none", label=label, zorder=5 + k, **style)
        ax.annotate(
            label,
            (a, b),
            textcoords="offset points",
            xytext=LABEL_OFFSETS[k % len(LABEL_OFFSETS)],
            fontsize=10,
            fontweight="bold",
            color=style["color"],
            ha="center",
            va="center",
            arrowprops=dict(arrowstyle="-", color=style["color"], lw=0.8, shrinkA=2, shrinkB=5),
            bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none", alpha=0.8),
            zorder=10,
        )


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
        The curves of constant eps2 are coloured by eps2, with a colourbar; the
        legend lists the line of minima, the front and the points.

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
    extra = []
    if line is not None:
        lx, ly = as_array(line.Phi), as_array(getattr(line, field))
        ax.plot(lx, ly, "k-", lw=2, label="line of minima")
        extra.append((lx, ly))
    if front is not None:
        fx, fy = as_array(front.Phi), as_array(getattr(front, field))
        ax.plot(fx, fy, "r--", lw=2, label="Pareto front")
        extra.append((fx, fy))
    mark_points(ax, dict(points or {}))
    extra += [([p], [c]) for p, c in (points or {}).values()]
    ax.set_xlabel(PHI_LABEL)
    ax.set_ylabel(CRITERION_LABEL[criterion])
    _limits(ax, phi, y, extra)
    ax.grid(True, alpha=0.3)
    legend(ax, loc="best")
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
    xs = [as_array(ln.eps2) for ln in lines.values()] + [[a] for a, _ in (points or {}).values()]
    ys = [as_array(ln.eps4) for ln in lines.values()] + [[b] for _, b in (points or {}).values()]
    for k, (label, (a, b)) in enumerate((points or {}).items()):
        color = ("k", "tab:red", "tab:purple", "tab:brown")[k % 4]
        ax.plot([a], [b], ls="none", marker="o", ms=12, mfc="none", mec=color, mew=2, label=label)
    ax.set_xscale("log")
    ax.set_yscale("log")
    # Pad the limits (in log space) so that no curve or point sits on the frame.
    for setlim, vals in ((ax.set_xlim, xs), (ax.set_ylim, ys)):
        v = np.concatenate([np.ravel(x) for x in vals])
        v = v[np.isfinite(v) & (v > 0)]
        if v.size:
            span = max(np.log10(v.max() / v.min()), 0.1)
            setlim(v.min() / 10 ** (0.06 * span), v.max() * 10 ** (0.06 * span))
    plain_log_axis(ax.xaxis)
    plain_log_axis(ax.yaxis)
    ax.set_xlabel(r"$\varepsilon_2 = k_s/k_{sv}$ (–)")
    ax.set_ylabel(r"$\varepsilon_4 = \omega_s T \varepsilon_2$ (–)")
    ax.grid(True, which="both", alpha=0.3)
    legend(ax)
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
    legend(ax)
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
        {"ride (min $U$)": ride_line, r"handling (min $\gamma$)": handling_line},
        points=pts,
        title=title,
    )


def optimum_locus_panels(eps3_values: Sequence[float], locus, *, title=None):
    """The ride-and-handling optimum as eps3 varies (Fig. 12b): eps2 and eps4 against eps3.

    Parameters
    ----------
    eps3_values : array_like, shape (K,)
        The values of eps3 = k_s / k_t (–).
    locus : RideHandlingOptimum
        Fields ``eps2``, ``eps4`` of shape (K,), NaN where the lines do not cross (as
        `jaxsusp.optimise.optimum_locus` gives it).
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
    >>> len(optimum_locus_panels([0.1, 0.2], locus).axes)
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


optimum_locus = deprecated_function(
    optimum_locus_panels,
    "jaxsusp.views.plots.optimum_locus",
    "jaxsusp.views.plots.optimum_locus_panels",
    " (jaxsusp.optimise.optimum_locus computes the locus that it plots)",
)
