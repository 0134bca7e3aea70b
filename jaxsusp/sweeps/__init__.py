"""Sweeps: grids of designs (or nonlinear cases) evaluated in chunks, stored as ``.npz`` or Zarr.

`parse_spec`/`load_spec` read a spec (format: `SPEC_FORMAT`), `sweep` evaluates
one in memory, `run_spec` writes it with checkpoints and resume, in-process or
on a Dask cluster, and `load_sweep` reads it back (docs/model.md §6, §7).

The modules are layered, each importing only those above it in this list:
`._kinds` (the kinds of sweep and axis) and `._io` (atomic files, output paths);
`.spec` (specs); `.store` (results, ``.npz`` files, provenance); `._checkpoint`
(``.npz`` checkpoints) and `._zarr` (stores); `._files` (reading an output);
`._evaluate` (the compiled evaluators); `._distributed` (Zarr runs, Dask);
`.runner` (`sweep`, `run_spec`).
"""

from ._evaluate import DEFAULT_CHUNK_SIZE as DEFAULT_CHUNK_SIZE
from ._evaluate import NONLINEAR_CHUNK_SIZE as NONLINEAR_CHUNK_SIZE
from ._files import load_sweep as load_sweep
from ._io import OUTPUT_SUFFIXES as OUTPUT_SUFFIXES
from ._kinds import AXIS_KINDS as AXIS_KINDS
from ._kinds import EPS as EPS
from ._kinds import MODELS as MODELS
from .runner import run_spec as run_spec
from .runner import sweep as sweep
from .spec import SPEC_FORMAT as SPEC_FORMAT
from .spec import SweepSpec as SweepSpec
from .spec import load_spec as load_spec
from .spec import parse_spec as parse_spec
from .spec import spec_names as spec_names
from .spec import spec_path as spec_path
from .store import PhysicalSweepResult as PhysicalSweepResult
from .store import ResponseSweepResult as ResponseSweepResult
from .store import SweepInterrupted as SweepInterrupted
from .store import SweepResult as SweepResult
from .store import SweepRun as SweepRun
