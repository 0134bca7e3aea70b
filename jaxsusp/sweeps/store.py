"""Sweep results and their ``.npz`` files: `SweepResult` and its kin, `SweepRun`, provenance.

A result is written atomically (`._io.atomic_write`); ``.zarr`` stores, written
chunk by chunk, are in `._zarr`; `._files.load_sweep` reads either.
"""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess
import zipfile
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from .._status import Status
from .._units import UNITS  # the one units table
from ._io import atomic_write, check_not_dangling, output_kind
from ._kinds import MODELS, SI_NAMES
from .spec import SweepSpec

STATUS_DTYPE = np.int8
"""How ``status`` (`jaxsusp.Status` codes) is stored in ``.npz`` files and Zarr stores."""


def stored(name: str, values: np.ndarray) -> np.ndarray:
    """Output ``name`` of a float block as it is stored: ``converged`` as bool, ``status``
    as `STATUS_DTYPE` codes, the rest as float64."""
    if name == "converged":
        return np.asarray(values) != 0
    if name == "status":
        return np.asarray(values).astype(STATUS_DTYPE)
    return np.asarray(values, dtype=np.float64)


def attributes(name: str) -> dict[str, Any]:
    """The attributes of output or coordinate ``name`` in xarray and Zarr: its unit (the one
    units table), and for ``status`` the CF flag attributes naming each `jaxsusp.Status`
    code."""
    attrs = {"units": UNITS.get(name, "1")}
    if name == "status":
        attrs.update(
            long_name="jaxsusp.Status code of the case (failed: every value NaN)",
            flag_values=[int(s) for s in Status],
            flag_meanings=" ".join(s.name for s in Status),
        )
    return attrs


def status_from_values(data: dict[str, Any]) -> np.ndarray:
    """The status of a nonlinear sweep written before it stored one: FAILED where a value
    is not finite (a failed case is NaN in every value), OK where converged, else
    MAX_ITERATIONS (the convention of `jaxsusp.nonlinear.FrequencyResponse`)."""
    values = [np.asarray(data[n], dtype=np.float64) for n in ("z_s", "z_u", "travel", "tyre_force")]
    finite = np.all(np.isfinite(np.stack(values)), axis=0)
    converged = np.asarray(data["converged"], dtype=bool)
    out = np.where(converged, Status.OK, Status.MAX_ITERATIONS)
    return np.where(finite, out, Status.FAILED).astype(STATUS_DTYPE)


class _Grid:
    """What every sweep result shares: coords, axes, outputs, metadata."""

    OUTPUTS: tuple[str, ...] = ()
    VARIABLES: tuple[str, ...] = ()

    @property
    def shape(self) -> tuple[int, ...]:
        """Grid shape, one dimension per axis."""
        return tuple(getattr(self, self.OUTPUTS[0]).shape)

    @property
    def data(self) -> dict[str, np.ndarray]:
        """The outputs by name."""
        return {name: getattr(self, name) for name in self.OUTPUTS}

    def save(self, path, *, overwrite: bool = False) -> Path:
        """Write the result to ``path`` (``.npz``) atomically: readers never see a partial file.

        Parameters
        ----------
        path : str or os.PathLike
            The file to write, ending in ``.npz``.
        overwrite : bool
            Replace an existing file (atomically, once the new one is complete).

        Returns
        -------
        pathlib.Path
            ``path``.

        Raises
        ------
        ValueError
            If ``path`` does not end in ``.npz``, is in a folder that does not exist, exists
            and ``overwrite`` is false, or is a symbolic link to nothing.
        """
        path = Path(path)
        if output_kind(path) != "npz":
            raise ValueError(f"{path}: a sweep result is saved as .npz; got suffix {path.suffix!r}")
        check_not_dangling(path)
        if not path.parent.is_dir():
            raise ValueError(f"{path}: directory {path.parent} does not exist (create it first)")
        if path.exists() and not overwrite:
            raise ValueError(
                f"{path} exists: pass overwrite=True to replace it, or choose another path"
            )
        arrays = {n: np.asarray(self.coords[n], dtype=np.float64) for n in self.VARIABLES}
        arrays.update({n: np.asarray(v) for n, v in self.data.items()})
        arrays["axes"] = np.array(self.axes, dtype=np.str_)
        arrays["metadata"] = np.array(json.dumps(self.metadata, sort_keys=True))
        atomic_write(path, lambda f: np.savez(f, **arrays))
        return path

    def to_xarray(self):
        """The result as an `xarray.Dataset`: outputs on dimensions named by the axes.

        Returns
        -------
        xarray.Dataset
            One variable per output, dimensions ``axes`` with their values as
            coordinates, fixed values as scalar coordinates, units as attributes and
            the provenance (spec, digest, versions) in ``attrs``.

        Examples
        --------
        >>> from jaxsusp.sweeps import sweep
        >>> r = sweep({"eps4": [0.5, 1.0]}, {"eps1": 0.15, "eps2": 3.0, "eps3": 0.2},
        ...           progress=False)
        >>> ds = r.to_xarray()
        >>> ds.U.dims, float(ds.eps2)
        (('eps4',), 3.0)
        """
        import xarray as xr

        coords = {}
        for name in self.VARIABLES:
            value = np.asarray(self.coords[name])
            coords[name] = xr.Variable(self._dims(name, value), value, attributes(name))
        data = {
            name: xr.Variable(self.axes, np.asarray(v), attributes(name))
            for name, v in self.data.items()
        }
        return xr.Dataset(data, coords=coords, attrs=xarray_attrs(self.metadata))

    def _dims(self, name: str, value) -> tuple[str, ...]:
        """Dimensions of the coordinate ``name``: its own axis, or none (a fixed value)."""
        return (name,) if name in self.axes else ()


