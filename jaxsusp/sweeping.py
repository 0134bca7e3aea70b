"""Compatibility alias: the code lives in `jaxsusp.sweeps`."""

from .sweeps import DEFAULT_CHUNK_SIZE as DEFAULT_CHUNK_SIZE
from .sweeps import EPS as EPS
from .sweeps import SweepResult as SweepResult
from .sweeps import SweepRun as SweepRun
from .sweeps import SweepSpec as SweepSpec
from .sweeps import load_spec as load_spec
from .sweeps import load_sweep as load_sweep
from .sweeps import parse_spec as parse_spec
from .sweeps import run_spec as run_spec
from .sweeps import sweep as sweep
