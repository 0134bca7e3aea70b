"""Transfer-function polynomials of one design and their roots (docs/model.md §4-§5).

Polynomials are coefficient arrays in *ascending* powers of the dimensionless
Laplace variable ``s~ = s / omega_s``. Roots: `poly_roots`, `poly_roots_status`, `traced_poly_roots` inside a caller's
own program, and the certificate of any approximate roots, `certify_roots`.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

# The roots live in _roots.py; these names are public from here.
from ._roots import FALLBACK_SLOTS as FALLBACK_SLOTS
from ._roots import WIDE_BATCH as WIDE_BATCH
from ._roots import certify_roots as certify_roots
from ._roots import poly_roots as poly_roots
from ._roots import poly_roots_status as poly_roots_status
from ._roots import polyder as polyder
from ._roots import polyval as polyval
from ._roots import traced_poly_roots as traced_poly_roots
from .design import Design, fields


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
