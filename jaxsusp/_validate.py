"""Eager input checks that name the parameter and its allowed range.

Checks run only on concrete values. Under `jax.jit` (or any other trace) the
values are tracers, the checks are skipped, and the numerical core returns NaN
for invalid input instead (see `jaxsusp.model` and `jaxsusp.criteria`).
"""

from __future__ import annotations

import jax
import numpy as np


def is_traced(*xs) -> bool:
    """True if any leaf of `xs` is a JAX tracer (we are inside jit, vmap or grad)."""
    return any(isinstance(leaf, jax.core.Tracer) for leaf in jax.tree_util.tree_leaves(xs))


def _values(x):
    return np.asarray(x, dtype=np.float64)


def as_array(x, dtype=float):
    """``x`` as an array of ``dtype``: NumPy when concrete (so no eager JAX operation
    compiles for each new value or shape), JAX when traced."""
    import jax.numpy as jnp

    return jnp.asarray(x, dtype) if is_traced(x) else np.asarray(x, dtype)


def check_grid(name: str, x):
    """``x`` as a float64 array; ValueError unless every value is finite and >= 0.

    For the time and frequency grids of the responses: checked in NumPy, and only
    when concrete (a traced grid is returned as a JAX array, unchecked).
    """
    x = as_array(x, np.float64)
    if not is_traced(x) and not np.all(np.isfinite(x) & (x >= 0)):
        raise ValueError(f"{name} must be finite and >= 0 (allowed range [0, inf))")
    return x


def check_positive(name: str, x) -> None:
    """Raise ValueError unless every value of `x` is finite and > 0 (skipped under tracing)."""
    if is_traced(x):
        return
    a = _values(x)
    if a.size == 0:
        raise ValueError(f"{name} is empty; it must hold finite values > 0")
    if not np.all(np.isfinite(a)) or np.any(a <= 0.0):
        bad = a[~(np.isfinite(a) & (a > 0.0))].ravel()[:3]
        raise ValueError(f"{name} must be finite and > 0 (allowed range (0, inf)); got {bad}")


def check_greater(name: str, x, lower: float) -> None:
    """Raise ValueError unless every value of `x` is finite and > `lower` (skipped under tracing)."""
    if is_traced(x):
        return
    a = _values(x)
    if a.size == 0:
        raise ValueError(f"{name} is empty; it must hold finite values > {lower:g}")
    if not np.all(np.isfinite(a)) or np.any(a <= lower):
        bad = a[~(np.isfinite(a) & (a > lower))].ravel()[:3]
        raise ValueError(
            f"{name} must be finite and > {lower:g} (allowed range ({lower:g}, inf)); got {bad}"
        )


def check_range(name: str, r_range) -> tuple:
    """Check a frequency range (r1, r2) with 0 <= r1 < r2 < inf; return it as a tuple."""
    if is_traced(r_range):
        return tuple(r_range)
    try:
        r1, r2 = (float(v) for v in r_range)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name} must be a pair (r1, r2) of numbers; got {r_range!r}") from err
    if not (np.isfinite(r1) and np.isfinite(r2)) or r1 < 0.0 or r2 <= r1:
        raise ValueError(
            f"{name} must satisfy 0 <= r1 < r2 < inf (a non-negative, increasing pair); "
            f"got ({r1}, {r2})"
        )
    return (r1, r2)


def check_interval(name: str, x, lo: float, hi: float = np.inf, *, unit: str = "", closed_lo=False):
    """Raise ValueError unless every value of `x` is finite and in (lo, hi) (or [lo, hi)).

    `name` should say what the parameter is, e.g. ``"QuarterCar.m_s (sprung mass, kg)"``;
    the message gives the allowed range in `unit`. Skipped under tracing.
    """
    if is_traced(x):
        return
    try:
        a = _values(x)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name} must be a real number; got {x!r}") from err
    ok = np.isfinite(a) & (a < hi) & ((a >= lo) if closed_lo else (a > lo))
    if a.size == 0 or not np.all(ok):
        bad = a[~ok].ravel()[:3] if a.size else a
        left = "[" if closed_lo else "("
        rng = f"{left}{lo:g}, {hi:g})" + (f" {unit}" if unit else "")
        shown = bad[0] if bad.size == 1 else bad
        raise ValueError(f"{name} must be finite and in {rng}; got {shown}")
