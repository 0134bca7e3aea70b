"""jaxsusp: design-space explorer for passive air suspensions, in JAX (float64)."""

import os as _os
from importlib import metadata as _metadata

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
    # jaxlib 0.10.0 to 0.11.1 run batched LAPACK kernels (LU, eig) with ParallelBatchMap
    # on the XLA intra-op pool and block the calling pool thread until the split is
    # done; two such kernels in one program can take every pool thread and wait
    # forever. jaxlib 0.11.2 no longer parallelises them (jax-ml/jax#36927).
    import warnings
    from importlib.metadata import PackageNotFoundError, version

    try:
        jaxlib_version = version("jaxlib")
    except PackageNotFoundError:
        return
    release = tuple(int(p) if p.isdigit() else 0 for p in jaxlib_version.split(".")[:3])
    if (0, 10) <= release < (0, 11, 2):
        warnings.warn(
            f"jaxlib {jaxlib_version} can deadlock on batched linear algebra on the CPU; "
            "install a jaxlib without the deadlock: pip install 'jax>=0.11.2' 'jaxlib>=0.11.2' "
            "(Python >= 3.12), or 'jax==0.9.2' 'jaxlib==0.9.2' (Python 3.11)",
            RuntimeWarning,
            stacklevel=3,
        )


_warn_if_deadlocking_jaxlib()

from . import criteria as criteria
from . import model as model
from . import optimise as optimise
from ._deprecate import deprecated_attributes as _deprecated_attributes
from ._jit import enable_compilation_cache as enable_compilation_cache
from ._status import Status as Status
from .criteria.integrals import RMS as RMS
from .criteria.integrals import SquaredIntegrals as SquaredIntegrals
from .criteria.integrals import rms as rms
from .criteria.integrals import squared_integrals as squared_integrals
from .model.car import QuarterCar as QuarterCar
from .model.design import ConventionalDesign as ConventionalDesign
from .model.design import Design as Design
from .model.poles import LimitFrequencies as LimitFrequencies
from .model.poles import limit_frequencies as limit_frequencies
from .model.poles import natural_frequencies as natural_frequencies
from .model.sizing import HardwareSizing as HardwareSizing
from .model.sizing import ImplausibleHardwareWarning as ImplausibleHardwareWarning
from .model.sizing import conductance as conductance
from .model.sizing import hardware as hardware  # deprecated: size_hardware
from .model.sizing import orifice_resistance as orifice_resistance
from .model.sizing import physical_designs as physical_designs
from .model.sizing import size_hardware as size_hardware
from .model.spring import AirSpring as AirSpring
from .model.spring import ImplausibleSpringWarning as ImplausibleSpringWarning
from .model.step import StepResponse as StepResponse
from .model.step import step_response as step_response
from .model.transfer import Transmissibility as Transmissibility
from .model.transfer import transmissibility as transmissibility
from .optimise import Alternatives as Alternatives
from .optimise import ConventionalOptimum as ConventionalOptimum
from .optimise import HardwareDesign as HardwareDesign
from .optimise import MinimaLine as MinimaLine
from .optimise import ParetoFront as ParetoFront
from .optimise import RideHandlingOptimum as RideHandlingOptimum
from .optimise import alternatives as alternatives
from .optimise import conventional_optimum as conventional_optimum
from .optimise import design_hardware as design_hardware
from .optimise import minima_line as minima_line
from .optimise import optimum_locus as optimum_locus
from .optimise import pareto_front as pareto_front
from .optimise import ride_handling_optimum as ride_handling_optimum
from .sweeps import PhysicalSweepResult as PhysicalSweepResult
from .sweeps import SweepResult as SweepResult
from .sweeps import SweepSpec as SweepSpec
from .sweeps import load_spec as load_spec
from .sweeps import load_sweep as load_sweep
from .sweeps import parse_spec as parse_spec
from .sweeps import run_spec as run_spec
from .sweeps import sweep as sweep

try:
    __version__ = _metadata.version("jaxsusp")
    """The installed distribution's version (pyproject.toml is its one source)."""
except _metadata.PackageNotFoundError:  # a source tree that was never installed
    __version__ = "0+unknown"

_LAZY = ("nonlinear", "views")
"""Subpackages that import diffrax, matplotlib or Panel: loaded on first use
(``jaxsusp.views.plots``, ``jaxsusp.nonlinear``), not at import."""

_DEPRECATED = {"Hardware": (lambda: HardwareSizing, "jaxsusp.HardwareSizing")}
_deprecated_getattr = _deprecated_attributes(__name__, _DEPRECATED)


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return importlib.import_module(f".{name}", __name__)
    return _deprecated_getattr(name)


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
