"""Fixed-step integration of an SDE with additive scalar noise, one path per key.

    dy = f(t, y) dt + g dB(t),   g a constant vector, B a standard Brownian motion

Each path's B is a `diffrax.VirtualBrownianTree` with space-time Lévy area
(`SpaceTimeLevyArea`): the path is fixed by its key, whatever the steps. The
solver is `diffrax.ShARK`, the additive-noise stochastic Runge-Kutta method
(two drift evaluations a step, strong order 1.5 for additive noise). Beside
the increment of B over a step it uses the space-time Lévy area H, i.e. the
time integral of B over the step, which is what reaches a state that
integrates the noisy one (the wheel velocity integrates the road height). A
scheme that sees only the increments (Euler-Maruyama, Heun) misses that
part of the variance, an error of order dt in the variances.

The steps are fixed (`diffrax.StepTo` on a grid), so the tree is queried on
known intervals only. `_TabulatedBrownian` asks the tree for all of them at
once (one vectorised search) before the solve and hands them to ShARK by
step index: the same increments and Lévy areas the tree gives inside the
loop (to rounding), for about a tenth of the cost, since a query inside the
loop is a ~16-level binary search of small operations run one after another.

`_shark_paths` is the same ShARK scheme written out as a `jax.lax.scan` over
uniform steps, for the random-road SDE: it draws each step's increment
``W ~ N(0, h)`` and space-time Lévy area ``H ~ N(0, h / 12)`` (independent, as
for a Brownian motion) from the path's key in blocks, and hands each step's
state to an observer, so nothing is saved per step. It gives the very states
`diffrax.ShARK` gives on the same increments (to rounding), at a fraction of
the cost of `diffrax.diffeqsolve`'s loop.
"""

from __future__ import annotations

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp
import jax.scipy.linalg as jsl


