"""Sweeps and their stores (docs/model.md §6, §7); the optimisation studies live in
`jaxsusp.optimise`."""

from .sweeps import DEFAULT_CHUNK_SIZE as DEFAULT_CHUNK_SIZE
from .sweeps import NONLINEAR_CHUNK_SIZE as NONLINEAR_CHUNK_SIZE
from .sweeps import SPEC_FORMAT as SPEC_FORMAT
from .sweeps import PhysicalSweepResult as PhysicalSweepResult
from .sweeps import ResponseSweepResult as ResponseSweepResult
from .sweeps import SweepResult as SweepResult
from .sweeps import SweepRun as SweepRun
from .sweeps import SweepSpec as SweepSpec
from .sweeps import load_spec as load_spec
from .sweeps import load_sweep as load_sweep
from .sweeps import parse_spec as parse_spec
from .sweeps import run_spec as run_spec
from .sweeps import spec_names as spec_names
from .sweeps import spec_path as spec_path
from .sweeps import sweep as sweep
