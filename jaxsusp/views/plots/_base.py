"""Shared pieces of the plot functions: axis labels, a displayable Figure, small helpers."""

from __future__ import annotations

import io
import math
import re

import numpy as np
from matplotlib import ticker
from matplotlib.figure import Figure

LEGEND_PT = 9.0
"""The smallest legend font size, points."""
TITLE_PT = 10.0
"""Figure title font size, points."""

CRITERION_LABEL = {
    "ride": r"$U$ (RMS sprung-mass acceleration, –)",
    "handling": r"$\gamma$ (RMS holding force, –)",
}
CRITERION_FIELD = {"ride": "U", "handling": "gamma"}
PHI_LABEL = r"$\Phi$ (RMS wheel travel, –)"
QUANTITY_LABEL = {
    "mu": r"$\mu = |Z_s/Z|$",
    "u": r"$u = r^2\mu$",
    "mu_u": r"$|Z_u/Z|$",
    "tau": r"$\tau = |1 - Z_u/Z|$",
    "eta": r"$\eta = |(Z_s - Z_u)/Z|$",
    "z_s": r"$|Z_s/Z|$",
    "z_u": r"$|Z_u/Z|$",
    "travel": r"$|(Z_s - Z_u)/Z|$",
    "tyre_force": r"$|F_t| / (k_t Z)$",
}
STEP_LABEL = {
    "z_s": r"$z_s / Z$ (–)",
    "z_u": r"$z_u / Z$ (–)",
    "acceleration": r"$\ddot z_s/(\omega_s^2 Z)$ (–)",
    "travel": r"$(z_s - z_u) / Z$ (–)",
    "holding_force": r"$F_t/(k_t Z)$ (–)",
}


class DisplayFigure(Figure):
    """A `matplotlib.figure.Figure` that shows itself in Jupyter whatever the backend.

    The plot functions build bare Figures (no pyplot state, nothing to close), which
    IPython would print as ``<Figure size ...>``; `_repr_png_` renders the figure
    instead, so the last expression of a notebook cell, or ``display(fig)``, draws it.

    Examples
    --------
    >>> fig = DisplayFigure(figsize=(2.0, 1.5))
    >>> fig._repr_png_()[:4]
    b'\\x89PNG'
    """

    def _repr_png_(self) -> bytes:
        buf = io.BytesIO()
        self.savefig(buf, format="png", dpi=100)
        return buf.getvalue()


def new_figure(ncols=1, nrows=1, title=None, width=6.0, height=4.2):
    """A `DisplayFigure` of ``nrows x ncols`` panels, each ``width x height`` inches, and its axes.

    A figure of several panels labels them (a), (b), ... in their top-left corners.
    """
    fig = DisplayFigure(figsize=(width * ncols, height * nrows), layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False).ravel()
    if title:
        fig.suptitle(wrap_title(title, int(80 * ncols * width / 6.0)), fontsize=TITLE_PT)
    if len(axes) > 1:
        for k, ax in enumerate(axes):
            panel_label(ax, k)
    return fig, axes


def wrap_title(title, width):
    """Break ``title`` into lines of about ``width`` visible characters, never inside ``$...$``."""
    glued = title.replace(" = ", "\x00=\x00")  # keep "ε1 = 0.15" on one line
    words = re.findall(r"(?:[^\s$]*\$[^$]*\$)+[^\s$]*|\S+", glued)

    def visible(w):
        return len(re.sub(r"\\[a-zA-Z]+|[{}_^$]", "x", w).replace("x", "")) + w.count("\\")

    lines, cur, n = [], [], 0
    for w in words:
        if cur and n + 1 + visible(w) > width:
            lines.append(" ".join(cur))
            cur, n = [], 0
        n += visible(w) + (1 if cur else 0)
        cur.append(w)
    return "\n".join(lines + [" ".join(cur)]).replace("\x00", " ")


def panel_label(ax, k):
    """Write the panel label ``(a)``, ``(b)``, ... (for index ``k``) above the axes' top-left corner."""
    ax.set_title(f"({chr(ord('a') + k)})", loc="left", fontsize=TITLE_PT, fontweight="bold")


def sci(x, digits=3, unit=""):
    r"""A number in mathtext, with a power of ten written as ×10ⁿ (never ``8e+06``).

    Parameters
    ----------
    x : float
        The number.
    digits : int
        Significant digits; trailing zeros are dropped.
    unit : str
        Appended after a thin space, as text.

    Returns
    -------
    str
        E.g. ``"$8\times10^{6}$"``; numbers between 0.01 and 10000 are written plainly.

    Examples
    --------
    >>> sci(8e6), sci(5e-9), sci(0.25), sci(1.9e6, unit="Pa/(kg/s)")
    ('$8\\times10^{6}$', '$5\\times10^{-9}$', '$0.25$', '$1.9\\times10^{6}$ Pa/(kg/s)')
    """
    x = float(x)
    tail = f" {unit}" if unit else ""
    if x == 0 or not math.isfinite(x) or 1e-2 <= abs(x) < 1e4:
        return f"${x:.{digits}g}$" + tail
    e = math.floor(math.log10(abs(x)))
    m = float(f"{x / 10**e:.{digits - 1}f}")
    if abs(m) >= 10:
        m, e = m / 10, e + 1
    mant = f"{m:.{digits}g}"
    body = f"10^{{{e}}}" if mant == "1" else f"{mant}\\times10^{{{e}}}"
    return f"${body}$" + tail


def plain_log_axis(axis):
    """Label a log axis with plain numbers (0.6, 2, 4, 10), not 6×10⁻¹ or 4×10⁰.

    Major ticks are decades; minor ticks at 2 and 5 times a decade are labelled
    too when the axis spans fewer than two decades.
    """
    lo, hi = sorted(v for v in axis.get_view_interval())
    few = lo > 0 and hi / lo < 100

    def plain(v, _pos=None):
        return f"{v:g}"

    def minor(v, _pos=None):
        if not few or v <= 0:
            return ""
        lead = round(v / 10 ** math.floor(math.log10(v) + 1e-9), 6)
        return f"{v:g}" if lead in (2.0, 5.0) else ""

    axis.set_major_formatter(ticker.FuncFormatter(plain))
    axis.set_minor_formatter(ticker.FuncFormatter(minor))


def figure_or_axes(ax, title):
    """A new one-panel figure, or the figure of ``ax`` when one is given."""
    return new_figure(title=title) if ax is None else (ax.figure, (ax,))


def legend(ax, **kw):
    """A legend only where something is labelled, in at least `LEGEND_PT` points."""
    kw["fontsize"] = max(LEGEND_PT, float(kw.get("fontsize", LEGEND_PT)))
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kw)


def as_array(x):
    """``x`` as a float NumPy array (JAX arrays included)."""
    return np.asarray(x, dtype=float)
