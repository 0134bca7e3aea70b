"""Property: a sweep equals direct `jaxsusp.rms` calls on the same designs (Hypothesis)."""

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from tolerance import assert_close

import jaxsusp
from jaxsusp.sweeps import EPS, sweep

# The design box of the studies (docs/model.md §3): eps2 > 1, the rest > 0.
BOX = {"eps1": (0.05, 0.4), "eps2": (1.02, 30.0), "eps3": (0.05, 1.5), "eps4": (0.01, 30.0)}


def _values(name, n):
    lo, hi = BOX[name]
    return st.lists(
        st.floats(lo, hi, allow_nan=False, allow_infinity=False), min_size=n, max_size=n
    )


@st.composite
def grids(draw):
    """Two swept variables (2 and 4 values, in a drawn order), two fixed, and an r_range."""
    names = draw(st.permutations(EPS))
    swept, fixed = names[:2], names[2:]
    axes = {swept[0]: draw(_values(swept[0], 2)), swept[1]: draw(_values(swept[1], 4))}
    fixed = {n: draw(_values(n, 1))[0] for n in fixed}
    r1 = draw(st.sampled_from([0.0, 0.5, 1.0]))
    r2 = draw(st.sampled_from([5.0, 20.0]))
    return axes, fixed, (r1, r2)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(grids())
def test_sweep_equals_direct_rms_calls(grid):
    axes, fixed, r_range = grid
    # chunk_size 8 = the grid size: one compiled shape for every example.
    r = sweep(axes, fixed, r_range=r_range, chunk_size=8, progress=False)
    names = list(axes)
    cols = {}
    for n in EPS:
        if n in axes:
            shape = [1, 1]
            shape[names.index(n)] = len(axes[n])
            cols[n] = np.asarray(axes[n]).reshape(shape)
        else:
            cols[n] = np.full((1, 1), fixed[n])
    ref = jaxsusp.rms(jaxsusp.Design(*(np.broadcast_to(cols[n], (2, 4)) for n in EPS)), r_range)
    assert r.shape == (2, 4) and r.axes == tuple(names)
    for name in ("U", "Phi", "gamma"):
        got, want = getattr(r, name), np.asarray(getattr(ref, name))
        assert np.array_equal(np.isnan(got), np.isnan(want)), name
        assert_close(got, want, rtol=1e-13, what=name)
