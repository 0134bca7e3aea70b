"""Running sweeps: `sweep` in memory, and `run_spec` to an ``.npz`` file or a ``.zarr`` store.

The grid is cut into chunks of at most ``chunk_size`` designs: runs of the flat
C-order grid for ``.npz`` output, blocks of the grid for ``.zarr`` stores (so
that each chunk is one Zarr chunk, written by one task). A run that was
interrupted and resumed writes the same bits as an uninterrupted one.
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path

import numpy as np

from ._checkpoint import (
    check_chunk_size,
    chunk_path,
    discard_checkpoint,
    n_chunks,
    open_checkpoint,
    read_chunk,
    write_chunk,
)
from ._distributed import run_zarr
from ._evaluate import (
    count_nonfinite,
    default_chunk_size,
    evaluate,
    flat_bounds,
    flat_chunks,
    output_data,
    padded_size,
    progress_bar,
)
from ._files import existing_output
from ._io import check_output, output_kind
from .spec import SweepSpec, _build_spec, as_spec
from .store import SweepInterrupted, SweepRun, _Grid, _load_npz, make_result, metadata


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
    with progress_bar(spec.size, progress) as bar:
        for k, v in evaluate(
            spec, flat_chunks(spec, chunk_size, todo), padded_size(spec, chunk_size)
        ):
            start, stop = flat_bounds(spec, chunk_size, k)
            values[:, start:stop] = v
            bar.update(stop - start)
    return make_result(spec, output_data(spec, values), metadata(spec))


def _finished_npz(spec: SweepSpec, out: Path, ckpt: Path, chunk_size, t0) -> SweepRun | None:
    """The run already complete at ``out`` (same digest, no checkpoint left), if any."""
    if ckpt.exists() or not out.is_file():
        return None
    try:
        done = _load_npz(out)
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
    try:
        with progress_bar(spec.size, progress) as bar:
            bar.update(spec.size - computed)
            chunks = flat_chunks(spec, chunk_size, todo)
            for k, v in evaluate(spec, chunks, padded_size(spec, chunk_size)):
                start, stop = flat_bounds(spec, chunk_size, k)
                write_chunk(ckpt, k, v)
                values[:, start:stop] = v
                bar.update(stop - start)
    except KeyboardInterrupt as err:
        saved = sum(chunk_path(ckpt, k).exists() for k in range(n))
        raise SweepInterrupted(saved, n, ckpt, str(err)) from None
    result = make_result(spec, output_data(spec, values), metadata(spec, chunk_size=chunk_size))
    result.save(out, overwrite=True)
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
        return run_zarr(spec, out, resume, chunk_size, progress, scheduler, workers, t0, overwrite)
    return _run_npz(spec, out, resume, chunk_size, progress, t0, overwrite)
