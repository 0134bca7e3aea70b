"""Transfer-function polynomials of one design and their roots (docs/model.md §4-§5).

Polynomials are coefficient arrays in *ascending* powers of the dimensionless
Laplace variable ``s~ = s / omega_s``. Roots: `poly_roots`, `poly_roots_status`.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from .._jit import pad_batch
from .._validate import check_greater, check_positive, is_traced

# Private root internals, still reached as polynomials._x by tests and benchmarks.
from ._roots import (  # noqa: F401
    _FALLBACK_SLOTS,
    _ITERATIONS,
    _TOL,
    _WIDE_BATCH,
    _bairstow,
    _certify,
    _cubic_real_root,
    _divide,
    _eig_roots,
    _factor_quartic,
    _factor_quintic,
    _horner,
    _poly_roots,
    _quadratic_roots,
    _roots_with_status,
    _squared_limits,
    _with_fallback,
)

# The roots live in _roots.py; these names stay importable from here.
from ._roots import poly_roots as poly_roots
from ._roots import poly_roots_status as poly_roots_status
from ._roots import polyder as polyder
from .design import ConventionalDesign, Design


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


def polynomials(design) -> tuple[jax.Array, dict[str, jax.Array]]:
    """Denominator Q and the numerators of every transfer function of a design.

    Returns ``(Q, numerators)`` with ascending coefficient arrays; the numerators
    are keyed ``mu`` (N), ``mu_u`` (s~² P + N), ``u`` (s~² N), ``eta``
    (s~² P, sign dropped) and ``tau`` (eps3 s~² (eps1 s~² P + (1 + eps1) N)).
    Q has degree 5 for a `Design` and 4 for a `ConventionalDesign`. The
    coefficient axis comes first: shape ``(degree + 1, *b)`` for fields of one
    shape b (``(degree + 1,)`` for a scalar design).
    """
    z = jnp.zeros(())
    if isinstance(design, Design):
        e1, e2, e3, e4 = (jnp.asarray(x, dtype=float) for x in fields(design))
        n = [1.0 + z, e4]  # N = 1 + eps4 s
        p = [e2, e4]  # P = eps2 + eps4 s
    else:
        e1, e3, xi = (jnp.asarray(x, dtype=float) for x in fields(design))
        n = [1.0 + z, 2.0 * xi]  # N = 1 + 2 xi s
        p = [1.0 + z]  # P = 1
    s2p, s4p, s2n = [z, z] + p, [z, z, z, z] + p, [z, z] + n
    q = _add(_add(_scale(e1 * e3, s4p), _scale((1.0 + e1) * e3, s2n)), _add(s2p, n))
    tau = _scale(e3, _add(_scale(e1, s4p), _scale(1.0 + e1, s2n)))
    nums = {"mu": n, "mu_u": _add(s2p, n), "u": s2n, "eta": s2p, "tau": tau}
    deg = 5 if isinstance(design, Design) else 4
    q = jnp.stack(jnp.broadcast_arrays(*q[: deg + 1]))
    return q, {k: jnp.stack(jnp.broadcast_arrays(*v)) for k, v in nums.items()}


def _scale(a, p):
    return [a * c for c in p]


def _add(p, q):
    m = max(len(p), len(q))
    p = list(p) + [0.0] * (m - len(p))
    q = list(q) + [0.0] * (m - len(q))
    return [a + b for a, b in zip(p, q)]


def polyval(c: jax.Array, x: jax.Array) -> jax.Array:
    """Horner evaluation of ascending coefficients `c` at `x`."""
    out = jnp.zeros_like(x) + c[-1]
    for k in range(c.shape[0] - 2, -1, -1):
        out = out * x + c[k]
    return out


def fields(design) -> tuple:
    """The field values of a design, in declaration order."""
    return tuple(getattr(design, f.name) for f in dataclasses.fields(design))


def _broadcast_design(design):
    """Broadcast the fields of `design` to one shape; return (flat design, shape)."""
    leaves = [jnp.asarray(x, dtype=float) for x in fields(design)]
    shape = jnp.broadcast_shapes(*(x.shape for x in leaves))
    flat = [jnp.broadcast_to(x, shape).reshape(-1) for x in leaves]
    return type(design)(*flat), shape
