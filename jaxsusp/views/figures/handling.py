"""Figs. 9-11: the handling study at eps1 = 0.2, eps3 = 0.15 (docs/model.md §6).

gamma against Phi with the line of minima and the Pareto front, a handling
point 1 with its alternatives, and the effect of eps1 and eps3.
"""

from __future__ import annotations

from .. import plots
from ._studies import (
    HANDLING,
    HANDLING_POINT1,
    Studies,
    fmt,
    parameter_lines,
    point_comparison,
    points_on_plane,
    three,
)


def _handling_line(s: Studies):
    return s.line(HANDLING["eps1"], HANDLING["eps3"], "handling")


def _points(s: Studies):
    return three(s.alternatives(HANDLING_POINT1, "handling"), "handling")


def fig09a(s: Studies):
    """gamma against Phi with the handling line of minima and Pareto front."""
    return plots.criterion_vs_phi(
        s.grid("handling"),
        criterion="handling",
        line=_handling_line(s),
        front=s.front("handling"),
        title="Fig. 9a: $\\gamma$ against $\\Phi$ with the handling line of minima and Pareto front, $\\varepsilon_1$ = 0.2, $\\varepsilon_3$ = 0.15",
    )


def fig09b(s: Studies):
    """A handling point 1 and its alternatives 2 and 3."""
    return plots.criterion_vs_phi(
        s.grid("handling"),
        criterion="handling",
        line=_handling_line(s),
        points=points_on_plane(_points(s), "handling"),
        title=f"Fig. 9b: handling point 1 ({fmt(HANDLING_POINT1)}) and its alternatives 2 and 3",
    )


def fig10a(s: Studies):
    """Handling lines of minima for eps3 = 0.1, 0.15, 0.3, 0.6."""
    return plots.parameter_effect(
        parameter_lines(s, HANDLING, "handling", "eps3", (0.1, 0.15, 0.3, 0.6)),
        criterion="handling",
        parameter=r"\varepsilon_3",
        title="Fig. 10a: handling lines of minima for several $\\varepsilon_3$, $\\varepsilon_1$ = 0.2",
    )


def fig10b(s: Studies):
    """Handling lines of minima for eps1 = 0.1, 0.15, 0.2, 0.3."""
    return plots.parameter_effect(
        parameter_lines(s, HANDLING, "handling", "eps1", (0.1, 0.15, 0.2, 0.3)),
        criterion="handling",
        parameter=r"\varepsilon_1",
        title="Fig. 10b: handling lines of minima for several $\\varepsilon_1$, $\\varepsilon_3$ = 0.15",
    )


def fig11(s: Studies):
    """eta(r) and the unit-step holding force of the handling points 1-3."""
    return point_comparison(
        _points(s),
        "eta",
        "holding_force",
        "Fig. 11: (a) $\\eta(r)$ and (b) unit-step holding force of the handling points 1-3",
    )
