"""Reproducer: on a CPU, does a case's result depend on the width of the batch it runs in?

Pure JAX first: ``jnp.sum(k, axis=1)`` of a ``(w, 13, 9)`` float64 array, lane 0 compared
bit for bit with the same lane computed alone, for w = 1 .. 128; then other inner shapes.
With jax 0.9.2 every width gives the same bits. With jax 0.12.1 the reduction takes
another summation order once the array has more than about 4096 elements (32 KiB), so
lane 0's last bits change with the number of other lanes (relative differences of
about 1e-15). In an adaptive ODE solve such a difference moves the step-size
decisions, and a periodic state found by shooting (tolerance 1e-5) moves by about
2e-7 relative: within the tolerance, but not the same bits.

``--frequency-response`` also solves three cases of `jaxsusp.nonlinear.frequency_response`
under `jax.jit` (one vmapped program over the batch) alone and padded to 4, 8, 16
and 64 lanes, and prints the largest relative difference of z_s from the 64-lane result
(compiles five programs: minutes on a small machine).

Run: python benchmarks/lane_bits.py [--frequency-response]
"""

import argparse

import jax
import jax.numpy as jnp
import numpy as np

jax.config.update("jax_enable_x64", True)


def reduction():
    rng = np.random.default_rng(0)
    f = jax.jit(lambda k: jnp.sum(k, axis=1))
    print(f"jax {jax.__version__}, backend {jax.default_backend()}")
    for inner in ((13, 9), (13, 14), (7, 5), (13, 70)):
        k = rng.normal(size=(128,) + inner)
        alone = np.asarray(f(k[:1]))[0]
        first, worst = None, 0.0
        for w in range(1, 129):
            lane = np.asarray(f(k[:w]))[0]
            worst = max(worst, float(np.max(np.abs(lane - alone) / np.abs(alone))))
            if first is None and not np.array_equal(lane, alone):
                first = w
        where = (
            "never"
            if first is None
            else f"from w = {first} ({first * inner[0] * inner[1]} elements)"
        )
        print(
            f"sum over axis 1 of (w, {inner[0]}, {inner[1]}): lane 0 differs from alone {where}; "
            f"largest relative difference {worst:.1e}"
        )


def frequency_response():
    import jaxsusp
    from jaxsusp import nonlinear as nl

    car = jaxsusp.QuarterCar()
    C = np.array([11e-9, 23e-9, 61e-9])

    @jax.jit
    def z_s(c):
        return nl.frequency_response(car, nl.Orifice(c), 1.7e-3, 1.7, max_periods=33).z_s

    out = {w: np.asarray(z_s(jnp.asarray(np.resize(C, w))))[:3] for w in (3, 4, 8, 16, 64)}
    for w, z in out.items():
        rel = np.max(np.abs(z - out[64]) / np.abs(out[64]))
        print(
            f"frequency_response under jit, 3 cases in {w:2d} lanes: max |dz_s| / z_s vs 64 lanes = {rel:.1e}"
        )


if __name__ == "__main__":
    ap = argparse.ArgumentParser()
    ap.add_argument("--frequency-response", action="store_true")
    args = ap.parse_args()
    reduction()
    if args.frequency_response:
        frequency_response()
