"""Zarr stores of sweeps: one array per output on dimensions named by the axes.

The grid is cut into blocks of at most ``chunk_size`` designs (whole trailing
axes first), and each block is one Zarr chunk of every output, written by one
task. A chunk counts as done only once its marker ``.jaxsusp/done/NNNNNNNN``
exists; the marker is written after the chunk's data, so a writer killed midway
leaves a chunk that is simply computed again. ``.jaxsusp/complete`` marks a
finished store. The root attributes carry the spec, its digest, the versions
and the layout; `xarray.open_zarr` reads the store as a Dataset.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import warnings
from pathlib import Path

import numpy as np

from .._status import Status
from ._checkpoint import check_chunk_size
from ._io import atomic_write
from .spec import FORMAT, SweepSpec
from .store import (
    RESULTS,
    STATUS_DTYPE,
    UNITS,
    _Grid,
    attributes,
    status_from_values,
    stored,
    xarray_attrs,
)

# dtype and fill (a chunk not written yet) of the outputs that are not float64 with NaN;
# an unwritten case reads as NaN values with status FAILED and converged False
_STORED = {
    "converged": ("bool", False),
    "status": (np.dtype(STATUS_DTYPE).name, int(Status.FAILED)),
}

_MARKERS = ".jaxsusp"


def block_shape(shape: tuple[int, ...], chunk_size: int) -> tuple[int, ...]:
    """Zarr chunk shape: whole trailing axes, then part of one, at most ``chunk_size`` designs."""
    block, rest = [], chunk_size
    for n in reversed(shape):
        c = max(1, min(n, rest))
        block.append(c)
        rest = max(1, rest // c)
    return tuple(reversed(block))


def _grid(shape, block) -> tuple[int, ...]:
    return tuple(-(-n // c) for n, c in zip(shape, block))


def n_blocks(shape, block) -> int:
    """Number of Zarr chunks of the grid."""
    return math.prod(_grid(shape, block))


def region(shape, block, k: int) -> tuple[slice, ...]:
    """The slices of the grid that chunk ``k`` covers."""
    at = np.unravel_index(k, _grid(shape, block)) if shape else ()
    return tuple(slice(i * c, min(n, (i + 1) * c)) for i, c, n in zip(at, block, shape))


def block_indices(shape, block, k: int) -> np.ndarray:
    """Flat C-order grid indices of the designs of chunk ``k``, in the chunk's C order."""
    if not shape:
        return np.zeros(1, dtype=np.int64)
    ranges = [np.arange(s.start, s.stop) for s in region(shape, block, k)]
    mesh = np.meshgrid(*ranges, indexing="ij")
    return np.ravel_multi_index(mesh, shape).ravel().astype(np.int64)


def _layout(spec: SweepSpec, chunk_size: int) -> dict:
    block = block_shape(spec.shape, chunk_size)
    return {
        "format": FORMAT,
        "spec_digest": spec.digest,
        "chunk_size": chunk_size,
        "chunks": list(block),
        "n_chunks": n_blocks(spec.shape, block),
        "shape": list(spec.shape),
        "axes": list(spec.names),
        "outputs": list(spec.outputs),
        "model": spec.model,
    }


def _create(path: Path, spec: SweepSpec, chunk_size: int, meta: dict) -> dict:
    import zarr

    layout = _layout(spec, chunk_size)
    attrs = {**xarray_attrs(meta), "jaxsusp": layout}
    root = zarr.open_group(str(path), mode="w", zarr_format=3, attributes=attrs)
    fixed = " ".join((*spec.fixed, *spec.derived))
    for name, values in spec.axes.items():
        a = root.create_array(name, shape=values.shape, dtype="f8", dimension_names=(name,))
        a.attrs["units"] = UNITS.get(name, "1")
        a[:] = values
    for name, value in spec.fixed.items():
        a = root.create_array(name, shape=(), dtype="f8", dimension_names=())
        a.attrs["units"] = UNITS.get(name, "1")
        a[...] = value
    for name, (dims, values) in spec.derived.items():
        a = root.create_array(name, shape=values.shape, dtype="f8", dimension_names=dims)
        a.attrs["units"] = UNITS.get(name, "1")
        a[...] = values
    for name in spec.outputs:
        dtype, fill = _STORED.get(name, ("f8", np.nan))
        root.create_array(
            name,
            shape=spec.shape,
            chunks=tuple(layout["chunks"]) or None,
            dtype=dtype,
            fill_value=fill,
            dimension_names=spec.names,
            attributes={**attributes(name), **({"coordinates": fixed} if fixed else {})},
        )
    with warnings.catch_warnings():
        # Consolidated metadata is not in the Zarr 3 spec yet; xarray reads it, and listing
        # the store (which would meet the marker folder) is avoided.
        warnings.simplefilter("ignore")
        zarr.consolidate_metadata(str(path))
    (path / _MARKERS / "done").mkdir(parents=True, exist_ok=True)
    return layout


def read_layout(path: Path) -> dict:
    """The jaxsusp layout attributes of a store; ValueError if it is not a jaxsusp sweep store."""
    try:
        attrs = json.loads((path / "zarr.json").read_text(encoding="utf-8"))["attributes"]
        layout = attrs["jaxsusp"]
        for key in ("format", "spec_digest", "chunk_size", "chunks", "outputs", "axes"):
            layout[key]
    except (OSError, UnicodeDecodeError, json.JSONDecodeError, KeyError, TypeError):
        raise ValueError(
            f"{path} is not a jaxsusp sweep store (no zarr.json with jaxsusp attributes)"
        ) from None
    return layout


