"""Studies over many designs: sweeps and their stores, the paper's optimisation (lines of
minima, Pareto fronts, alternatives, the ride-handling optimum) and the comfort optimum
on random roads (docs/model.md §6, §9, §10)."""

from ..sweeps import DEFAULT_CHUNK_SIZE as DEFAULT_CHUNK_SIZE
from ..sweeps import NONLINEAR_CHUNK_SIZE as NONLINEAR_CHUNK_SIZE
from ..sweeps import SPEC_FORMAT as SPEC_FORMAT
from ..sweeps import PhysicalSweepResult as PhysicalSweepResult
from ..sweeps import ResponseSweepResult as ResponseSweepResult
from ..sweeps import SweepResult as SweepResult
from ..sweeps import SweepRun as SweepRun
from ..sweeps import SweepSpec as SweepSpec
from ..sweeps import load_spec as load_spec
from ..sweeps import load_sweep as load_sweep
from ..sweeps import parse_spec as parse_spec
from ..sweeps import run_spec as run_spec
from ..sweeps import spec_names as spec_names
from ..sweeps import spec_path as spec_path
from ..sweeps import sweep as sweep
from .comfort import ComfortOptimum as ComfortOptimum
from .comfort import comfort_optimum as comfort_optimum
from .hardware_design import HardwareDesign as HardwareDesign
from .hardware_design import design_hardware as design_hardware
from .optimise import Alternatives as Alternatives
from .optimise import ConventionalOptimum as ConventionalOptimum
from .optimise import MinimaLine as MinimaLine
from .optimise import ParetoFront as ParetoFront
from .optimise import RideHandlingOptimum as RideHandlingOptimum
from .optimise import alternatives as alternatives
from .optimise import conventional_optimum as conventional_optimum
from .optimise import minima_line as minima_line
from .optimise import optimum_locus as optimum_locus
from .optimise import pareto_front as pareto_front
from .optimise import ride_handling_optimum as ride_handling_optimum
