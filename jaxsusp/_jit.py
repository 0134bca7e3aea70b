"""`jax.jit` built at its first call, with compiler options for the backend it runs on.

XLA's CPU compiler spends most of its time on jaxsusp's small, deep programs in its
MLIR fusion emitters; without them a program compiles in about two thirds of the time
and runs at the same speed (benchmarks/rms_throughput.py, benchmarks/first_call.py).
The options are CPU flags, so they are chosen when the backend is known: at the
first call, not at import. Other backends keep their defaults.
"""

from __future__ import annotations

import functools
import math

import jax
import numpy as np

CPU_FAST_COMPILE: dict = {}
"""CPU options for programs that run often or on large batches (the criteria)."""

CPU_QUICK_COMPILE: dict = {}
"""CPU options for small, deep programs whose compile time dominates their run time
(the optimisers' kernels, the explorer's snapshot): about 2-4x less to compile."""


class LazyJit:
    """`jax.jit(fun, static_argnames=..., compiler_options=...)`, built at the first call.

    With ``filter=True`` it is `equinox.filter_jit` instead (every non-array argument
    static), for the diffrax programs, whose arguments hold solvers and settings.
    """

    def __init__(self, fun, static_argnames=(), cpu_options=None, filter=False):
        self.__wrapped__ = fun
        self.__doc__ = fun.__doc__
        self.__name__ = getattr(fun, "__name__", "jitted")
        self._static = static_argnames
        self._cpu_options = CPU_FAST_COMPILE if cpu_options is None else cpu_options
        self._filter = filter
        self._jitted = None

    def _build(self):
        if self._jitted is None:
            opts = (self._cpu_options or None) if jax.default_backend() == "cpu" else None
            if self._filter:
                import equinox as eqx

                self._jitted = eqx.filter_jit(self.__wrapped__, compiler_options=opts)
                self._nested = eqx.filter_jit(self.__wrapped__)
            else:
                self._jitted = jax.jit(
                    self.__wrapped__, static_argnames=self._static, compiler_options=opts
                )
                self._nested = jax.jit(self.__wrapped__, static_argnames=self._static)
        return self._jitted

    def __call__(self, *args, **kwargs):
        return self._build()(*args, **kwargs)

    def lower(self, *args, **kwargs):
        """As `jax.jit(...).lower`."""
        return self._build().lower(*args, **kwargs)

    def _cache_size(self):
        return 0 if self._jitted is None else self._jitted._cache_size()


def lazy_jit(*, static_argnames=(), cpu_options=None):
    """Decorator: a `LazyJit` with these static arguments and CPU compiler options.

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
    return lambda fun: LazyJit(fun, static_argnames, cpu_options)


def lazy_filter_jit(*, cpu_options=None):
    """Decorator: `equinox.filter_jit` built at the first call, with CPU compiler options.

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
    return lambda fun: LazyJit(fun, cpu_options=cpu_options, filter=True)


BATCH_WIDTHS = (4, 16, 64, 256, 1024)
"""Flat widths a concrete batch of up to 1024 cases is padded to (`pad_batch`): a call
with a new batch shape then reuses the program of a width already compiled. Larger
batches keep their size (they are few and run long; padding would cost run time)."""


def batch_width(n: int) -> int:
    """The width `pad_batch` gives a flat batch of n cases: the first of `BATCH_WIDTHS`
    that holds them, or n itself above the last one (and for n = 0)."""
    return next((w for w in BATCH_WIDTHS if w >= n), n) if n > 0 else n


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
    with ``steps``, leaves with a second axis keep its first ``steps`` entries.
    Each case's result is the same at every width (the programs are vmaps of one
    case), so padding changes no value; it only lets one compiled program serve
    batches of 2, 3 or 4 cases, or of 7 x 5 and 60.

    Example:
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