class _ClosedForm(_Grid):
    """A sweep of the closed-form (linear) criteria: a case fails only where its design is
    invalid, and is then NaN in every value (U, Phi, gamma)."""

    @property
    def status(self) -> np.ndarray:
        """`jaxsusp.Status` code of each case (grid shape, `STATUS_DTYPE`): OK where U, Phi
        and gamma are finite, FAILED where they are NaN (an invalid design: outside the
        ranges of docs/model.md §3, or an unstable car). Derived from the values, so
        files written before it existed carry it too."""
        values = np.stack(
            [np.asarray(getattr(self, n), dtype=np.float64) for n in ("U", "Phi", "gamma")]
        )
        finite = np.all(np.isfinite(values), axis=0)
        return np.where(finite, Status.OK, Status.FAILED).astype(STATUS_DTYPE)


@dataclasses.dataclass(frozen=True, eq=False)
class SweepResult(_ClosedForm):
    """U, Phi and gamma on a grid (dimensionless, docs/model.md §6), with coordinates and provenance.

        ``coords`` maps each of eps1..eps4 to an array: 1-D for an axis, 0-d for a
        fixed value. ``U``, ``Phi`` and ``gamma`` have shape
        ``tuple(coords[a].size for a in axes)``: ``U[i, j]`` belongs to
        ``coords[axes[0]][i], coords[axes[1]][j]``. An invalid design gives NaN, and its
    ``status`` (a property, `jaxsusp.Status` codes of the grid's shape) is FAILED; every
    other case is OK.

        Examples
        --------
        >>> from jaxsusp.sweeps import sweep
        >>> r = sweep({"eps4": [0.5, 1.0]}, {"eps1": 0.15, "eps2": 3.0, "eps3": 0.2},
        ...           progress=False)
        >>> r.shape, r.axes
        ((2,), ('eps4',))
    """

    OUTPUTS = MODELS["linear"].outputs
    VARIABLES = tuple(MODELS["linear"].variables)
    coords: dict[str, np.ndarray]
    axes: tuple[str, ...]
    U: np.ndarray
    Phi: np.ndarray
    gamma: np.ndarray
    metadata: dict[str, Any]


@dataclasses.dataclass(frozen=True, eq=False)
class ResponseSweepResult(_Grid):
    """Nonlinear steady-state responses on a grid of cases (docs/model.md §7).

    ``coords`` maps C (m³/(s Pa)), b, V_20 (m³), amplitude (m) and frequency
    (Hz) to arrays (1-D for an axis, 0-d for a fixed value). ``z_s``, ``z_u``,
    ``travel`` are first-harmonic amplitude ratios to the road amplitude Z,
    ``tyre_force`` is the tyre-force amplitude over k_t Z; ``status`` is the
    `jaxsusp.Status` code of each case (OK; MAX_ITERATIONS: the periodicity test did not
    hold within ``max_periods``, the last iterate is kept; FAILED: no periodic state
    found, a solver error or an unphysical state, and every value is NaN), and
    ``converged`` its view, ``status == OK``. All have the grid shape.
    """

    OUTPUTS = MODELS["nonlinear"].outputs
    VARIABLES = tuple(MODELS["nonlinear"].variables)
    coords: dict[str, np.ndarray]
    axes: tuple[str, ...]
    z_s: np.ndarray
    z_u: np.ndarray
    travel: np.ndarray
    tyre_force: np.ndarray
    converged: np.ndarray
    status: np.ndarray
    metadata: dict[str, Any]


