"""Curves against frequency or time: transmissibilities, nonlinear harmonics, step responses.

Every function takes computed results (arrays or result tuples), returns a
`matplotlib.figure.Figure` that displays itself in a notebook, labels its axes
with symbols and units, and never calls ``plt.show()``. The quantities are the
dimensionless ones of docs/model.md §4 (transfer functions, frequency ratio
``r = omega / omega_s``) and the step response of docs/model.md §4.
"""

from __future__ import annotations

from collections.abc import Mapping

from ..._deprecate import deprecated_function
from ._base import QUANTITY_LABEL, STEP_LABEL, as_array, figure_or_axes, legend, new_figure


def magnitude_curves(
    x,
    curves: Mapping[str, object],
    *,
    xlabel: str = r"$r = \omega/\omega_s$ (–)",
    ylabel: str = QUANTITY_LABEL["mu"],
    title: str | None = None,
    logx: bool = False,
    logy: bool = False,
    ax=None,
):
    """Magnitude curves against frequency, one per label (paper Fig. 1).

    Parameters
    ----------
    x : array_like, shape (F,)
        Frequencies: the ratio ``r`` (–), or ``f`` in Hz with a matching ``xlabel``.
    curves : mapping of str to array_like, shape (F,)
        Label -> magnitude ratio (–), e.g. ``Transmissibility.mu`` for several R_F.
    xlabel, ylabel : str
        Axis labels (symbol and unit).
    title : str, optional
        Figure title (ignored when ``ax`` is given).
    logx, logy : bool
        Logarithmic axes.
    ax : matplotlib.axes.Axes, optional
        Draw into this axes instead of a new figure.

    Returns
    -------
    matplotlib.figure.Figure
        The figure (that of ``ax`` when given).

    Examples
    --------
    >>> import numpy as np
    >>> fig = magnitude_curves(np.linspace(0.0, 5.0, 6), {"flat": np.ones(6)}, logy=True)
    >>> fig.axes[0].get_yscale(), len(fig.axes[0].lines)
    ('log', 1)
    """
    fig, (ax,) = figure_or_axes(ax, title)
    for label, y in curves.items():
        ax.plot(as_array(x), as_array(y), label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    ax.grid(True, alpha=0.3)
    legend(ax)
    return fig


def transmissibility_panels(
    r, transmissibilities: Mapping[str, object], quantities=("u", "eta"), *, title=None
):
    """Side-by-side panels of `Transmissibility` fields for several designs (Figs. 7, 8a, 11a, 12a).

    Parameters
    ----------
    r : array_like, shape (F,)
        Frequency ratio ``omega / omega_s`` (–).
    transmissibilities : mapping of str to Transmissibility
        Label -> `jaxsusp.transmissibility` result on ``r``.
    quantities : sequence of str
        One panel per field name: ``"mu"``, ``"u"``, ``"tau"``, ``"eta"``, ...
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per quantity.

    Examples
    --------
    >>> import numpy as np, jaxsusp
    >>> r = np.linspace(0.0, 10.0, 50)
    >>> t = {"a": jaxsusp.transmissibility(jaxsusp.Design(0.15, 3.0, 0.2, 1.0), r)}
    >>> len(transmissibility_panels(r, t, ("u", "eta", "tau")).axes)
    3
    """
    fig, axes = new_figure(ncols=len(quantities), title=title)
    for ax, q in zip(axes, quantities):
        magnitude_curves(
            r,
            {k: getattr(t, q) for k, t in transmissibilities.items()},
            ylabel=QUANTITY_LABEL[q],
            ax=ax,
        )
    return fig


def linear_vs_nonlinear(
    f_linear,
    linear: Mapping[str, object],
    f_nonlinear,
    nonlinear: Mapping[str, object],
    *,
    quantity="z_s",
    title=None,
    ax=None,
):
    """Nonlinear first-harmonic amplitudes (markers) over linear curves (lines), paper Fig. 2.

    Parameters
    ----------
    f_linear : array_like, shape (F,)
        Frequencies of the linear curves, Hz.
    linear : mapping of str to array_like, shape (F,)
        Label -> amplitude ratio (–), e.g. ``|z_s / Z|``.
    f_nonlinear : array_like, shape (G,)
        Frequencies of the nonlinear results (docs/model.md §7), Hz.
    nonlinear : mapping of str to array_like, shape (G,)
        Label -> amplitude ratio (–); NaN marks a failed case.
    quantity : str
        Key of the y label, e.g. ``"z_s"``.
    title : str, optional
        Figure title.
    ax : matplotlib.axes.Axes, optional
        Draw into this axes instead of a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np
    >>> f = np.linspace(0.5, 5.0, 10)
    >>> fig = linear_vs_nonlinear(f, {"linear": np.ones(10)}, f[::3], {"nonlinear": np.ones(4)})
    >>> fig.axes[0].get_xlabel()
    'frequency $f$ (Hz)'
    """
    fig, (ax,) = figure_or_axes(ax, title)
    for label, y in linear.items():
        ax.plot(as_array(f_linear), as_array(y), "-", label=label)
    for label, y in nonlinear.items():
        ax.plot(as_array(f_nonlinear), as_array(y), "ko", ms=4, mfc="none", label=label)
    ax.set_xlabel("frequency $f$ (Hz)")
    ax.set_ylabel(QUANTITY_LABEL.get(quantity, quantity))
    ax.grid(True, alpha=0.3)
    legend(ax)
    return fig


def time_responses(
    t,
    curves: Mapping[str, object],
    *,
    xlabel: str = r"$\tilde t = \omega_s t$ (–)",
    ylabel: str = r"$z_s / Z$ (–)",
    title: str | None = None,
    ax=None,
):
    """Time histories, one per label (step responses: paper Figs. 8b, 11b, 13, 14).

    Parameters
    ----------
    t : array_like, shape (T,)
        Times: dimensionless ``omega_s t`` (–), or seconds with a matching ``xlabel``.
    curves : mapping of str to array_like, shape (T,)
        Label -> response (unit given by ``ylabel``).
    xlabel, ylabel : str
        Axis labels (symbol and unit).
    title : str, optional
        Figure title.
    ax : matplotlib.axes.Axes, optional
        Draw into this axes instead of a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np
    >>> fig = time_responses(np.linspace(0.0, 1.0, 5), {"ramp": np.linspace(0.0, 1.0, 5)})
    >>> fig.axes[0].get_ylabel()
    '$z_s / Z$ (–)'
    """
    fig, (ax,) = figure_or_axes(ax, title)
    for label, y in curves.items():
        ax.plot(as_array(t), as_array(y), label=label)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    legend(ax)
    return fig


def step_panels(t, steps: Mapping[str, object], fields=("z_s", "holding_force"), *, title=None):
    """Step responses side by side, one panel per field of `StepResponse` (Figs. 13, 14).

    Parameters
    ----------
    t : array_like, shape (T,)
        Dimensionless times ``omega_s t`` (–).
    steps : mapping of str to StepResponse
        Label -> `jaxsusp.step_response` result on ``t`` (dimensionless fields).
    fields : sequence of str
        ``"z_s"``, ``"z_u"``, ``"acceleration"``, ``"travel"``, ``"holding_force"``.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        One panel per field.

    Examples
    --------
    >>> import numpy as np, jaxsusp
    >>> t = np.linspace(0.0, 10.0, 30)
    >>> s = {"a": jaxsusp.step_response(jaxsusp.Design(0.15, 3.0, 0.2, 1.0), t)}
    >>> len(step_panels(t, s, ("z_s", "acceleration")).axes)
    2
    """
    fig, axes = new_figure(ncols=len(fields), title=title)
    for ax, name in zip(axes, fields):
        time_responses(
            t, {k: getattr(v, name) for k, v in steps.items()}, ylabel=STEP_LABEL[name], ax=ax
        )
    return fig


def three_point_comparison(
    r,
    transmissibilities: Mapping[str, object],
    quantity,
    t,
    steps: Mapping[str, object],
    step_field,
    *,
    title=None,
):
    """Designs compared in frequency and in time, side by side (paper Figs. 8 and 11).

    Parameters
    ----------
    r : array_like, shape (F,)
        Frequency ratio (–).
    transmissibilities : mapping of str to Transmissibility
        Label -> transmissibility on ``r``.
    quantity : str
        The `Transmissibility` field of the left panel, e.g. ``"mu"``.
    t : array_like, shape (T,)
        Dimensionless times (–).
    steps : mapping of str to StepResponse
        Label -> step response on ``t``.
    step_field : str
        The `StepResponse` field of the right panel, e.g. ``"z_s"``.
    title : str, optional
        Figure title.

    Returns
    -------
    matplotlib.figure.Figure
        Two panels.

    Examples
    --------
    >>> import numpy as np, jaxsusp
    >>> d = jaxsusp.Design(0.15, 3.0, 0.2, 1.0)
    >>> r, t = np.linspace(0.0, 10.0, 40), np.linspace(0.0, 10.0, 30)
    >>> fig = three_point_comparison(
    ...     r, {"a": jaxsusp.transmissibility(d, r)}, "mu", t, {"a": jaxsusp.step_response(d, t)}, "z_s"
    ... )
    >>> len(fig.axes)
    2
    """
    fig, (a, b) = new_figure(ncols=2, title=title)
    magnitude_curves(
        r,
        {k: getattr(v, quantity) for k, v in transmissibilities.items()},
        ylabel=QUANTITY_LABEL[quantity],
        ax=a,
    )
    time_responses(
        t,
        {k: getattr(v, step_field) for k, v in steps.items()},
        ylabel=STEP_LABEL[step_field],
        ax=b,
    )
    return fig


frequency_responses = deprecated_function(
    magnitude_curves,
    "jaxsusp.views.plots.frequency_responses",
    "jaxsusp.views.plots.magnitude_curves",
    " (jaxsusp.nonlinear.frequency_response computes a response)",
)
