"""Dimensionless designs: the air suspension's eps1-eps4 and the conventional baseline
(docs/model.md §3, §8), and their validation: `is_valid`, `check_design`, `sanitise`."""

from __future__ import annotations

import dataclasses

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np

from .._jit import pad_batch
from .._validate import check_greater, check_positive, is_traced


class Design(eqx.Module):
    """The dimensionless design of an air-suspended quarter car (docs/model.md §3).

    Fields may be Python floats or broadcastable arrays (a PyTree, so `jax.vmap`
    batches over them):

    - ``eps1 = m_u / m_s``: mass ratio, > 0;
    - ``eps2 = k_s / k_sv``: closed-over-open stiffness ratio, > 1;
    - ``eps3 = k_s / k_t``: suspension-over-tyre stiffness ratio, > 0;
    - ``eps4 = omega_s T eps2``: dissipation factor, finite and > 0.

    Every field must be finite. The two undamped orifice limits are limits, not
    designs: eps4 -> 0 is the open orifice (spring and reservoir, K / k_s -> 1 / eps2)
    and eps4 -> inf the closed one (the spring alone, K / k_s -> 1). Both have
    poles on the imaginary axis, so their RMS over a band holding a resonance is
    infinite; `limit_frequencies` gives their natural frequencies. The functions
    that take a design raise ValueError for eps4 = 0 or inf (NaN under jit).

    Examples
    --------
    >>> import jaxsusp
    >>> d = jaxsusp.Design(0.15, 5.18, 0.2, 1.8)
    """

    eps1: jax.Array | float
    eps2: jax.Array | float
    eps3: jax.Array | float
    eps4: jax.Array | float


class ConventionalDesign(eqx.Module):
    """The spring-and-viscous-damper baseline (docs/model.md §8).

    - ``eps1 = m_u / m_s`` (> 0), ``eps3 = k / k_t`` (> 0),
    - ``xi = c / (2 sqrt(k m_s))``: damping ratio (> 0).

    Examples
    --------
    >>> import jaxsusp
    >>> d = jaxsusp.ConventionalDesign(1 / 3, 0.27, 0.15)
    """

    eps1: jax.Array | float
    eps3: jax.Array | float
    xi: jax.Array | float


def fields(design) -> tuple:
    """The field values of a design, in declaration order."""
    return tuple(getattr(design, f.name) for f in dataclasses.fields(design))


def is_valid(design) -> jax.Array:
    """Elementwise validity of a design: finite, eps1, eps3, eps4 (or xi) > 0 and eps2 > 1."""
    if isinstance(design, Design):
        f = (design.eps1, design.eps2, design.eps3, design.eps4)
        ok = (f[0] > 0) & (f[1] > 1) & (f[2] > 0) & (f[3] > 0)
    else:
        f = (design.eps1, design.eps3, design.xi)
        ok = (f[0] > 0) & (f[1] > 0) & (f[2] > 0)
    for x in f:
        ok = ok & jnp.isfinite(x)
    return ok


def sanitise(design):
    """Replace an invalid design by a harmless valid one (so no NaN leaks into gradients)."""
    ok = is_valid(design)
    if isinstance(design, Design):
        safe = Design(0.15, 3.0, 0.2, 1.0)
    else:
        safe = ConventionalDesign(0.15, 0.2, 0.3)
    return jax.tree_util.tree_map(lambda x, y: jnp.where(ok, x, y), design, safe), ok


def canonical_design(design):
    """A concrete design with float64 NumPy fields of one broadcast shape (traced: as is).

    Python floats enter JAX programs as weakly typed scalars and arrays as strongly
    typed ones, and fields of different shapes as different signatures: each mix
    would compile its own copy of the same program. In one canonical form, the same
    batch shape always reuses one program, whatever mix of floats and arrays built it.
    """
    if is_traced(design):
        return design
    values = [np.asarray(x, dtype=np.float64) for x in fields(design)]
    return type(design)(*np.broadcast_arrays(*values))


def check_design(design):
    """Raise ValueError naming the first out-of-range field (skipped under tracing).

    Returns the design in `canonical_design`'s form, for the compiled programs.
    """
    if is_traced(design):
        return design
    if isinstance(design, Design):
        check_positive("eps1", design.eps1)
        check_greater("eps2", design.eps2, 1.0)
        check_positive("eps3", design.eps3)
        check_positive("eps4", design.eps4)
    elif isinstance(design, ConventionalDesign):
        check_positive("eps1", design.eps1)
        check_positive("eps3", design.eps3)
        check_positive("xi", design.xi)
    else:
        raise TypeError(f"expected a Design or ConventionalDesign, got {type(design).__name__}")
    return canonical_design(design)


def padded_design(design, *extra):
    """A concrete design (and per-case arrays that broadcast with it) as flat columns
    padded to a compiled width (`jaxsusp._jit.pad_batch`).

    Returns ``(design, *extra, restore)``; ``restore`` maps a program's outputs back to
    the batch shape. Traced inputs, and a single design (the commonest call, whose own
    program skips the slicing), pass through unchanged, with ``restore`` the identity.
    """
    if is_traced(design, *extra) or all(np.size(x) == 1 for x in (*fields(design), *extra)):
        return (design, *extra, lambda tree: tree)
    values = fields(design)
    flat, restore = pad_batch([*values, *extra])
    return (type(design)(*flat[: len(values)]), *flat[len(values) :], restore)


def broadcast_design(design):
    """The fields of ``design`` broadcast to one shape B and flattened: ``(flat design, B)``.

    The flat design's fields have shape ``(prod(B),)``; ``B`` is the broadcast shape of
    the fields (``()`` for a scalar design). Works on traced fields.

    Examples
    --------
    >>> import jaxsusp
    >>> flat, shape = broadcast_design(jaxsusp.Design(0.15, [3.0, 4.0], 0.2, 1.0))
    >>> shape, flat.eps1.shape
    ((2,), (2,))
    """
    leaves = [jnp.asarray(x, dtype=float) for x in fields(design)]
    shape = jnp.broadcast_shapes(*(x.shape for x in leaves))
    flat = [jnp.broadcast_to(x, shape).reshape(-1) for x in leaves]
    return type(design)(*flat), shape
