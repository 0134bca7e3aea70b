"""Figs. 12-14: ride and handling together (docs/model.md §6 and §10).

The crossing of the two lines of minima (the ride-and-handling optimum), its
locus against eps3, and the step responses of the optimum and its alternatives.
"""

from __future__ import annotations

import numpy as np

from ... import optimise
from ...model import step_response, transmissibility
from .. import plots
from ._studies import RIDE, Studies, T
from ._studies import R as R_GRID


def fig12a(s: Studies):
    """Ride and handling lines of minima in (eps2, eps4) and their crossing."""
    # From eps2 = 1.01, so that the crossing near 1.08 lies inside the drawn lines.
    e2 = np.geomspace(1.01, 20.0, s.n)
    lines = {
        crit: s.get(
            ("line12", crit), lambda c=crit: optimise.minima_line(RIDE["eps1"], RIDE["eps3"], e2, c)
        )
        for crit in ("ride", "handling")
    }
    return plots.ride_handling_crossing(
        lines["ride"],
        lines["handling"],
        s.optimum(),
        title="Fig. 12a: ride and handling lines of minima and their crossing, $\\varepsilon_1$ = 0.15, $\\varepsilon_3$ = 0.2",
    )


def fig12a_tau(s: Studies):
    """tau(r) and u(r) at the ride-and-handling optimum and its alternatives."""
    return plots.transmissibility_panels(
        R_GRID,
        {k: transmissibility(d, R_GRID) for k, d in s.optimum_points().items()},
        ("tau", "u"),
        title="Fig. 12a': $\\tau(r)$ and $u(r)$ at the ride-and-handling optimum (1) and its alternatives",
    )


def fig12b(s: Studies):
    """The locus of the ride-and-handling optimum against eps3."""
    e3 = np.array([0.1, 0.2, 0.3, 0.4])
    loc = s.get("locus", lambda: optimise.optimum_locus(RIDE["eps1"], e3, warn=False))
    return plots.optimum_locus_panels(
        e3,
        loc,
        title="Fig. 12b: locus of the ride-and-handling optimum against $\\varepsilon_3$, $\\varepsilon_1$ = 0.15",
    )


def _steps(s: Studies):
    return {k: step_response(d, T) for k, d in s.optimum_points().items()}


def fig13(s: Studies):
    """Unit-step z_s and holding force at the Fig. 12 points."""
    return plots.step_panels(
        T,
        _steps(s),
        ("z_s", "holding_force"),
        title="Fig. 13: unit-step (a) z_s/Z and (b) holding force, points of Fig. 12",
    )


def fig14(s: Studies):
    """Unit-step sprung-mass acceleration at the Fig. 12 points."""
    return plots.step_panels(
        T,
        _steps(s),
        ("acceleration",),
        title="Fig. 14: unit-step sprung-mass acceleration, points of Fig. 12",
    )
