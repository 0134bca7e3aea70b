"""Time the batched, jitted Lyapunov solve of jaxsusp.road against a SciPy loop.

For N designs (Table 1 car, eps4 on a log grid) both compute the ISO 2631-1
Wk-weighted RMS acceleration on an ISO 8608 class-C road at 20 m/s:

- jaxsusp: `criteria.road_response`, one jitted vmapped call (block-triangular
  Kronecker solves, 5 + 8 states);
- baseline: `scipy.linalg.solve_continuous_lyapunov` on the full 13-state
  system of each design, in a Python loop.

Compiles first, repeats, reports the median time, the ratio, and the largest
relative difference between the two (the
baseline is the less accurate one: against quad, jaxsusp is within ~1e-14 and
SciPy within ~3e-9 at eps4 = 50). Run: ``python benchmarks/road_lyapunov.py``.
"""

import time

import jax
import jax.numpy as jnp
import numpy as np
import scipy.linalg

import jaxsusp
from jaxsusp import criteria

jax.config.update("jax_enable_x64", True)


def median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main(n=400, repeat=5):
    car = jaxsusp.QuarterCar.paper_table1()
    eps4 = np.geomspace(0.02, 50.0, n)
    design = jaxsusp.Design(car.eps1, car.eps2, car.eps3, jnp.asarray(eps4))
    g_v = float(criteria.road_velocity_psd("C", 20.0))

    def ours():
        return jax.block_until_ready(criteria.road_response(design, car, "C", 20.0).acc_wk_rms)

    # The same 13-state systems (`criteria.road_state_space`), assembled once (jitted)
    # outside the timed SciPy loop: a P + P a^T + (G_v / 2) b b^T = 0, Wk row of c.
    wk_row = criteria.ROAD_OUTPUTS.index("acc_wk")

    @jax.jit
    def assemble(e4):
        d = jaxsusp.Design(car.eps1, car.eps2, car.eps3, e4)
        a, b, c = criteria.road_state_space(d, car)
        return a, 0.5 * g_v * jnp.outer(b, b), c[wk_row]

    a_all, q_all, c_all = (np.asarray(x) for x in jax.vmap(assemble)(jnp.asarray(eps4)))
    systems = list(zip(a_all, q_all, c_all))

    def baseline():
        res = np.empty(n)
        for i, (a, q, c) in enumerate(systems):
            p = scipy.linalg.solve_continuous_lyapunov(a, -q)
            res[i] = np.sqrt(c @ p @ c)
        return res

    got = np.asarray(ours())  # compile
    want = baseline()
    t_ours = median_time(ours, repeat)
    t_base = median_time(baseline, repeat)
    err = np.max(np.abs(got / want - 1.0))
    print(f"designs: {n}, device: {jax.devices()[0].platform}")
    print(f"jaxsusp.road (jit+vmap): {t_ours * 1e3:8.2f} ms")
    print(f"scipy loop:              {t_base * 1e3:8.2f} ms")
    print(f"speed-up (scipy / jaxsusp): {t_base / t_ours:.1f}x")
    print(f"max relative difference: {err:.2e}")


if __name__ == "__main__":
    main()