def open_store(path: Path, spec: SweepSpec, chunk_size, resume: bool, default: int, meta) -> dict:
    """Create the store, or validate an existing one for ``resume``; return its layout.

    Raises
    ------
    ValueError
        If it exists and ``resume`` is false, or is not a jaxsusp store, or belongs
        to another spec (digest) or chunk size.
    """
    if path.exists():
        if not resume:
            raise ValueError(
                f"store {path} exists: pass --resume (resume=True) to continue it, "
                f"or --overwrite (overwrite=True) to replace it"
            )
        layout = read_layout(path)
        if layout["spec_digest"] != spec.digest or layout["format"] != FORMAT:
            raise ValueError(
                f"store {path} was made by a different spec (digest "
                f"{str(layout['spec_digest'])[:12]}..., this spec {spec.digest[:12]}...); "
                f"refusing to mix it in: delete it or choose another output path"
            )
        if list(layout["outputs"]) != list(spec.outputs):
            raise ValueError(
                f"store {path} holds the outputs {', '.join(layout['outputs'])}, this version "
                f"writes {', '.join(spec.outputs)}: it was started by another jaxsusp version; "
                f"finish it with that version, or pass --overwrite (overwrite=True) to start over"
            )
        if chunk_size is not None and check_chunk_size(chunk_size, default) != layout["chunk_size"]:
            raise ValueError(
                f"chunk_size={chunk_size} differs from the store's {layout['chunk_size']} "
                f"({path}); resume with the same chunk size, or omit it"
            )
        (path / _MARKERS / "done").mkdir(parents=True, exist_ok=True)
        return layout
    return _create(path, spec, check_chunk_size(chunk_size, default), meta)


def done_chunks(path: Path) -> dict[int, int]:
    """Finished chunks: index -> its count of non-finite (or unconverged) designs."""
    done = {}
    for entry in os.scandir(path / _MARKERS / "done"):
        if entry.name.isdigit():
            try:
                done[int(entry.name)] = int(json.loads(Path(entry.path).read_text())["nonfinite"])
            except (OSError, ValueError, KeyError, TypeError):
                pass  # an unreadable marker: the chunk is computed again
    return done


def write_block(path: Path, layout: dict, k: int, values: np.ndarray, nonfinite: int) -> None:
    """Write chunk ``k``'s outputs (shape (len(outputs), n)) into the store, then its marker."""
    import zarr

    shape, block = tuple(layout["shape"]), tuple(layout["chunks"])
    where = region(shape, block, k)
    sub = tuple(s.stop - s.start for s in where)
    for i, name in enumerate(layout["outputs"]):
        a = zarr.open_array(str(path / name), mode="r+")
        a[where] = stored(name, values[i].reshape(sub))
    text = json.dumps({"nonfinite": int(nonfinite)}).encode()
    atomic_write(path / _MARKERS / "done" / f"{k:08d}", lambda f: f.write(text))


def mark_complete(path: Path) -> None:
    """Mark the store finished (every chunk done)."""
    atomic_write(path / _MARKERS / "complete", lambda f: f.write(b"1\n"))


def is_complete(path: Path) -> bool:
    """Whether the store at ``path`` is marked finished."""
    return (path / _MARKERS / "complete").exists()


def discard_store(path: Path) -> None:
    """Remove a jaxsusp store (only one: ValueError, and nothing removed, for anything else)."""
    read_layout(path)
    shutil.rmtree(path)


def swap_in(new: Path, out: Path) -> None:
    """Put the finished store ``new`` at ``out``, replacing what is there.

    A directory cannot be renamed onto a non-empty one, so the old store is first
    renamed aside and removed only once ``new`` is in place: ``out`` is the old store or
    the new one, never a mixture, and is missing only between the two renames (a process
    killed there leaves the old store whole at ``.OUT.old-PID`` beside it).
    """
    old = out.with_name(f".{out.name}.old-{os.getpid()}")
    if out.exists():
        os.rename(out, old)
    os.rename(new, out)
    if old.is_dir():
        shutil.rmtree(old, ignore_errors=True)
    elif old.exists():
        old.unlink()


def _open_result(path: Path, read: bool) -> _Grid:
    import zarr

    layout = read_layout(path)
    meta = json.loads(zarr.open_group(str(path), mode="r").attrs["jaxsusp_metadata"])
    cls = RESULTS[layout.get("model", "linear")]
    coords = {}
    for name in cls.VARIABLES:
        coords[name] = np.asarray(zarr.open_array(str(path / name), mode="r")[...])
    written = [n for n in cls.OUTPUTS if n in layout["outputs"]]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        data = {n: zarr.open_array(str(path / n), mode="r") for n in written}
    if read:
        data = {n: np.asarray(a[...]) for n, a in data.items()}
    if "status" in cls.OUTPUTS and "status" not in data:  # written before status was stored
        data["status"] = status_from_values({n: np.asarray(a[...]) for n, a in data.items()})
    return cls(coords=coords, axes=tuple(layout["axes"]), metadata=meta, **data)


def lazy_result(path: Path) -> _Grid:
    """The store's result with `zarr.Array` outputs (read on demand)."""
    return _open_result(path, read=False)


def load_zarr(path: Path) -> _Grid:
    """Read a finished store whole; ValueError if it is not one."""
    read_layout(path)
    if not is_complete(path):
        raise ValueError(f"{path} is an unfinished sweep store: finish it with --resume")
    return _open_result(path, read=True)
