"""Exact stationary covariances of a block-triangular linear system (docs/model.md §9)."""

from __future__ import annotations

import functools

import jax.numpy as jnp
import numpy as np


def _sylvester(a, b, c):
    """Solve A X + X B^T = C by the Kronecker-sum system (row-major vec), X of shape (n, m)."""
    n, m = a.shape[0], b.shape[0]
    op = jnp.kron(a, jnp.eye(m, dtype=a.dtype)) + jnp.kron(jnp.eye(n, dtype=a.dtype), b)
    return jnp.linalg.solve(op, c.reshape(-1)).reshape(n, m)


@functools.cache
def _vech_operators(n):
    """Constant maps of the symmetric Lyapunov operator on the n(n+1)/2 unknowns p_ij,
    i <= j: ``T`` (m, m, n²) with ``M = T @ vec(a)`` the operator's matrix, ``pick``
    (m, n²) taking vech(q) from vec(q), and ``unpack`` (n², m) rebuilding vec(p)."""
    pairs = [(i, j) for i in range(n) for j in range(i, n)]
    m = len(pairs)
    index = {}
    for k, (i, j) in enumerate(pairs):
        index[i, j] = index[j, i] = k
    T = np.zeros((m, m, n * n))
    for row, (i, j) in enumerate(pairs):
        for k in range(n):  # (a p)_ij + (p a^T)_ij = sum_k a_ik p_kj + p_ik a_jk
            T[row, index[k, j], i * n + k] += 1.0
            T[row, index[i, k], j * n + k] += 1.0
    pick = np.zeros((m, n * n))
    unpack = np.zeros((n * n, m))
    for k, (i, j) in enumerate(pairs):
        pick[k, i * n + j] = 1.0
        unpack[i * n + j, k] = unpack[j * n + i, k] = 1.0
    return T, pick, unpack


def lyapunov(a, q):
    """Solve ``a p + p a^T + q = 0`` for symmetric p, q (n, n), exactly.

    The equation is symmetric, so only the n(n+1)/2 unknowns p_ij (i <= j) are solved
    for (15 instead of the Kronecker sum's 25 for n = 5); a must be Hurwitz.

    Examples
    --------
    >>> import numpy as np, scipy.linalg
    >>> a = np.array([[0.0, 1.0], [-4.0, -0.4]])
    >>> q = np.diag([0.0, 2.0])
    >>> p = np.asarray(lyapunov(a, q))
    >>> bool(np.allclose(p, scipy.linalg.solve_continuous_lyapunov(a, -q)))
    True
    """
    n = a.shape[0]
    T, pick, unpack = _vech_operators(n)
    op = jnp.tensordot(jnp.asarray(T), a.reshape(-1), axes=1)
    p = jnp.linalg.solve(op, -(jnp.asarray(pick) @ q.reshape(-1)))
    return (jnp.asarray(unpack) @ p).reshape(n, n)


def lyapunov_block(a11, a21, a22, q11):
    """Covariance P of the block-triangular system A = [[A11, 0], [A21, A22]], noise Q11 into block 1.

    Solves A P + P A^T + diag(Q11, 0) = 0 block by block, exactly:

        A11 P11 + P11 A11^T = -Q11
        A22 P21 + P21 A11^T = -A21 P11
        A22 P22 + P22 A22^T = -(A21 P21^T + P21 A21^T)

    (n1² + n2 n1 + n2² unknowns instead of (n1 + n2)²). Both A11 and A22 must be Hurwitz.
    """
    p11 = _sylvester(a11, a11, -q11)
    p11 = 0.5 * (p11 + p11.T)
    p21 = _sylvester(a22, a11, -a21 @ p11)
    rhs = a21 @ p21.T
    p22 = _sylvester(a22, a22, -(rhs + rhs.T))
    p22 = 0.5 * (p22 + p22.T)
    return jnp.block([[p11, p21.T], [p21, p22]])