@dataclasses.dataclass(frozen=True, eq=False)
class PhysicalSweepResult(_ClosedForm):
    """U, Phi, gamma over the hardware of a car (SI units), with each point's design.

    ``coords`` maps V_20 (m³), C (m³/(s Pa)), R_F (Pa/(kg/s)) and m_s (kg) to
    arrays: 1-D for an axis, 0-d for a fixed value; the orifice quantity that
    was not given is derived (eq. 21) and lies along the other's axis. ``U``,
    ``Phi``, ``gamma`` (docs/model.md §6), ``eps1``-``eps4`` (the design of each
    point, docs/model.md §3), ``h_0`` (trim height at the load, m) and
    ``volume_ratio`` (V_20 / V_1(h_0)) have the grid shape, as has the property
    ``status`` (`jaxsusp.Status` codes: FAILED where the point's design is invalid and
    U, Phi, gamma are NaN, else OK).

    Examples
    --------
    >>> from jaxsusp.sweeps import sweep
    >>> r = sweep({"V_20": [0.006, 0.012]}, {"R_F": 8e6}, progress=False)
    >>> r.axes, round(float(r.eps4[1]), 4), r.to_xarray().U.dims
    (('V_20',), 4.6809, ('V_20',))
    """

    OUTPUTS = MODELS["linear_si"].outputs
    VARIABLES = SI_NAMES
    coords: dict[str, np.ndarray]
    axes: tuple[str, ...]
    U: np.ndarray
    Phi: np.ndarray
    gamma: np.ndarray
    eps1: np.ndarray
    eps2: np.ndarray
    eps3: np.ndarray
    eps4: np.ndarray
    h_0: np.ndarray
    volume_ratio: np.ndarray
    metadata: dict[str, Any]

    def _dims(self, name: str, value) -> tuple[str, ...]:
        if name in self.axes:
            return (name,)
        if np.ndim(value) == 1:  # the derived orifice quantity, along the given one's axis
            return tuple(n for n in ("C", "R_F") if n != name)
        return ()


RESULTS = {
    "linear": SweepResult,
    "nonlinear": ResponseSweepResult,
    "linear_si": PhysicalSweepResult,
}
"""The result class of each kind of sweep."""


class SweepRun(NamedTuple):
    """What `run_spec` did: the result, where it went and how much work it took.

    For a ``.zarr`` store ``result`` holds `zarr.Array` fields, read on demand.
    """

    result: _Grid
    path: Path
    chunk_size: int
    n_chunks: int
    resumed_chunks: int
    """Chunks taken from the checkpoint or store rather than computed."""
    computed_designs: int
    seconds: float
    """Wall time of the whole call, s."""
    nonfinite: int = -1
    """Designs with a non-finite output (or not converged), or -1 when not counted."""


class SweepInterrupted(KeyboardInterrupt):
    """`run_spec` was stopped (Ctrl-C, or SIGTERM in the command line) after saving some chunks.

    The finished chunks are kept where ``where`` says (a checkpoint folder or a
    store); the same call with ``resume=True`` computes only the others.
    """

    def __init__(self, saved: int, n_chunks: int, where: Path, signal: str = ""):
        self.saved, self.n_chunks, self.where = int(saved), int(n_chunks), Path(where)
        self.signal = signal or "SIGINT"
        super().__init__(
            f"interrupted ({self.signal}): {self.saved} of {self.n_chunks} chunks are saved "
            f"in {self.where}; resume=True (--resume) continues from them"
        )


def make_result(spec: SweepSpec, data: dict[str, Any], metadata: dict) -> _Grid:
    """Wrap flat or shaped output arrays of ``spec`` as its result class."""
    cls = RESULTS[spec.model]
    coords = {}
    for n in cls.VARIABLES:
        if n in spec.derived:
            coords[n] = np.asarray(spec.derived[n][1])
        else:
            coords[n] = spec.axes[n] if n in spec.axes else np.array(spec.fixed[n])
    shaped = {n: v.reshape(spec.shape) if isinstance(v, np.ndarray) else v for n, v in data.items()}
    return cls(coords=coords, axes=spec.names, metadata=metadata, **shaped)


