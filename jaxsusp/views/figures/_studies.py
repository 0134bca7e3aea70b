"""The studies the figures share: the paper's parameters and designs, and a lazy result cache."""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ... import optimise
from ...criteria import rms
from ...model import Design, QuarterCar, step_response, transmissibility
from ...sweeps import sweep

RIDE = dict(eps1=0.15, eps3=0.2)
"""The paper's ride study (eps1, eps3), docs/model.md §6."""
HANDLING = dict(eps1=0.2, eps3=0.15)
"""The paper's handling study (eps1, eps3)."""
RIDE_POINT1 = Design(0.15, 5.18, 0.2, 1.8)
"""The paper's off-optimal point 1 of its Table 3."""
HANDLING_POINT1 = Design(0.2, 3.0, 0.15, 1.0)
"""An off-optimal handling design (a reference design of docs/model.md §6)."""
R = np.linspace(0.0, 12.0, 1201)
"""Frequency ratios r = omega / omega_s (–) of the frequency-domain figures."""
T = np.linspace(0.0, 40.0, 801)
"""Dimensionless times omega_s t (–) of the step responses."""


class FigureSpec(NamedTuple):
    """One figure of the set: its file name, a line for ``index.md`` and how to draw it.

    Examples
    --------
    >>> FigureSpec("fig99_demo.png", "A demo.", lambda studies: None).name
    'fig99_demo.png'
    """

    name: str
    """File name, ``figNN_<what>.png``."""
    what: str
    """One line for ``index.md``."""
    draw: Callable
    """``draw(studies: Studies) -> matplotlib.figure.Figure``."""


def fmt(d: Design) -> str:
    """A design as ``ε1=..., ε2=..., ε3=..., ε4=...`` (3 significant digits)."""
    return ", ".join(
        f"$\\varepsilon_{i}$ = {float(getattr(d, f'eps{i}')):.3g}" for i in range(1, 5)
    )


def three(alt, criterion):
    """The paper's points 1-3 of an `Alternatives` result, labelled."""
    sym = "$U$" if criterion == "ride" else "$\\gamma$"
    return {
        "1: off-optimal": alt.design,
        f"2: equal {sym}, least $\\Phi$": alt.same_objective,
        f"3: equal $\\Phi$, least {sym}": alt.same_Phi,
    }


def points_on_plane(designs, criterion):
    """Label number -> (Phi, U or gamma) of each design, for markers on the criterion plane."""
    out = {}
    for label, d in designs.items():
        c = rms(d)
        out[label.split(":")[0]] = (float(c.Phi), float(c.U if criterion == "ride" else c.gamma))
    return out


def parameter_lines(s, study, criterion, varied, values):
    """Lines of minima of ``criterion`` for each ``varied`` (``"eps1"`` or ``"eps3"``) value.

    The other of eps1, eps3 is held at ``study``'s value (`RIDE` or `HANDLING`).
    Returns ``{label: MinimaLine}`` for `plots.parameter_effect`.
    """
    fixed = dict(study)
    out = {}
    for v in values:
        fixed[varied] = v
        out[f"{v:g}"] = s.line(fixed["eps1"], fixed["eps3"], criterion)
    return out


def point_comparison(points, quantity, step_field, title):
    """One transmissibility and one unit-step response of the points 1-3, side by side."""
    from .. import plots

    return plots.three_point_comparison(
        R,
        {k: transmissibility(d, R) for k, d in points.items()},
        quantity,
        T,
        {k: step_response(d, T) for k, d in points.items()},
        step_field,
        title=title,
    )


class Studies:
    """Lazily computed shared results, each computed once on first use.

    Parameters
    ----------
    quick : bool
        Coarser grids and fewer nonlinear frequencies (for tests and a fast look).
    car : QuarterCar, optional
        The vehicle of Figs. 1-2; the paper's Table 1 car by default.
    """

    def __init__(self, quick: bool, car: QuarterCar | None = None):
        self.quick = quick
        self.car = QuarterCar.paper_table1() if car is None else car
        # The same sizes as the notebooks, so compiled programs are shared through the cache.
        self.n = 32
        self._cache = {}

    def get(self, key, fn):
        """The cached value of ``key``, computing ``fn()`` the first time."""
        if key not in self._cache:
            self._cache[key] = fn()
        return self._cache[key]

    def grid(self, study):
        """The (eps2, eps4) sweep of the ride or handling study."""
        p = RIDE if study == "ride" else HANDLING
        n2, n4 = (12, 96) if self.quick else (16, 192)
        axes = {"eps2": np.geomspace(1.05, 20.0, n2), "eps4": np.geomspace(0.02, 20.0, n4)}
        return self.get(("grid", study), lambda: sweep(axes, dict(p), progress=False))

    def line(self, e1, e3, criterion):
        """The line of minima of ``criterion`` at (eps1, eps3) over 32 values of eps2."""
        e2 = np.geomspace(1.05, 20.0, self.n)
        return self.get(
            ("line", e1, e3, criterion), lambda: optimise.minima_line(e1, e3, e2, criterion)
        )

    def front(self, study):
        """The 32-point Pareto front of the ride or handling study."""
        p = RIDE if study == "ride" else HANDLING
        return self.get(
            ("front", study), lambda: optimise.pareto_front(p["eps1"], p["eps3"], study, n=32)
        )

    def alternatives(self, point, criterion):
        """The alternatives 2 and 3 of ``point``."""
        return self.get(("alt", criterion), lambda: optimise.alternatives(point, criterion))

    def optimum(self):
        """The ride-and-handling optimum of the ride study."""
        return self.get(
            "optimum", lambda: optimise.ride_handling_optimum(RIDE["eps1"], RIDE["eps3"])
        )

    def optimum_points(self):
        """Point 1: the ride-and-handling optimum; 2 and 3: least gamma and least U at its Phi."""

        def compute():
            opt = self.optimum()
            p1 = Design(RIDE["eps1"], float(opt.eps2), RIDE["eps3"], float(opt.eps4))
            return {
                "1: ride-and-handling optimum": p1,
                "2: least $\\gamma$ at equal $\\Phi$": optimise.alternatives(
                    p1, "handling"
                ).same_Phi,
                "3: least $U$ at equal $\\Phi$": optimise.alternatives(p1, "ride").same_Phi,
            }

        return self.get("opt_points", compute)
