"""Zarr runs, in-process or on a Dask cluster: one task per chunk, written by the worker.

The client creates (or validates) the store, submits one task per chunk not
yet done, at most a few per worker at a time, and keeps only the per-chunk
counts it gets back, so its memory does not grow with the grid. A worker
computes its chunk with the same evaluator as an in-process run, writes it
into the store and then its marker. Dask reruns the tasks of a worker that dies
(SIGKILL included); a chunk written twice gets the same bits both times.
"""

from __future__ import annotations

import contextlib
import functools
import itertools
import logging
import math
import os
import signal
import threading
import time
from pathlib import Path

from .._cache import enable_compilation_cache
from ._evaluate import count_nonfinite, default_chunk_size, evaluate, padded_size, progress_bar
from ._files import existing_output
from ._zarr import (
    block_indices,
    discard_store,
    done_chunks,
    lazy_result,
    mark_complete,
    open_store,
    region,
    swap_in,
    write_block,
)
from .spec import SweepSpec
from .store import SweepInterrupted, SweepRun, metadata

_IN_FLIGHT_PER_WORKER = 3


@functools.cache
def _worker_setup() -> None:
    """Once per worker process: float64 (importing jaxsusp) and the compilation cache."""
    import jax

    if not jax.config.jax_compilation_cache_dir:
        enable_compilation_cache()


def compute_chunk(path: str, spec: SweepSpec, layout: dict, k: int) -> tuple[int, int, int]:
    """Compute and store chunk ``k`` (the task a Dask worker runs); return (k, designs, bad)."""
    _worker_setup()
    shape, block = tuple(layout["shape"]), tuple(layout["chunks"])
    idx = block_indices(shape, block, k)
    ((_, values),) = evaluate(spec, [(k, idx)], padded_size(spec, layout["chunk_size"]))
    bad = count_nonfinite(spec, values)
    write_block(Path(path), layout, k, values, bad)
    return k, int(idx.size), bad


def _in_process(path: Path, spec: SweepSpec, layout: dict, todo, bar) -> int:
    shape, block = tuple(layout["shape"]), tuple(layout["chunks"])
    chunks = ((k, block_indices(shape, block, k)) for k in todo)
    bad = 0
    for k, values in evaluate(spec, list(chunks), padded_size(spec, layout["chunk_size"])):
        n = count_nonfinite(spec, values)
        write_block(path, layout, k, values, n)
        bad += n
        bar.update(values.shape[1])
    return bad


@contextlib.contextmanager
def _workers_ignore_sigint():
    """Start worker processes that ignore SIGINT, so that Ctrl-C, which the terminal sends
    to the whole process group, interrupts only the client (which then stops them), and
    that log only errors (their shutdown warnings are not the user's business)."""
    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    env = os.environ.get(_WORKER_LOG_ENV)
    os.environ[_WORKER_LOG_ENV] = "error"
    try:
        yield
    finally:
        if env is None:
            os.environ.pop(_WORKER_LOG_ENV, None)
        else:
            os.environ[_WORKER_LOG_ENV] = env
        if main:
            signal.signal(signal.SIGINT, old)


_WORKER_LOG_ENV = "DASK_LOGGING__DISTRIBUTED"


@contextlib.contextmanager
def _quiet_logs():
    """No log records (of distributed's shutdown after an interrupt) reach the terminal."""
    logging.disable(logging.CRITICAL)
    try:
        yield
    finally:
        logging.disable(logging.NOTSET)


def _client(scheduler, workers):
    """(client, cleanup) for an address, an existing client, or a new LocalCluster."""
    from distributed import Client, LocalCluster

    if workers is not None:
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ValueError(f"workers must be an integer >= 1; got {workers!r}")
        with _workers_ignore_sigint():
            cluster = LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None
            )
        client = Client(cluster)
        return client, lambda: (client.close(timeout=10), cluster.close(timeout=10))
    if isinstance(scheduler, Client):
        return scheduler, lambda: None
    client = Client(scheduler, timeout="30s")
    return client, client.close


def _on_cluster(path: Path, spec: SweepSpec, layout: dict, todo, bar, scheduler, workers) -> int:
    from distributed import as_completed

    client, cleanup = _client(scheduler, workers)
    submitted = []
    interrupted = False
    try:
        n_workers = max(1, len(client.scheduler_info(n_workers=-1).get("workers", {})))
        window = _IN_FLIGHT_PER_WORKER * n_workers
        pending = iter(todo)
        tag = spec.digest[:12]

        def submit(k):
            future = client.submit(
                compute_chunk, str(path), spec, layout, k, key=f"jaxsusp-{tag}-{k}", retries=2
            )
            submitted.append(future)
            return future

        running = as_completed([submit(k) for k in itertools.islice(pending, window)])
        bad = 0
        for future in running:
            _, n, b = future.result()
            bad += b
            bar.update(n)
            future.release()
            nxt = next(pending, None)
            if nxt is not None:
                running.add(submit(nxt))
        return bad
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:
        if interrupted:  # stop the work, then the cluster, quietly: the caller says what was saved
            with _quiet_logs(), contextlib.suppress(Exception):
                client.cancel(submitted, force=True)
                cleanup()
        else:
            cleanup()


def partial_store(out: Path) -> Path:
    """Where an ``overwrite`` run builds its store before it replaces ``out``."""
    return out.with_name(out.name + ".partial")


def _target(spec: SweepSpec, out: Path, resume: bool, overwrite: bool) -> Path:
    """The store to write: ``out``, or beside it when an existing ``out`` is to be replaced."""
    partial = partial_store(out)
    if not out.exists():
        return out
    if not overwrite:
        if not resume:
            raise existing_output(out, spec.digest, partial)
        return out
    if partial.exists() and not resume:
        discard_store(partial)
    return partial


def run_zarr(
    spec, out: Path, resume, chunk_size, progress, scheduler, workers, t0, overwrite=False
) -> SweepRun:
    """`run_spec` for a ``.zarr`` output (see there)."""
    default = default_chunk_size(spec)
    meta = metadata(spec, chunk_size=chunk_size or default)
    final, out = out, _target(spec, out, resume, overwrite)
    layout = open_store(out, spec, chunk_size, resume, default, meta)
    done = done_chunks(out)
    todo = [k for k in range(layout["n_chunks"]) if k not in done]
    try:
        with progress_bar(spec.size, progress) as bar:
            bar.update(spec.size - _designs(layout, todo))
            if not todo:
                bad = 0
            elif scheduler is None and workers is None:
                bad = _in_process(out, spec, layout, todo, bar)
            else:
                bad = _on_cluster(out, spec, layout, todo, bar, scheduler, workers)
    except KeyboardInterrupt as err:
        raise SweepInterrupted(len(done_chunks(out)), layout["n_chunks"], out, str(err)) from None
    missing = layout["n_chunks"] - len(done_chunks(out))
    if missing:
        raise RuntimeError(f"{out}: {missing} chunks were not written; rerun with --resume")
    mark_complete(out)
    if out != final:
        swap_in(out, final)
        out = final
    bad += sum(v for k, v in done.items())
    seconds = time.perf_counter() - t0
    n = layout["n_chunks"]
    computed = _designs(layout, todo)
    return SweepRun(
        lazy_result(out), out, layout["chunk_size"], n, n - len(todo), computed, seconds, bad
    )


def _designs(layout: dict, chunks) -> int:
    shape, block = tuple(layout["shape"]), tuple(layout["chunks"])
    return sum(math.prod(s.stop - s.start for s in region(shape, block, k)) for k in chunks)