def _grid(t_end, t_mark, dt):
    """Step times 0 .. t_end (s), with t_mark on the grid and no step longer than dt."""
    n1 = max(1, int(-(-t_mark // dt)))
    n2 = max(1, int(-(-(t_end - t_mark) // dt)))
    first = jnp.linspace(0.0, t_mark, n1 + 1)
    second = jnp.linspace(t_mark, t_end, n2 + 1)[1:]
    return jnp.concatenate([first, second])


def _tree(grid, key):
    """The path's `diffrax.VirtualBrownianTree` on [grid[0], grid[-1]], resolving B below a step."""
    tol = 0.5 * jnp.min(jnp.diff(grid))
    return diffrax.VirtualBrownianTree(
        grid[0], grid[-1], tol=tol, shape=(), key=key, levy_area=diffrax.SpaceTimeLevyArea
    )


class _TabulatedBrownian(diffrax.AbstractBrownianPath):
    """A `VirtualBrownianTree`'s increments and space-time Lévy areas on the steps of a grid.

    Only valid for queries over one step ``[grid[i], grid[i + 1]]`` (what a
    fixed-step solver on that grid asks for).
    """

    grid: jax.Array
    W: jax.Array
    H: jax.Array
    levy_area: type = eqx.field(static=True, default=diffrax.SpaceTimeLevyArea)

    @property
    def t0(self):
        return self.grid[0]

    @property
    def t1(self):
        return self.grid[-1]

    @classmethod
    def of_tree(cls, tree, grid):
        inc = jax.vmap(lambda a, b: tree.evaluate(a, b, use_levy=True))(grid[:-1], grid[1:])
        return cls(grid, inc.W, inc.H)

    def evaluate(self, t0, t1=None, left=True, use_levy=False):
        del left
        # The midpoint is robust to rounding of the step's end times.
        i = jnp.searchsorted(self.grid, 0.5 * (t0 + t1)) - 1
        i = jnp.clip(i, 0, self.W.shape[0] - 1)
        if not use_levy:
            return self.W[i]
        return diffrax.SpaceTimeLevyArea(dt=t1 - t0, W=self.W[i], H=self.H[i])


def _solve_path(drift, noise, y0, args, grid, save_ts, key):
    """One path of ``dy = drift(t, y, args) dt + noise dB`` with ShARK on the steps ``grid``.

    B is the `VirtualBrownianTree` of ``key`` (`_tree`). Returns the diffrax
    solution saved at ``save_ts`` (None: at every step, then ``grid.shape[0]``
    states from t0 on and one inf row), with ``throw=False`` (a failed path
    carries its ``result``).
    """
    bm = _TabulatedBrownian.of_tree(_tree(grid, key), grid)
    terms = diffrax.MultiTerm(
        diffrax.ODETerm(drift), diffrax.ControlTerm(lambda t, y, a: noise, bm)
    )
    return diffrax.diffeqsolve(
        terms,
        diffrax.ShARK(),
        grid[0],
        grid[-1],
        None,
        y0,
        args=args,
        saveat=diffrax.SaveAt(t0=True, steps=True)
        if save_ts is None
        else diffrax.SaveAt(ts=save_ts),
        stepsize_controller=diffrax.StepTo(ts=grid),
        max_steps=grid.shape[0],
        adjoint=diffrax.DirectAdjoint(),
        throw=False,
    )


def _solve_paths(drift, noise, y0, args, grid, save_ts, key, n_paths):
    """`_solve_path` for each of n_paths keys split from ``key`` (vmap over keys)."""
    keys = jax.random.split(key, n_paths)
    return jax.vmap(lambda k: _solve_path(drift, noise, y0, args, grid, save_ts, k))(keys)


# ShARK's tableau (diffrax.ShARK, Foster, dos Reis and Strange 2023, eq. 6.1), additive noise:
# stage 1 at y + g H, stage 2 at y + (5/6) h k1 + g ((5/6) W + H), y' = y + h (0.4 k1 + 0.6 k2) + g W.
_C2 = 5.0 / 6.0
_B1, _B2 = 0.4, 0.6


def _shark_step(drift, noise, y, h, w, hh):
    """One ShARK step of ``dy = f(y) dt + noise dB`` with increment w and Lévy area hh.

    ``drift(y)`` returns ``(f(y), aux)``; returns the new state and the aux of the first
    stage (at ``y + noise hh``, which differs from y only in the noisy states).
    """
    k1, aux = drift(y + noise * hh)
    k2, _ = drift(y + (_C2 * h) * k1 + noise * (_C2 * w + hh))
    return y + h * (_B1 * k1 + _B2 * k2) + noise * w, aux


def _shark_paths(drift, noise, y0, h, i_b, n_steps, chunk, observe, obs0, key):
    """One path of ``dy = f(y) dt + noise dB`` on n_steps steps of h from t = 0, observed.

    Before step i (time i h) ``obs = observe(obs, y_i, aux_i, in_window, counted)``
    runs, with ``in_window`` 1.0 for i_b <= i < n_steps and ``counted`` 1.0 for
    i < n_steps (0.0 on the padding steps of the last block). B is drawn in blocks
    of ``chunk`` steps, block k from ``fold_in(key, k)``. Returns the final ``obs``.
    """
    n_blocks = -(-n_steps // chunk)
    root_h, root_h12 = jnp.sqrt(h), jnp.sqrt(h / 12.0)

    def block(carry, k):
        z = jax.random.normal(jax.random.fold_in(key, k), (chunk, 2), dtype=y0.dtype)
        idx = k * chunk + jnp.arange(chunk)

        def step(carry, inp):
            y, obs = carry
            i, zz = inp
            w, hh = root_h * zz[0], root_h12 * zz[1]
            y_new, aux = _shark_step(drift, noise, y, h, w, hh)
            counted = (i < n_steps).astype(y.dtype)
            in_window = counted * (i >= i_b).astype(y.dtype)
            return (y_new, observe(obs, y, aux, in_window, counted)), None

        return jax.lax.scan(step, carry, (idx, z))[0], None

    (_, obs), _ = jax.lax.scan(block, (y0, obs0), jnp.arange(n_blocks))
    return obs


def _foh(a, b, h):
    """Exact discretisation of ``x' = a x + b u`` over a step h for u linear in the step.

    Returns ``(Phi, G0, G1)`` with ``x(t + h) = Phi x(t) + G0 u(t) + G1 u(t + h)``.
    """
    n = a.shape[0]
    m = jnp.zeros((n + 2, n + 2))
    m = m.at[:n, :n].set(a).at[:n, n].set(b).at[n, n + 1].set(1.0)
    e = jsl.expm(m * h)
    f1, f2 = e[:n, n], e[:n, n + 1]
    return e[:n, :n], f1 - f2 / h, f2 / h
