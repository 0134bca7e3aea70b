"""Running sweeps: chunks of designs, the compiled evaluators, progress, `sweep` and `run_spec`.

The grid is cut into chunks of at most ``chunk_size`` designs: runs of the flat
C-order grid for ``.npz`` output, blocks of the grid for ``.zarr`` stores (so
that each chunk is one Zarr chunk, written by one task). A linear chunk is
padded to a fixed size and split into one equal piece per JAX device; the
pieces run concurrently (asynchronous dispatch), each by the same
single-device program. Each design's result depends on nothing but the design,
not on its position, the chunk size or the device count, so a sweep gives the
same bits on one device or several, in-process or on a Dask cluster, and a run
that was interrupted and resumed writes the same bits as an uninterrupted one.
"""

from __future__ import annotations

import functools
import sys
import time
from collections.abc import Iterator
from pathlib import Path
from typing import NamedTuple

import numpy as np

from .._jit import batch_width
from ._checkpoint import (
    check_chunk_size,
    discard_checkpoint,
    n_chunks,
    open_checkpoint,
    read_chunk,
    write_chunk,
)
from ._physical import launch_si
from .spec import SweepSpec, _build_spec, as_spec
from .store import _Grid, existing_output, load_sweep, make_result, metadata

DEFAULT_CHUNK_SIZE = 1 << 15
"""Designs per chunk: ~0.2 s of linear work and a working set of ~50 MB (about 1.3 kB a design)."""

_MIN_PIECE = 8

NONLINEAR_CHUNK_SIZE = 256
"""Cases per chunk of a nonlinear sweep (each chunk is one batched `frequency_response`)."""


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


def default_chunk_size(spec: SweepSpec) -> int:
    """`NONLINEAR_CHUNK_SIZE` for nonlinear sweeps, `DEFAULT_CHUNK_SIZE` for the others."""
    return NONLINEAR_CHUNK_SIZE if spec.model == "nonlinear" else DEFAULT_CHUNK_SIZE


# --- evaluators ----------------------------------------------------------------------------------


@functools.cache
def _linear_kernel():
    """The compiled evaluator of one piece of a chunk: (U, Phi, gamma) of flat eps arrays."""
    from .._jit import LazyJit
    from ..criteria.rms import _rms
    from ..model.design import Design

    def piece(e1, e2, e3, e4, r1, r2):
        return tuple(_rms(Design(e1, e2, e3, e4), r1, r2))

    return LazyJit(piece)  # rms' own compiler options: the same bits as a direct call


def columns(spec: SweepSpec, idx: np.ndarray, padded: int) -> dict[str, np.ndarray]:
    """Each variable's values at the flat grid indices ``idx``, padded by repeating the last one."""
    idx = np.concatenate([idx, np.full(padded - idx.size, idx[-1], dtype=np.int64)])
    sub = np.unravel_index(idx, spec.shape) if spec.shape else ()
    cols = {}
    for name in (*spec.axes, *spec.fixed):
        if name in spec.axes:
            cols[name] = spec.axes[name][sub[spec.names.index(name)]]
        else:
            cols[name] = np.full(padded, spec.fixed[name], dtype=np.float64)
    return cols


def _launch_linear(spec: SweepSpec, idx: np.ndarray, padded: int):
    """Dispatch one linear chunk over the devices; return a function that fetches it."""
    import jax

    devices = jax.devices()
    per = padded // len(devices)
    cols = columns(spec, idx, padded)
    f = _linear_kernel()
    outs = []
    for i, dev in enumerate(devices):
        sl = slice(i * per, (i + 1) * per)
        args = [jax.device_put(cols[n][sl], dev) for n in ("eps1", "eps2", "eps3", "eps4")]
        outs.append(f(*args, *(jax.device_put(np.float64(r), dev) for r in spec.r_range)))

    def fetch() -> np.ndarray:
        return np.stack(
            [np.concatenate([np.asarray(o[j]) for o in outs])[: idx.size] for j in range(3)]
        )

    return fetch


