"""Optimisation of the air suspension: the studies that use the optimisers (docs/model.md §6, §8-§11).

In the (eps2, eps4) plane: lines of minima (`minima_line`), Pareto fronts of a
criterion against wheel travel (`pareto_front`), the paper's alternatives of an off-optimal design
(`alternatives`), the ride-and-handling optimum and its locus over eps3
(`ride_handling_optimum`, `optimum_locus`), the best conventional damper
(`conventional_optimum`) and the closed-form ride optimum over all frequencies
(`ride_eps4_limit`). Lines of minima take a few safeguarded secant steps on the
exact first derivative from a coarse grid; the 2-D problems a few Newton steps on
their KKT conditions on exact gradients, with their central differences as
Hessians. Each kernel is one small compiled program (``refine="optax"`` keeps the
first version's optax L-BFGS refinement, a larger program). Every refined point
carries a status: ``converged`` is True only for an interior point that satisfies its optimality conditions to
tolerance, and ``on_bound`` marks an optimum pressed against a bound; neither is
ever reported silently as an optimum.

Coordinates: the optimisers work in ``a = log(eps2 - 1)`` and ``b = log(eps4)``,
and the optimality condition of a line of minima is stated in log eps4:
``|d f / d log eps4| <= 1e-8 f``. Criteria are ``"ride"`` (U), ``"handling"``
(gamma), ``"travel"`` (Phi), or a callable ``f(design) -> scalar`` on one scalar
`Design`, which must be JAX traceable and differentiable (twice for
``refine="optax"`` lines; e.g. a road-comfort criterion).

The one-dimensional solver of the lines of minima, the conventional optimum and the
nonlinear orifice optimum is public as `minimise_1d` (safeguarded secant on the exact
first derivative, with its certificate); the Newton-KKT core of `design_hardware` is
`jaxsusp.optimise.newton_kkt`.

On a car in SI units: the orifice that minimises a road criterion (`comfort_optimum`)
and the reservoir and orifice for every load case of a car (`design_hardware`).
"""

from ._common import CON_TOL as CON_TOL
from ._common import CRITERIA as CRITERIA
from ._common import GRAD_TOL as GRAD_TOL
from ._secant import Minimum1D as Minimum1D
from ._secant import minimise_1d as minimise_1d
from .alternative_designs import Alternatives as Alternatives
from .alternative_designs import alternatives as alternatives
from .comfort import ComfortOptimum as ComfortOptimum
from .comfort import comfort_optimum as comfort_optimum
from .conventional import ConventionalOptimum as ConventionalOptimum
from .conventional import conventional_optimum as conventional_optimum
from .crossing import RideHandlingOptimum as RideHandlingOptimum
from .crossing import optimum_locus as optimum_locus
from .crossing import ride_handling_optimum as ride_handling_optimum
from .hardware_design import HardwareDesign as HardwareDesign
from .hardware_design import design_hardware as design_hardware
from .minima import MinimaLine as MinimaLine
from .minima import minima_line as minima_line
from .minima import ride_eps4_limit as ride_eps4_limit
from .orifice import OrificeOptimum as OrificeOptimum
from .orifice import optimum_orifice as optimum_orifice
from .pareto import ParetoFront as ParetoFront
from .pareto import pareto_front as pareto_front
