"""Figs. 3-8: the ride study at eps1 = 0.15, eps3 = 0.2 (docs/model.md §6).

U against Phi, the line of minima and the Pareto front, the effect of eps1 and
eps3, and the paper's point 1 with its alternatives 2 and 3.
"""

from __future__ import annotations

from ...model import transmissibility
from .. import plots
from ._studies import (
    RIDE,
    RIDE_POINT1,
    Studies,
    fmt,
    parameter_lines,
    point_comparison,
    points_on_plane,
    three,
)
from ._studies import R as R_GRID


def _ride_line(s: Studies):
    return s.line(RIDE["eps1"], RIDE["eps3"], "ride")


def fig03(s: Studies):
    """U against Phi for constant eps2, with the ride line of minima."""
    return plots.criterion_vs_phi(
        s.grid("ride"),
        line=_ride_line(s),
        title="Fig. 3: $U$ against $\\Phi$, curves of constant $\\varepsilon_2$ over $\\varepsilon_4$, $\\varepsilon_1$ = 0.15, $\\varepsilon_3$ = 0.2, $r$ in [0, 20]",
    )


def fig04a(s: Studies):
    """The ride line of minima and Pareto front in the (Phi, U) plane."""
    return plots.criterion_vs_phi(
        s.grid("ride"),
        line=_ride_line(s),
        front=s.front("ride"),
        title="Fig. 4a: line of minima and Pareto front of $U(\\Phi)$, $\\varepsilon_1$ = 0.15, $\\varepsilon_3$ = 0.2",
    )


def fig04b(s: Studies):
    """eps4 against eps2 along the ride line of minima."""
    return plots.eps2_eps4_line(
        {"ride line of minima": _ride_line(s)},
        title="Fig. 4b: $\\varepsilon_4$ against $\\varepsilon_2$ along the ride line of minima, $\\varepsilon_1$ = 0.15, $\\varepsilon_3$ = 0.2",
    )


def fig05a(s: Studies):
    """Ride lines of minima for eps3 = 0.1, 0.2, 0.4, 0.8."""
    return plots.parameter_effect(
        parameter_lines(s, RIDE, "ride", "eps3", (0.1, 0.2, 0.4, 0.8)),
        criterion="ride",
        parameter=r"\varepsilon_3",
        title="Fig. 5a: ride lines of minima for several $\\varepsilon_3$, $\\varepsilon_1$ = 0.15",
    )


def fig05b(s: Studies):
    """Ride lines of minima for eps1 = 0.1, 0.15, 0.2, 0.3."""
    return plots.parameter_effect(
        parameter_lines(s, RIDE, "ride", "eps1", (0.1, 0.15, 0.2, 0.3)),
        criterion="ride",
        parameter=r"\varepsilon_1",
        title="Fig. 5b: ride lines of minima for several $\\varepsilon_1$, $\\varepsilon_3$ = 0.2",
    )


def _points(s: Studies):
    return three(s.alternatives(RIDE_POINT1, "ride"), "ride")


def fig06(s: Studies):
    """The paper's point 1 and its alternatives 2 (equal U) and 3 (equal Phi)."""
    return plots.criterion_vs_phi(
        s.grid("ride"),
        line=_ride_line(s),
        front=s.front("ride"),
        points=points_on_plane(_points(s), "ride"),
        title=f"Fig. 6: point 1 ({fmt(RIDE_POINT1)}) and its alternatives 2 (equal $U$) and 3 (equal $\\Phi$)",
    )


def fig07(s: Studies):
    """u(r) and eta(r) of the ride points 1-3."""
    tr = {k: transmissibility(d, R_GRID) for k, d in _points(s).items()}
    return plots.transmissibility_panels(
        R_GRID,
        tr,
        ("u", "eta"),
        title="Fig. 7: (a) $u(r)$ and (b) $\\eta(r)$ of the ride points 1-3",
    )


def fig08(s: Studies):
    """mu(r) and the unit-step response of the ride points 1-3."""
    return point_comparison(
        _points(s),
        "mu",
        "z_s",
        "Fig. 8: (a) $\\mu(r)$ and (b) unit-step response $z_s/Z$ of the ride points 1-3",
    )
