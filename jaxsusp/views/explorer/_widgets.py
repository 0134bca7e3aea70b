"""The explorer's controls: eps sliders (log scale for eps2 - 1 and eps4), car and hardware inputs.

Every slider shows its value in its own unit, whatever scale it moves on: ε₂ and ε₄
themselves (not their logarithms), the reservoir in litres, the conductance in
m³/(s·Pa) and dm³/(s·bar). Notation is Unicode throughout (ε₁, ωₛ, Zₛ).
"""

from __future__ import annotations

import math

import panel as pn
from bokeh.models import CustomJSTickFormatter

from ._model import CAR_DEFAULTS, HARDWARE_DEFAULTS, ROAD_DEFAULTS, SPRING_LAW, fields_of

CAR_FIELDS = (
    ("m_s", "mₛ, sprung mass (kg)"),
    ("m_u", "mᵤ, unsprung mass (kg)"),
    ("k_t", "kₜ, tyre stiffness (N/m)"),
    ("h_0", "h₀, trim height (m)"),
    ("A_0", "A₀, effective area (m²)"),
    ("alpha", "α = dAₑ/dh (m)"),
    ("v", "v = dV₁/dh (m²)"),
    ("V_10", "V₁₀, spring volume (m³)"),
)
"""`QuarterCar` keyword fields shown in the physical mode, with their labels and units."""

DISABLED = {"opacity": "0.4", "filter": "grayscale(1)"}
"""How a disabled control looks: faded and grey, so it reads as not in use."""

_FORMAT = {
    "plain": "return tick.toPrecision(6);",
    "eps2": "return (1 + Math.pow(10, tick)).toPrecision(6);",
    "eps4": "return Math.pow(10, tick).toPrecision(6);",
    "litre": "return Math.pow(10, tick).toPrecision(4) + ' L';",
    "C": (
        "const c = Math.pow(10, tick);"
        "const [m, e] = c.toExponential(2).split('e');"
        "const sup = {'-': '⁻', '0': '⁰', '1': '¹', '2': '²', '3': '³', '4': '⁴', '5': '⁵',"
        " '6': '⁶', '7': '⁷', '8': '⁸', '9': '⁹'};"
        "const p = String(Number(e)).split('').map(ch => sup[ch]).join('');"
        "return m + '×10' + p + ' m³/(s·Pa) = ' + (c * 1e8).toPrecision(3) + ' dm³/(s·bar)';"
    ),
    "speed": "return tick.toFixed(1) + ' m/s (' + (3.6 * tick).toFixed(0) + ' km/h)';",
}
"""JavaScript that turns a slider's position into the value it stands for, in its unit."""


def _slider(name, start, end, value, fmt="plain", step=1e-4):
    return pn.widgets.FloatSlider(
        label=name,
        start=start,
        end=end,
        step=step,
        value=value,
        format=CustomJSTickFormatter(code=_FORMAT[fmt]),
        sizing_mode="stretch_width",
    )


def set_disabled(widget, disabled: bool):
    """Disable (or enable) ``widget`` and make it look so."""
    widget.disabled = disabled
    widget.styles = DISABLED if disabled else {}


