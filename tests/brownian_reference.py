"""Test helper: a Brownian path of given increments for diffrax, written here for the tests.

`TabulatedBrownian` hands a fixed-step diffrax SDE solve (`diffrax.StepTo` on the same
grid) the increment W and space-time Lévy area H of each step, so that diffrax's own
`diffrax.ShARK` can be run on increments the test chooses. Shares no code with jaxsusp.
"""

import diffrax
import equinox as eqx
import jax
import jax.numpy as jnp


class TabulatedBrownian(diffrax.AbstractBrownianPath):
    """Increments W and space-time Lévy areas H of B on the steps of ``grid``.

    Only valid for queries over one step ``[grid[i], grid[i + 1]]``.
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

    def evaluate(self, t0, t1=None, left=True, use_levy=False):
        del left
        # the step whose midpoint this is (robust to rounding of the step's ends)
        i = jnp.clip(jnp.searchsorted(self.grid, 0.5 * (t0 + t1)) - 1, 0, self.W.shape[0] - 1)
        if not use_levy:
            return self.W[i]
        return diffrax.SpaceTimeLevyArea(dt=t1 - t0, W=self.W[i], H=self.H[i])