def xarray_attrs(metadata: dict) -> dict[str, Any]:
    """Provenance as xarray/Zarr attributes: the JSON whole, and its main keys flat."""
    attrs = {"jaxsusp_metadata": json.dumps(metadata, sort_keys=True)}
    for key in ("spec_digest", "jax", "numpy", "date", "git_commit"):
        if key in metadata:
            attrs[key] = metadata[key]
    if "package" in metadata:
        attrs["jaxsusp_version"] = metadata["package"].get("version", "unknown")
    attrs["spec"] = json.dumps(metadata.get("spec", {}), sort_keys=True)
    return attrs


# --- reading -------------------------------------------------------------------------------------


def _not_a_sweep(path, why: str) -> ValueError:
    return ValueError(f"{path} is not a jaxsusp sweep file: {why}")


def _model_of(metadata):
    """The sweep model named by a file's metadata record, or None if it is not one."""
    spec = metadata.get("spec", {}) if isinstance(metadata, dict) else None
    options = spec.get("options", {}) if isinstance(spec, dict) else None
    return options.get("model", "linear") if isinstance(options, dict) else None


def _load_npz(path: Path) -> _Grid:
    with open(path, "rb") as f:
        magic = f.read(4)
    if magic != b"PK\x03\x04":
        raise _not_a_sweep(path, "not an .npz (zip) archive")
    try:
        with np.load(path, allow_pickle=False) as data:
            files = set(data.files)
            if "metadata" not in files or "axes" not in files:
                raise _not_a_sweep(path, "no 'metadata' and 'axes' arrays (a foreign .npz)")
            metadata = json.loads(str(data["metadata"]))
            model = _model_of(metadata)
            if model is None:
                raise _not_a_sweep(path, "its metadata is not a jaxsusp record")
            cls = RESULTS.get(model) if isinstance(model, str) else None
            if cls is None:
                raise _not_a_sweep(path, f"unknown sweep model {model!r}")
            # a nonlinear sweep written before status was stored: derived below
            wanted = [k for k in (*cls.VARIABLES, *cls.OUTPUTS) if k in files or k != "status"]
            missing = [k for k in wanted if k not in files]
            if missing:
                raise _not_a_sweep(path, f"missing {', '.join(missing)}")
            arrays = {k: data[k] for k in (*wanted, "axes")}
    except json.JSONDecodeError:  # a ValueError: answered before the generic case
        raise _not_a_sweep(path, "its metadata is not JSON") from None
    except ValueError as err:
        if str(err).startswith(f"{path} is not"):
            raise
        raise _not_a_sweep(path, f"unreadable arrays ({type(err).__name__})") from None
    except (OSError, EOFError, zipfile.BadZipFile, KeyError) as err:
        raise _not_a_sweep(path, f"truncated or corrupt archive ({err})") from None
    axes = tuple(str(a) for a in arrays.pop("axes"))
    shape = tuple(arrays[a].size for a in axes) if set(axes) <= set(cls.VARIABLES) else None
    if shape is None or any(arrays[k].shape != shape for k in cls.OUTPUTS if k in arrays):
        raise _not_a_sweep(path, "its arrays do not match its axes")
    if "status" in cls.OUTPUTS and "status" not in arrays:
        arrays["status"] = status_from_values(arrays)
    coords = {k: arrays[k] for k in cls.VARIABLES}
    return cls(coords=coords, axes=axes, metadata=metadata, **{k: arrays[k] for k in cls.OUTPUTS})


# --- provenance ----------------------------------------------------------------------------------


def _git_commit() -> str | None:
    try:
        out = subprocess.run(
            ["git", "rev-parse", "HEAD"],
            cwd=Path(__file__).resolve().parent,
            capture_output=True,
            text=True,
            timeout=5,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    commit = out.stdout.strip()
    return commit if re.fullmatch(r"[0-9a-f]{40}", commit) else None


def _package_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("jaxsusp")
    except PackageNotFoundError:
        return "unknown"


def metadata(spec: SweepSpec, **extra) -> dict[str, Any]:
    """Provenance of a sweep: spec, digest, versions, date, devices and git commit."""
    import jax

    meta = {
        "spec": spec.source,
        "spec_digest": spec.digest,
        "r_range": list(spec.r_range),
        "package": {"name": "jaxsusp", "version": _package_version()},
        "jax": jax.__version__,
        "numpy": np.__version__,
        "dtype": "float64",
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "devices": [str(d) for d in jax.devices()],
        **extra,
    }
    commit = _git_commit()
    if commit is not None:
        meta["git_commit"] = commit
    return meta
