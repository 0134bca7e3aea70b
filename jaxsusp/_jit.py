"""The compile policy, in one place: the jit wrapper, batch padding and the on-disk cache.

- `lazy_jit` / `lazy_filter_jit` (`LazyJit`): `jax.jit` or `equinox.filter_jit`, built
  at the first call, with XLA's default options; ``lazy_jit(quick=True)`` compiles
  with `QUICK_COMPILE` on a CPU and ``lazy_filter_jit(quick="loop")`` with
  `LOOP_COMPILE` (the one XLA option the package sets, its two values, and where).
- One padding rule and one table: a concrete batch of n cases runs at
  `batch_width` (n, least, most), the first of `BATCH_WIDTHS` that holds it and is
  at least ``least``, at most ``most`` (a larger batch then runs in chunks), padded
  by repeating a case. Every entry point uses it: `pad_batch` for the flat batches
  of the linear programs and `simulate`'s save times, `piece_width` for a sweep's
  per-device pieces, `chunks` for the outer loop of the periodic solves (16 to 64
  lanes, `PERIODIC_LEAST` and `CHUNK`) and `chunked` for the optimisers' kernels
  (one fixed width each, ``least = most``). A new batch shape then reuses a program
  already compiled, and each case's result is the same at every width of its
  range (the programs are vmaps of one case; `PERIODIC_LEAST` says why the
  periodic solves start at 16 lanes).
- `blocked_map`: a wide elementwise computation run block by block of `BLOCK_WIDTH`
  rows inside one program, so that its intermediates stay in cache (the wide layout
  of `jaxsusp.rms` and its root finder).
- `enable_compilation_cache`: JAX's persistent compilation cache, the only cache of
  compiled programs. From jax 0.11 it also keeps programs that hold host callbacks
  (the runtime checks of diffrax and ``equinox.error_if``); an older jax compiles those
  again in each process.
"""

from __future__ import annotations

import functools
import math
import os
from pathlib import Path

import jax
import numpy as np

QUICK_COMPILE = {"xla_backend_optimization_level": 0}
"""XLA's CPU options for the programs that run once per call of a study, so that their
compile time dominates: the optimisers' kernels and the explorer's program. With jax
0.12.1 on a CPU, a 200-point line of minima compiles in 2.9 CPU s instead of 4.5 and a
64-point Pareto front in 2.6 instead of 3.9, and runs in 0.17 s instead of 0.04 s
(benchmarks/first_call.py). jax takes compiler options only on a jit called outside
any other trace, so only programs that are never traced (they take and return NumPy)
use them. Other backends keep their defaults. No other public XLA CPU option of jax
0.12.1 cuts the line kernel's compile (xla_llvm_disable_expensive_passes,
xla_cpu_parallel_codegen_split_count=1, xla_cpu_prefer_vector_width=128,
xla_cpu_enable_concurrency_optimized_scheduler=False, xla_cpu_use_new_xtile_lowering=False,
xla_cpu_multi_thread_eigen=False: within +-0.3 of 1.9 CPU s; the FAST_COMPILE
xla_cpu_opt_preset splits it into twice the fusions and compiles slower): the legacy
emitters of 0.9.2 compiled it in 0.9 to 1.1 (`benchmarks/upstream_compile_regression.py`)."""


LOOP_COMPILE = {"xla_backend_optimization_level": 1}
"""XLA's CPU options for the periodic solves' programs (the first states and the
advance steps of `jaxsusp.nonlinear.frequency_response`, called from its outer loop
in NumPy, never traced): the option of `QUICK_COMPILE` at level 1 instead of XLA's
default. With jax 0.12.1 on a CPU a 16-lane Newton step compiles in 3.8 CPU s instead
of 5.4 and runs in 86 ms of CPU instead of 81, a Broyden step in 2.5 instead of 3.2
at the same run time (level 0 would compile in 2.3 and 1.7 but run 1.6 and 2.2 times
longer; `benchmarks/compile_breakdown.py --aot`)."""


