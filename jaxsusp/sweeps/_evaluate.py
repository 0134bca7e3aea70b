"""Evaluating chunks of a sweep: the compiled evaluators of each kind, padding, pipelining.

A linear chunk is padded to a fixed size and split into one equal piece per JAX
device; the pieces run concurrently (asynchronous dispatch), each by the same
single-device program. Each design's result depends on nothing but the design,
not on its position, the chunk size or the device count, so a sweep gives the
same bits on one device or several, in-process or on a Dask cluster.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Iterator

import jax
import jax.numpy as jnp
import numpy as np

from .._jit import LazyJit, piece_width
from .._status import Status
from ..criteria.integrals import traced_rms
from ..model.design import Design
from ..model.sizing import physical_designs
from .spec import SweepSpec, spec_car, spec_orifice
from .store import stored

DEFAULT_CHUNK_SIZE = 1 << 15
"""Designs per chunk: ~0.2 s of linear work and a working set of ~50 MB (about 1.3 kB a design)."""

NONLINEAR_CHUNK_SIZE = 256
"""Cases per chunk of a nonlinear sweep (each chunk is one batched `frequency_response`)."""


PROGRESS_DELAY_S = 2.0
"""Seconds of work before a progress bar appears."""


def default_chunk_size(spec: SweepSpec) -> int:
    """`NONLINEAR_CHUNK_SIZE` for nonlinear sweeps, `DEFAULT_CHUNK_SIZE` for the others."""
    return NONLINEAR_CHUNK_SIZE if spec.model == "nonlinear" else DEFAULT_CHUNK_SIZE


# --- evaluators ----------------------------------------------------------------------------------


@functools.cache
def _linear_kernel():
    """The compiled evaluator of one piece of a chunk: (U, Phi, gamma) of flat eps arrays."""

    def piece(e1, e2, e3, e4, r1, r2):
        return tuple(traced_rms(Design(e1, e2, e3, e4), r1, r2))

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
    from ..nonlinear import Orifice, frequency_response  # lazy: diffrax is slow to import

    cols = columns(spec, idx, idx.size)
    car = spec_car(spec).with_reservoir(cols["V_20"])
    fr = frequency_response(
        car,
        Orifice(cols["C"], cols["b"]),
        cols["amplitude"],
        cols["frequency"],
        tol=spec.options["tol"],
        max_periods=spec.options["max_periods"],
    )
    # converged is a view of status (OK), as in every result; status is stored as its code
    status = np.asarray(fr.status)
    out = {"converged": Status.is_ok(status), "status": status}
    values = np.stack(
        [np.asarray(out[n] if n in out else getattr(fr, n), dtype=np.float64) for n in spec.outputs]
    )
    return lambda: values


@functools.cache
def _si_kernel(orifice: str, levelled: bool):
    """The compiled evaluator: outputs of `PhysicalSweepResult` for flat V_20, orifice, m_s arrays."""

    def one(car, V, o, m):
        d, xy = physical_designs(car, V_20=V, m_s=m, levelled=levelled, **{orifice: o})
        fields = (d.eps1, d.eps2, d.eps3, d.eps4, xy["h_0"], xy["volume_ratio"])
        return tuple(jnp.broadcast_to(x, (1, 1, 1)).reshape(()) for x in fields)

    def piece(car, V, o, m, r1, r2):
        e1, e2, e3, e4, h, ratio = jax.vmap(one, in_axes=(None, 0, 0, 0))(car, V, o, m)
        return (*traced_rms(Design(e1, e2, e3, e4), r1, r2), e1, e2, e3, e4, h, ratio)

    return LazyJit(piece)  # rms' compiler options, as the linear chunks


def launch_si(spec: SweepSpec, idx: np.ndarray, padded: int):
    """Dispatch one chunk of an SI sweep (padded to ``padded`` designs); return its fetcher."""
    orifice = spec_orifice(spec)
    cols = columns(spec, idx, padded)
    f = _si_kernel(orifice, bool(spec.options["levelled"]))
    r1, r2 = (np.float64(r) for r in spec.r_range)
    out = f(spec_car(spec), cols["V_20"], cols[orifice], cols["m_s"], r1, r2)

    def fetch() -> np.ndarray:
        return np.stack([np.asarray(o, dtype=np.float64)[: idx.size] for o in out])

    return fetch


_LAUNCH = {"linear": _launch_linear, "nonlinear": _launch_nonlinear, "linear_si": launch_si}


def padded_size(spec: SweepSpec, chunk_size: int) -> int:
    """The size every linear chunk is padded to (`jaxsusp._jit.piece_width`): each
    device's piece has a batch width, so sweeps of 21 and of 50 designs run one program."""
    return piece_width(min(chunk_size, spec.size), len(jax.devices()))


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


def progress_bar(total: int, progress: bool):
    """A tqdm bar over ``total`` designs, shown only when ``progress`` and stderr is a terminal,
    and only once the work has run `PROGRESS_DELAY_S` (short work shows none)."""
    from tqdm.auto import tqdm

    enabled = progress and sys.stderr.isatty()
    return tqdm(
        total=total,
        unit="design",
        unit_scale=True,
        desc="sweep",
        disable=not enabled,
        dynamic_ncols=True,
        delay=PROGRESS_DELAY_S,
    )


def flat_bounds(spec: SweepSpec, chunk_size: int, k: int) -> tuple[int, int]:
    """Flat index range [start, stop) of chunk ``k`` of an ``.npz`` run."""
    return k * chunk_size, min(spec.size, (k + 1) * chunk_size)


def flat_chunks(spec: SweepSpec, chunk_size: int, todo):
    """(k, flat indices) of each chunk ``k`` in ``todo`` of an ``.npz`` run or in-memory sweep."""
    for k in todo:
        start, stop = flat_bounds(spec, chunk_size, k)
        yield k, np.arange(start, stop, dtype=np.int64)


def output_data(spec: SweepSpec, values: np.ndarray) -> dict[str, np.ndarray]:
    """The outputs by name of a (len(outputs), n) block (``converged`` as bool, ``status``
    as `STATUS_DTYPE` codes)."""
    return {name: stored(name, values[i]) for i, name in enumerate(spec.outputs)}


def count_nonfinite(spec: SweepSpec, values: np.ndarray) -> int:
    """Designs of a (len(outputs), n) block with a non-finite output or not converged."""
    bad = ~np.all(np.isfinite(values), axis=0)
    if "converged" in spec.outputs:
        bad |= values[spec.outputs.index("converged")] == 0
    return int(bad.sum())
