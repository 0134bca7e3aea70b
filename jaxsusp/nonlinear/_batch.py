"""Batching of per-case solvers: broadcast-and-vmap, and an outer loop that drops finished cases.

Under vmap a while loop runs until its slowest lane is done, so one batch over
all cases pays max(iterations) x max(steps per iteration) for every case. The
outer loop here advances only the cases still running, a few iterations per
compiled call, sorted by their last solver step count and cut into chunks of the
package's batch widths (`jaxsusp._jit.chunks`), so cases that finish early stop
costing time.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from .._jit import PERIODIC_LEAST, chunks, flat_columns


def _broadcast_vmap(fn, *trees):
    """vmap `fn` over the broadcast of every array leaf of `trees`; restore the batch shape."""
    leaves, treedef = jax.tree_util.tree_flatten(trees)
    arrs = [jnp.asarray(x, dtype=float) for x in leaves]
    shape = jnp.broadcast_shapes(*(x.shape for x in arrs)) if arrs else ()
    flat = [jnp.broadcast_to(x, shape).reshape(-1) for x in arrs]
    out = jax.vmap(lambda *ls: fn(*jax.tree_util.tree_unflatten(treedef, ls)))(*flat)
    return jax.tree_util.tree_map(lambda x: x.reshape(shape + x.shape[1:]), out)


# Widths each advance program has run at in this process (so it is compiled there).
_RAN: dict = {}


def _columns(trees):
    """Broadcast every leaf of `trees` to one batch shape; return (shape, flat columns, rebuild)."""
    leaves, treedef = jax.tree_util.tree_flatten(trees)
    shape, cols = flat_columns(leaves)

    def params(idx):
        return jax.tree_util.tree_unflatten(treedef, [jnp.asarray(x[idx]) for x in cols])

    return shape, (cols[0].size if cols else 1), params


def _run_chunked(trees, start, advance, active, cfg):
    """Drive per-case iterations over a broadcast batch.

    Parameters
    ----------
    trees : tuple of PyTrees
        The per-case parameters (broadcast together).
    start : callable
        ``start(params, cfg)``, jitted and vmapped over a chunk: initial states.
    advance : callable or tuple of callables
        ``advance(params, state, cfg)``, jitted and vmapped: a few more
        iterations. With several, ``active`` picks one per case.
    active : callable
        ``active(state)`` on NumPy leaves: per case, True (or the index into
        ``advance``) while it is still running, False (or -1) when done.
    cfg : dict
        Static settings passed through.

    Returns
    -------
    PyTree
        The final states, leaves of the batch shape (+ their own trailing shape).
    """
    advances = advance if isinstance(advance, tuple) else (advance,)
    shape, N, params = _columns(trees)
    s_leaves, s_def = None, None
    # One chunk width for the start (`batch_width(N, 16, 16)`): on jax >= 0.12 a sum
    # compiled for 64 lanes can differ from one for 16 lanes in the last bits.
    B = PERIODIC_LEAST
    for i in range(0, N, B):
        idx = np.arange(i, i + B) % N
        m = min(B, N - i)
        out, s_def = jax.tree_util.tree_flatten(start(params(idx), cfg))
        if s_leaves is None:
            s_leaves = [np.empty((N,) + o.shape[1:], o.dtype) for o in out]
        for x, o in zip(s_leaves, out):
            x[idx[:m]] = np.asarray(o)[:m]
    while True:
        c = jax.tree_util.tree_unflatten(s_def, s_leaves)
        kind = np.asarray(active(c))
        kind = np.where(kind, 0, -1) if kind.dtype == bool else kind
        if not np.any(kind >= 0):
            break
        calls = []
        for j, adv in enumerate(advances):
            run = np.flatnonzero(kind == j)
            order = run[np.argsort(-np.asarray(c.steps)[run], kind="stable")]
            ran = _RAN.setdefault(adv, set())
            for idx, m in chunks(order, ran):
                sub = jax.tree_util.tree_unflatten(s_def, [jnp.asarray(x[idx]) for x in s_leaves])
                calls.append((idx[:m], m, adv(params(idx), sub, cfg)))
                ran.add(len(idx))
        for idx, m, out in calls:  # dispatch every chunk first, then collect
            for x, o in zip(s_leaves, jax.tree_util.tree_leaves(out)):
                x[idx] = np.asarray(o)[:m]
    return jax.tree_util.tree_unflatten(
        s_def, [jnp.asarray(x.reshape(shape + x.shape[1:])) for x in s_leaves]
    )
