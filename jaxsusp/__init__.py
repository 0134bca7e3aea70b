"""jaxsusp: design-space explorer for passive air suspensions, in JAX (float64)."""

import os as _os

# XLA's C++ logs a line each time a compiled program loads from the on-disk cache
# ("pjrt_executable.cc:642] Assume version compatibility"); quiet them unless the user
# chose a level. jax sets TF_CPP_MIN_LOG_LEVEL=1 itself when it is unset, and child
# processes inherit that, so "1" counts as jax's default, not a choice (0 or
# JAX_LOGGING_LEVEL shows the warnings). The variable works only if set before jaxlib
# loads; when jax was imported first, jax's public jax_logging_level sets the C++ level
# (and jax's loggers) instead.
_USER_LOG_LEVEL = (
    "JAX_LOGGING_LEVEL" in _os.environ or _os.environ.get("TF_CPP_MIN_LOG_LEVEL", "1") != "1"
)
if not _USER_LOG_LEVEL:
    _os.environ["TF_CPP_MIN_LOG_LEVEL"] = "3"

import jax as _jax  # noqa: E402

_jax.config.update("jax_enable_x64", True)
if not _USER_LOG_LEVEL and _jax.config.jax_logging_level in (None, "NOTSET"):
    _jax.config.update("jax_logging_level", "ERROR")


def _warn_if_deadlocking_jaxlib() -> None:
    # jaxlib 0.10.x runs batched LAPACK kernels (LU, eig) with ParallelBatchMap on the
    # XLA intra-op pool and blocks the calling pool thread until the split is done; two
    # such kernels in one program can take every pool thread and wait forever.
    import warnings

    import jaxlib

    major_minor = tuple(int(p) for p in jaxlib.__version__.split(".")[:2])
    if major_minor >= (0, 10):
        warnings.warn(
            f"jaxlib {jaxlib.__version__} can deadlock on batched linear algebra on the CPU "
            "(jaxsusp is tested with 0.9.2: pip install 'jax==0.9.2' 'jaxlib==0.9.2')",
            RuntimeWarning,
            stacklevel=3,
        )


_warn_if_deadlocking_jaxlib()

from . import integrals as integrals  # compatibility aliases of 0.1.0's flat modules
from . import linear as linear
from . import optimise as optimise
from . import params as params
from . import road as road
from . import sweeping as sweeping
from ._cache import enable_compilation_cache as enable_compilation_cache
from ._status import Status as Status
from .criteria.rms import RMS as RMS
from .criteria.rms import SquaredIntegrals as SquaredIntegrals
from .criteria.rms import rms as rms
from .criteria.rms import squared_integrals as squared_integrals
from .model.car import QuarterCar as QuarterCar
from .model.design import ConventionalDesign as ConventionalDesign
from .model.design import Design as Design
from .model.hardware import Hardware as Hardware
from .model.hardware import ImplausibleHardwareWarning as ImplausibleHardwareWarning
from .model.hardware import conductance as conductance
from .model.hardware import hardware as hardware
from .model.hardware import orifice_resistance as orifice_resistance
from .model.hardware import physical_designs as physical_designs
from .model.poles import LimitFrequencies as LimitFrequencies
from .model.poles import limit_frequencies as limit_frequencies
from .model.poles import natural_frequencies as natural_frequencies
from .model.spring import AirSpring as AirSpring
from .model.spring import ImplausibleSpringWarning as ImplausibleSpringWarning
from .model.step import StepResponse as StepResponse
from .model.step import step_response as step_response
from .model.transfer import Transmissibility as Transmissibility
from .model.transfer import transmissibility as transmissibility
from .studies.hardware_design import HardwareDesign as HardwareDesign
from .studies.hardware_design import design_hardware as design_hardware
from .studies.optimise import Alternatives as Alternatives
from .studies.optimise import ConventionalOptimum as ConventionalOptimum
from .studies.optimise import MinimaLine as MinimaLine
from .studies.optimise import ParetoFront as ParetoFront
from .studies.optimise import RideHandlingOptimum as RideHandlingOptimum
from .studies.optimise import alternatives as alternatives
from .studies.optimise import conventional_optimum as conventional_optimum
from .studies.optimise import minima_line as minima_line
from .studies.optimise import optimum_locus as optimum_locus
from .studies.optimise import pareto_front as pareto_front
from .studies.optimise import ride_handling_optimum as ride_handling_optimum
from .sweeps import PhysicalSweepResult as PhysicalSweepResult
from .sweeps import SweepResult as SweepResult
from .sweeps import SweepSpec as SweepSpec
from .sweeps import load_spec as load_spec
from .sweeps import load_sweep as load_sweep
from .sweeps import parse_spec as parse_spec
from .sweeps import run_spec as run_spec
from .sweeps import sweep as sweep

__version__ = "0.1.0"


_LAZY = ("plots", "figures", "explorer", "nonlinear")
"""Modules that import matplotlib, Panel or diffrax: loaded on first use (``jaxsusp.plots``),
not at import."""


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
