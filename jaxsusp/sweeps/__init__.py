"""Sweeps: grids of designs (or nonlinear cases) evaluated in chunks, stored as ``.npz`` or Zarr.

`parse_spec`/`load_spec` read a spec (format: `SPEC_FORMAT`), `sweep` evaluates
one in memory, `run_spec` writes it with checkpoints and resume, in-process or
on a Dask cluster, and `load_sweep` reads it back (docs/model.md §6, §7).
"""

from ._kinds import AXIS_KINDS as AXIS_KINDS
from ._kinds import EPS as EPS
from ._kinds import MODELS as MODELS
from ._physical import PhysicalSweepResult as PhysicalSweepResult
from .runner import DEFAULT_CHUNK_SIZE as DEFAULT_CHUNK_SIZE
from .runner import NONLINEAR_CHUNK_SIZE as NONLINEAR_CHUNK_SIZE
from .runner import SweepRun as SweepRun
from .runner import run_spec as run_spec
from .runner import sweep as sweep
from .spec import SPEC_FORMAT as SPEC_FORMAT
from .spec import SweepSpec as SweepSpec
from .spec import load_spec as load_spec
from .spec import parse_spec as parse_spec
from .spec import spec_names as spec_names
from .spec import spec_path as spec_path
from .store import ResponseSweepResult as ResponseSweepResult
from .store import SweepResult as SweepResult
from .store import load_sweep as load_sweep