def _launch_nonlinear(spec: SweepSpec, idx: np.ndarray, padded: int):
    """Solve one nonlinear chunk (one batched `frequency_response`); return its fetcher."""
    from ..model.car import QuarterCar
    from ..nonlinear import Orifice, frequency_response

    cols = columns(spec, idx, idx.size)
    car = QuarterCar(**spec.car).with_reservoir(cols["V_20"])
    fr = frequency_response(
        car,
        Orifice(cols["C"], cols["b"]),
        cols["amplitude"],
        cols["frequency"],
        tol=spec.options["tol"],
        max_periods=spec.options["max_periods"],
    )
    values = np.stack([np.asarray(getattr(fr, n), dtype=np.float64) for n in spec.outputs])
    return lambda: values


_LAUNCH = {"linear": _launch_linear, "nonlinear": _launch_nonlinear, "linear_si": launch_si}


def padded_size(spec: SweepSpec, chunk_size: int) -> int:
    """The size every linear chunk is padded to: each device's piece has a width of
    `BATCH_WIDTHS` (to 1024), so sweeps of 21 and of 50 designs run one program."""
    import jax

    n_dev = len(jax.devices())
    # A piece of one design would run without the batch axis (other last bits): >= 8.
    return batch_width(max(_MIN_PIECE, -(-min(chunk_size, spec.size) // n_dev))) * n_dev


def evaluate(spec: SweepSpec, chunks, padded: int) -> Iterator[tuple[object, np.ndarray]]:
    """Yield (key, outputs of shape (len(spec.outputs), n)) for each (key, flat indices).

    The next chunk is dispatched before the previous one is fetched, so host work
    (building inputs, writing files) overlaps the computation.
    """
    launch = _LAUNCH[spec.model]
    pending = None
    for item in [*chunks, None]:
        launched = None if item is None else (item[0], launch(spec, item[1], padded))
        if pending is not None:
            yield pending[0], pending[1]()
        pending = launched


def _progress_bar(total: int, progress: bool):
    from tqdm.auto import tqdm

    enabled = progress and sys.stderr.isatty()
    return tqdm(
        total=total,
        unit="design",
        unit_scale=True,
        desc="sweep",
        disable=not enabled,
        dynamic_ncols=True,
    )


def flat_bounds(spec: SweepSpec, chunk_size: int, k: int) -> tuple[int, int]:
    """Flat index range [start, stop) of chunk ``k`` of an ``.npz`` run."""
    return k * chunk_size, min(spec.size, (k + 1) * chunk_size)


def _flat_chunks(spec: SweepSpec, chunk_size: int, todo):
    for k in todo:
        start, stop = flat_bounds(spec, chunk_size, k)
        yield k, np.arange(start, stop, dtype=np.int64)


def _data(spec: SweepSpec, values: np.ndarray) -> dict[str, np.ndarray]:
    data = {name: values[i] for i, name in enumerate(spec.outputs)}
    if "converged" in data:
        data["converged"] = data["converged"] != 0
    return data


def count_nonfinite(spec: SweepSpec, values: np.ndarray) -> int:
    """Designs of a (len(outputs), n) block with a non-finite output or not converged."""
    bad = ~np.all(np.isfinite(values), axis=0)
    if "converged" in spec.outputs:
        bad |= values[spec.outputs.index("converged")] == 0
    return int(bad.sum())


def sweep(
    axes,
    fixed,
    r_range=(0.0, 20.0),
    chunk_size=None,
    progress=True,
    *,
    model="linear",
    car=None,
    options=None,
) -> _Grid:
    """U, Phi and gamma (docs/model.md §6) on the outer product of the given axes, in memory.

    Parameters
    ----------
    axes : Mapping
        Ordered mapping of some of ``eps1..eps4`` (dimensionless, docs/model.md §3)
        to 1-D arrays of values, or to ``{"geomspace": [a, b, n]}``,
        ``{"linspace": ...}`` or ``{"values": ...}``. The result's dimensions
        follow this order.
    fixed : Mapping
        The remaining variables, name -> number.
    r_range : tuple of float
        ``(r1, r2)``, ``0 <= r1 < r2 < inf``: the band of dimensionless frequency
        r = omega / omega_s of the RMS integrals.
    chunk_size : int, optional
        Designs per compiled call (default `DEFAULT_CHUNK_SIZE`); bounds memory.
    progress : bool
        Show a tqdm bar (only when stderr is a terminal).
    model, car, options
        ``model="nonlinear"`` sweeps steady-state responses instead, over C, b,
        V_20, amplitude, frequency (see `SPEC_FORMAT`); ``car`` holds QuarterCar
        fields, ``options`` ``tol`` and ``max_periods``. Axes over V_20, C|R_F, m_s: SI units.

    Returns
    -------
    SweepResult
        ``U``, ``Phi``, ``gamma`` of shape ``(len(axes[a]) for a in axes)`` (a
        `ResponseSweepResult` for ``model="nonlinear"``, a `PhysicalSweepResult` in SI units).

    Raises
    ------
    ValueError
        Before any work, naming the key (``axes.eps2``, ``fixed.eps1``, ...): an
        unknown name, a variable both swept and fixed or missing, an empty or
        non-numeric axis, eps2 <= 1 or a value <= 0, a bad r_range or chunk_size.

    Examples
    --------
    >>> import numpy as np
    >>> from jaxsusp.sweeps import sweep
    >>> r = sweep({"eps2": [3.0, 5.18], "eps4": np.geomspace(0.1, 10, 3)},
    ...           {"eps1": 0.15, "eps3": 0.2}, progress=False)
    >>> r.U.shape, r.axes, bool(np.all(r.U > 0))
    ((2, 3), ('eps2', 'eps4'), True)
    """
    opts = {"model": model, **(options or {})}
    spec = _build_spec(axes, fixed, r_range if model == "linear" else None, "r_range", opts, car)
    chunk_size = check_chunk_size(chunk_size, default_chunk_size(spec))
    values = np.empty((len(spec.outputs), spec.size))
    todo = range(n_chunks(spec, chunk_size))
    with _progress_bar(spec.size, progress) as bar:
        for k, v in evaluate(
            spec, _flat_chunks(spec, chunk_size, todo), padded_size(spec, chunk_size)
        ):
            start, stop = flat_bounds(spec, chunk_size, k)
            values[:, start:stop] = v
            bar.update(stop - start)
    return make_result(spec, _data(spec, values), metadata(spec))


def _finished_npz(spec: SweepSpec, out: Path, ckpt: Path, chunk_size, t0) -> SweepRun | None:
    """The run already complete at ``out`` (same digest, no checkpoint left), if any."""
    if ckpt.exists() or not out.is_file():
        return None
    try:
        done = load_sweep(out)
    except (OSError, ValueError):
        return None
    if done.metadata.get("spec_digest") != spec.digest:
        return None
    cs = int(
        done.metadata.get("chunk_size", check_chunk_size(chunk_size, default_chunk_size(spec)))
    )
    n = n_chunks(spec, cs)
    return SweepRun(done, out, cs, n, n, 0, time.perf_counter() - t0, -1)


def _run_npz(spec: SweepSpec, out: Path, resume, chunk_size, progress, t0, overwrite) -> SweepRun:
    ckpt = out.with_name(out.name + ".ckpt")
    if out.exists() and not overwrite:
        if resume and (done := _finished_npz(spec, out, ckpt, chunk_size, t0)) is not None:
            return done
        raise existing_output(out, spec.digest, ckpt)
    if overwrite and not resume and ckpt.exists():
        discard_checkpoint(ckpt)
    chunk_size = open_checkpoint(ckpt, spec, chunk_size, resume, default_chunk_size(spec))
    n = n_chunks(spec, chunk_size)
    values = np.empty((len(spec.outputs), spec.size))
    todo = []
    for k in range(n):
        start, stop = flat_bounds(spec, chunk_size, k)
        v = read_chunk(ckpt, k, (len(spec.outputs), stop - start))
        if v is None:
            todo.append(k)
        else:
            values[:, start:stop] = v
    computed = sum(stop - start for start, stop in (flat_bounds(spec, chunk_size, k) for k in todo))
    with _progress_bar(spec.size, progress) as bar:
        bar.update(spec.size - computed)
        chunks = _flat_chunks(spec, chunk_size, todo)
        for k, v in evaluate(spec, chunks, padded_size(spec, chunk_size)):
            start, stop = flat_bounds(spec, chunk_size, k)
            write_chunk(ckpt, k, v)
            values[:, start:stop] = v
            bar.update(stop - start)
    result = make_result(spec, _data(spec, values), metadata(spec, chunk_size=chunk_size))
    result.save(out, overwrite=True)
    import shutil

    shutil.rmtree(ckpt, ignore_errors=True)
    seconds = time.perf_counter() - t0
    bad = count_nonfinite(spec, values)
    return SweepRun(result, out, chunk_size, n, n - len(todo), int(computed), seconds, bad)


def run_spec(
    spec,
    out,
    resume=False,
    chunk_size=None,
    progress=True,
    *,
    scheduler=None,
    workers=None,
    overwrite=False,
) -> SweepRun:
    """Run a sweep spec and write it to ``out``: an ``.npz`` file or a ``.zarr`` store.

    ``.npz``: chunks are saved atomically as ``OUT.ckpt/chunk_NNNNNNNN.npy``
    beside a ``manifest.json`` holding the spec digest and the chunk size; the
    output appears by atomic rename and the checkpoint is then removed.
    ``.zarr``: each chunk is written into the store (by Dask workers when
    ``scheduler`` or ``workers`` is given) and then marked done; the client never
    holds the whole grid. With ``resume=True`` finished chunks are kept, not
    recomputed, and the result is bit for bit that of an uninterrupted run.

    Parameters
    ----------
    spec : SweepSpec, Mapping, str or os.PathLike
        A spec, a mapping (as `parse_spec`), a TOML file or a shipped spec's name.
    out : str or os.PathLike
        Output path: ``OUT.npz`` (one file) or ``OUT.zarr`` (a Zarr store).
    resume : bool
        Continue from the checkpoint (or store) of an interrupted run of the same spec;
        an existing ``.npz`` result of the same spec is returned as it is.
    overwrite : bool
        Replace an existing output. The new result is built beside it (``OUT.npz.ckpt/``,
        ``OUT.zarr.partial/``) and takes its place only once complete, so an interrupted
        run leaves the old output as it was; with ``resume`` too, it continues there.
    chunk_size : int, optional
        Designs per chunk; on resume, default to the checkpoint's.
    progress : bool
        tqdm bar on a terminal.
    scheduler : str or distributed.Client, optional
        ``tcp://host:port`` of a Dask scheduler, or a client (``.zarr`` only).
    workers : int, optional
        Start a `distributed.LocalCluster` of this many single-threaded worker
        processes (``.zarr`` only).

    Returns
    -------
    SweepRun
        The result, path, chunk counts, wall time (s) and the non-finite count.

    Raises
    ------
    ValueError
        Before any work: an invalid spec, an output suffix other than ``.npz`` or
        ``.zarr``, an output path that cannot be written (a directory, a missing
        parent, no write permission), an existing output while ``overwrite`` is
        false (naming what it holds and how to proceed), a checkpoint or store
        that exists while ``resume`` is false, or that belongs to another spec or
        chunk size, or is corrupt.

    Examples
    --------
    >>> import os, tempfile
    >>> from jaxsusp.sweeps import run_spec
    >>> spec = {"axes": {"eps4": [0.5, 1.0, 2.0]},
    ...         "fixed": {"eps1": 0.15, "eps2": 3.0, "eps3": 0.2}}
    >>> run = run_spec(spec, os.path.join(tempfile.mkdtemp(), "s.npz"), progress=False)
    >>> run.n_chunks, run.computed_designs, run.result.U.shape
    (1, 3, (3,))
    """
    from .store import check_output, output_kind

    t0 = time.perf_counter()
    out = Path(out)
    zarr_out = output_kind(out) == "zarr"
    spec = as_spec(spec)
    check_output(out, zarr_out)
    if (scheduler is not None or workers is not None) and not zarr_out:
        raise ValueError(f"--scheduler/--workers write a .zarr store; got output {out}")
    if scheduler is not None and workers is not None:
        raise ValueError("give either scheduler or workers, not both")
    if zarr_out:
        from ._distributed import run_zarr

        return run_zarr(spec, out, resume, chunk_size, progress, scheduler, workers, t0, overwrite)
    return _run_npz(spec, out, resume, chunk_size, progress, t0, overwrite)
