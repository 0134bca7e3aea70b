"""The one tolerance helper of the test suite: every call states its tolerance."""

import numpy as np


def assert_close(actual, expected, *, rtol: float, atol: float = 0.0, what: str = ""):
    """Assert |actual - expected| <= atol + rtol |expected| elementwise, with a useful message
    (complex values as complex numbers: |.| is the modulus)."""
    a, e = np.asarray(actual), np.asarray(expected)
    # complex values (roots, poles) are compared as complex numbers, never cast to real
    kind = np.complex128 if np.iscomplexobj(a) or np.iscomplexobj(e) else np.float64
    a, e = a.astype(kind), e.astype(kind)
    a, e = np.broadcast_arrays(a, e)
    err = np.abs(a - e)
    bound = atol + rtol * np.abs(e)
    bad = ~(err <= bound)
    if np.any(bad):
        rel = err / np.where(e == 0, 1.0, np.abs(e))
        i = np.unravel_index(np.argmax(np.where(bad, rel, -1)), a.shape) if a.ndim else ()
        raise AssertionError(
            f"{what or 'values'} differ: {int(bad.sum())} of {a.size} outside "
            f"rtol={rtol:g}, atol={atol:g}; worst at {i}: actual={a[i]!r}, expected={e[i]!r}, "
            f"rel err={rel[i]:.3g}"
        )