def _options(quick):
    """XLA's options on a CPU: `QUICK_COMPILE` for ``quick=True``, `LOOP_COMPILE` for
    ``quick="loop"``, else None (XLA's defaults)."""
    if not quick or jax.default_backend() != "cpu":
        return None
    return LOOP_COMPILE if quick == "loop" else QUICK_COMPILE


class LazyJit:
    """`jax.jit(fun, static_argnames=...)`, built at the first call.

    With ``filter=True`` it is `equinox.filter_jit` instead (every non-array argument
    static), for the diffrax programs, whose arguments hold solvers and settings. With
    ``quick=True`` it compiles with `QUICK_COMPILE` on a CPU (the backend is known at
    the first call, not at import), with ``quick="loop"`` with `LOOP_COMPILE`; such a
    program must not be called inside a trace.
    """

    def __init__(self, fun, static_argnames=(), filter=False, quick=False):
        self.__wrapped__ = fun
        self.__doc__ = fun.__doc__
        self.__name__ = getattr(fun, "__name__", "jitted")
        self._static = static_argnames
        self._filter = filter
        self._quick = quick
        self._jitted = None

    def _build(self):
        if self._jitted is None:
            opts = _options(self._quick)
            if self._filter:
                import equinox as eqx

                kwargs = {} if opts is None else dict(compiler_options=opts)
                self._jitted = eqx.filter_jit(self.__wrapped__, **kwargs)
            else:
                self._jitted = jax.jit(
                    self.__wrapped__,
                    static_argnames=self._static,
                    compiler_options=opts,
                )
        return self._jitted

    def __call__(self, *args, **kwargs):
        return self._build()(*args, **kwargs)

    def lower(self, *args, **kwargs):
        """As `jax.jit(...).lower`."""
        return self._build().lower(*args, **kwargs)

    def _cache_size(self):
        return 0 if self._jitted is None else self._jitted._cache_size()


def lazy_jit(*, static_argnames=(), quick=False):
    """Decorator: a `LazyJit` with these static arguments (and `QUICK_COMPILE` if ``quick``).

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> from jaxsusp._jit import lazy_jit
    >>> @lazy_jit()
    ... def double(x):
    ...     return 2.0 * x
    >>> float(double(jnp.asarray(1.5)))
    3.0
    """
    return lambda fun: LazyJit(fun, static_argnames, quick=quick)


def lazy_filter_jit(*, quick=False):
    """Decorator: `equinox.filter_jit` built at the first call (with `LOOP_COMPILE` on a
    CPU for ``quick="loop"``: only for programs that are never traced).

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> from jaxsusp._jit import lazy_filter_jit
    >>> @lazy_filter_jit()
    ... def scale(x, factor):
    ...     return factor * x
    >>> float(scale(jnp.asarray(1.5), 2.0))
    3.0
    """
    return lambda fun: LazyJit(fun, filter=True, quick=quick)


# --- batch padding --------------------------------------------------------------------------

BATCH_WIDTHS = (4, 16, 64, 256, 1024)
"""The one table of widths a concrete batch runs at (`batch_width`): a call with a new
batch shape then reuses the program of a width already compiled. None is 1: XLA
compiles a batch of one differently, and its results can then differ in the last bits
from those of a batch. Batches above 1024 keep their size (they are few and run long;
padding would cost run time)."""

CHUNK = 64
"""The widest chunk of a loop over cases (`chunks`, `chunked`): 64 lanes already reach
the per-lane cost of much larger batches on a CPU, and narrower chunks let cases that
finish early stop costing time."""

PERIODIC_LEAST = 16
"""The narrowest width of the periodic solves (`chunks`). On a CPU, jax >= 0.12 (XLA's
new CPU emitters) reduces an array of more than 4096 elements in another order than a
smaller one (benchmarks/lane_bits.py), so a case's last bits depend on the width of
the batch it runs in; the shooting programs give results about 2e-7 relative apart
at 4 or 8 lanes and at 16 or 64 lanes, which agree with each other. That is well
inside the solver's own tolerance (the periodic state is certified to ``tol`` = 1e-5
relative), but with at least 16 lanes a case has the same bits in every batch."""

