"""The explorer's Bokeh figures and how a `Snapshot` updates their data sources.

Transmissibilities are drawn on log-log axes, or in dB (20 log₁₀) on a log frequency
axis; every figure has a crosshair and a hover readout, and its legend sits above the
plot (click an entry to hide its curve), never over the data.
"""

from __future__ import annotations

import math

import numpy as np
from bokeh.models import ColumnDataSource, CrosshairTool, HoverTool, Legend
from bokeh.palettes import Category10_4
from bokeh.plotting import figure

from ._model import Snapshot

CURVES = (
    ("mu", "μ = |Zₛ/Z|"),
    ("u", "u = r²μ"),
    ("tau", "τ = |1 − Zᵤ/Z|"),
    ("eta", "η = |(Zₛ − Zᵤ)/Z|"),
)
STEPS = (("z_s", "zₛ/Z"), ("holding_force", "Fₜ/(kₜZ)"))
X_LABEL = {
    None: ("r = ω/ωₛ (–)", "ωₛt (–)"),
    "Hz": ("frequency f (Hz)", "time t (s)"),
}
SCALES = ("log-log", "dB")


def _figure(title, x_label, y_label, height=260, **kw):
    fig = figure(
        title=title,
        height=height,
        min_width=300,
        sizing_mode="stretch_width",
        tools="pan,wheel_zoom,box_zoom,reset,save",
        **kw,
    )
    fig.xaxis.axis_label = x_label
    fig.yaxis.axis_label = y_label
    fig.toolbar.logo = None
    fig.add_tools(CrosshairTool(line_alpha=0.4))
    return fig


def _legend_above(fig):
    """Move the figure's legend above the plot, in one row, with click-to-hide entries."""
    items = list(fig.legend[0].items)
    fig.center = [c for c in fig.center if not isinstance(c, Legend)]
    leg = Legend(
        items=items,
        orientation="horizontal",
        click_policy="hide",
        label_text_font_size="9pt",
        spacing=8,
        padding=2,
        margin=0,
    )
    fig.add_layout(leg, "above")


class Figures:
    """Bokeh figures: transmissibilities against r (or f); the step response; the (Φ, U) plane.

    Examples
    --------
    >>> len(Figures().plane.renderers)
    3
    """

    def __init__(self):
        self.freq_src = ColumnDataSource(
            {"x": [], **{k: [] for k, _ in CURVES}, **{k + "_db": [] for k, _ in CURVES}}
        )
        self.step_src = ColumnDataSource({"x": [], **{k: [] for k, _ in STEPS}})
        self.line_src = ColumnDataSource({"Phi": [], "U": []})
        self.front_src = ColumnDataSource({"Phi": [], "U": []})
        self.point_src = ColumnDataSource({"Phi": [], "U": []})
        self.freq = _figure(
            "Transmissibilities",
            X_LABEL[None][0],
            "magnitude (–)",
            x_axis_type="log",
            y_axis_type="log",
        )
        self.freq_db = _figure(
            "Transmissibilities (dB)",
            X_LABEL[None][0],
            "magnitude (dB, 20 log₁₀)",
            x_axis_type="log",
            visible=False,
        )
        for fig, suffix in ((self.freq, ""), (self.freq_db, "_db")):
            lines = [
                fig.line(
                    "x",
                    k + suffix,
                    source=self.freq_src,
                    legend_label=label,
                    color=color,
                    line_width=2,
                )
                for (k, label), color in zip(CURVES, Category10_4)
            ]
            unit = " dB" if suffix else ""
            fig.add_tools(
                HoverTool(
                    renderers=lines[:1],
                    mode="vline",
                    tooltips=[("x", "@x{0.000}")]
                    + [(label, f"@{{{k}{suffix}}}{{0.000}}{unit}") for k, label in CURVES],
                )
            )
            _legend_above(fig)
        self.step = _figure("Unit road step", X_LABEL[None][1], "response (–)")
        lines = [
            self.step.line(
                "x", k, source=self.step_src, legend_label=label, color=color, line_width=2
            )
            for (k, label), color in zip(STEPS, Category10_4)
        ]
        self.step.add_tools(
            HoverTool(
                renderers=lines[:1],
                mode="vline",
                tooltips=[("t", "@x{0.000}")] + [(lab, f"@{k}{{0.000}}") for k, lab in STEPS],
            )
        )
        _legend_above(self.step)
        self.plane = _figure(
            "Ride: U against Φ (lower left is better)",
            "Φ, RMS wheel travel (–)",
            "U, RMS acceleration (–)",
            height=300,
        )
        line = self.plane.line(
            "Phi",
            "U",
            source=self.line_src,
            color="black",
            line_width=2,
            legend_label="line of minima",
        )
        front = self.plane.line(
            "Phi",
            "U",
            source=self.front_src,
            color="red",
            line_dash="dashed",
            line_width=2,
            legend_label="Pareto front",
        )
        point = self.plane.scatter(
            "Phi",
            "U",
            source=self.point_src,
            size=13,
            color="royalblue",
            marker="diamond",
            legend_label="this design",
        )
        self.plane.add_tools(
            HoverTool(
                renderers=[line, front, point],
                tooltips=[("Φ", "@Phi{0.0000}"), ("U", "@U{0.0000}")],
            )
        )
        _legend_above(self.plane)

    def set_scale(self, scale: str):
        """Show the transmissibilities on log-log axes (``"log-log"``) or in dB (``"dB"``)."""
        self.freq.visible = scale == "log-log"
        self.freq_db.visible = scale == "dB"

    def show(self, snap: Snapshot, omega_s: float | None = None):
        """Draw ``snap``; with ``omega_s`` (rad/s) the axes are in Hz and seconds."""
        if omega_s is None:
            fx, tx = snap.r, snap.t
            labels = X_LABEL[None]
        else:
            fx, tx = snap.r * omega_s / (2 * math.pi), snap.t / omega_s
            labels = X_LABEL["Hz"]
        for fig in (self.freq, self.freq_db):
            if fig.xaxis.axis_label != labels[0]:
                fig.xaxis.axis_label = labels[0]
        if self.step.xaxis.axis_label != labels[1]:
            self.step.xaxis.axis_label = labels[1]
        keep = np.asarray(fx) > 0  # log axes: r = 0 has no place
        curves = {k: _positive(snap.curves[k])[keep] for k, _ in CURVES}
        self.freq_src.data = {
            "x": np.asarray(fx)[keep],
            **curves,
            **{k + "_db": 20.0 * np.log10(v) for k, v in curves.items()},
        }
        self.step_src.data = {"x": tx, **{k: _finite(snap.step[k]) for k, _ in STEPS}}
        self.point_src.data = {"Phi": [snap.Phi], "U": [snap.U]}

    def show_references(self, refs):
        """Draw ``(line, front)`` from `References.get`, or clear them for ``None``."""
        empty = {"Phi": [], "U": []}
        line, front = refs if refs is not None else (empty, empty)
        self.line_src.data = dict(line)
        self.front_src.data = dict(front)


def _finite(y):
    return np.where(np.isfinite(y), y, np.nan)


def _positive(y):
    y = np.asarray(y, dtype=float)
    return np.where(np.isfinite(y) & (y > 0), y, np.nan)