class Controls:
    """Every input widget of the explorer, and conversions between sliders and designs.

    Examples
    --------
    >>> from jaxsusp.views.explorer._model import DEFAULT
    >>> Controls(DEFAULT).eps_values()
    {'eps1': 0.15, 'eps2': 5.18, 'eps3': 0.2, 'eps4': 1.8}
    """

    def __init__(self, design):
        e = fields_of(design)
        self.eps1 = _slider("ε₁ = mᵤ/mₛ, mass ratio", 0.02, 0.5, e["eps1"])
        self.eps3 = _slider("ε₃ = kₛ/kₜ, stiffness ratio", 0.02, 1.0, e["eps3"])
        self.eps2 = _slider(
            "ε₂ = kₛ/kₛᵥ, reservoir (log scale)", -2.0, 1.5, math.log10(e["eps2"] - 1), "eps2"
        )
        self.eps4 = _slider(
            "ε₄ = ωₛTε₂, orifice (log scale)", -2.0, 2.0, math.log10(e["eps4"]), "eps4"
        )
        self.mode = pn.widgets.RadioButtonGroup(
            options=["dimensionless", "physical"], value="dimensionless", color="primary"
        )
        self.car = {
            k: pn.widgets.FloatInput(label=label, value=CAR_DEFAULTS[k], width=140)
            for k, label in CAR_FIELDS
        }
        self.V_20 = _slider(
            "V₂₀, reservoir volume",
            -0.5,
            2.0,
            math.log10(HARDWARE_DEFAULTS["V_20"] * 1e3),
            "litre",
        )
        self.C = _slider(
            "C, orifice",
            -10.0,
            -6.5,
            math.log10(HARDWARE_DEFAULTS["C"]),
            "C",
        )
        self.road = pn.widgets.Select(
            label="ISO 8608 road class", options=list("ABCDEFGH"), value=ROAD_DEFAULTS["road"]
        )
        self.speed = _slider("speed", 2.0, 50.0, ROAD_DEFAULTS["speed"], "speed", step=0.5)
        self.upload = pn.widgets.FileInput(accept=".csv", multiple=False)
        self.linear_spring = pn.widgets.Button(
            label="back to the linear spring laws", visible=False, color="light"
        )
        self.spring_label = pn.pane.HTML(
            "Spring: the linear laws (A₀, α, v, V₁₀ below).", sizing_mode="stretch_width"
        )
        self.to_line = pn.widgets.Button(label="to the line of minima", sizing_mode="stretch_width")
        self.to_p2 = pn.widgets.Button(
            label="to point 2: equal U, least Φ", sizing_mode="stretch_width"
        )
        self.to_p3 = pn.widgets.Button(
            label="to point 3: equal Φ, least U", sizing_mode="stretch_width"
        )
        self.physical_box = pn.Column(
            pn.pane.HTML("<b>Car</b> (<code>QuarterCar</code> fields) <b>and hardware</b>"),
            pn.GridBox(*self.car.values(), ncols=2),
            self.V_20,
            self.C,
            self.spring_label,
            pn.pane.HTML(
                "<small>Upload a spring as CSV: a table (height m, area m², volume m³) "
                "or a datasheet (height, volume, and one force column in N per gauge "
                "pressure, headed by the pressure: F@3 bar, F@300 kPa; Pa unless a unit "
                "is named), as a sweep spec's spring_table or datasheet file.</small>"
            ),
            self.upload,
            self.linear_spring,
            pn.pane.HTML("<b>Road</b> for the physical equivalents"),
            self.road,
            self.speed,
            visible=False,
            sizing_mode="stretch_width",
        )

    def eps_values(self) -> dict[str, float]:
        """The design the eps sliders show (6 significant digits)."""
        return {
            "eps1": float(f"{self.eps1.value:.6g}"),
            "eps2": float(f"{1.0 + 10.0**self.eps2.value:.6g}"),
            "eps3": float(f"{self.eps3.value:.6g}"),
            "eps4": float(f"{10.0**self.eps4.value:.6g}"),
        }

    def show_design(self, design):
        """Move the eps sliders to ``design``, widening a range only where it lies outside.

        Only what changed is set: each property set is a message to the browser, and a
        range or title change makes it lay the page out again.
        """
        e = fields_of(design)
        for w, v in (
            (self.eps1, e["eps1"]),
            (self.eps3, e["eps3"]),
            (self.eps2, math.log10(e["eps2"] - 1.0)),
            (self.eps4, math.log10(e["eps4"])),
        ):
            if v < w.start:
                w.start = v
            if v > w.end:
                w.end = v
            if abs(w.value - v) > 1e-12:
                w.value = v

    def set_eps_disabled(self, disabled: bool):
        """Disable the eps sliders (physical mode: the car sets them) and show it."""
        for w in (self.eps1, self.eps2, self.eps3, self.eps4):
            set_disabled(w, disabled)

    def set_spring(self, name: str | None, slips=()):
        """Show which spring the car has: the linear laws, or the uploaded file ``name``
        with the unit slips its reader warned about (``slips``, messages)."""
        for k in SPRING_LAW:
            set_disabled(self.car[k], name is not None)
        self.linear_spring.visible = name is not None
        self.spring_label.object = (
            "Spring: the linear laws (A₀, α, v, V₁₀ below)."
            if name is None
            else f"Spring: <b>uploaded, {_escape(name)}</b> (the URL marks it custom; "
            "upload it again to reopen this link)."
            + "".join(f'<br><b style="color:#b35900">Check: {_escape(m)}</b>' for m in slips)
        )

    def car_fields(self) -> dict[str, float]:
        """The car inputs over `CAR_DEFAULTS`, as `QuarterCar` keyword arguments (SI units)."""
        return {**CAR_DEFAULTS, **{k: float(w.value) for k, w in self.car.items()}}

    def show_car(self, fields):
        """Set the car inputs to ``fields`` (a mapping of `CAR_FIELDS` names)."""
        for k, w in self.car.items():
            if k in fields and float(w.value) != float(fields[k]):
                w.value = float(fields[k])

    def hardware_values(self) -> tuple[float, float]:
        """(V_20 in m³, C in m³/(s Pa)) from the hardware sliders."""
        return 10.0**self.V_20.value / 1e3, 10.0**self.C.value

    def show_hardware(self, V_20, C):
        """Move the hardware sliders to V_20 (m³) and C (m³/(s Pa))."""
        for w, v in ((self.V_20, math.log10(V_20 * 1e3)), (self.C, math.log10(C))):
            w.start, w.end = min(w.start, v), max(w.end, v)
            if abs(w.value - v) > 1e-12:
                w.value = v

    def sidebar(self, *extra):
        """The controls in one column, followed by ``extra`` panes."""
        return pn.Column(
            self.mode,
            self.eps1,
            self.eps3,
            self.eps2,
            self.eps4,
            self.physical_box,
            self.to_line,
            self.to_p2,
            self.to_p3,
            *extra,
            sizing_mode="stretch_width",
        )


def _escape(text):
    import html

    return html.escape(str(text))
