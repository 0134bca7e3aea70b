"""The explorer's controls: eps sliders (log scale for eps2 - 1 and eps4), car and hardware inputs."""

from __future__ import annotations

import math

import panel as pn

from ...model import QuarterCar
from ._model import fields_of

CAR_FIELDS = (
    ("m_s", "m_s, sprung mass (kg)"),
    ("m_u", "m_u, unsprung mass (kg)"),
    ("k_t", "k_t, tyre stiffness (N/m)"),
    ("A_0", "A_0, effective area (m²)"),
    ("alpha", "α = dA_e/dh (m)"),
    ("v", "v = dV_1/dh (m²)"),
    ("V_10", "V_10, spring volume (m³)"),
)
"""`QuarterCar` keyword fields shown in the physical mode, with their labels and units."""


def _slider(name, start, end, value):
    return pn.widgets.FloatSlider(
        label=name, start=start, end=end, step=0.001, value=value, sizing_mode="stretch_width"
    )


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
        self.eps1 = _slider("ε1 = m_u / m_s", 0.02, 0.5, e["eps1"])
        self.eps3 = _slider("ε3 = k_s / k_t", 0.02, 1.0, e["eps3"])
        self.eps2 = _slider(
            "log₁₀(ε2 − 1), ε2 = k_s / k_sv (value below)", -2.0, 1.5, math.log10(e["eps2"] - 1)
        )
        self.eps4 = _slider(
            "log₁₀ ε4, ε4 = ω_s T ε2 (value below)", -2.0, 2.0, math.log10(e["eps4"])
        )
        self.mode = pn.widgets.RadioButtonGroup(
            options=["dimensionless", "physical"], value="dimensionless"
        )
        car = QuarterCar.paper_table1()
        spring = {"A_0": 0.01667, "alpha": -0.1138, "v": 0.01686, "V_10": 0.00292}
        defaults = {"m_s": float(car.m_s), "m_u": float(car.m_u), "k_t": float(car.k_t), **spring}
        self.car = {
            k: pn.widgets.FloatInput(label=label, value=defaults[k], width=150)
            for k, label in CAR_FIELDS
        }
        self.V_20 = _slider("log₁₀(V_20 / litre), reservoir volume", -0.5, 2.0, math.log10(12.0))
        self.C = _slider(
            "log₁₀(C / (m³/(s·Pa))), ISO 6358 conductance", -10.0, -6.5, math.log10(5e-9)
        )
        self.to_line = pn.widgets.Button(label="to the line of minima")
        self.to_p2 = pn.widgets.Button(label="point 2: equal U, least Φ")
        self.to_p3 = pn.widgets.Button(label="point 3: equal Φ, least U")
        self.physical_box = pn.Column(
            pn.pane.HTML("<b>Car</b> (<code>QuarterCar</code> fields) <b>and hardware</b>"),
            pn.GridBox(*self.car.values(), ncols=2),
            self.V_20,
            self.C,
            visible=False,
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

    def car_fields(self) -> dict[str, float]:
        """The car inputs as `QuarterCar` keyword arguments (SI units)."""
        return {k: float(w.value) for k, w in self.car.items()}

    def hardware_values(self) -> tuple[float, float]:
        """(V_20 in m³, C in m³/(s Pa)) from the hardware sliders."""
        return 10.0**self.V_20.value / 1e3, 10.0**self.C.value

    def show_hardware(self, V_20, C):
        """Move the hardware sliders to V_20 (m³) and C (m³/(s Pa))."""
        for w, v in ((self.V_20, math.log10(V_20 * 1e3)), (self.C, math.log10(C))):
            w.start, w.end = min(w.start, v), max(w.end, v)
            w.value = v

    def sidebar(self, *extra):
        """The controls in one column, followed by ``extra`` panes."""
        return pn.Column(
            pn.pane.HTML("<h2>jaxsusp explorer</h2>Air suspension, docs/model.md §3-§6"),
            self.mode,
            self.eps1,
            self.eps3,
            self.eps2,
            self.eps4,
            self.physical_box,
            pn.Row(self.to_line),
            pn.Row(self.to_p2, self.to_p3),
            *extra,
            width=380,
        )