REUSE_WIDTH = 4
"""`chunks` runs a chunk at a width already compiled when that wastes at most this
factor of lanes: a compile costs seconds, a few wider iterations milliseconds."""


def batch_width(n: int, least: int = BATCH_WIDTHS[0], most: int | None = None) -> int:
    """The one padding rule: the width n cases run at.

    The first width of `BATCH_WIDTHS` that holds n cases and is at least ``least``;
    with ``most`` (a width of the table) never more than that, a larger batch then
    running in chunks of ``most``. Without ``most``, n itself above the table (and
    for n = 0). ``least = most`` is one fixed width whatever n: the optimisers'
    kernels, which run once per study, compile one program whatever the number of
    points.

    Examples
    --------
    >>> from jaxsusp._jit import batch_width
    >>> batch_width(1), batch_width(5), batch_width(2000), batch_width(100, 16, 64)
    (4, 16, 2000, 64)
    """
    if n <= 0:
        return n
    width = next((w for w in BATCH_WIDTHS if w >= max(n, least)), n)
    return width if most is None else min(width, most)


def piece_width(n: int, pieces: int) -> int:
    """The padded size of n cases cut into ``pieces`` equal pieces (one per device), each
    of a `batch_width`: ``pieces * batch_width(ceil(n / pieces))``.

    Examples
    --------
    >>> from jaxsusp._jit import piece_width
    >>> piece_width(21, 1), piece_width(50, 1), piece_width(20, 2)
    (64, 64, 32)
    """
    return batch_width(-(-max(n, 1) // pieces)) * pieces


def flat_columns(leaves):
    """Concrete arrays broadcast to one batch shape: ``(shape, columns)``, the columns
    float64 NumPy arrays of the flattened shape, one per leaf."""
    arrs = [np.asarray(x, dtype=np.float64) for x in leaves]
    shape = np.broadcast_shapes(*(a.shape for a in arrs))
    return shape, [np.ascontiguousarray(np.broadcast_to(a, shape).reshape(-1)) for a in arrs]


def pad_repeating(column, width: int, at: int = 0):
    """A 1-D ``column`` lengthened to ``width`` by repeating its entry ``at``."""
    extra = width - column.shape[0]
    return np.concatenate([column, np.full(extra, column[at])]) if extra > 0 else column


def pad_batch(leaves):
    """Broadcast concrete arrays to one batch shape, flatten it, pad it to `batch_width`.

    The pad repeats the first case. Returns ``(flat, restore)``: the float64 NumPy
    columns, and ``restore(tree, steps=None)``, which maps every output leaf of
    leading axis `batch_width` back to the batch shape (+ its own trailing axes);
    with ``steps``, leaves with a second axis keep its first ``steps`` entries (for a
    second axis padded by `pad_repeating` to a `batch_width`, such as save times).
    Each case's result is the same at every width (the programs are vmaps of one
    case), so padding changes no value; it only lets one compiled program serve
    batches of 2, 3 or 4 cases, or of 7 x 5 and 60.

    Examples
    --------
    >>> import numpy as np
    >>> from jaxsusp._jit import pad_batch
    >>> (a, b), restore = pad_batch([np.ones((2, 1)), np.arange(3.0)])
    >>> a.shape, restore(a + b).shape
    ((16,), (2, 3))
    """
    shape, flat = flat_columns(leaves)
    n = math.prod(shape)
    width = batch_width(n)
    flat = [pad_repeating(f, width) for f in flat]

    def restore(tree, steps=None):
        if (n, shape, steps) == (width, (width,), None):
            return tree
        return _unpadder(n, shape, steps)(tree)

    return flat, restore


@functools.lru_cache(maxsize=512)
def _unpadder(n, shape, steps):
    """A jitted slice-and-reshape of padded outputs: one dispatch for the whole result
    (a few tens of microseconds), compiled per batch shape in milliseconds."""

    def unpad(x):
        x = x[:n] if steps is None or x.ndim < 2 else x[:n, :steps]
        return x.reshape(shape + x.shape[1:])

    def _unpad(tree):
        return jax.tree_util.tree_map(unpad, tree)

    return jax.jit(_unpad)


def chunks(order, compiled=frozenset(), least=PERIODIC_LEAST, most=CHUNK):
    """Cut the case indices ``order`` into chunks of `batch_width` widths in [least, most].

    Each chunk is padded (by repeating its first case) to its width; returns a list of
    ``(indices, m)``, the padded indices and the number of real cases. A chunk takes
    the smallest width in ``compiled`` (widths already compiled) that holds its cases
    when that wastes at most `REUSE_WIDTH` times their lanes; otherwise the width that
    fits best: ``batch_width(r, least, most)`` for the r cases left, or the widest
    width below r when its padding would outnumber the cases. The defaults are the
    periodic solves' (`PERIODIC_LEAST`, `CHUNK`).

    Examples
    --------
    >>> import numpy as np
    >>> from jaxsusp._jit import chunks
    >>> [len(i) for i, m in chunks(np.arange(3))]  # 3 cases and 13 repeats of the first
    [16]
    >>> [len(i) for i, m in chunks(np.arange(20))]  # 16, then 4 cases at the same width
    [16, 16]
    """
    out, i, total, compiled = [], 0, len(order), set(compiled)
    while i < total:
        r = total - i
        up = batch_width(r, least, most)
        fits = [b for b in BATCH_WIDTHS if least <= b <= min(r, most)]
        size = up if up - r <= r or not fits else max(fits)
        near = [b for b in sorted(compiled) if r <= b <= REUSE_WIDTH * max(r, least)]
        size = near[0] if near and size not in compiled else size
        compiled.add(size)
        idx = order[i : i + size]
        out.append((pad_repeating(idx, size), len(idx)))
        i += len(idx)
    return out


def chunked(kernel, width: int, batched, *rest, **static):
    """``kernel(*chunk, *rest, **static)`` on the rows of ``batched`` in chunks of ``width``.

    ``batched`` are arrays of one leading length n; each chunk has ``width`` rows (a
    width of `BATCH_WIDTHS`, ``batch_width(n, width, width)``), the last one padded by
    repeating its last row. One batch shape per kernel means one trace and one
    compilation per process (and one entry in the persistent compilation cache),
    whatever n: for the optimisers' kernels tracing costs more than running a few
    padded rows. Padding and joining are done in NumPy, so they compile nothing.
    Returns the outputs' NumPy leaves, of leading length n.

    Examples
    --------
    >>> import numpy as np
    >>> from jaxsusp._jit import chunked
    >>> chunked(lambda x, k: x * k, 4, (np.arange(6.0),), 2.0)
    array([ 0.,  2.,  4.,  6.,  8., 10.])
    """
    if width not in BATCH_WIDTHS:
        raise ValueError(f"width must be one of BATCH_WIDTHS {BATCH_WIDTHS}; got {width!r}")
    batched = [np.asarray(x) for x in batched]
    n = batched[0].shape[0]
    total = -(-n // width) * width
    full = [np.concatenate([x, np.repeat(x[-1:], total - n, axis=0)]) for x in batched]
    # Every chunk is dispatched before any is read back: the host's dispatch of the next
    # chunks overlaps the device's work on the first (one wait, not one per chunk).
    outs = [
        kernel(*(x[k : k + width] for x in full), *rest, **static) for k in range(0, total, width)
    ]
    outs = [jax.tree_util.tree_map(np.asarray, out) for out in outs]
    return jax.tree_util.tree_map(lambda *xs: np.concatenate(xs)[:n], *outs)


BLOCK_WIDTH = 512
"""Rows per block of `blocked_map`. An elementwise program over a wide batch writes
each fused intermediate to memory and reads it back: for `jaxsusp.rms` on 65536
designs a few hundred arrays of 512 KiB, more than the caches hold. Blocks of 512
float64 rows (4 KiB an array) keep them in a core's cache; with jax 0.12.1 on this
2-core CPU the wide `rms` then takes about a third of the CPU time (512 did better
than 256, 1024 and 2048 rows; benchmarks/rms_throughput.py). No XLA option is
involved."""


def blocked_map(f, xs, width: int = BLOCK_WIDTH):
    """``f(xs)`` computed block by block of at most ``width`` rows, one after another.

    ``f`` maps a PyTree of arrays with a common leading (batch) axis to another such
    PyTree, row by row (row i of the output depends only on row i of the input). A
    batch of more than ``width`` rows is cut into blocks of ``width`` rows, the last
    padded by repeating row 0, and `jax.lax.map` runs ``f`` on one block after
    another (XLA's CPU runtime still spreads each block's work over the cores); a
    batch of ``width`` rows or fewer is one call of ``f``. Every row of a batch wider
    than ``width`` is thus computed by the same program of ``width`` rows, whatever
    the batch size. This is cache blocking, not batch padding for program reuse
    (`pad_batch`): the caller's program has one shape either way. Works on traced
    arrays, under `jax.vmap` and the autodiff transforms (it is a `jax.lax.scan`).

    Examples
    --------
    >>> import jax.numpy as jnp
    >>> from jaxsusp._jit import blocked_map
    >>> y = blocked_map(lambda x: 2.0 * x, jnp.arange(20.0), width=8)
    >>> y.shape, float(y[-1])
    ((20,), 38.0)
    """
    b = jax.tree_util.tree_leaves(xs)[0].shape[0]
    if b <= width:
        return f(xs)
    blocks = -(-b // width)
    pad = blocks * width - b

    def cut(x):
        if pad:
            x = jax.numpy.concatenate([x, jax.numpy.broadcast_to(x[:1], (pad, *x.shape[1:]))])
        return x.reshape(blocks, width, *x.shape[1:])

    out = jax.lax.map(f, jax.tree_util.tree_map(cut, xs))
    return jax.tree_util.tree_map(lambda y: y.reshape(blocks * width, *y.shape[2:])[:b], out)


# --- the on-disk cache ----------------------------------------------------------------------


def default_cache_dir() -> Path:
    """``$JAXSUSP_CACHE_DIR``, else ``$XDG_CACHE_HOME/jaxsusp/xla``, else ``~/.cache/jaxsusp/xla``."""
    if os.environ.get("JAXSUSP_CACHE_DIR"):
        return Path(os.environ["JAXSUSP_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "jaxsusp" / "xla"


def enable_compilation_cache(path=None, min_compile_time_s: float = 0.0) -> Path:
    """Turn on JAX's persistent compilation cache in ``path`` (default `default_cache_dir`).

    The optimisers and the diffrax solves take tens of seconds to compile; with the
    cache, later processes (notebooks, ``jaxsusp figures``, ``jaxsusp explore``,
    tests) load them instead. With jax >= 0.11 that includes the programs that hold
    host callbacks (`jaxsusp.nonlinear.simulate`, `optimum_orifice`, the random-road
    SDE); an older jax compiles those again in each process. Also sets
    ``JAX_COMPILATION_CACHE_DIR`` so child processes (Jupyter kernels, subprocesses)
    share it. The command line and the explorer turn it on themselves. Returns the
    directory used.

    Examples
    --------
    >>> import jaxsusp
    >>> d = jaxsusp.enable_compilation_cache()
    """
    cache = Path(path) if path is not None else default_cache_dir()
    cache.mkdir(parents=True, exist_ok=True)
    jax.config.update("jax_compilation_cache_dir", str(cache))
    jax.config.update("jax_persistent_cache_min_compile_time_secs", min_compile_time_s)
    os.environ["JAX_COMPILATION_CACHE_DIR"] = str(cache)
    os.environ["JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS"] = str(min_compile_time_s)
    return cache
